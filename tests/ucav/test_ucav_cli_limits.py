"""``metaswarm fly`` and ``metaswarm evaluate`` size their work from their options before any
plan or sample (metaswarm.tools.sizing): one line, exit code 2, at once."""

import json

import pytest

from metaswarm.cli.main import main
from tests.core.test_cli_hardening import deadline, refused

FLY = ["fly", "--problem", "ucav-case1", "--algorithm", "de", "--seed", "1", "--no-video"]


@pytest.mark.parametrize("options, words", [
    (["--replan-every", "1e-9"], "--replan-every 1e-09: the flight would take "),
    (["--flight-set", "check_every=1e-9"], "--flight-set check_every 1e-09: the flight would take "),
    (["--flight-set", "measure_step=1e-9"], "--flight-set measure_step 1e-09: the flight would take "),
    (["--flight-set", "separation_step=1e-9"], "--flight-set separation_step 1e-09: the flight would take "),
    (["--frames", "1000000000000"], "--frames 1,000,000,000,000: the flight's animation would do"),
    (["--budget", "1000000000000"], "--budget 1,000,000,000,000: the convergence history of a plan"),
    (["--flight-set", "initial_budget=1000000000000"], "--flight-set initial_budget 1,000,000,000,000: the "
                                                       "convergence history of a plan"),
])
def test_fly_refuses_oversized_work_before_the_first_plan(options, words, capsys, tmp_path):
    out = tmp_path / "out"
    line = refused([*FLY, "--out", str(out), *options], capsys, seconds=20)
    assert words in line and ("METASWARM_MAX_RUNS" in line or "METASWARM_MAX_MEMORY_MB" in line)
    assert not out.exists()


def test_the_flight_limits_follow_metaswarm_max_runs(capsys, monkeypatch):
    monkeypatch.setenv("METASWARM_MAX_RUNS", "100")
    line = refused([*FLY, "--flight-set", "check_every=0.01"], capsys, seconds=20)
    assert "steps of 0.01 over" in line and "over the limit of 100; give a longer interval" in line


def test_evaluate_refuses_a_sample_step_too_fine_for_the_path(tmp_path, capsys, monkeypatch):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"waypoints": [[10, 16, 0], [30, 50, 3], [55, 100, 0]]}))
    line = refused(["evaluate", "--problem", "ucav-case1", "--path", str(path), "--sample-step", "1e-12"], capsys,
                   seconds=10)
    assert "--sample-step 1e-12: the collision samples of the path" in line and "METASWARM_MAX_MEMORY_MB" in line
    monkeypatch.setenv("METASWARM_MAX_MEMORY_MB", "1")
    line = refused(["evaluate", "--problem", "ucav-case1", "--path", str(path), "--sample-step", "1e-4"], capsys,
                   seconds=10)
    assert "over the limit of 1 MB" in line
    with deadline(60):
        assert main(["evaluate", "--problem", "ucav-case1", "--path", str(path), "--sample-step", "0.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["L_traj"] > 0


def test_fly_names_an_unknown_constraint_method(capsys):
    line = refused([*FLY, "--constraint-handling", "no_such"], capsys, seconds=20)
    assert "fly: constraint_handling = 'no_such' is invalid: unknown constraint method 'no_such'; known: " in line
