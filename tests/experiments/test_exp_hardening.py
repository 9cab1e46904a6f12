"""Adversarial input to `metaswarm experiment`: one clear line and exit 2 before any run, no hang,
no silent acceptance, nothing already written lost; concurrent and misplaced writers detected."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
import time

import pytest

from metaswarm.cli.main import main
from metaswarm.experiments import Store, load_experiment, plan, read_record
from metaswarm.base.io import out_dir_lock

BASE = """
name = "h"
seed = 3
runs = 2
[termination]
evaluations = 60
[[problems]]
name = "sphere"
dim = 2
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 10
[reports]
convergence = false
boxes = false
solutions = false
tests = false
"""


def spec(tmp_path, text=BASE, name="h.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return str(path)


def fails(capsys, argv, *messages):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and len(err) < 1200, err
    for message in messages:
        assert message in err, err
    return err


def run(tmp_path, capsys, path, out, *extra):
    assert main(["experiment", path, "--out", str(out), "--workers", "1", *extra]) == 0, capsys.readouterr().err
    return capsys.readouterr()


def records(out):
    """Every record's identity and numbers (less the time), by path."""
    out_records = {}
    for p in sorted((out / "records").rglob("run-*.json")):
        r = read_record(p)
        result = {k: v for k, v in r["result"].items() if k != "elapsed_s"}
        out_records[str(p.relative_to(out))] = (r["key"], r["task"], r["run_spec"], result)
    return out_records


# ----------------------------------------------------------------------------------- tracebacks
@pytest.mark.parametrize("field", ["seed", "runs"])
def test_null_for_a_number_in_an_experiment_json(tmp_path, capsys, field):
    data = {"name": "j", "problems": ["sphere"], "algorithms": ["random_search"], field: None}
    path = tmp_path / "j.json"
    path.write_text(json.dumps(data))
    fails(capsys, ["experiment", str(path), "--out", str(tmp_path / "o")], f"{field} = None is invalid: must be a whole number")
    assert not (tmp_path / "o").exists()


def test_a_deeply_nested_spec_is_refused(tmp_path, capsys):
    path = spec(tmp_path, BASE + "deep = " + "[" * 3000 + "]" * 3000 + "\n")
    fails(capsys, ["experiment", path], "nested too deeply")


def test_a_deeply_nested_record_is_corrupt_not_a_crash(tmp_path, capsys):
    out = tmp_path / "o"
    run(tmp_path, capsys, spec(tmp_path), out)
    victim = sorted((out / "records").rglob("run-*.json"))[0]
    victim.write_text('{"a": ' * 100_000 + "1" + "}" * 100_000)
    err = run(tmp_path, capsys, spec(tmp_path), out, "--resume").err
    assert "is corrupt (nested too deeply to be a record)" in err
    read_record(victim)  # redone and sound


def test_an_integer_of_thousands_of_digits_is_refused_in_a_spec_and_corrupt_in_a_record(tmp_path, capsys):
    """Python refuses to convert integers of more than 4,300 digits (a ValueError, not a decode
    error): one line for a spec, a corrupt record redone for a record."""
    huge = "9" * 5000
    fails(capsys, ["experiment", spec(tmp_path, BASE + f"extra = {huge}\n")], "a number of more than 4,300 digits is refused")
    path = tmp_path / "j.json"
    path.write_text('{"name": "j", "seed": ' + huge + "}")
    fails(capsys, ["experiment", str(path)], "j.json: a number of more than 4,300 digits is refused")
    out = tmp_path / "o"
    run(tmp_path, capsys, spec(tmp_path), out)
    victim = sorted((out / "records").rglob("run-*.json"))[0]
    victim.write_text('{"a": ' + huge + "}")
    err = run(tmp_path, capsys, spec(tmp_path), out, "--resume").err
    assert "is corrupt (a number too long to be a record's)" in err
    read_record(victim)  # redone and sound


def test_memory_bomb_in_an_experiment_is_refused_before_any_run(tmp_path, capsys):
    path = spec(tmp_path, BASE.replace("population_size = 10", "population_size = 1e9"))
    fails(capsys, ["experiment", path, "--out", str(tmp_path / "o")], "section 'h', RS on sphere(dim=2)",
          "population_size = 1,000,000,000", "needs about", "METASWARM_MAX_MEMORY_MB")
    assert not (tmp_path / "o").exists()


def test_long_names(tmp_path, capsys):
    fails(capsys, ["experiment", spec(tmp_path, BASE.replace('name = "h"', f'name = "{"n" * 300}"'))],
          "use at most 100 letters", "characters)")
    long_label = "L" * 300
    out = tmp_path / "o"
    run(tmp_path, capsys, spec(tmp_path, BASE.replace('label = "RS"', f'label = "{long_label}"')), out)
    folder = next((out / "records" / "h" / "sphere-dim-2").iterdir()).name
    assert len(folder) == 80 and folder.startswith("LLLL")  # cut, with a hash that keeps it unique
    assert main(["experiment", str(tmp_path / ("x" * 300 + ".toml"))]) == 2
    assert "File name too long" in capsys.readouterr().err


@pytest.mark.parametrize("blocker, message", [
    ("REPORT.md/", "REPORT.md is a directory"),
    ("summary.json/", "summary.json is a directory"),
    ("records", "records is a file"),
    ("figures@", "figures is a symbolic link; the command writes a folder of that name and does not follow links"),
])
def test_out_entries_in_the_way_are_refused_before_any_run(tmp_path, capsys, blocker, message):
    out = tmp_path / "o"
    out.mkdir()
    if blocker.endswith("/"):
        (out / blocker[:-1]).mkdir()
    elif blocker.endswith("@"):
        (tmp_path / "elsewhere").mkdir()
        (out / blocker[:-1]).symlink_to(tmp_path / "elsewhere")
        blocker = "../elsewhere/"
    else:
        (out / blocker).write_text("mine")
    fails(capsys, ["experiment", spec(tmp_path), "--out", str(out), "--workers", "1"], message)
    if not blocker.endswith("/"):
        assert (out / blocker).read_text() == "mine"


def test_a_report_that_cannot_be_written_keeps_the_records(tmp_path, capsys):
    out = tmp_path / "o"
    run(tmp_path, capsys, spec(tmp_path), out)
    before = records(out)
    (out / "REPORT.md").unlink()
    (out / "REPORT.md").mkdir()  # appears after the check at the start
    from metaswarm.base.errors import OutputError
    from metaswarm.experiments.report import write_report
    from metaswarm.registry import get_registry

    experiment = load_experiment(spec(tmp_path))
    with pytest.raises(OutputError, match=r"REPORT.md: cannot write \(Is a directory\); nothing was left there"):
        write_report(experiment, plan(experiment), Store(out), out, registry=get_registry(), invocation={})
    assert records(out) == before
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


# ------------------------------------------------------------------------------ hangs
def test_a_billion_runs_are_refused_at_once(tmp_path, capsys):
    t0 = time.perf_counter()
    fails(capsys, ["experiment", spec(tmp_path, BASE.replace("runs = 2", "runs = 1000000000"))],
          "plans 1,000,000,000 runs, over the limit of 1,000,000", "METASWARM_MAX_RUNS")
    fails(capsys, ["experiment", spec(tmp_path), "--runs", "2000000"], "plans 2,000,000 runs")
    assert time.perf_counter() - t0 < 30


def test_a_composed_algorithm_that_never_evaluates_is_refused(tmp_path, capsys):
    text = BASE + '[[algorithms]]\nlabel = "idle"\nsteps = ["uniform_sample", "clip"]\n'
    fails(capsys, ["experiment", spec(tmp_path, text), "--out", str(tmp_path / "o")],
          "algorithm 'idle': the pipeline of phase 1 has no evaluation step")


@pytest.mark.filterwarnings("ignore:constrained_layout not applied")
def test_huge_names_are_cut_in_figures(tmp_path):
    from metaswarm.base.plotting import Band, plot_bands, plot_boxes
    import numpy as np

    name = "z" * 100_000
    band = Band(np.arange(3.0), np.ones(3), np.ones(3), np.ones(3), 2)
    t0 = time.perf_counter()
    plot_bands({name: band}, tmp_path / "a.png", xlabel="x", title=name)
    plot_boxes({name: [1.0, 2.0]}, tmp_path / "b.png", title=name)
    assert time.perf_counter() - t0 < 20
    assert (tmp_path / "a.png").stat().st_size < 200_000


# ------------------------------------------------------------------------------ silently wrong
def test_labels_mapping_to_one_folder_are_refused(tmp_path, capsys):
    text = BASE.replace('label = "RS"', 'label = "a/b"') + \
        '[[algorithms]]\nname = "random_search"\nlabel = "a b"\npopulation_size = 12\n'
    fails(capsys, ["experiment", spec(tmp_path, text), "--out", str(tmp_path / "o")],
          "the algorithm labels 'a/b' and 'a b' map to the same folder or file name 'a-b'; rename one")
    text = BASE + '[[problems]]\nname = "sphere"\nlabel = "Sphere(dim=2)"\ndim = 3\n'
    fails(capsys, ["experiment", spec(tmp_path, text)], "problem labels 'sphere(dim=2)' and 'Sphere(dim=2)'")


def test_nan_in_a_spec_is_refused(tmp_path, capsys):
    fails(capsys, ["experiment", spec(tmp_path, BASE.replace("dim = 2", "dim = 2\nshift = nan"))],
          "problems.0.shift = nan is invalid: numbers must be finite")
    fails(capsys, ["experiment", spec(tmp_path, BASE.replace("convergence = false", "alpha = inf"))],
          "reports.alpha = inf is invalid: numbers must be finite")
    fails(capsys, ["experiment", spec(tmp_path, BASE.replace("evaluations = 60", "evaluations = true"))],
          "evaluations = True is invalid: must be a number, not true/false")


def test_scenario_paths_are_relative_to_the_spec(tmp_path, capsys, monkeypatch):
    from metaswarm.registry import get_registry

    folder = tmp_path / "study"
    folder.mkdir()
    shutil.copy(get_registry().problem("ucav").examples[0]["scenario"], folder / "map.toml")
    text = BASE.replace('name = "sphere"\ndim = 2', 'name = "ucav"\nlabel = "map"\nscenario = "map.toml"')
    path = spec(folder, text.replace("runs = 2", "runs = 1"))
    monkeypatch.chdir(tmp_path)  # not the spec's folder
    run(tmp_path, capsys, path, tmp_path / "o")
    record = read_record(next((tmp_path / "o" / "records").rglob("run-*.json")))
    assert record["run_spec"]["problem"]["params"]["scenario"] == str(folder / "map.toml")
    assert record["task"]["problem"] == "map"


# ------------------------------------------------------------------------------ faults
def test_a_second_process_on_one_out_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    with out_dir_lock(out):
        fails(capsys, ["experiment", spec(tmp_path), "--out", str(out), "--workers", "1"],
              f"in use by another metaswarm process (pid {os.getpid()})")
    assert not (out / "records").exists()
    run(tmp_path, capsys, spec(tmp_path), out)  # the lock went with its holder


@pytest.mark.slow
def test_resume_never_removes_a_live_writers_temporary_file(tmp_path, capsys):
    out = tmp_path / "o"
    run(tmp_path, capsys, spec(tmp_path), out)
    folder = next((out / "records").rglob("run-0000.json")).parent
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                              text=True).stdout.strip()
        mine = folder / f".run-0000.json.{live.pid}.abcd1234.tmp"
        stale = folder / f".run-0001.json.{dead}.abcd1234.tmp"
        mine.write_text("being written")
        stale.write_text("left by a kill")
        err = run(tmp_path, capsys, spec(tmp_path), out, "--resume").err
        assert mine.exists() and not stale.exists()
        assert "removed 1 temporary file" in err
    finally:
        live.kill()
        live.wait()


def test_a_record_copied_onto_another_runs_path_is_misplaced(tmp_path, capsys):
    out = tmp_path / "o"
    run(tmp_path, capsys, spec(tmp_path), out)
    before = records(out)
    r0, r1 = sorted((out / "records").rglob("run-*.json"))
    shutil.copy(r0, r1)
    err = run(tmp_path, capsys, spec(tmp_path), out, "--resume").err
    assert f"{r1.relative_to(out)} is corrupt (misplaced: it is the record of run 0 of RS on sphere(dim=2)" in err
    assert f"whose place is {r0.relative_to(out)}" in err
    assert records(out) == before  # redone, number for number
    assert (r1.parent / "run-0001.json.corrupt").exists()


def test_the_report_pool_ends_with_its_parent(monkeypatch):
    import concurrent.futures

    from metaswarm.experiments import runner
    from metaswarm.experiments.report import compute as report

    seen = {}

    class Recording(concurrent.futures.ThreadPoolExecutor):
        def __init__(self, max_workers=None, mp_context=None, initializer=None, initargs=()):
            seen.update(initializer=initializer, initargs=initargs)
            super().__init__(max_workers=max_workers)

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", Recording)
    monkeypatch.setattr(report, "_group_job", lambda job: job)
    assert report._map_groups([1, 2], 2, None, print) == [1, 2]
    assert seen == {"initializer": runner.init_worker, "initargs": (os.getpid(),)}


@pytest.mark.slow
def test_the_watchdog_ends_a_worker_whose_parent_is_gone():
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    code = f"from metaswarm.experiments.runner import init_worker; import time; init_worker({dead}); time.sleep(30)"
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], timeout=60)
    assert proc.returncode == 1 and time.perf_counter() - t0 < 25


# ------------------------------------------------------------------------------ durability
def test_records_are_readable_before_they_are_flushed(tmp_path):
    experiment = load_experiment(spec(tmp_path))
    tasks = plan(experiment)
    store = Store(tmp_path / "o", sync_interval=3600)
    payload = {"result": {"x": 1}, "metrics": {}, "cpu_s": 0.0}
    store.write(tasks[0], payload)
    assert store.status(tasks[0]) == ("done", "")  # what a resume after SIGKILL sees
    assert store._unsynced  # not flushed yet: the flush is batched
    store.sync()
    assert not store._unsynced
    durable = Store(tmp_path / "p", sync_interval=0)
    durable.write(tasks[1], payload)
    assert durable.status(tasks[1]) == ("done", "") and not durable._unsynced


# ------------------------------------------------------------------------------ properties
from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=100)
@given(st.text(min_size=1, max_size=400), st.text(min_size=1, max_size=400))
def test_slugs_are_short_safe_and_keep_long_labels_apart(a, b):
    import re

    from metaswarm.experiments.store import MAX_SLUG, slug

    for label in (a, b):
        s = slug(label)
        assert 1 <= len(s) <= MAX_SLUG and re.fullmatch(r"[A-Za-z0-9._-]+", s) and s not in (".", "..")
    long_a, long_b = "L" * 100 + a, "L" * 100 + b  # cut to the length limit: told apart by a hash
    assert (slug(long_a) == slug(long_b)) == (long_a == long_b)


def test_slugs_of_ordinary_and_empty_labels():
    from metaswarm.base.io import MAX_SLUG, slug

    assert [slug(x) for x in ("PPPIO", "case 1", "PPPIO decay e^-R per step", "..a/b..", "---", "é")] == [
        "PPPIO", "case-1", "PPPIO-decay-e--R-per-step", "a-b", "x", "x"]
    s = slug("y" * 200)
    assert len(s) == MAX_SLUG and s.startswith("y" * (MAX_SLUG - 17) + "-")


@settings(max_examples=100)
@given(st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
                    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner, max_size=3),
                    max_leaves=20))
def test_non_finite_numbers_and_nul_characters_are_found_wherever_they_are(data):
    import math

    from metaswarm.base.errors import ConfigError
    from metaswarm.base.validation import check_plain_data

    def bad(v):
        if isinstance(v, float):
            return not math.isfinite(v)
        if isinstance(v, str):
            return "\x00" in v
        if isinstance(v, dict):
            return any(bad(k) or bad(x) for k, x in v.items())
        if isinstance(v, list):
            return any(bad(x) for x in v)
        return False

    if bad(data):
        with pytest.raises(ConfigError, match="numbers must be finite|holds a NUL character"):
            check_plain_data(data, "f")
    else:
        check_plain_data(data, "f")


def _worker_settings():
    import dask

    return os.environ.get("MALLOC_TRIM_THRESHOLD_"), dask.config.get("distributed.worker.profile.enabled")


@pytest.mark.dask
def test_the_local_dask_workers_run_without_the_nannys_malloc_trim(monkeypatch):
    from metaswarm.experiments.runner import DaskExecutor

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    executor = DaskExecutor("local", 1)
    try:
        settings_ = executor._client.run(_worker_settings)
    finally:
        executor.close()
    assert list(settings_.values()) == [(None, False)]


@pytest.mark.dask
def test_a_local_dask_cluster_leaves_this_process_environment_as_it_was(monkeypatch):
    from metaswarm.experiments import runner

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    monkeypatch.setattr(runner, "DASK_UNSET_ENV", ())  # as Dask's defaults would have it
    before = dict(os.environ)
    executor = runner.DaskExecutor("local", 1)
    try:
        assert list(executor._client.run(_worker_settings).values())[0][0] == "65536"  # the nanny's setting ...
        assert dict(os.environ) == before  # ... stays with its workers
    finally:
        executor.close()
