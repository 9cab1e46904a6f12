"""The bbob suite of COCO (``cocoex``) as metaswarm problems.

A :class:`BbobProblem` is one bbob function (1–24), instance and dimension, evaluated by
``cocoex`` itself: metaswarm hands it whole populations, ``cocoex`` (whose interface takes one
point per call) evaluates them row by row in its C code. The region of interest ``[-5, 5]^d``
is the box; the problem's ``optimum_cost`` is the instance's ``f_opt`` and ``optimum_x`` its
``x_opt``, both read from ``cocoex``.
"""

from __future__ import annotations

import os
import tempfile
import threading
from typing import Literal

import numpy as np
from pydantic import Field

from metaswarm.base.params import Params
from metaswarm import ConfigError, Problem

#: The dimensions ``cocoex`` provides for bbob.
BBOB_DIMENSIONS = (2, 3, 5, 10, 20, 40)

#: The five function groups of bbob (Hansen et al. 2009, "Real-parameter black-box
#: optimization benchmarking 2009: noiseless functions definitions").
FUNCTION_GROUPS: dict[str, tuple[int, ...]] = {
    "separable": (1, 2, 3, 4, 5),
    "moderate": (6, 7, 8, 9),
    "ill-conditioned": (10, 11, 12, 13, 14),
    "multimodal": (15, 16, 17, 18, 19),
    "weakly structured": (20, 21, 22, 23, 24),
}

FUNCTION_NAMES = {
    1: "sphere", 2: "ellipsoid separable", 3: "Rastrigin separable", 4: "skew Rastrigin-Bueche",
    5: "linear slope", 6: "attractive sector", 7: "step ellipsoid", 8: "Rosenbrock original",
    9: "Rosenbrock rotated", 10: "ellipsoid", 11: "discus", 12: "bent cigar", 13: "sharp ridge",
    14: "sum of different powers", 15: "Rastrigin", 16: "Weierstrass", 17: "Schaffer F7 condition 10",
    18: "Schaffer F7 condition 1000", 19: "Griewank-Rosenbrock F8F2", 20: "Schwefel x*sin(x)",
    21: "Gallagher 101 peaks", 22: "Gallagher 21 peaks", 23: "Katsuura", 24: "Lunacek bi-Rastrigin",
}


def function_group(function: int) -> str:
    """The group of a bbob function index (1–24)."""
    for group, members in FUNCTION_GROUPS.items():
        if function in members:
            return group
    raise ConfigError(f"bbob function {function!r} does not exist: bbob has functions 1-24")


class BbobParams(Params):
    """Parameters of the ``bbob`` problem."""

    function: int = Field(1, ge=1, le=24, description="bbob function index, 1-24")
    instance: int = Field(1, ge=1, le=10_000, description="instance (a random rotation, shift and f_opt)")
    dim: Literal[2, 3, 5, 10, 20, 40] = Field(10, description="dimension d (the dimensions cocoex provides)")


_CWD_LOCK = threading.Lock()


def coco_problem(function: int, instance: int, dim: int):
    """A fresh, unobserved ``cocoex`` problem and its suite (which must outlive it)."""
    try:
        import cocoex
    except ImportError:
        raise ConfigError("problem 'bbob' needs COCO's cocoex: pip install 'metaswarm[coco]'") from None
    suite = cocoex.Suite("bbob", f"instances: {instance}", f"dimensions: {dim} function_indices: {function}")
    return suite, suite.get_problem(0)


def optimum(function: int, instance: int, dim: int) -> tuple[np.ndarray, float]:
    """``(x_opt, f_opt)`` of an instance, from ``cocoex`` (on a separate, unobserved problem)."""
    return best_parameter(*coco_problem(function, instance, dim))


def best_parameter(suite, problem) -> tuple[np.ndarray, float]:
    """``(x_opt, f_opt)`` of a ``cocoex`` problem of ``suite``, which are freed afterwards.

    ``cocoex`` exposes ``x_opt`` only as a file written into the working directory, so it is
    written into a temporary one (under a lock: the working directory is the process's)."""
    with _CWD_LOCK, tempfile.TemporaryDirectory(prefix="metaswarm-coco-") as tmp:
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            problem._best_parameter("print")
            x_opt = np.loadtxt(os.path.join(tmp, "._bbob_problem_best_parameter.txt"), ndmin=1)
        finally:
            os.chdir(cwd)
    f_opt = float(problem(x_opt))
    problem.free()
    del suite
    return x_opt, f_opt


class BbobProblem(Problem):
    """bbob function ``f`` instance ``i`` in dimension ``d`` (``bbob_fFFF_iII_dDD``).

    ``evaluate`` sends every row to the ``cocoex`` problem in :attr:`coco`, so an observer
    attached to it (:meth:`observe`) sees every evaluation and ``coco.evaluations`` counts
    them. Pickled, the problem is rebuilt from its parameters (without an observer).
    """

    def __init__(self, params: BbobParams):
        self._init(params)

    def _init(self, params: BbobParams) -> None:
        f, i, d = params.function, params.instance, params.dim
        x_opt, f_opt = optimum(f, i, d)
        super().__init__(
            np.full(d, -5.0), np.full(d, 5.0), name="bbob",
            description=f"bbob f{f} ({FUNCTION_NAMES[f]}) instance {i}, d = {d}",
            optimum_cost=f_opt, optimum_x=x_opt,
        )
        self.bbob_params = params
        self.params = params.model_dump()
        self._suite, self.coco = coco_problem(f, i, d)
        self.group = function_group(f)

    @property
    def coco_id(self) -> str:
        """COCO's id, e.g. ``bbob_f008_i03_d05``."""
        return self.coco.id

    def observe(self, observer) -> None:
        """Attach a ``cocoex.Observer``: it logs every later evaluation in COCO's data format."""
        self.coco.observe_with(observer)

    def free(self) -> None:
        """Close the ``cocoex`` problem, which makes an attached observer write its last lines."""
        self.coco.free()

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        f = self.coco
        return np.fromiter((f(x) for x in np.asarray(X, dtype=float)), dtype=float, count=len(X))

    def __getstate__(self):
        return {"bbob_params": self.bbob_params}

    def __setstate__(self, state):
        self._init(state["bbob_params"])
