"""Progress when piped (lines with done/total, rate, ETA), --verbose, --quiet, python -m metaswarm,
checkpoint and parallel evaluation from the command line, and a start-up free of heavy imports."""

import io
import json
import os
import subprocess
import sys
import types

import numpy as np
import pytest

from metaswarm.tools.progress import ProgressReport, format_seconds


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_piped_progress_prints_a_line_per_interval():
    stream, clock = io.StringIO(), Clock()
    with ProgressReport(200, "it", "pso on sphere", stream=stream, interval=5, clock=clock) as report:
        assert report.mode == "lines"
        for done in range(1, 201):
            clock.now += 0.125  # 8 it/s: a line every 40 iterations
            report.update(done, f"best {1.0 / done:.3g}")
    lines = stream.getvalue().splitlines()
    assert len(lines) == 5  # the last one at the end of the work, not repeated by close()
    assert lines[0] == "pso on sphere: 40/200 it (20%), 8 it/s, ETA 20 s, best 0.025"
    assert lines[-1] == "pso on sphere: 200/200 it (100%), 8 it/s, done in 25 s, best 0.005"


def test_progress_off_and_unknown_total():
    stream, clock = io.StringIO(), Clock()
    report = ProgressReport(None, "runs", "report", stream=stream, interval=0, clock=clock)
    clock.now += 2
    report.update(4)
    assert stream.getvalue() == "report: 4 runs, 2 runs/s\n"
    quiet = ProgressReport(10, "it", "x", mode="off", stream=stream, interval=0, clock=clock)
    quiet.update(5)
    quiet.close()
    assert stream.getvalue().count("\n") == 1
    with pytest.raises(ValueError, match="mode = 'loud'"):
        ProgressReport(1, "it", "x", mode="loud")
    assert [format_seconds(s) for s in (4.2, 185, 3725)] == ["4 s", "3 min 05 s", "1 h 02 min"]


def test_the_eta_waits_for_a_rate_and_ignores_the_start_up():
    # 30 s before the first iteration (imports, compilation), then 10 it/s: the ETA of the
    # remaining 990 iterations is 99 s, not the 8 h 15 min the start-up would suggest
    stream, clock = io.StringIO(), Clock()
    report = ProgressReport(1000, "it", "pppio on ucav-case1", stream=stream, interval=0, clock=clock,
                            rate_from_first_update=True)
    clock.now += 30
    report.update(1, "best 9")
    clock.now += 0.9
    report.update(10, "best 8")
    first, second = stream.getvalue().splitlines()
    assert first == "pppio on ucav-case1: 1/1000 it (0%), ETA pending, best 9"
    assert second == "pppio on ucav-case1: 10/1000 it (1%), 10 it/s, ETA 1 min 39 s, best 8"
    assert report.rate() == pytest.approx(10.0)
    from_start = ProgressReport(1000, "it", "x", mode="off", clock=clock)  # counted from the start: runs of an experiment
    clock.now += 4
    from_start.update(1)
    assert from_start.line() == "x: 1/1000 it (0%), 0.25 it/s, ETA 1 h 06 min"


def cli(*args, env=None):
    full_env = dict(os.environ, **(env or {}))
    p = subprocess.run([sys.executable, "-m", "metaswarm", *args], capture_output=True, text=True, timeout=120,
                       env=full_env)
    return p.returncode, p.stdout, p.stderr


RUN = ["run", "--problem", "rastrigin", "--problem-set", "dim=4", "--algorithm", "pso", "--set", "population_size=10",
       "--iterations", "30", "--seed", "3", "--json"]


@pytest.mark.slow
def test_run_piped_reports_progress_lines_and_quiet_silences():
    code, out, err = cli(*RUN, env={"METASWARM_PROGRESS_SECONDS": "0"})
    assert code == 0, err
    lines = err.splitlines()
    assert len(lines) >= 30 and lines[-1].startswith("pso on rastrigin: 30/30 it (100%)")
    assert "ETA pending" in lines[0] and "it/s" not in lines[0] and "best" in lines[0]  # no rate after one iteration
    assert "it/s" in lines[1] and "ETA" in lines[1] and "pending" not in lines[1]
    code, out_quiet, err = cli(*RUN, "--quiet", env={"METASWARM_PROGRESS_SECONDS": "0"})
    assert code == 0 and err == ""
    assert json.loads(out_quiet)["best_x"] == json.loads(out)["best_x"]


@pytest.mark.slow
def test_run_verbose_logs_every_iteration():
    code, out, err = cli(*RUN, "--verbose")
    assert code == 0
    lines = err.splitlines()
    assert len(lines) == 30 and lines[0].startswith("iteration     1  evaluations       20  best ")
    assert cli(*RUN, "--verbose", "--quiet")[0] == 2


@pytest.mark.slow
def test_checkpoint_and_eval_workers_on_the_command_line(tmp_path):
    code, out, _ = cli(*RUN, "--quiet")
    whole = json.loads(out)
    ckpt = tmp_path / "run.ckpt"
    short = [a if a != "30" else "17" for a in RUN]  # an interrupted run: 17 of 30 iterations
    assert cli(*short, "--quiet", "--checkpoint", str(ckpt), "--checkpoint-every", "5")[0] == 0
    code, out, err = cli(*RUN, "--checkpoint", str(ckpt), "--eval-workers", "2")
    assert code == 0, err
    assert "resuming from" in err and "iteration 15" in err
    resumed = json.loads(out)
    assert resumed["success"] is False  # scipy's meaning: a budget ran out before convergence
    assert resumed["message"] == "Iteration budget reached (30 iterations) before convergence."
    for key in ("best_x", "best_cost", "evaluations", "iterations", "history_best", "seed"):
        assert resumed[key] == whole[key], key


@pytest.mark.slow
def test_python_m_metaswarm_and_light_start_up():
    code, out, _ = cli("--help")
    assert code == 0 and "describe" in out and "list" in out
    probe = ("import sys, io, contextlib\nfrom metaswarm.cli.main import main\n"
             "with contextlib.redirect_stdout(io.StringIO()):\n    main(sys.argv[1:])\n"
             "print(sorted({m.split('.')[0] for m in sys.modules} & "
             "{'scipy', 'matplotlib', 'tqdm', 'distributed', 'dask', 'PIL'}))")
    for argv in (["list"], ["--help"], ["describe", "pppio"]):
        p = subprocess.run([sys.executable, "-c", probe, *argv], capture_output=True, text=True, timeout=120)
        assert p.stdout.strip().splitlines()[-1] == "[]", (argv, p.stdout, p.stderr)


def test_minimize_progress_reaches_the_end_of_an_fe_budget(monkeypatch, capsys):
    import metaswarm as ms

    monkeypatch.setenv("METASWARM_PROGRESS_SECONDS", "0")
    r = ms.minimize(lambda X: (X ** 2).sum(axis=1), [(-1, 1)] * 2, algorithm="pso", vectorized=True,
                    evaluations=1000, seed=1, population_size=30, progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert r.evaluations == 1000 and len(lines) >= 2
    assert lines[0].startswith("pso on function: 60/1000 FE (6%)")  # after iteration 1: 30 + 30 FEs
    assert lines[-1].startswith("pso on function: 1000/1000 FE (100%)") and f"best {r.best_cost:.6g}" in lines[-1]


def test_the_eta_appears_from_the_first_item_done_and_not_before():
    clock = Clock()
    report = ProgressReport(10, "runs", "runs", mode="off", clock=clock)
    clock.now += 4
    assert report.line() == "runs: 0/10 runs (0%), 0 runs/s"
    report.update(1)
    assert report.line() == "runs: 1/10 runs (10%), 0.25 runs/s, ETA 36 s"
    report.update(10)
    assert report.line() == "runs: 10/10 runs (100%), 2.5 runs/s, done in 4 s"


def test_seconds_at_the_unit_boundaries_and_the_iteration_log():
    from metaswarm.tools.progress import iteration_log

    assert [format_seconds(s) for s in (-3, 0, 59.4, 60, 61, 3599, 3600, 3661, 90061)] == [
        "0 s", "0 s", "59 s", "1 min 00 s", "1 min 01 s", "59 min 59 s", "1 h 00 min", "1 h 01 min", "25 h 01 min"]
    stream = io.StringIO()
    log = iteration_log(stream)
    state = types.SimpleNamespace(iteration=7, evaluations=1234, best_cost=0.123456789012, X=np.zeros((15, 2)))
    log(state, None)
    assert stream.getvalue() == "iteration     7  evaluations     1234  best 0.123456789  population 15\n"


def test_each_iteration_line_is_one_write_with_its_newline():
    """A Ctrl-C lands between two writes, never inside one: written with its newline in one call, a
    line is whole before the interruption's message, which then starts a line of its own."""
    from metaswarm.tools.progress import iteration_log

    class Writes(io.StringIO):
        def __init__(self):
            super().__init__()
            self.calls = []

        def write(self, text):
            self.calls.append(text)
            return super().write(text)

    stream = Writes()
    log = iteration_log(stream)
    for i in range(3):
        log(types.SimpleNamespace(iteration=i, evaluations=10 * i, best_cost=1.0 / (i + 1), X=np.zeros((4, 2))), None)
    assert len(stream.calls) == 3 and all(c.endswith("\n") and c.count("\n") == 1 for c in stream.calls)


def test_a_run_progress_is_counted_in_iterations_or_fes_and_notes_the_best(capsys):
    from metaswarm import MaxEvaluations, MaxIterations, get_registry
    from metaswarm.tools.progress import run_progress
    from metaswarm.testing import ShiftedSphere

    opt = get_registry().make_algorithm("pso", population_size=4)
    report, callback = run_progress(opt, ShiftedSphere(2), MaxIterations(7), mode="off")
    assert (report.total, report.unit, report.description, report.mode) == (7, "it", "pso on shifted_sphere", "off")
    callback(types.SimpleNamespace(iteration=3, evaluations=16, best_cost=0.5), None)
    first_update = report.clock()
    assert report.line(now=first_update) == "pso on shifted_sphere: 3/7 it (43%), ETA pending, best 0.5"
    callback(types.SimpleNamespace(iteration=5, evaluations=24, best_cost=0.25), None)
    # counted from the first update (iteration 3), not from the start: 2 iterations in 2 s
    line = report.line(now=report._first[0] + 2)
    assert line == "pso on shifted_sphere: 5/7 it (71%), 1 it/s, ETA 2 s, best 0.25"
    report, _ = run_progress(opt, ShiftedSphere(2), MaxEvaluations(90), mode="off")
    assert (report.total, report.unit) == (90, "FE")
    report, _ = run_progress(opt, ShiftedSphere(2), None, mode="off")
    assert (report.total, report.unit) == (opt.planned_iterations, "it")
    assert capsys.readouterr().err == ""
