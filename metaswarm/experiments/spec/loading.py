"""Reading an experiment file: one section, or a suite whose ``parts`` are section files
(relative to it) sharing its defaults. Every error names the file it is in and the field."""

from __future__ import annotations

from pathlib import Path
from collections.abc import Iterable
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError, field_validator, model_validator

from metaswarm.base.errors import ConfigError, config_error, shorten
from metaswarm.base.io import read_mapping
from metaswarm.experiments.spec.models import SUITE_KEYS, ExperimentSpec, check_name, parse_section, text, unknown_fields, whole_number


class SuiteSpec(BaseModel):
    """A suite file: its parts and the defaults (seed, runs, quick_runs) of the parts that set none."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    title: str = ""
    description: str = ""
    seed: int = 0
    runs: int = 10
    quick_runs: int | None = None
    parts: tuple[str, ...]

    @model_validator(mode="before")
    @classmethod
    def _known_fields(cls, data: Any) -> Any:
        unknown_fields(data, SUITE_KEYS, " in a suite file (it has 'parts')")
        return data

    _name = field_validator("name", mode="before")(classmethod(lambda cls, v: check_name(v)))
    _text = field_validator("title", "description", mode="before")(classmethod(lambda cls, v: text(v)))
    _seed = field_validator("seed", mode="before")(classmethod(lambda cls, v: whole_number(v, 0)))
    _runs = field_validator("runs", mode="before")(classmethod(lambda cls, v: whole_number(v, 1)))
    _quick = field_validator("quick_runs", mode="before")(
        classmethod(lambda cls, v: None if v is None else whole_number(v, 1)))

    @field_validator("parts", mode="before")
    @classmethod
    def _parts(cls, value: Any) -> Any:
        if not isinstance(value, list) or not value or not all(isinstance(p, str) for p in value):
            raise ConfigError("parts must be a non-empty list of file names")
        return tuple(value)


def load_experiment(path: str | Path, registry=None, allowed_modules: Iterable[str] = ()) -> ExperimentSpec:
    """Read an experiment file (a section or a suite of section files); errors name file and field.

    Relative paths in it (``parts``, and problem parameters that are paths) are relative to its folder.
    A problem named ``module:function`` must come from a module in the folder of the file that
    names it, or one in ``allowed_modules`` (the command's ``--allow-module``) or
    ``METASWARM_ALLOW_MODULES``; any other is refused before anything is imported.
    """
    path = Path(path)
    data = read_mapping(path)
    where = shorten(path)
    if "parts" not in data:
        section = parse_section(data, name=path.stem, where=where, base=path.parent, registry=registry,
                                allowed_modules=tuple(allowed_modules))
        return ExperimentSpec(section.name, section.title, section.description, (section,), str(path))
    try:
        suite = SuiteSpec.model_validate({"name": path.stem, **data})
    except ValidationError as exc:
        raise config_error(where, exc) from None
    defaults = {"seed": suite.seed, "runs": suite.runs, "quick_runs": suite.quick_runs}
    sections = []
    for part in suite.parts:
        part_path = path.parent / part
        part_data = read_mapping(part_path)
        if "parts" in part_data:
            raise ConfigError(f"{part_path}: a part cannot itself have parts")
        sections.append(parse_section(part_data, name=part_path.stem, where=shorten(part_path), defaults=defaults,
                                      base=part_path.parent, registry=registry,
                                      allowed_modules=tuple(allowed_modules)))
    names = [s.name for s in sections]
    for n in names:
        if names.count(n) > 1:
            raise ConfigError(f"{where}: two parts are named '{n}'; give each a distinct 'name'")
    return ExperimentSpec(suite.name, suite.title or suite.name, suite.description, tuple(sections), str(path))
