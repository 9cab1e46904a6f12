"""Traps a plugin author falls into, each caught by one named check of the conformance suite,
and how parametrize_with_checks lays the checks out (ids, tags, strict expected failures)."""

from typing import Any, ClassVar

import numpy as np
import pytest
from pydantic import Field

from metaswarm import EVALUATE, AlgorithmEntry, Operator, Optimizer, Pipeline, Problem
from metaswarm.blocks.boundary import Clip
from metaswarm.base.params import Params
from metaswarm.blocks.swarm import SwarmParams, VelocitySwarmParams, configured
from metaswarm.testing import check_all, check_operator, parametrize_with_checks
from metaswarm.testing.algorithm_checks import check_params_consumed, check_reading_sets_change_the_optimizer
from metaswarm_predator_prey import PredatorPrey, PredatorPreyParams


def params_of(objects, **kwargs):
    """The pytest params parametrize_with_checks makes, by id."""
    mark = parametrize_with_checks(objects, **kwargs)
    assert mark.args[0] == "obj, check"
    return {p.id: p for p in mark.args[1]}


def run(param):
    obj, check = param.values
    check(obj)


# ------------------------------------------------------------------------------------- (a) best_x is None
class TowardsBest(Operator):
    """Moves halfway to the best-so-far, read as ``state.best_x``: ``None`` before any finite cost."""

    name = "towards_best"
    deterministic = True

    def step(self, state, ctx):
        return {"X": 0.5 * (state.X + state.best_x)}


class TowardsGlobalBest(TowardsBest):
    name = "towards_global_best"

    def step(self, state, ctx):
        return {"X": 0.5 * (state.X + state.global_best())}


def test_trap_a_best_x_read_directly_fails_when_no_cost_is_finite():
    param = params_of([TowardsBest])["towards_best-check_survives_no_finite_cost"]
    with pytest.raises(AssertionError, match=r"^check_survives_no_finite_cost: operator 'towards_best': raised TypeError "
                                             r"\(.*NoneType.*\) on a swarm whose costs are all inf"):
        run(param)
    run(params_of([TowardsGlobalBest])["towards_global_best-check_survives_no_finite_cost"])
    check_operator(TowardsGlobalBest)  # and it passes every other check


# ------------------------------------------------------------------------------------- (b) greedy does nothing
class PushedPrey(PredatorPrey):
    """Inherits ``acceptance`` from PredatorPreyParams but its own step never looks at it."""

    name = "pushed_prey"
    Params = PredatorPreyParams
    provides = ("X",)
    per_individual = ()

    def step(self, state, ctx):
        return {"X": state.X + 0.01 * ctx.span * (2 * ctx.rng.random(state.X.shape) - 1)}


def test_trap_b_inherited_greedy_acceptance_that_does_nothing_fails():
    params = params_of([PushedPrey])
    with pytest.raises(AssertionError, match=r"^check_switches_change_the_step: operator 'pushed_prey': "
                                             r"(\w+) = .* instead of the default .* changes nothing step returns"):
        run(params["pushed_prey-check_switches_change_the_step"])
    from metaswarm.testing.operator_checks import check_switches_change_the_step

    with pytest.raises(AssertionError, match="acceptance = 'greedy' instead of the default 'always' changes nothing"):
        check_switches_change_the_step("pushed_prey", PushedPrey, params={k: v for k, v in (
            ("push_decay", True), ("worst_becomes_predator", False), ("coordinates", "raw"), ("distance", "euclidean"))})
    run(params_of([PredatorPrey])["predator_prey-check_switches_change_the_step"])  # the real one returns the parents


# ------------------------------------------------------------------------------------- (c) swarm field names
class SubsampleParams(Params):
    population_size: int = Field(5, ge=1, description="how many of the swarm move at every iteration")


class Subsample(Operator):
    """Moves ``population_size`` random individuals: in an algorithm, that is the whole swarm's Np."""

    name = "subsample"
    Params = SubsampleParams

    def step(self, state, ctx):
        X = state.X.copy()
        chosen = ctx.rng.permutation(len(X))[: self.params.population_size]
        X[chosen] += 0.01 * ctx.span * ctx.rng.standard_normal((len(chosen), X.shape[1]))
        return {"X": X}


class SubsampleSwarmParams(SubsampleParams, SwarmParams):
    pass


def test_trap_c_operator_parameter_named_like_a_swarm_field_fails():
    (moves,) = configured(SubsampleSwarmParams(population_size=40), Subsample)
    assert moves.params.population_size == 40  # the trap: the operator silently gets the swarm's Np
    with pytest.raises(AssertionError, match=r"^check_no_swarm_field_names: operator 'subsample': parameter\(s\) "
                                             r"\['population_size'\] are named like field\(s\) of metaswarm.blocks.swarm.SwarmParams"):
        run(params_of([Subsample])["subsample-check_no_swarm_field_names"])

    class Declared(Subsample):
        name = "declared_subsample"
        swarm_parameters = ("population_size",)

    run(params_of([Declared])["declared_subsample-check_no_swarm_field_names"])


# ------------------------------------------------------------------------------------- (d) reading sets
class WalkParams(VelocitySwarmParams):
    step_size: float = Field(0.05, gt=0, le=1, description="step as a share of the box width")


class WalkOp(Operator):
    name = "walk_op"

    class Params(Params):
        step_size: float = Field(0.05, gt=0, le=1)

    def step(self, state, ctx):
        return {"X": state.X + self.params.step_size * ctx.span * ctx.rng.standard_normal(state.X.shape)}


def build_walk(p):
    (walk,) = configured(p, WalkOp)
    return Optimizer(Pipeline(walk, p.bound(), EVALUATE), init=p.initialization(),
                     population_size=p.population_size, planned_iterations=p.planned_iterations)


class MisspeltReadings(WalkParams):
    reading_sets: ClassVar[dict[str, dict[str, Any]]] = {"default": {}, "literal": {"boundry": "clip"}}


def test_trap_d_reading_set_naming_a_missing_field_fails():
    entry = AlgorithmEntry("misspelt", build_walk, MisspeltReadings, "a walk whose literal reading set is misspelt")
    params = params_of([entry])
    with pytest.raises(AssertionError, match=r"^check_reading_sets_name_model_fields: algorithm 'misspelt': reading set "
                                             r"'literal' names field\(s\) \['boundry'\] that its parameter model MisspeltReadings lacks"):
        run(params["misspelt-check_reading_sets_name_model_fields"])
    with pytest.raises(AssertionError, match=r"readings = 'literal' does not build"):
        run(params["misspelt-check_reading_sets_change_the_optimizer"])


class IdleReadings(WalkParams):
    reading_sets: ClassVar[dict[str, dict[str, Any]]] = {"default": {}, "literal": {"step_size": 0.05}}


def test_a_reading_set_equal_to_the_defaults_fails():
    entry = AlgorithmEntry("idle", build_walk, IdleReadings, "a walk whose literal readings are the defaults")
    with pytest.raises(AssertionError, match=r"^check_reading_sets_change_the_optimizer: algorithm 'idle': readings = "
                                             r"'literal' \(\{'step_size': 0.05\}\) builds the same optimizer as the defaults"):
        check_reading_sets_change_the_optimizer("idle", entry)


def test_an_unused_model_parameter_fails_and_a_used_one_passes():
    def build_ignoring_step(p):
        return Optimizer(Pipeline(WalkOp(), p.bound(), EVALUATE), init=p.initialization(),
                         population_size=p.population_size, planned_iterations=p.planned_iterations)

    ignoring = AlgorithmEntry("ignoring", build_ignoring_step, WalkParams, "a walk that ignores its step size")
    with pytest.raises(AssertionError, match=r"^check_params_consumed: algorithm 'ignoring': parameter 'step_size' is not "
                                             r"used: step_size = 1.0 or 0.005\d* or 0.1 instead of the default 0.05"):
        check_params_consumed("ignoring", ignoring)
    check_params_consumed("walk", AlgorithmEntry("walk", build_walk, WalkParams, "a walk"))


# ------------------------------------------------------------------------------------- (e) stated optimum
class TwoWells(Problem):
    """States the shallower of two wells as its optimum: ``x = 0.6`` (cost 0); ``x = -0.6`` costs −0.01 a dimension."""

    name = "two_wells"

    def __init__(self, d=3):
        super().__init__([-1.0] * d, [1.0] * d, optimum_cost=0.0, optimum_x=[0.6] * d)

    def evaluate(self, X):
        return np.sum(np.minimum((X - 0.6) ** 2, (X + 0.6) ** 2 - 0.01), axis=1)


def test_trap_e_stated_optimum_that_is_not_the_best_point_fails():
    params = params_of([TwoWells()])
    run(params["two_wells-check_optimum_has_stated_cost"])  # its cost is right: only a search finds it out
    with pytest.raises(AssertionError, match=r"^check_optimum_not_beaten: problem 'two_wells': the stated optimum 0.0 "
                                             r"is not the minimum: sampling and a local search found -0.0"):
        run(params["two_wells-check_optimum_not_beaten"])


class HalfPlaneSphere(Problem):
    """``min |x|²`` subject to ``x_1 ≥ 1`` (``g = 1 − x_1 ≤ 0``): the constrained optimum is
    ``(1, 0, …)`` with cost 1; the unconstrained one, the origin, is infeasible."""

    name = "half_plane_sphere"
    n_ieq = 1

    def __init__(self, optimum_x, optimum_cost, d=3):
        super().__init__([-2.0] * d, [2.0] * d, optimum_cost=optimum_cost, optimum_x=optimum_x)

    def evaluate(self, X):
        from metaswarm.constraints import Evaluation

        return Evaluation(np.sum(X**2, axis=1), (1.0 - X[:, :1]))


def test_a_constrained_problem_is_checked_on_its_feasible_points():
    right = params_of([HalfPlaneSphere([1.0, 0.0, 0.0], 1.0)])
    for check in ("check_optimum_has_stated_cost", "check_optimum_not_beaten", "check_costs_shape_and_dtype",
                  "check_batch_matches_rows"):
        run(right[f"half_plane_sphere-{check}"])
    infeasible = params_of([HalfPlaneSphere([0.0, 0.0, 0.0], 0.0)])
    with pytest.raises(AssertionError, match=r"^check_optimum_has_stated_cost: problem 'half_plane_sphere': the known "
                                             r"optimum is infeasible \(violation 1.0\)"):
        run(infeasible["half_plane_sphere-check_optimum_has_stated_cost"])
    beaten = params_of([HalfPlaneSphere([1.5, 0.0, 0.0], 2.25)])
    run(beaten["half_plane_sphere-check_optimum_has_stated_cost"])
    with pytest.raises(AssertionError, match=r"^check_optimum_not_beaten: problem 'half_plane_sphere': the stated "
                                             r"optimum 2.25 is not the minimum"):
        run(beaten["half_plane_sphere-check_optimum_not_beaten"])


# ------------------------------------------------------------------------------------- the layout
def test_ids_name_the_object_and_the_check_and_tags_choose_the_checks():
    ids = set(params_of(["pso", "clip", "sphere"]))
    assert {"pso-check_fe_budget_exact", "pso-check_reading_sets_change_the_optimizer", "clip-check_keeps_in_bounds",
            "clip-check_deterministic_ignores_seed", "sphere-check_optimum_not_beaten"} <= ids
    assert "clip-check_randomness_from_ctx_rng" not in ids  # clip is deterministic
    assert "pso_update-check_keeps_in_bounds" not in set(params_of(["pso_update"]))
    free = Optimizer(Pipeline(WalkOp(), EVALUATE), population_size=5, may_leave_box=True)
    assert "custom-check_asks_inside_box" not in set(params_of([free]))


def test_expected_failures_are_strict_xfails_with_their_reason():
    params = params_of([TowardsBest], expected_failed_checks={"towards_best": {"check_survives_no_finite_cost": "reads best_x"}})
    (mark,) = params["towards_best-check_survives_no_finite_cost"].marks
    assert mark.name == "xfail" and mark.kwargs == {"strict": True, "reason": "reads best_x"}
    assert not params["towards_best-check_pickles"].marks
    by_object = params_of([TowardsBest], expected_failed_checks={TowardsBest: {"check_pickles": "no reason"}})
    assert by_object["towards_best-check_pickles"].marks[0].kwargs["reason"] == "no reason"


@pytest.mark.parametrize("expected, message", [
    ({"no_such_plugin": {"check_pickles": "x"}}, "names 'no_such_plugin', which is none of the objects checked"),
    ({"towards_best": {"check_pickle": "x"}}, r"names \['check_pickle'\], which are not checks of that object"),
    ({"towards_best": {"check_randomness_from_ctx_rng": "x"}}, "which are not checks of that object"),  # deterministic
    ({"towards_best": {"check_pickles": ""}}, "needs a reason"),
])
def test_expected_failures_that_name_nothing_are_refused(expected, message):
    with pytest.raises(ValueError, match=message):
        parametrize_with_checks([TowardsBest], expected_failed_checks=expected)


def test_a_registry_name_in_two_tables_or_none_is_refused():
    with pytest.raises(ValueError, match="'no_such_thing' is not a registered operator, algorithm or problem"):
        parametrize_with_checks(["no_such_thing"])
    with pytest.raises(ValueError, match="'spso' names a registered algorithm and a problem: write algorithm:spso or problem:spso"):
        parametrize_with_checks(["spso"])
    assert "spso-check_params_consumed" in params_of(["algorithm:spso"])


def test_check_all_raises_the_first_failure_with_its_name_and_skips_expected_ones():
    with pytest.raises(AssertionError, match="^check_survives_no_finite_cost: "):
        check_all(TowardsBest)
    check_all(TowardsBest, expected_failed_checks={"check_survives_no_finite_cost": "reads best_x"})
    check_all(Optimizer(Pipeline(WalkOp(step_size=0.2), Clip(), EVALUATE), population_size=10))


def test_the_guide_lists_every_check_once_by_kind():
    from pathlib import Path

    from metaswarm.testing import all_checks

    guide = (Path(__file__).resolve().parents[2] / "docs" / "writing-a-plugin.md").read_text(encoding="utf-8")
    section = guide[guide.index("## Test it with the conformance suite"):guide.index("## Rules a plugin follows")]
    parts = dict(zip(("operator", "algorithm", "problem"),
                     (section.split("The operator checks")[1].split("The algorithm checks")[0],
                      section.split("The algorithm checks")[1].split("The problem checks")[0],
                      section.split("The problem checks")[1])))
    import re

    for kind, checks in all_checks().items():
        listed = re.findall(r"^- `(check_\w+)`", parts[kind], re.M)
        assert listed == [c.name for c in checks], kind


# ------------------------------------------------------------------------------------- a plain pydantic model
def test_a_parameter_model_that_does_not_inherit_params_is_named():
    """A plain ``BaseModel`` accepts NaN and inf and is not frozen; the suite names the model."""
    from pydantic import BaseModel

    class LooseParams(BaseModel):
        step_size: float = Field(0.5, gt=0)

    class LooseStep(Operator):
        name = "loose_step"
        deterministic = True
        Params = LooseParams

        def step(self, state, ctx):
            return {"X": state.X}

    with pytest.raises(AssertionError, match=r"^check_params_model_is_params: operator 'loose_step': its Params "
                                             r"'LooseParams' does not inherit metaswarm.Params"):
        run(params_of([LooseStep])["loose_step-check_params_model_is_params"])

    def build(p):
        return Optimizer(Pipeline(LooseStep(), EVALUATE))

    loose = AlgorithmEntry("loose", build, LooseParams, "a loose model")
    with pytest.raises(AssertionError, match=r"^check_params_model_is_params: algorithm 'loose': its parameter model "
                                             r"'LooseParams' does not inherit metaswarm.Params"):
        run(params_of([loose])["loose-check_params_model_is_params"])

    class TightParams(Params):
        step_size: float = Field(0.5, gt=0)

    run(params_of([AlgorithmEntry("tight", build, TightParams, "")])["tight-check_params_model_is_params"])
