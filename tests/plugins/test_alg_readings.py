"""Readings of the paper as options (spec A19): the ``literal`` reading set, the boundary
operators' velocity reset, and no silent sharing of a parameter between operators."""

import json

import numpy as np
import pytest

from metaswarm import ConfigError, MaxIterations, Operator, RunContext, SwarmState, get_registry
from metaswarm.blocks.boundary import BOUNDARY_HANDLERS, reset_velocity
from metaswarm.cli.main import main
from metaswarm.base.params import Params
from metaswarm.blocks.swarm import SwarmParams, configured
from metaswarm_predator_prey import PreySelection
from test_alg_bare import bare

REG = get_registry()


@pytest.mark.parametrize("name", ["pppio", "pio"])
def test_literal_readings_from_the_command_line_reproduce_the_first_code_exactly(name, capsys):
    """``--set readings=literal`` gives the first readings' result (benchmarks/bare.py, an independent
    copy of the first kernels: scalar rand, clip) on UCAV case 1, to the last bit."""
    problem = REG.make_problem("ucav-case1")
    best, best_x = bare.LOOPS[name](problem.total, problem.lower, problem.upper, 12, 8, 11)
    assert main(["run", "--problem", "ucav-case1", "--algorithm", name, "--set", "readings=literal",
                 "--set", "population_size=12", "--iterations", "8", "--seed", "11", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["best_cost"] == best and out["best_x"] == best_x.tolist()
    assert out["params"]["rand"] == "per_individual" and out["params"]["boundary"] == "clip"
    default = REG.make_algorithm(name, population_size=12).run(problem, MaxIterations(8), seed=11)
    assert default.best_cost != best  # the default readings are a different algorithm


def test_a_reading_set_fills_only_what_is_not_given_and_unknown_sets_are_refused():
    p = REG.algorithm("pppio").validate({"readings": "literal", "boundary": "reflect"})
    assert (p.rand, p.boundary) == ("per_individual", "reflect")
    assert REG.algorithm("de").validate({"readings": "literal"}).boundary == "clip"  # DE has no rand
    with pytest.raises(ConfigError, match="readings = 'first' is invalid: choose one of default, literal"):
        REG.make_algorithm("pso", readings="first")


@pytest.mark.parametrize("boundary", sorted(BOUNDARY_HANDLERS))
@pytest.mark.parametrize("velocity", ["keep", "zero", "reverse"])
def test_boundary_operators_reset_the_velocity_of_the_components_they_moved(boundary, velocity):
    ctx = RunContext.for_bounds([0.0, 0.0], [1.0, 1.0], seed=3)
    X = np.array([[0.5, 1.5], [-0.2, 0.3]])
    V = np.array([[0.1, 0.2], [-0.3, 0.4]])
    out = BOUNDARY_HANDLERS[boundary](velocity=velocity).step(SwarmState(X=X, V=V, costs=np.zeros(2)), ctx)
    moved = np.array([[False, True], [True, False]])
    assert np.array_equal(out["X"] != X, moved)
    expected = {"keep": V, "zero": np.where(moved, 0.0, V), "reverse": np.where(moved, -V, V)}[velocity]
    assert np.array_equal(out.get("V", V), expected)
    assert ("V" in out) == (velocity != "keep")
    assert np.array_equal(reset_velocity(V, moved, velocity), expected)


def test_boundary_velocity_reaches_every_boundary_operator_of_an_algorithm():
    opt = REG.make_algorithm("pppio", boundary="clip", boundary_velocity="zero", acceptance="greedy")
    bounds = [s for s in opt.schedule.phases[0].pipeline.steps if type(s) in BOUNDARY_HANDLERS.values()]
    assert len(bounds) == 3 and all(b.params.velocity == "zero" for b in bounds)
    assert isinstance(opt.schedule.phases[0].pipeline.steps[-1], PreySelection)


class _AParams(Params):
    strength: float = 1.0


class _A(Operator):
    name, Params = "a_op", _AParams


class _B(Operator):
    name, Params = "b_op", _AParams


class _Both(_AParams, SwarmParams):
    pass


def test_configured_refuses_a_parameter_two_operators_would_share_silently():
    p = _Both(strength=2.0)
    with pytest.raises(ConfigError, match="operators 'a_op' and 'b_op' both have a parameter 'strength'"):
        configured(p, _A, _B)
    a, b = configured(p, _A, _B, shared=("strength",))
    assert a.params.strength == b.params.strength == 2.0
    with pytest.raises(ConfigError, match="shared= names strength, which fewer than two"):
        configured(p, _A, shared=("strength",))
