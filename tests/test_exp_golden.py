"""The report of a tiny experiment, byte for byte: REPORT.md, summary.json and summary.csv of
tests/data/golden_report/golden.toml (a comparison with a baseline, pairs, a reference with a
stand-in and a claim; a sweep) against the files kept beside it.

The files were written by the report before it was split into a model and its renderers, so
this test holds the split to the same output. The run times and CPU times of the records are
replaced by fixed numbers (they are the only figures that depend on the machine). Regenerate,
after a change that is meant to change the report, with::

    METASWARM_REGENERATE_GOLDEN=1 .venv/bin/python -m pytest -q -p no:cacheprovider tests/test_exp_golden.py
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


def golden_report(tmp_path, monkeypatch) -> Path:
    """Run the experiment into ``tmp_path/out`` and write its report again with fixed times."""
    from metaswarm.experiments.report import write_report
    from metaswarm.registry import get_registry

    experiment = load_experiment(GOLDEN / "golden.toml")
    out = tmp_path / "out"
    run_experiment(experiment, out, workers=1, progress=False)
    fixed_times(monkeypatch)
    write_report(experiment, plan(experiment), Store(out), out, registry=get_registry(), invocation=dict(INVOCATION),
                 workers=1, progress=False)
    return out


def test_the_report_of_the_tiny_experiment_is_the_one_kept(tmp_path, monkeypatch):
    out = golden_report(tmp_path, monkeypatch)
    if os.environ.get("METASWARM_REGENERATE_GOLDEN"):
        for name in FILES:
            shutil.copyfile(out / name, GOLDEN / name)
        pytest.skip("golden files regenerated")
    for name in FILES:
        assert (out / name).read_text() == (GOLDEN / name).read_text(), name
