"""The :class:`Problem` interface: a batch-evaluated minimisation problem over a box."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .errors import ConfigError


def box_bounds(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """``lower``, ``upper`` as float arrays of shape ``(d,)``, or :class:`ConfigError`.

    The bounds must be one-dimensional, non-empty, finite, with ``lower < upper`` and a finite
    width ``upper − lower`` in every dimension (``±1.5e308`` are finite, their width is not).
    """
    try:
        lower = np.atleast_1d(np.asarray(lower, dtype=float))
        upper = np.atleast_1d(np.asarray(upper, dtype=float))
        lower, upper = np.broadcast_arrays(lower, upper)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"bounds must be numbers of the same length: {exc}") from None
    if lower.ndim != 1 or lower.size == 0:
        raise ConfigError("bounds must be one-dimensional and non-empty")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower < upper)):
        raise ConfigError("bounds must be finite with lower < upper in every dimension")
    with np.errstate(over="ignore"):
        width = upper - lower
    if not np.all(np.isfinite(width)):
        j = int(np.flatnonzero(~np.isfinite(width))[0])
        raise ConfigError(
            f"bounds of dimension {j} ({lower[j]!r}, {upper[j]!r}) are too far apart: their width overflows"
        )
    return lower, upper


class Problem:
    """A minimisation problem over the box ``[lower, upper]`` of dimension ``d``.

    Subclasses implement :meth:`evaluate`, which takes a whole population ``X`` of shape
    ``(n, d)`` and returns the ``n`` costs, each depending on its own row only (not on the
    batch size or the order of the rows), without modifying ``X``; write it with numpy, not a
    Python loop over rows. The engine never validates inside the optimisation loop; the
    conformance suite (:func:`metaswarm.testing.check_problem`) checks this contract, apart
    from the loop (a matter for review and ``benchmarks/``).

    Attributes
    ----------
    name, description:
        Registry name and a one-line description.
    lower, upper:
        Bounds, float arrays of shape ``(d,)``.
    optimum_cost, optimum_x:
        The known optimum, where there is one (``None`` otherwise).
    """

    name: str = "problem"
    description: str = ""

    def __init__(
        self,
        lower,
        upper,
        *,
        name: str | None = None,
        description: str | None = None,
        optimum_cost: float | None = None,
        optimum_x=None,
    ):
        lower, upper = box_bounds(lower, upper)
        self.lower = lower.copy()
        self.upper = upper.copy()
        self.lower.flags.writeable = False
        self.upper.flags.writeable = False
        if name is not None:
            self.name = name
        if description is not None:
            self.description = description
        self.params: dict[str, Any] = {}
        self.optimum_cost = None if optimum_cost is None else float(optimum_cost)
        self.optimum_x = None if optimum_x is None else np.asarray(optimum_x, dtype=float)

    @property
    def dimension(self) -> int:
        """Number of decision variables ``d``."""
        return self.lower.shape[0]

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Costs of the rows of ``X`` (shape ``(n, d)``), a float array of shape ``(n,)``."""
        raise NotImplementedError

    def decode(self, x: np.ndarray) -> Any:
        """The domain object a decision vector stands for (a path, a design...). Default: ``x``."""
        return np.asarray(x, dtype=float)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} d={self.dimension}>"


class FunctionProblem(Problem):
    """A :class:`Problem` made from a batch function ``f(X (n, d)) -> (n,)``.

    >>> import numpy as np
    >>> p = FunctionProblem(lambda X: (X**2).sum(axis=1), lower=[-5] * 3, upper=[5] * 3)
    >>> p.evaluate(np.zeros((2, 3))).tolist()
    [0.0, 0.0]
    """

    def __init__(self, function: Callable[[np.ndarray], np.ndarray], lower, upper, **kwargs):
        super().__init__(lower, upper, **kwargs)
        self.function = function

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        return np.asarray(self.function(X), dtype=float)
