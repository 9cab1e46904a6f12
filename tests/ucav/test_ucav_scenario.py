"""UCAV scenarios: the spec's defaults, the bundled cases, loading and validation."""

import json
import math

import numpy as np
import pytest

from metaswarm.base.errors import ConfigError
from metaswarm_ucav.scenario import BUNDLED, Scenario, bundled_scenario, load_scenario, scenario_from_mapping
from metaswarm_ucav.terrain import grid_axis, height

CASE1_ZONES = [(28, 30, 8, -0.20, 0.05), (48, 48, 9, -0.25, 0.05), (18, 70, 8, 0.20, -0.05),
               (60, 78, 8, -0.20, 0.00), (30, 95, 7, 0.15, -0.10)]
CASE3_ZONES = [(22, 38, 8, 0, 0), (40, 52, 9, 0, 0), (28, 66, 8, 0, 0), (44, 80, 8, 0, 0), (50, 92, 6, 0, 0)]


def zones_of(s: Scenario):
    return [(*z.center, z.radius, *z.velocity) for z in s.zones]


def test_defaults_are_the_spec_values():
    s = Scenario()
    assert (s.terrain.a, s.terrain.b) == (0.2, 0.1)                       # U1
    assert s.terrain.x_range == (0, 100) and s.terrain.y_range == (0, 110)
    assert s.start == (10, 16, 0) and s.target == (55, 100, 0)
    assert s.ucav.speed == 1 and s.ucav.min_turn_radius == 4               # U4, U5
    assert s.ucav.max_length_factor == 1.5 and s.penalty == 5             # U6
    assert s.terrain.altitude_margin == 0.5 and s.terrain.grid_step == 1   # U7
    assert s.waypoints == 10 and s.lateral_range == 30                     # U8, U9
    assert s.zones == ()


def test_bundled_cases_hold_the_spec_zones():
    assert BUNDLED == ("case1", "case2", "case3")
    assert zones_of(bundled_scenario("case1")) == CASE1_ZONES
    case2 = list(CASE1_ZONES)
    case2[2] = (28, 66, 8, 0, 0)
    assert zones_of(bundled_scenario("case2")) == case2
    assert zones_of(bundled_scenario("case3")) == CASE3_ZONES
    for name in BUNDLED:
        s = bundled_scenario(name)
        assert s.name == name
        assert s.model_dump(exclude={"zones", "name", "description"}) == Scenario().model_dump(exclude={"zones", "name", "description"})


def test_endpoints_below_the_terrain_are_raised_U2():
    s = bundled_scenario("case1")
    ground_S = height(10, 16)
    assert ground_S > 0 and s.start_point.tolist() == [10, 16, pytest.approx(float(ground_S), abs=0)]
    assert height(55, 100) < 0 and s.target_point.tolist() == [55, 100, 0]  # T is above the ground already
    high = Scenario(start=(10, 16, 7.5))
    assert high.start_point[2] == 7.5
    assert s.straight_length == pytest.approx(math.dist(s.start_point, s.target_point))
    assert s.max_length == pytest.approx(1.5 * s.straight_length)


def test_altitude_limits_on_the_one_unit_grid_U7():
    s = Scenario()
    gx, gy = np.arange(0, 101.0), np.arange(0, 111.0)
    z = height(gx[:, None], gy[None, :])
    assert s.z_limits == pytest.approx((z.min() - 0.5, z.max() + 0.5), abs=1e-12)


def test_grid_includes_both_ends_U13():
    assert grid_axis(0, 100, 1).tolist() == list(range(101))
    assert grid_axis(0, 2.5, 1).tolist() == [0, 1, 2, 2.5]
    assert grid_axis(-1, 1, 0.5).tolist() == [-1, -0.5, 0, 0.5, 1]


def test_case1_zones_move_onto_the_straight_path():
    """The spec's claim: no zone touches S–T at time 0, every one does while the UCAV flies it."""
    s = bundled_scenario("case1")
    S, T = s.start_point[:2], s.target_point[:2]
    u = (T - S) / np.linalg.norm(T - S)
    for z in s.zones:
        c = np.asarray(z.center) - S
        assert abs(c[0] * u[1] - c[1] * u[0]) > z.radius  # distance from the S–T line at t = 0


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_load_toml_and_json_round_trip(tmp_path, suffix):
    s = bundled_scenario("case2")
    data = s.model_dump(mode="json")
    path = tmp_path / f"s{suffix}"
    if suffix == ".json":
        path.write_text(json.dumps(data))
    else:
        lines = [f'name = "{s.name}"', f"start = {list(s.start)}", f"target = {list(s.target)}", "[ucav]",
                 f"min_turn_radius = {s.ucav.min_turn_radius}"]
        for z in s.zones:
            lines += ["[[zones]]", f"center = {list(z.center)}", f"radius = {z.radius}", f"velocity = {list(z.velocity)}"]
        path.write_text("\n".join(lines) + "\n")
    loaded = load_scenario(path)
    assert loaded.model_dump(exclude={"description"}) == s.model_dump(exclude={"description"})


BAD = [
    ({"zones": [{"center": [50, 50], "radius": 0}]}, "zones.0.radius = 0 is invalid"),
    ({"zones": [{"center": [50, 50], "radius": -2}]}, "zones.0.radius = -2 is invalid"),
    ({"ucav": {"speed": 0}}, "ucav.speed = 0 is invalid"),
    ({"ucav": {"speed": -1}}, "ucav.speed = -1 is invalid"),
    ({"start": [55, 100, 0]}, "coincide horizontally"),
    ({"target": [10, 16, 3]}, "coincide horizontally"),
    ({"zones": [{"center": [50, float("nan")], "radius": 3}]}, "zones.0.center.1"),
    ({"penalty": float("inf")}, "penalty = inf is invalid"),
    ({"terrain": {"a": float("nan")}}, "terrain.a"),
    ({"color": "red"}, "unknown field 'color'"),
    ({"zones": [{"center": [50, 50], "radius": 3, "height": 9}]}, "unknown field 'zones.0.height'"),
    ({"ucav": {"sped": 1}}, "unknown field 'ucav.sped'"),
    ({"waypoints": 0}, "waypoints = 0 is invalid"),
    ({"waypoints": -3}, "waypoints = -3 is invalid"),
    ({"zones": [{"center": [12, 18], "radius": 5}]}, "start (10, 16) is inside zone 1 at time 0"),
    ({"zones": [{"center": [50, 50], "radius": 3}, {"center": [54, 97], "radius": 4, "velocity": [9, 9]}]},
     "target (55, 100) is inside zone 2 at time 0"),
    ({"penalty": 3}, "penalty = 3 is invalid"),
    ({"ucav": {"max_length_factor": 0.9}}, "ucav.max_length_factor"),
    ({"terrain": {"x_range": [5, 5]}}, "terrain.x_range"),
    ({"start": [10, 16, 1e308]}, "start = (10.0, 16.0, 1e+308): values beyond ±1e+100 are not supported"),
    ({"lateral_range": 1e300}, "lateral_range = 1e+300: values beyond ±1e+100"),
    ({"terrain": {"altitude_margin": 1e307}}, "terrain.altitude_margin = 1e+307: values beyond"),
    ({"terrain": {"a": 1e308, "b": 1e308}}, "terrain.a = 1e+308: values beyond"),
    ({"zones": [{"center": [50, 50], "radius": 3, "velocity": [1e200, 0]}]}, "zone 1 velocity = (1e+200, 0.0)"),
]


@pytest.mark.parametrize("data, message", BAD, ids=[m for _, m in BAD])
def test_bad_scenarios_give_a_clear_error(data, message):
    with pytest.raises(ConfigError) as info:
        scenario_from_mapping(data, "scenario test")
    assert message in str(info.value)
    assert str(info.value).startswith("scenario test")


def test_non_finite_numbers_in_files_are_rejected(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text("[[zones]]\ncenter = [50, 50]\nradius = nan\n")
    with pytest.raises(ConfigError, match="zones.0.radius"):
        load_scenario(toml)
    js = tmp_path / "s.json"
    js.write_text('{"start": [10, 16, Infinity]}')
    with pytest.raises(ConfigError, match="start.2"):
        load_scenario(js)


def test_unreadable_files_give_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("zones = [\n")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_scenario(bad)


def test_a_zone_that_only_later_reaches_the_start_is_allowed():
    s = Scenario(zones=[{"center": [30, 16], "radius": 5, "velocity": [-1, 0]}])
    assert s.zones[0].center_at(20.0).tolist() == [10, 16]


def test_overrides_are_validated():
    s = bundled_scenario("case1")
    assert s.with_overrides(waypoints=12).waypoints == 12
    assert s.with_overrides(waypoints=None) is s
    with pytest.raises(ConfigError, match="waypoints = 0 is invalid"):
        s.with_overrides(waypoints=0)
    with pytest.raises(ConfigError, match="unknown bundled scenario 'case9'"):
        bundled_scenario("case9")


def test_equal_scenarios_stay_equal_once_their_constants_are_used():
    from pathlib import Path

    import metaswarm_ucav
    from metaswarm_ucav.cost import cost_model

    a = bundled_scenario("case1")
    b = load_scenario(Path(metaswarm_ucav.__file__).parent / "scenarios" / "case1.toml")
    assert a is not b
    a.start_point, a.z_limits, a.max_length, a.zone_arrays
    assert a == b and hash(a) == hash(b)
    b.start_point, b.z_limits, b.max_length
    assert a == b
    assert cost_model(a) is cost_model(b)
    assert a != a.with_overrides(waypoints=11)


@pytest.mark.parametrize("changes, message", [
    ({"lateral_range": 1e99}, "a segment can be up to 2e+99 long (lateral range ±1e+99, altitudes"),
    ({"terrain": {"altitude_margin": 1e90}}, "(lateral range ±30, altitudes -1e+90 to 1e+90)"),
])
def test_a_scenario_too_large_for_its_sample_step_names_what_makes_it_large(changes, message):
    """The refusal of a scenario whose paths could need too many collision samples says which
    extent makes the segments that long (it used to blame ``sample_step`` alone, and a span of
    1e308 altitudes gave a traceback)."""
    from metaswarm_ucav.problem import UcavProblem

    with pytest.raises(ConfigError) as info:
        UcavProblem(scenario_from_mapping(changes, "scenario test"))
    assert "sample_step = 0.5 is too small for this scenario" in str(info.value)
    assert message in str(info.value)
