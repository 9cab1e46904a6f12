"""The report of a tiny experiment, byte for byte: REPORT.md, summary.json and summary.csv of
tests/experiments/data/golden_report/golden.toml (a comparison with a baseline, pairs, a reference with a
stand-in and a claim; a sweep) against the files kept beside it.

The files were written by the report before it was split into a model and its renderers, so
this test holds the split to the same output. The run times and CPU times of the records are
replaced by fixed numbers (they are the only figures that depend on the machine). Regenerate,
after a change that is meant to change the report, with::

    METASWARM_REGENERATE_GOLDEN=1 .venv/bin/python -m pytest -q -p no:cacheprovider tests/experiments/test_exp_golden.py
"""

import os
import shutil
from pathlib import Path

import pytest

from metaswarm.experiments import load_experiment, plan, run_experiment
from metaswarm.experiments.store import Store

GOLDEN = Path(__file__).parent / "data" / "golden_report"
FILES = ("REPORT.md", "summary.json", "summary.csv")
#: what a run of the command would put in the report's invocation line, minus the wall time
INVOCATION = {"command": "metaswarm experiment golden.toml", "executed": 40, "reused": 0, "shared": 0,
              "executor": "1 local process", "run_seconds": 1.5, "redone_corrupt": []}


def fixed_times(monkeypatch):
    """Records read with run times and CPU times that depend only on the run's index."""
    load = Store.load

    def load_with_fixed_times(self, task):
        record = load(self, task)
        record["result"]["elapsed_s"] = 0.25 * (task.run + 1)
        record["cpu_s"] = 0.125 * (task.run + 1)
        return record

    monkeypatch.setattr(Store, "load", load_with_fixed_times)


@pytest.fixture(scope="module")
def golden(tmp_path_factory):
    """The experiment run once; its report written again with fixed times, and its model."""
    from metaswarm.experiments.report import compute_report, write_report
    from metaswarm.registry import get_registry

    experiment = load_experiment(GOLDEN / "golden.toml")
    out = tmp_path_factory.mktemp("golden") / "out"
    run_experiment(experiment, out, workers=1, progress=False)
    with pytest.MonkeyPatch.context() as monkeypatch:
        fixed_times(monkeypatch)
        write_report(experiment, plan(experiment), Store(out), out, registry=get_registry(),
                     invocation=dict(INVOCATION), workers=1, progress=False)
        model = compute_report(experiment, plan(experiment), out, registry=get_registry(),
                               invocation=dict(INVOCATION), workers=1, progress=False)
    return out, model


def test_the_report_of_the_tiny_experiment_is_the_one_kept(golden):
    out, _ = golden
    if os.environ.get("METASWARM_REGENERATE_GOLDEN"):
        for name in FILES:
            shutil.copyfile(out / name, GOLDEN / name)
        pytest.skip("golden files regenerated")
    for name in FILES:
        assert (out / name).read_text() == (GOLDEN / name).read_text(), name


def numbers(value, seen=None) -> list:
    """Every number (not a bool) in nested data: dicts, lists, dataclasses (their fields and
    properties), pydantic models (their fields)."""
    import dataclasses

    import numpy as np
    from pydantic import BaseModel

    seen = {} if seen is None else seen  # id -> object, kept alive so that no id is reused
    if isinstance(value, bool) or value is None or isinstance(value, (str, np.ndarray)):
        return []
    if isinstance(value, (int, float)):
        return [value]
    if id(value) in seen:
        return []
    seen[id(value)] = value
    if isinstance(value, dict):
        return [n for k, v in value.items() for n in numbers(k, seen) + numbers(v, seen)]
    if isinstance(value, (list, tuple, set, frozenset)):
        return [n for v in value for n in numbers(v, seen)]
    if isinstance(value, BaseModel):
        return numbers(value.model_dump(), seen)
    if dataclasses.is_dataclass(value):
        out = [n for f in dataclasses.fields(value) for n in numbers(getattr(value, f.name), seen)]
        props = [k for k, v in vars(type(value)).items() if isinstance(v, property)]
        return out + [n for k in props for n in numbers(getattr(value, k), seen)]
    return []


def test_every_number_of_summary_json_is_one_of_the_model(golden):
    import json
    import math

    from metaswarm.experiments.report import render_json

    out, model = golden
    text = (out / "summary.json").read_text()
    assert render_json(model) == text  # summary.json is a view of the model ...
    in_model = {n for n in numbers(model) if not (isinstance(n, float) and math.isnan(n))}
    in_json = numbers(json.loads(text))
    assert len(in_json) > 300
    missing = [n for n in in_json if n not in in_model]
    assert not missing, missing[:10]  # ... holding no number the model has not


def test_the_markdown_tables_show_the_values_of_the_model(golden):
    from metaswarm.experiments.report import render_markdown
    from metaswarm.experiments.report.markdown import _fmt, _fmt_p

    out, model = golden
    text = (out / "REPORT.md").read_text()
    assert render_markdown(model) == text
    checked = 0
    for section in model.sections:
        for group in section.groups:
            table = text.split(f"#### {group.title}\n\n", 1)[1].split("\n\n", 1)[0].splitlines()
            head = [c.strip() for c in table[0].strip("|").split("|")]
            for line, row in zip(table[2:], group.rows, strict=True):
                cells = dict(zip(head, (c.strip() for c in line.strip("|").split("|"))))
                assert cells["mean"] == _fmt(row.stats["mean"]) and cells["median"] == _fmt(row.stats["median"])
                assert cells["worst"] == _fmt(row.stats["worst"]) and cells["runs"] == str(row.stats["n"])
                if row.row != group.baseline:
                    assert cells["p (Holm)"] == _fmt_p(row.p_holm)
                checked += 1
    assert checked == 2 * 4 + 2 + 2


def test_both_views_follow_a_change_of_the_model(golden):
    import copy
    import json

    from metaswarm.experiments.report import render_json, render_markdown

    _, model = golden
    changed = copy.deepcopy(model)
    row = changed.sections[0].groups[0].rows[0]
    row.stats["mean"] = 123.456
    row.verdict = "a verdict of the model"
    md, data = render_markdown(changed), json.loads(render_json(changed))
    first = data["sections"][0]["groups"][0]["rows"][0]
    assert (first["mean"], first["verdict"]) == (123.456, "a verdict of the model")
    assert f"| {row.row} | 4 | 123.5 |" in md and "| a verdict of the model |" in md
    assert render_markdown(model) != md
