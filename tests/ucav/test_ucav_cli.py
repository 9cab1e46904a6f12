"""``metaswarm evaluate``, ``run --out`` on a UCAV problem, the metrics and report hooks."""

import json

import numpy as np
import pytest
from PIL import Image

from metaswarm.cli.main import main
from metaswarm.registry import get_registry
from metaswarm_ucav import TERM_KEYS, evaluate_polylines
from metaswarm_ucav.output.report import write_report

REGISTRY = get_registry()


@pytest.fixture(scope="module")
def case1():
    return REGISTRY.make_problem("ucav-case1")


@pytest.fixture(scope="module")
def good_x(case1):
    """A feasible vector: a gentle detour at a safe altitude."""
    lateral = np.array([-3, -6, -8, -9, -9, -8, -6, -4, -2, -1.0])
    return np.concatenate([lateral, np.full(10, case1.scenario.z_limits[1] - 0.2)])


def write(tmp_path, name, data):
    f = tmp_path / name
    f.write_text(data if isinstance(data, str) else json.dumps(data))
    return str(f)


def test_evaluate_waypoints_json(tmp_path, capsys, case1, good_x):
    W = case1.decode(good_x).waypoints
    f = write(tmp_path, "p.json", {"waypoints": W.tolist()})
    assert main(["evaluate", "--problem", "ucav-case1", "--path", f, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == list(TERM_KEYS)
    expected = evaluate_polylines(case1.scenario, W).row()
    assert out == pytest.approx(expected)
    assert out["N_total"] == 10 and isinstance(out["feasible"], bool)


def test_evaluate_decision_vector_and_sample_step(tmp_path, capsys, case1, good_x):
    f = write(tmp_path, "x.json", {"x": good_x.tolist(), "note": "ignored"})
    assert main(["evaluate", "--problem", "ucav-case1", "--path", f, "--sample-step", "0.01", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["total"] == pytest.approx(case1.terms(good_x, 0.01).total[0])


def test_evaluate_general_polyline_and_table(tmp_path, capsys):
    s = REGISTRY.make_problem("ucav-case2").scenario
    f = write(tmp_path, "p.json", {"waypoints": [list(s.start), [30, 50, 3], list(s.target)]})
    assert main(["evaluate", "--problem", "ucav-case2", "--path", f]) == 0
    out = capsys.readouterr().out
    for label in ("C_length", "C_altitude", "C_danger", "C_power", "C_collision", "C_smoothing", "F (total)",
                  "L_inside", "L_under", "N_impossible", "feasible"):
        assert label in out
    assert "3 points, 1 interior" in out


def test_evaluate_scenario_file_problem(tmp_path, capsys):
    sc = write(tmp_path, "s.toml", 'name = "mine"\nwaypoints = 2\n')
    f = write(tmp_path, "x.json", {"x": [1.0, -1.0, 2.0, 2.0]})
    assert main(["evaluate", "--problem", "ucav", "--problem-set", f"scenario={sc}", "--path", f, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["N_total"] == 2


@pytest.mark.parametrize("content, message", [
    (None, "no such file"),
    ("{not json", "invalid JSON"),
    ([1, 2], "expected a table/object"),
    ({"path": []}, "expected a key 'waypoints'"),
    ({"x": [0.0] * 7}, "'x' has 7 numbers, expected 20"),
    ({"x": "abc"}, "'x' must be a list of 20 numbers"),
    ({"x": [0.0] * 19 + [1e9]}, "x[19] = 1e+09 is outside the bounds"),
    ('{"x": [NaN' + ", 0" * 19 + "]}", "x.0 = nan is invalid: numbers must be finite"),
    ({"waypoints": [[10, 16, 0]]}, "p >= 2"),
    ({"waypoints": [[10, 16, 0], [50, 100, 0]]}, "last point must be the target T"),
    ({"waypoints": [[10, 16, 0], ["a", 1, 2], [55, 100, 0]]}, "list of [x, y, z] points"),
    ({"waypoints": [[10, 16, 0], [30, 50], [55, 100, 0]]}, "list of [x, y, z] points"),
    ({"waypoints": [[[10, 16, 0], [55, 100, 0]]] * 2}, "expected one path (a list of [x, y, z] points), got 2 paths"),
])
def test_evaluate_bad_input_exits_2_with_a_clear_message(tmp_path, capsys, content, message):
    f = str(tmp_path / "missing.json") if content is None else write(tmp_path, "p.json", content)
    assert main(["evaluate", "--problem", "ucav-case1", "--path", f]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


@pytest.mark.parametrize("args, message", [
    (["--problem", "sphere"], "is not a UCAV problem"),
    (["--problem", "ucav-case1", "--sample-step", "0"], "must be a finite number > 0"),
    (["--problem", "ucav-case1", "--sample-step", "nan"], "must be a finite number > 0"),
    (["--problem", "ucav-case9"], "unknown problem 'ucav-case9'"),
    (["--problem", "ucav"], "missing required field 'scenario'"),
])
def test_evaluate_bad_options(tmp_path, capsys, args, message, good_x):
    f = write(tmp_path, "x.json", {"x": good_x.tolist()})
    assert main(["evaluate", *args, "--path", f]) == 2
    assert message in capsys.readouterr().err


def test_metrics_hook(case1, good_x):
    m = REGISTRY.solution_metrics(case1, good_x)
    assert m["feasible"] is True and m["feasible_recheck"] is True
    assert m["recheck_sample_step"] == 0.01 and m["sample_step"] == 0.5
    assert m["total"] == pytest.approx(case1.total(good_x[None])[0])
    assert {k for k in TERM_KEYS} <= set(m) | {"feasible"}
    sphere = REGISTRY.make_problem("sphere", dim=3)
    assert REGISTRY.solution_metrics(sphere, np.zeros(3)) == {}
    assert REGISTRY.solution_report(sphere, {"a": np.zeros(3)}, "unused") == []


def test_a_dip_between_two_samples_is_caught_at_every_step(case1):
    """A dip below the terrain shorter than the search step (U12): plain sampling at 0.5 misses
    it, the certified verdict does not, at 0.5 as at 0.01, and the re-check agrees. Built by
    flying waypoints 6 and 7 level, 1e-4 below the highest point of the terrain between them,
    everything else at Z_max."""
    from metaswarm_ucav.reference import path_cost
    from metaswarm_ucav.terrain import height

    x = np.concatenate([np.zeros(10), np.full(10, case1.scenario.z_limits[1])])
    W = case1.decode(x).waypoints
    u = np.linspace(0, 1, 4001)[1:-1]
    A, B = W[6], W[7]
    ridge = height(A[0] + u * (B[0] - A[0]), A[1] + u * (B[1] - A[1])).max()
    x[15] = x[16] = ridge - 1e-4
    assert path_cost(case1.scenario, case1.decode(x).waypoints, 0.5)["feasible"] is True   # sampling misses it
    m = REGISTRY.solution_metrics(case1, x)
    assert m["feasible"] is False and m["L_under"] > 0 and m["collision"] > case1.scenario.penalty
    assert m["feasible_recheck"] is False and m["L_under_recheck"] > 0
    assert m["total_recheck"] > case1.scenario.penalty
    assert 0 <= m["L_under_error"] < m["L_under"]
    for step in (0.5, 0.1, 0.01):
        assert case1.terms(x, step).row()["feasible"] is False
    assert case1.total(x[None])[0] == pytest.approx(m["total"])
    assert "certified" in m["feasible_note"]


def test_run_out_writes_path_and_figures(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "--problem", "ucav-case1", "--algorithm", "random_search", "--evaluations", "300",
                 "--seed", "3", "--out", str(out), "--json"])
    assert code == 0, capsys.readouterr().err
    payload = json.loads(capsys.readouterr().out)
    assert payload["solution"]["recheck_sample_step"] == 0.01
    names = {p.split("/")[-1] for p in payload["files"]}
    assert {"result.json", "path.json", "plan.png", "plan3d.png", "smoothing.png", "terrain.png", "flight.gif"} <= names
    record = json.loads((out / "path.json").read_text())
    assert record["x"] == payload["best_x"]
    assert len(record["waypoints"]) == 12 and record["terms"]["sample_step"] == 0.5
    assert record["terms_recheck"]["sample_step"] == 0.01
    assert set(TERM_KEYS) - {"L_under_error"} <= set(record["terms_recheck"])
    assert len(record["smoothed"]["points"]) == len(record["smoothed"]["time"]) > 12
    assert len(record["smoothed"]["fillets"]) == 10
    with Image.open(out / "flight.gif") as gif:
        assert 2 <= gif.n_frames <= 60
    # the path file can be evaluated again
    assert main(["evaluate", "--problem", "ucav-case1", "--path", str(out / "path.json"), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["total"] == pytest.approx(payload["best_cost"])


def test_report_of_several_solutions(tmp_path, case1, good_x):
    other = good_x.copy()
    other[:10] *= -1
    written = write_report(case1, {"PSO": good_x, "PP-PIO (run 2)": other}, tmp_path)
    names = sorted(p.name for p in written)
    assert names == ["path-PP-PIO-run-2.json", "path-PSO.json", "plan.png", "plan3d.png"]
    for p in written:
        assert p.stat().st_size > 0
