"""UCAV 3D path planning in a dynamic environment (Zhang & Duan, PPPIO paper) as a metaswarm plugin.

Registers the problems ``ucav-case1``, ``ucav-case2``, ``ucav-case3`` (the bundled scenarios),
``ucav-spso-terrain`` (real terrain, a gridded elevation model) and ``ucav`` (any scenario file:
``--problem-set scenario=FILE``), the ``metaswarm evaluate`` and ``metaswarm fly`` commands, the
experiment run kind ``flight`` (closed-loop replanning, ``docs/flight.md``), and the solution
metrics and report hooks (path files and figures for ``run --out``
and experiment reports). See ``docs/ucav.md``.

Public API: :class:`~.scenario.Scenario`, :func:`~.scenario.load_scenario`,
:func:`~.scenario.bundled_scenario`, :func:`~.cost.evaluate_polylines` (any polyline from S to
T), :class:`~.problem.UcavProblem` (the decision vector of Section 2.3),
:func:`~.smoothing.smooth_path`, and from :mod:`.terrain`: :class:`~.terrain.Terrain` (the
terrain interface of the cost model), :class:`~.terrain.SineTerrain` (Eq. 1) and the gridded
terrain (``ElevationGrid``, ``GridTerrain``, ``load_grid``).

Subpackages, and what may import what:

- :mod:`.terrain` (the terrains): ``interface`` (:class:`~.terrain.Terrain`, what a terrain must
  provide), ``certified`` (the certified clearance of U12: pieces proven clear or a point below
  found), ``sine``, ``sine_kernel``, ``sine_fast`` and ``sine_coarse`` (Eq. 1 and its compiled passes),
  ``grid``, ``grid_io``, ``grid_walk`` and ``grid_kernel`` (the gridded terrain: its types, its
  GeoTIFF/``.npy``/``.npz`` readers, the compiled exact length under the terrain and its
  vectorised reference). The terrain imports nothing of the rest of this package: neither the
  problem (scenario, cost, problem) nor the output.
- The problem, flat in this package: ``scenario`` (the scenario file, U1–U13), ``cost`` (Eq. 2
  vectorised, with ``inside_kernel``, the compiled exact ``L_inside``, and ``cost_kernel``, the
  compiled decoding, geometry and last elementwise stage), ``problem`` (the decision
  vector), ``smoothing`` (Section 5), ``reference`` (the per-path re-check), ``truth``, ``cli``
  and ``paper_experiment``. It imports the terrain, never the output (the plugin hooks below load
  the report lazily). ``grid`` is the gridded terrain under its former module name, kept for
  importers outside this package.
- :mod:`.output` (what is written for people): ``figures``, ``animation`` (the flight GIF) and
  ``report`` (solution metrics and report files). It may import the terrain and the problem.
- :mod:`.flight` (closed-loop replanning, ``docs/flight.md``): may import all of the above.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

from pydantic import Field

from metaswarm.base.params import Params
from metaswarm import ProblemEntry, hookimpl

from .cost import DEFAULT_SAMPLE_STEP, RECHECK_SAMPLE_STEP, TERM_KEYS, CostTerms, evaluate_polylines
from .problem import Polyline, UcavProblem
from .scenario import BUNDLED, BUNDLED_GRID, Scenario, Zone, bundled_scenario, load_scenario
from .smoothing import SmoothedPath, smooth_path
from .terrain import SineTerrain, Terrain

__all__ = [
    "BUNDLED", "BUNDLED_GRID", "CostTerms", "DEFAULT_SAMPLE_STEP", "Polyline", "RECHECK_SAMPLE_STEP", "Scenario",
    "SineTerrain", "SmoothedPath", "TERM_KEYS", "Terrain", "UcavProblem", "Zone", "bundled_scenario",
    "evaluate_polylines", "load_scenario", "smooth_path",
]


class CaseParams(Params):
    """Parameters of ``ucav-case1`` … ``ucav-case3``."""

    sample_step: float = Field(DEFAULT_SAMPLE_STEP, gt=0, le=100, description="step of the collision sampling (U12)")
    waypoints: int | None = Field(None, ge=1, le=1000, description="D, interior waypoints (default: the scenario's, 10)")


class ScenarioParams(CaseParams):
    """Parameters of ``ucav``: a scenario file (TOML or JSON) and the case parameters."""

    scenario: Path = Field(description="scenario file, TOML or JSON (schema: docs/ucav.md)")


def _build(case: str | None, params: CaseParams) -> UcavProblem:
    from metaswarm.base.errors import ConfigError

    try:
        scenario = bundled_scenario(case) if case is not None else load_scenario(params.scenario)
    except ConfigError as exc:
        raise ConfigError(f"problem '{'ucav-' + case if case else 'ucav'}': {exc}") from None
    scenario = scenario.with_overrides(waypoints=params.waypoints)
    return UcavProblem(scenario, params.sample_step, name=f"ucav-{case}" if case else "ucav")


@hookimpl
def metaswarm_problems():
    from metaswarm.base.io import read_mapping

    scenarios = Path(__file__).parent / "scenarios"
    entries = [   # descriptions read from the files: no terrain is loaded to register the problems
        ProblemEntry(f"ucav-{case}", partial(_build, case), CaseParams,
                     f"UCAV 3D path planning, bundled {case}: {read_mapping(scenarios / (case + '.toml')).get('description', '')}",
                     examples=({}, {"waypoints": 3, "sample_step": 1.0}))
        for case in BUNDLED + BUNDLED_GRID
    ]
    example_file = Path(__file__).parent / "scenarios" / "case2.toml"
    entries.append(ProblemEntry("ucav", partial(_build, None), ScenarioParams,
                                "UCAV 3D path planning on a scenario file (--problem-set scenario=FILE)",
                                examples=({"scenario": str(example_file)},)))
    return entries


@hookimpl
def metaswarm_commands():
    from .cli import EVALUATE
    from .flight.command import FLY

    return [EVALUATE, FLY]


@hookimpl
def metaswarm_run_kinds():
    from .flight.run_kind import FLIGHT

    return [FLIGHT]


@hookimpl
def metaswarm_solution_metrics(problem, x):
    if not isinstance(problem, UcavProblem):
        return None
    from .output.report import solution_metrics

    return solution_metrics(problem, x)


@hookimpl
def metaswarm_solution_report(problem, solutions, out_dir):
    if not isinstance(problem, UcavProblem):
        return None
    from .output.report import write_report

    return write_report(problem, solutions, Path(out_dir))

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "problems": {
        'ucav-case1': 'UCAV 3D path planning, bundled case1: every danger zone moves at constant velocity',
        'ucav-case2': 'UCAV 3D path planning, bundled case2: moving danger zones and one fixed zone (the third)',
        'ucav-case3': 'UCAV 3D path planning, bundled case3: all danger zones fixed',
        'ucav-spso-terrain': 'UCAV 3D path planning, bundled spso-terrain: the SPSO elevation model (real terrain, bilinear) with six moving danger zones',
        'ucav': 'UCAV 3D path planning on a scenario file (--problem-set scenario=FILE)',
    },
    "commands": {
        'evaluate': 'cost terms of one path on a UCAV problem',
        'fly': 'fly a UCAV plan in a changing world, replanning on the way',
    },
    "run_kinds": {
        'flight': 'fly the plan in a world that differs from its model, replanning on the way (open loop: replan_every = none)',
    },
}
