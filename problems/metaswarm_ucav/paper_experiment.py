"""Bundled experiments: the paper's comparison (``metaswarm reproduce``, name ``paper``) and the
closed-loop flights (``metaswarm reproduce flight``, ``docs/flight.md``), and a close measurement
of PPPIO's feasible share (``metaswarm reproduce pppio-feasibility --full``,
``docs/readings-study.md``).

The experiment is data: the TOML spec files in ``experiments/`` next to this module
(``paper.toml`` lists the parts (a)–(e); (a), (b) and (e) hold the paper's Table 1 as reference
values).
"""

from __future__ import annotations

from pathlib import Path

from metaswarm import ExperimentEntry, hookimpl

EXPERIMENTS = Path(__file__).resolve().parent / "experiments"


@hookimpl
def metaswarm_experiments():
    return [
        ExperimentEntry(
            "paper",
            EXPERIMENTS / "paper.toml",
            "the paper's comparison on the three UCAV cases: paper style (Np = 150, Nc = 200), "
            "equal FE budget, PPPIO parameter analysis, ablation, readings study",
        ),
        ExperimentEntry(
            "pppio-feasibility",
            EXPERIMENTS / "pppio-feasibility.toml",
            "PPPIO's feasible share on the three cases at the paper's setting, with 100 runs per cell "
            "(--full): the default readings and the readings that raised it in the readings study",
        ),
        ExperimentEntry(
            "constraints",
            EXPERIMENTS / "constraints" / "constraints.toml",
            "every built-in algorithm with each constraint-handling method (penalty, feasibility, epsilon, "
            "stochastic ranking) on the three cases and the real terrain, at the paper's setting",
        ),
        ExperimentEntry(
            "spso-terrain",
            EXPERIMENTS / "spso-terrain.toml",
            "our UCAV cost on the SPSO benchmark's real elevation model with moving zones: PPPIO, PIO, PSO, DE, SPSO",
        ),
        ExperimentEntry(
            "flight",
            EXPERIMENTS / "flight.toml",
            "closed-loop replanning against the open loop on the three cases, each in a world where "
            "zones turn and one pops up (PPPIO, PSO, DE; plans searched with the paper's penalty and with "
            "the feasibility rules; measure: true time inside zones)",
        ),
    ]

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "experiments": {
        'paper': "the paper's comparison on the three UCAV cases: paper style (Np = 150, Nc = 200), equal FE budget, PPPIO parameter analysis, ablation, readings study",
        'pppio-feasibility': "PPPIO's feasible share on the three cases at the paper's setting, with 100 runs per cell (--full): the default readings and the readings that raised it in the readings study",
        'constraints': "every built-in algorithm with each constraint-handling method (penalty, feasibility, epsilon, stochastic ranking) on the three cases and the real terrain, at the paper's setting",
        'spso-terrain': "our UCAV cost on the SPSO benchmark's real elevation model with moving zones: PPPIO, PIO, PSO, DE, SPSO",
        'flight': "closed-loop replanning against the open loop on the three cases, each in a world where zones turn and one pops up (PPPIO, PSO, DE; plans searched with the paper's penalty and with the feasibility rules; measure: true time inside zones)",
    },
}
