"""Benchmark functions: known optima, batch equals row-by-row, shifts."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import ConfigError
from metaswarm.testing import check_problem
from metaswarm.testing.strategies import benchmark_problems

NAMES = ["sphere", "ellipsoid", "rosenbrock", "rastrigin", "ackley", "griewank", "schwefel", "levy", "zakharov", "styblinski_tang"]

# Known optimum values from the literature (Jamil & Yang 2013; SFU library), d = 2.
KNOWN_2D = {
    "sphere": ([0, 0], 0.0), "ellipsoid": ([0, 0], 0.0), "rosenbrock": ([1, 1], 0.0), "rastrigin": ([0, 0], 0.0),
    "ackley": ([0, 0], 0.0), "griewank": ([0, 0], 0.0), "schwefel": ([420.9687, 420.9687], 0.0),
    "levy": ([1, 1], 0.0), "zakharov": ([0, 0], 0.0), "styblinski_tang": ([-2.903534, -2.903534], -78.33233),
}
# Values at a non-optimal point, computed by hand from the definitions.
AT_ONES = {"sphere": 3.0, "ellipsoid": 6.0, "rastrigin": 3.0, "zakharov": 3 + 3.0**2 + 3.0**4, "styblinski_tang": 1.5 * (1 - 16 + 5)}


@pytest.mark.parametrize("name", NAMES)
def test_known_optimum_2d(registry, name):
    p = registry.make_problem(name, dim=2)
    x, f = KNOWN_2D[name]
    assert p.evaluate(np.array([x], dtype=float))[0] == pytest.approx(f, abs=1e-4)
    assert p.optimum_cost == pytest.approx(f, abs=1e-4)
    assert p.evaluate(p.optimum_x[None])[0] == pytest.approx(p.optimum_cost, abs=1e-6)


@pytest.mark.parametrize("name", sorted(AT_ONES))
def test_hand_computed_values_at_ones(registry, name):
    p = registry.make_problem(name, dim=3)
    assert p.evaluate(np.ones((1, 3)))[0] == pytest.approx(AT_ONES[name])


def test_default_dimension_and_bounds(registry):
    p = registry.make_problem("ackley")
    assert p.dimension == 30 and p.lower[0] == -32.768 and p.upper[0] == 32.768


@settings(max_examples=40)
@given(benchmark_problems(max_dim=12), st.integers(1, 30), st.integers(0, 2**31))
def test_batch_equals_row_by_row(problem, n, seed):
    rng = np.random.default_rng(seed)
    X = problem.lower + rng.random((n, problem.dimension)) * (problem.upper - problem.lower)
    batch = problem.evaluate(X)
    rows = np.array([problem.evaluate(X[i : i + 1])[0] for i in range(n)])
    np.testing.assert_allclose(batch, rows, rtol=1e-12, atol=1e-12)


@settings(max_examples=25)
@given(st.sampled_from(NAMES), st.integers(1, 8), st.integers(0, 10_000))
def test_shift_moves_the_optimum(name, dim, shift_seed):
    from metaswarm.registry import get_registry

    reg = get_registry()
    base = reg.make_problem(name, dim=dim)
    shifted = reg.make_problem(name, dim=dim, shift_seed=shift_seed)
    check_problem(shifted, n=4)
    assert shifted.evaluate(shifted.optimum_x[None])[0] == pytest.approx(base.optimum_cost, abs=1e-6 * max(1, abs(base.optimum_cost)))
    assert np.all(shifted.optimum_x >= shifted.lower) and np.all(shifted.optimum_x <= shifted.upper)


def test_explicit_shift_and_errors(registry):
    p = registry.make_problem("sphere", dim=3, shift=[1.0, -2.0, 0.5])
    assert p.evaluate(np.array([[1.0, -2.0, 0.5]]))[0] == 0.0
    with pytest.raises(ConfigError, match="out of the bounds"):
        registry.make_problem("sphere", dim=2, shift=9.0)
    with pytest.raises(ConfigError, match="shift has 2 entries but dim = 3"):
        registry.make_problem("sphere", dim=3, shift=[1.0, 2.0])
    with pytest.raises(ConfigError, match="not both"):
        registry.make_problem("sphere", dim=3, shift=1.0, shift_seed=2)


@pytest.mark.parametrize(
    "name, shift",
    [("schwefel", -800.0), ("schwefel", 60.0), ("styblinski_tang", 6.0), ("rastrigin", -4.0), ("rosenbrock", 3.0)],
)
def test_shifted_functions_are_clipped_to_their_own_box(name, shift):
    """Shifted, a function is evaluated at ``clip(x − s, lb, ub)``: no point of the box beats the
    stated optimum, even where ``x − s`` leaves the function's box (Schwefel 2.26 falls below
    its optimum outside it), and every value is one the unshifted function takes in its box."""
    from metaswarm.registry import get_registry

    reg = get_registry()
    base = reg.make_problem(name, dim=2)
    shifted = reg.make_problem(name, dim=2, shift=shift)
    g = np.linspace(shifted.lower[0], shifted.upper[0], 401)
    X = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    f = shifted.evaluate(X)
    assert f.min() >= shifted.optimum_cost - 1e-6 * max(1.0, abs(shifted.optimum_cost))
    np.testing.assert_array_equal(f, base.evaluate(np.clip(X - shift, base.lower, base.upper)))
    assert np.any(((X - shift) < base.lower) | ((X - shift) > base.upper))  # the grid reaches past the function's box


def _reference(name, x):
    """The textbook definition of each function, one point at a time (Jamil & Yang 2013; SFU library)."""
    d = len(x)
    if name == "sphere":
        return sum(v * v for v in x)
    if name == "ellipsoid":
        return sum((i + 1) * v * v for i, v in enumerate(x))
    if name == "rosenbrock":
        if d == 1:
            return (1 - x[0]) ** 2
        return sum(100 * (x[i + 1] - x[i] ** 2) ** 2 + (1 - x[i]) ** 2 for i in range(d - 1))
    if name == "rastrigin":
        return 10 * d + sum(v * v - 10 * math.cos(2 * math.pi * v) for v in x)
    if name == "ackley":
        return (-20 * math.exp(-0.2 * math.sqrt(sum(v * v for v in x) / d))
                - math.exp(sum(math.cos(2 * math.pi * v) for v in x) / d) + 20 + math.e)
    if name == "griewank":
        return 1 + sum(v * v for v in x) / 4000 - math.prod(math.cos(v / math.sqrt(i + 1)) for i, v in enumerate(x))
    if name == "schwefel":
        return 418.9828872724337 * d - sum(v * math.sin(math.sqrt(abs(v))) for v in x)
    if name == "levy":
        w = [1 + (v - 1) / 4 for v in x]
        return (math.sin(math.pi * w[0]) ** 2
                + sum((wi - 1) ** 2 * (1 + 10 * math.sin(math.pi * wi + 1) ** 2) for wi in w[:-1])
                + (w[-1] - 1) ** 2 * (1 + math.sin(2 * math.pi * w[-1]) ** 2))
    if name == "zakharov":
        s = sum(0.5 * (i + 1) * v for i, v in enumerate(x))
        return sum(v * v for v in x) + s**2 + s**4
    if name == "styblinski_tang":
        return 0.5 * sum(v**4 - 16 * v * v + 5 * v for v in x)
    raise KeyError(name)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", [1, 2, 5])
def test_functions_match_their_textbook_definitions(name, dim):
    from metaswarm.registry import get_registry

    p = get_registry().make_problem(name, dim=dim)
    X = p.lower + np.random.default_rng(dim).random((6, dim)) * (p.upper - p.lower)
    expected = [_reference(name, [float(v) for v in x]) for x in X]
    np.testing.assert_allclose(p.evaluate(X), expected, rtol=1e-12, atol=1e-9)


def test_a_shift_seed_always_moves_the_optimum_to_the_same_place(registry):
    """The shift is part of the problem's definition: the same seed gives the same optimum in any
    process, another seed another one, and it is not the first draw of a run seeded alike."""
    a = registry.make_problem("rastrigin", dim=4, shift_seed=7).optimum_x
    assert np.array_equal(a, registry.make_problem("rastrigin", dim=4, shift_seed=7).optimum_x)
    assert not np.allclose(a, registry.make_problem("rastrigin", dim=4, shift_seed=8).optimum_x)
    p = registry.make_problem("rastrigin", dim=4)
    first = p.lower + np.random.default_rng(7).random(4) * (p.upper - p.lower)
    inner = p.lower + 0.1 * (p.upper - p.lower) + np.random.default_rng(7).random(4) * 0.8 * (p.upper - p.lower)
    assert not np.allclose(a, first) and not np.allclose(a, inner)
    assert np.all(np.abs(a - p.optimum_x) <= 0.4 * (p.upper - p.lower) + 1e-12)  # the inner 80 % of the box
