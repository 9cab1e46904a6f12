"""Runner and store: identical numbers across executors, kill and resume, corrupt records."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from metaswarm.cli.main import main
from metaswarm.tools.config import RunSpec
from metaswarm.experiments import CorruptRecord, Store, load_experiment, plan, read_record, run_experiment

SPEC = """
title = "determinism"
seed = 11
runs = 3
[termination]
evaluations = 600
[[problems]]
name = "sphere"
dim = 4
[[problems]]
name = "rastrigin"
label = "rastrigin-3"
dim = 3
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 20
[[algorithms]]
label = "composed"
population_size = 30
steps = ["uniform_sample", "clip", "evaluate"]
"""

#: fields that depend on the machine (time), not on the seeds
TIMING = {"elapsed_s", "cpu_s", "mean_time_s", "total_time_s", "mean_cpu_s", "total_cpu_s"}


def spec_file(tmp_path, text=SPEC, name="det.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def numbers(out: Path) -> dict:
    """Every record's identity and result (less the time), by path."""
    records = {}
    for f in sorted((out / "records").rglob("run-*.json")):
        r = read_record(f)
        result = {k: v for k, v in r["result"].items() if k not in TIMING}
        records[str(f.relative_to(out))] = (r["key"], r["task"], r["run_spec"], result, r["metrics"])
    return records


def summary(out: Path) -> dict:
    """summary.json less the fields that depend on the machine or the invocation."""

    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in TIMING and k != "invocation"}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    return strip(json.loads((out / "summary.json").read_text()))


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ref")
    path = spec_file(tmp)
    run_experiment(load_experiment(path), tmp / "w1", workers=1, progress=False)
    return path, tmp / "w1"


@pytest.mark.dask
def test_workers_2_and_dask_local_give_the_numbers_of_workers_1(reference_run, tmp_path):
    path, w1 = reference_run
    expected = numbers(w1)
    assert len(expected) == 2 * 2 * 3
    run_experiment(load_experiment(path), tmp_path / "w2", workers=2, progress=False)
    assert numbers(tmp_path / "w2") == expected
    assert summary(tmp_path / "w2") == summary(w1)
    run_experiment(load_experiment(path), tmp_path / "dask", workers=2, dask="local", progress=False)
    assert numbers(tmp_path / "dask") == expected
    assert summary(tmp_path / "dask") == summary(w1)


def test_a_record_repeats_alone_with_run_spec_and_command(reference_run, capsys):
    _, w1 = reference_run
    f = sorted((w1 / "records").rglob("run-0002.json"))[0]
    record = read_record(f)
    again = RunSpec.model_validate(record["run_spec"]).execute()
    assert again.best_cost == float(record["result"]["best_cost"])
    assert again.history_best.tolist() == [float(v) for v in record["result"]["history_best"]]
    named = next(read_record(g) for g in sorted((w1 / "records").rglob("RS/run-0001.json")))
    cmd = named["command"].split()
    assert cmd[:2] == ["metaswarm", "run"] and "--seed" in cmd
    assert main(cmd[1:] + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["best_x"] == named["result"]["best_x"]


def test_report_files(reference_run):
    _, w1 = reference_run
    report = (w1 / "REPORT.md").read_text()
    for text in ("sphere(dim=4)", "rastrigin-3", "| RS |", "p (Holm)", "Average rank across problems",
                 "convergence-iterations.png", "convergence-evaluations.png", "final-costs.png"):
        assert text in report, text
    for fig in (w1 / "figures").rglob("*.png"):
        assert fig.stat().st_size > 1000
    assert len(list((w1 / "figures").rglob("*.png"))) == 2 * 3
    csv_lines = (w1 / "summary.csv").read_text().splitlines()
    assert len(csv_lines) == 1 + 4 and csv_lines[0].startswith("section,group,row,problem,algorithm,n,")
    data = json.loads((w1 / "summary.json").read_text())
    rows = data["sections"][0]["groups"][0]["rows"]
    costs = [float(c) for c in rows[0]["final_costs"]]
    assert rows[0]["n"] == 3 and abs(rows[0]["mean"] - sum(costs) / 3) < 1e-12
    assert min(costs) == rows[0]["best"] and max(costs) == rows[0]["worst"]


def test_existing_records_need_resume_and_stay_untouched(reference_run, tmp_path, capsys):
    path, w1 = reference_run
    before = {f: f.read_bytes() for f in (w1 / "records").rglob("*.json")}
    assert main(["experiment", str(path), "--out", str(w1), "--workers", "1"]) == 2
    assert "already holds run records; pass --resume" in capsys.readouterr().err
    # resume with a changed budget: the records belong to another configuration
    changed = spec_file(tmp_path, SPEC.replace("evaluations = 600", "evaluations = 700"))
    assert main(["experiment", str(changed), "--out", str(w1), "--workers", "1", "--resume"]) == 2
    err = capsys.readouterr().err
    assert "holds a run of a different configuration" in err and err.count("\n") == 1
    assert {f: f.read_bytes() for f in (w1 / "records").rglob("*.json")} == before


def test_corrupt_records_are_detected_and_redone(reference_run, tmp_path, capsys):
    path, w1 = reference_run
    out = tmp_path / "c"
    run_experiment(load_experiment(path), out, workers=1, progress=False)
    files = sorted((out / "records").rglob("run-*.json"))
    truncated, edited = files[1], files[4]
    truncated.write_bytes(truncated.read_bytes()[:200])
    text = edited.read_text()
    record = json.loads(text)
    record["result"]["best_cost"] = float(record["result"]["best_cost"]) / 2  # a plausible-looking edit
    edited.write_text(json.dumps(record, indent=1))
    with pytest.raises(CorruptRecord, match="invalid JSON"):
        read_record(truncated)
    with pytest.raises(CorruptRecord, match="checksum mismatch"):
        read_record(edited)
    assert main(["experiment", str(path), "--out", str(out), "--workers", "1", "--resume"]) == 0
    captured = capsys.readouterr()
    assert captured.err.count("is corrupt") == 2 and "10 reused" in captured.out and "2 executed" in captured.out
    assert numbers(out) == numbers(w1)
    assert summary(out) == summary(w1)
    assert truncated.with_name(truncated.name + ".corrupt").exists()  # kept aside, never used


KILL_SPEC = """
title = "long"
seed = 5
runs = 24
[termination]
evaluations = 60000
[[problems]]
name = "rastrigin"
dim = 20
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 50
"""


@pytest.mark.slow
def test_resume_after_sigkill_gives_the_uninterrupted_report(tmp_path):
    path = spec_file(tmp_path, KILL_SPEC, "long.toml")
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "metaswarm.cli.main", "experiment", str(path), "--out", str(out), "--workers", "1"]
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    records = out / "records"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if records.exists() and len(list(records.rglob("run-*.json"))) >= 3:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the experiment ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    done = len(list(records.rglob("run-*.json")))
    assert 3 <= done < 24
    assert not (out / "REPORT.md").exists()
    for f in records.rglob("run-*.json"):
        read_record(f)  # every record left is whole

    p = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    assert f"{done} reused" in p.stdout
    full = tmp_path / "uninterrupted"
    run_experiment(load_experiment(path), full, workers=2, progress=False)
    assert numbers(out) == numbers(full)
    assert summary(out) == summary(full)


def test_store_status_and_temporary_files(reference_run, tmp_path):
    path, w1 = reference_run
    tasks = plan(load_experiment(path))
    store = Store(w1)
    assert {store.status(t)[0] for t in tasks} == {"done"}
    other = Store(tmp_path)
    assert other.status(tasks[0]) == ("missing", "")
    (tmp_path / "records" / "x").mkdir(parents=True)
    (tmp_path / "records" / "x" / ".run-0000.json.abc.tmp").write_text("{")
    assert other.clean_temporary() == 1


def test_a_failing_run_stops_with_one_line_and_keeps_the_records(tmp_path, capsys, monkeypatch):
    import metaswarm.experiments.runner as runner

    path = spec_file(tmp_path)
    out = tmp_path / "fail"
    original = runner.execute_run

    def flaky(task):
        if task.run == 2 and task.algorithm_label == "composed":
            raise RuntimeError("boom")
        return original(task)

    monkeypatch.setattr(runner, "execute_run", flaky)
    assert main(["experiment", str(path), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run 2 of composed on sphere(dim=4)" in err and "RuntimeError: boom" in err
    assert "continue with --resume" in err
    kept = len(list((out / "records").rglob("run-*.json")))
    assert kept == 5 and not (out / "REPORT.md").exists()
    monkeypatch.setattr(runner, "execute_run", original)
    assert main(["experiment", str(path), "--out", str(out), "--workers", "1", "--resume"]) == 0
    assert f"{kept} reused" in capsys.readouterr().out
