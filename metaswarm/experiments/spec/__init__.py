"""Experiment specs (pydantic, TOML): problems × algorithms × runs × budget × base seed.

An experiment file is either one *section* or a *suite* that lists section files in ``parts``.
A section::

    name = "demo"                  # default: the file name without .toml
    title = "PSO against random search"
    seed = 7                       # base seed; every run's seed derives from it and the cell
    runs = 30                      # runs per cell
    quick_runs = 5                 # runs per cell for `metaswarm reproduce` without --full

    [termination]                  # the budget of every run (metaswarm.tools.config.TerminationSpec)
    evaluations = 20000

    [[problems]]                   # metaswarm.tools.config.ProblemSpec, plus an optional label
    name = "sphere"
    label = "sphere-10"
    dim = 10

    [[algorithms]]                 # a named algorithm (metaswarm.tools.config.AlgorithmSpec) ...
    name = "random_search"
    label = "RS"
    population_size = 50

    [[algorithms]]                 # ... or a composed one (metaswarm.tools.config.ComposedAlgorithmSpec)
    label = "my-pipeline"
    steps = ["uniform_sample", "evaluate"]
    termination = { iterations = 300 }   # replaces these fields of [termination] for this one

    [reports]                      # which parts of the report to make (all by default)
    convergence = true
    boxes = true
    solutions = true               # figures of the best solutions, from the problem's plugin
    tests = true                   # rank-sum (exact) and Fisher against the best, Holm-corrected
    alpha = 0.05
    baseline = "RS"                # test against this algorithm instead of each group's best
    highlight = "RS"               # its best solution also gets figures of its own (UCAV: an animation)

    [reference]                    # published values to compare the ordering with
    title = "paper, Table 1"
    statistic = "mean"             # which of our statistics stands beside them
    [reference.values.sphere-10]
    RS = 12.5
    # stand_in = "RS"              # repeat the comparison with each other row in RS's place

A section with a ``[sweep]`` table varies one parameter at a time around its single problem
and algorithm (the parameter analysis of a paper)::

    [sweep]
    "algorithm.population_size" = [20, 50, 100]
    "problem.dim" = [5, 10, 20]

Each swept parameter must be set in the base problem/algorithm: its value there is where the
parameter is held while the others vary, and the base cell is shared by all sweeps.

A suite::

    title = "The paper's comparison"
    seed = 2014                    # default for parts that set none (also runs, quick_runs)
    parts = ["a.toml", "b.toml"]   # relative to this file

Labels name the cells in the report and in the seeds: a run's seed is derived from the base
seed, the problem label, the algorithm label and the run index (:mod:`.seeds`), so adding or
removing a cell never changes another cell's numbers.

The models and their validators are in :mod:`.models`, the expansion of a section into cells
in :mod:`.cells`, the reading of files (suites and their parts) in :mod:`.loading`.
"""

from __future__ import annotations

from metaswarm.tools.config import AlgorithmSpec
from metaswarm.experiments.spec.cells import Cell, _fmt, _param_of, base_row, section_cells  # noqa: F401  (_fmt, _param_of: as before)
from metaswarm.experiments.spec.loading import SuiteSpec, load_experiment
from metaswarm.experiments.spec.models import (MAX_NAME, NAME_PATTERN, SECTION_KEYS, SUITE_KEYS, AlgorithmItem, ClaimSpec, ExperimentSpec,
                     ProblemItem, ReferenceSpec, ReportSpec, SectionSpec, parse_section)

__all__ = [
    "AlgorithmItem", "Cell", "ClaimSpec", "ExperimentSpec", "ProblemItem", "ReferenceSpec", "ReportSpec", "SectionSpec",
    "SuiteSpec", "base_row", "load_experiment", "parse_section", "section_cells", "AlgorithmSpec", "MAX_NAME",
    "NAME_PATTERN", "SECTION_KEYS", "SUITE_KEYS",
]
