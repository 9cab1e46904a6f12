"""The SPSO benchmark (Phung & Ha 2021) as a metaswarm problem plugin.

Registers the problem ``spso`` (their scenario and cost on the bundled elevation model; the
Cartesian or spherical vector as ``representation``; readings S1–S3 as parameters), the
solution metrics and figures (3D view over the terrain, plan view with the threats), and the
bundled experiment ``spso`` (``metaswarm reproduce spso``). See ``docs/spso.md``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field

from metaswarm.base.params import Params
from metaswarm import ExperimentEntry, ProblemEntry, hookimpl

from .benchmark import TERM_KEYS, SpsoCost, SpsoProblem, SpsoScenario, bundled_terrain_path

__all__ = ["SpsoCost", "SpsoParams", "SpsoProblem", "SpsoScenario", "TERM_KEYS", "bundled_terrain_path"]

EXPERIMENTS = Path(__file__).resolve().parent / "experiments"


class SpsoParams(Params):
    """Parameters of the problem ``spso``."""

    representation: Literal["spherical", "cartesian"] = Field(
        "spherical", description="decision vector: (r, ψ, φ) per node (theirs for SPSO) or (x, y, z) per node")
    interpolation: Literal["bilinear", "nearest"] = Field(
        "bilinear", description="S1: terrain height between nodes of the grid; theirs is 'nearest'")
    terrain_check: bool = Field(
        False, description="S2: a path whose segments cut the terrain costs inf (off: their cost, checked at nodes only)")
    heading: Literal["theirs", "target"] = Field(
        "theirs", description="S3: φ0 = atan2(dy, dx) as their code, or the direction of T for their sin/cos order")
    nodes: int = Field(10, ge=1, le=200, description="n, interior path nodes")


def _build(p: SpsoParams) -> SpsoProblem:
    scenario = SpsoScenario() if p.nodes == 10 else SpsoScenario(nodes=p.nodes)
    return SpsoProblem(scenario, representation=p.representation, interpolation=p.interpolation,
                       terrain_check=p.terrain_check, heading=p.heading, name="spso")


@hookimpl
def metaswarm_problems():
    return [ProblemEntry(
        "spso", _build, SpsoParams,
        "SPSO benchmark (Phung & Ha 2021): UAV path on a real elevation model with six threats, their cost J1-J4",
        examples=({}, {"representation": "cartesian", "nodes": 3}, {"terrain_check": True, "interpolation": "nearest"}),
    )]


@hookimpl
def metaswarm_experiments():
    return [ExperimentEntry(
        "spso", EXPERIMENTS / "spso.toml",
        "the SPSO benchmark: SPSO, PSO, DE, PPPIO on their scenario, spherical and Cartesian vectors",
    )]


@hookimpl
def metaswarm_solution_metrics(problem, x):
    if not isinstance(problem, SpsoProblem):
        return None
    from .report import solution_metrics

    return solution_metrics(problem, x)


@hookimpl
def metaswarm_solution_report(problem, solutions, out_dir):
    if not isinstance(problem, SpsoProblem):
        return None
    from .report import write_report

    return write_report(problem, solutions, Path(out_dir))

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "problems": {
        'spso': 'SPSO benchmark (Phung & Ha 2021): UAV path on a real elevation model with six threats, their cost J1-J4',
    },
    "experiments": {
        'spso': 'the SPSO benchmark: SPSO, PSO, DE, PPPIO on their scenario, spherical and Cartesian vectors',
    },
}
