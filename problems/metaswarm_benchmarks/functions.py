"""Standard test functions, vectorised over a population ``X`` of shape ``(n, d)``.

Each function returns the ``n`` costs. Definitions follow the usual references
(Jamil & Yang 2013, "A literature survey of benchmark functions for global optimization
problems"; the SFU virtual library of simulation experiments).
"""

from __future__ import annotations

import numpy as np

SCHWEFEL_CONSTANT = 418.98288727243369  # -min of x·sin(sqrt|x|) on [-500, 500], at x = 420.968746...
STYBLINSKI_TANG_MIN = -39.16616570377142  # per dimension, at x = -2.903534018185960


def sphere(X):
    """``Σ x_i²``."""
    return np.einsum("ij,ij->i", X, X)


def ellipsoid(X):
    """Axis-parallel hyper-ellipsoid ``Σ i·x_i²`` (i = 1..d)."""
    w = np.arange(1, X.shape[1] + 1, dtype=float)
    return (X * X) @ w


def rosenbrock(X):
    """``Σ 100·(x_{i+1} − x_i²)² + (1 − x_i)²``; zero at ``x = 1``. For d = 1: ``(1 − x)²``."""
    if X.shape[1] == 1:
        return (1.0 - X[:, 0]) ** 2
    a, b = X[:, :-1], X[:, 1:]
    return np.sum(100.0 * (b - a * a) ** 2 + (1.0 - a) ** 2, axis=1)


def rastrigin(X):
    """``10·d + Σ (x_i² − 10·cos(2π·x_i))``."""
    return 10.0 * X.shape[1] + np.sum(X * X - 10.0 * np.cos(2.0 * np.pi * X), axis=1)


def ackley(X):
    """``−20·exp(−0.2·sqrt(mean x²)) − exp(mean cos 2πx) + 20 + e``."""
    r = np.sqrt(np.mean(X * X, axis=1))
    c = np.mean(np.cos(2.0 * np.pi * X), axis=1)
    return -20.0 * np.exp(-0.2 * r) - np.exp(c) + 20.0 + np.e


def griewank(X):
    """``1 + Σ x_i²/4000 − Π cos(x_i/sqrt(i))``."""
    i = np.sqrt(np.arange(1, X.shape[1] + 1, dtype=float))
    return 1.0 + np.sum(X * X, axis=1) / 4000.0 - np.prod(np.cos(X / i), axis=1)


def schwefel(X):
    """Schwefel 2.26: ``418.98289·d − Σ x_i·sin(sqrt|x_i|)``; ≈ 0 at ``x_i = 420.968746``."""
    return SCHWEFEL_CONSTANT * X.shape[1] - np.sum(X * np.sin(np.sqrt(np.abs(X))), axis=1)


def levy(X):
    """Levy: with ``w = 1 + (x − 1)/4``, ``sin²(πw_1) + Σ (w_i − 1)²(1 + 10 sin²(πw_i + 1)) + (w_d − 1)²(1 + sin²(2πw_d))``."""
    W = 1.0 + (X - 1.0) / 4.0
    first = np.sin(np.pi * W[:, 0]) ** 2
    mid = W[:, :-1]
    middle = np.sum((mid - 1.0) ** 2 * (1.0 + 10.0 * np.sin(np.pi * mid + 1.0) ** 2), axis=1)
    last = W[:, -1]
    return first + middle + (last - 1.0) ** 2 * (1.0 + np.sin(2.0 * np.pi * last) ** 2)


def zakharov(X):
    """``Σ x_i² + (Σ 0.5·i·x_i)² + (Σ 0.5·i·x_i)⁴``."""
    i = 0.5 * np.arange(1, X.shape[1] + 1, dtype=float)
    s = X @ i
    return np.sum(X * X, axis=1) + s**2 + s**4


def styblinski_tang(X):
    """``½·Σ (x_i⁴ − 16·x_i² + 5·x_i)``; minimum ``−39.16617·d`` at ``x_i = −2.903534``."""
    X2 = X * X
    return 0.5 * np.sum(X2 * X2 - 16.0 * X2 + 5.0 * X, axis=1)


#: name -> (function, lower, upper, optimum position per coordinate, optimum cost per dimension or total fn, description)
CATALOGUE = {
    "sphere": (sphere, -5.12, 5.12, 0.0, lambda d: 0.0, "sum of squares; unimodal, separable"),
    "ellipsoid": (ellipsoid, -5.12, 5.12, 0.0, lambda d: 0.0, "axis-parallel hyper-ellipsoid sum i*x_i^2; unimodal"),
    "rosenbrock": (rosenbrock, -5.0, 10.0, 1.0, lambda d: 0.0, "Rosenbrock's valley; unimodal for d <= 3, curved"),
    "rastrigin": (rastrigin, -5.12, 5.12, 0.0, lambda d: 0.0, "Rastrigin; highly multimodal, separable"),
    "ackley": (ackley, -32.768, 32.768, 0.0, lambda d: 0.0, "Ackley; multimodal with a deep central funnel"),
    "griewank": (griewank, -600.0, 600.0, 0.0, lambda d: 0.0, "Griewank; multimodal, non-separable product term"),
    "schwefel": (schwefel, -500.0, 500.0, 420.968746, lambda d: 0.0, "Schwefel 2.26; deceptive, optimum near a corner"),
    "levy": (levy, -10.0, 10.0, 1.0, lambda d: 0.0, "Levy; multimodal"),
    "zakharov": (zakharov, -5.0, 10.0, 0.0, lambda d: 0.0, "Zakharov; unimodal, non-separable"),
    "styblinski_tang": (
        styblinski_tang, -5.0, 5.0, -2.903534018185960, lambda d: STYBLINSKI_TANG_MIN * d,
        "Styblinski-Tang; multimodal, minimum -39.16617*d",
    ),
}
