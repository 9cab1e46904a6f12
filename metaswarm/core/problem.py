"""The :class:`Problem` interface: a batch-evaluated minimisation problem over a box.

One module because the interface, the problem of a user's function and the references to
problems in run and experiment files share one validation of bounds, start points and names.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.errors import ConfigError, shorten
from metaswarm.constraints.functions import call_user_function, constraint_functions
from metaswarm.constraints.model import Evaluation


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
    n_ieq, n_eq:
        Numbers of inequality constraints ``g(x) ≤ 0`` and equality constraints ``h(x) = 0``
        (spec C1; 0 by default). A problem that declares some returns an
        :class:`~metaswarm.constraints.Evaluation` from :meth:`evaluate`.
    """

    name: str = "problem"
    description: str = ""
    n_ieq: int = 0
    n_eq: int = 0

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
    """A :class:`Problem` made from your function.

    ``vectorized=True`` (the default here): ``function(X)`` takes a batch ``X`` of shape
    ``(n, d)`` and returns the ``n`` costs. ``vectorized=False``: ``function(x)`` takes one
    point of shape ``(d,)`` and returns one number; the problem calls it row by row (a Python
    loop: write the function for batches where speed matters). A function that returns the
    wrong shape for its mode gets a :class:`~metaswarm.base.errors.ConfigError` saying which mode fits.

    >>> import numpy as np
    >>> p = FunctionProblem(lambda X: (X**2).sum(axis=1), lower=[-5] * 3, upper=[5] * 3)
    >>> p.evaluate(np.zeros((2, 3))).tolist()
    [0.0, 0.0]
    >>> q = FunctionProblem(lambda x: float(x @ x), lower=[-5] * 3, upper=[5] * 3, vectorized=False)
    >>> q.evaluate(np.ones((2, 3))).tolist()
    [3.0, 3.0]

    ``constraints``: scipy's form (``{'type': 'ineq', 'fun': f}`` meaning ``f(x) ≥ 0``,
    ``{'type': 'eq', ...}``, ``NonlinearConstraint(fun, lb, ub)``, or a list of them; see
    :mod:`metaswarm.constraints.functions`), called in the same ``vectorized`` mode as the
    function. The problem then declares ``n_ieq``/``n_eq`` (C1) and ``evaluate`` returns an
    :class:`~metaswarm.constraints.Evaluation`:

    >>> c = FunctionProblem(lambda X: X.sum(axis=1), [-1, -1], [1, 1],
    ...                     constraints={"type": "ineq", "fun": lambda X: X[:, 0] - 0.5})
    >>> c.n_ieq, c.evaluate(np.array([[0.0, 0.0]])).ineq.tolist()
    (1, [[0.5]])
    """

    def __init__(self, function: Callable[[np.ndarray], Any], lower, upper, *, vectorized: bool = True,
                 constraints: Any = None, args: tuple = (), **kwargs):
        if not callable(function):
            raise ConfigError(f"the function to minimise must be callable, got {type(function).__name__}")
        if "name" not in kwargs:  # the function's own name; a lambda is "function"
            name = getattr(function, "__name__", "function")
            kwargs["name"] = "function" if name == "<lambda>" else name
        super().__init__(lower, upper, **kwargs)
        self.function = function
        self.vectorized = flag("vectorized", vectorized)
        self.args = tuple(args) if isinstance(args, (tuple, list)) else (args,)
        self.constraint_functions = constraint_functions(constraints)
        if self.constraint_functions:  # one call at the centre of the box tells how many values each gives
            centre = ((self.lower + self.upper) / 2)[None, :]
            counts = [tuple(part.shape[1] for part in f.columns(f.raw(centre, self.vectorized)))
                      for f in self.constraint_functions]
            self.n_ieq = sum(c[0] for c in counts)
            self.n_eq = sum(c[1] for c in counts)

    def evaluate(self, X: np.ndarray) -> np.ndarray | Evaluation:
        costs = self._costs(X)
        if not self.constraint_functions:
            return costs
        parts = [f.columns(f.raw(X, self.vectorized)) for f in self.constraint_functions]
        G = np.concatenate([g for g, _ in parts], axis=1)
        H = np.concatenate([h for _, h in parts], axis=1)
        if G.shape[1] != self.n_ieq or H.shape[1] != self.n_eq:
            raise ConfigError(f"the constraint functions of {self.name} gave {G.shape[1]} inequality and "
                              f"{H.shape[1]} equality values, but {self.n_ieq} and {self.n_eq} at the centre of the box")
        return Evaluation(costs, G if self.n_ieq else None, H if self.n_eq else None)

    def _costs(self, X: np.ndarray) -> np.ndarray:
        n = X.shape[0]
        if self.vectorized:
            where = f"{self.name}(X) with a batch X of shape {X.shape} (vectorized=True)"
            out = call_user_function(self.function, X, self.args, where, X,
                                     hint="for a function of one point x (d,) -> float, pass vectorized=False")
            if out.shape == (n,):
                return out
            if out.size == n and out.ndim == 2:  # (n, 1), as pymoo returns
                return out.reshape(n)
            if out.ndim == 0:
                raise ConfigError(f"{self.name}(X) returned one number for a batch X of shape {X.shape}: a function "
                                  f"of one point x (d,) -> float needs vectorized=False")
            raise ConfigError(f"{self.name}(X) returned an array of shape {out.shape} for a batch X of shape "
                              f"{X.shape}: expected one cost per row, shape ({n},)")
        costs = np.empty(n)
        for i in range(n):
            where = f"{self.name}(x) for row {i} (vectorized=False)"
            value = call_user_function(self.function, X[i], self.args, where, X[i : i + 1],
                                       hint="for a function of a batch X (n, d) -> (n,), pass vectorized=True")
            if value.size != 1:
                raise ConfigError(f"{self.name}(x) returned an array of shape {value.shape} for one point x of shape "
                                  f"{X[i].shape}: expected one number; a function of a batch X (n, d) -> (n,) "
                                  f"needs vectorized=True")
            costs[i] = value.reshape(())
        return costs


def flag(name: str, value: Any) -> bool:
    """``value`` if it is a bool (``numpy.bool_`` too), else a :class:`ConfigError`: a flag such as
    ``vectorized="yes"`` is refused rather than read as true."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ConfigError(f"{name} = {shorten(repr(value), 60)} is invalid: must be True or False")


def function_bounds(bounds, x0=None) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` from scipy-style bounds: a sequence of ``(low, high)`` pairs, one per
    dimension, or an object with ``.lb`` and ``.ub`` (``scipy.optimize.Bounds``; one value of
    ``lb`` and of ``ub`` take their dimension from ``x0``, and without ``x0`` are refused: scipy
    stores ``Bounds(-5, 5)`` and ``Bounds([-5], [5])`` alike, so the dimension is open). A :class:`ConfigError` names what is wrong."""
    if hasattr(bounds, "lb") and hasattr(bounds, "ub"):
        try:
            lower = np.atleast_1d(np.asarray(bounds.lb, dtype=float))
            upper = np.atleast_1d(np.asarray(bounds.ub, dtype=float))
        except (TypeError, ValueError):
            raise ConfigError("bounds: .lb and .ub must be numbers or arrays of numbers") from None
        scalars = np.ndim(bounds.lb) == 0 and np.ndim(bounds.ub) == 0
        # scipy's Bounds(-5, 5) holds lb = array([-5]), as Bounds([-5], [5]) does: one value says no dimension
        scipy_single = type(bounds).__module__.startswith("scipy.") and lower.size == 1 and upper.size == 1
        if scalars or (scipy_single and x0 is None) or (lower.size == 1 and upper.size == 1 and x0 is not None):
            if x0 is None:
                raise ConfigError("bounds: one value for lb and one for ub leave the dimension open; give x0, or "
                                  "one value per dimension (Bounds([-5] * d, [5] * d)); a 1-D problem: [(-5, 5)]")
            try:
                d = np.atleast_2d(np.asarray(x0, dtype=float)).shape[1]
            except (TypeError, ValueError):
                raise ConfigError("x0: expected a point (d,) or points (k, d) of numbers") from None
            lower, upper = np.full(d, lower[0]), np.full(d, upper[0])
        try:
            lower, upper = np.broadcast_arrays(lower, upper)
        except ValueError:
            raise ConfigError(f"bounds: lb has {lower.size} values but ub has {upper.size}") from None
    else:
        try:
            pairs = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError("bounds: expected a sequence of (low, high) pairs, one per dimension, or an object "
                              "with .lb and .ub (scipy.optimize.Bounds)") from None
        if pairs.ndim != 2 or pairs.shape[1] != 2 or pairs.shape[0] == 0:
            raise ConfigError(f"bounds: expected a sequence of (low, high) pairs, one per dimension, or an object "
                              f"with .lb and .ub (scipy.optimize.Bounds); got an array of shape {pairs.shape}")
        lower, upper = pairs[:, 0], pairs[:, 1]
    if lower.ndim != 1:
        raise ConfigError(f"bounds: lb and ub must be one-dimensional, got shape {lower.shape}")
    infinite = ~(np.isfinite(lower) & np.isfinite(upper))
    if infinite.any():
        i = int(infinite.argmax())
        raise ConfigError(f"bounds: dimension {i} is ({lower[i]}, {upper[i]}); swarm methods need a finite box")
    empty = ~(lower < upper)
    if empty.any():
        i = int(empty.argmax())
        raise ConfigError(f"bounds: dimension {i} has low {lower[i]} >= high {upper[i]}")
    return lower.copy(), upper.copy()


def start_points(x0, lower, upper) -> np.ndarray:
    """``x0`` as a ``(k, d)`` array of points inside the box, or a :class:`ConfigError`."""
    try:
        points = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("x0: expected a point (d,) or points (k, d) of numbers") from None
    d = np.asarray(lower).shape[0]
    if points.ndim == 1:
        points = points[None, :]
    if points.ndim != 2 or points.shape[1] != d or points.shape[0] == 0:
        raise ConfigError(f"x0: expected a point of shape ({d},) or points of shape (k, {d}); got shape "
                          f"{np.asarray(x0).shape}")
    outside = ~(np.isfinite(points) & (points >= lower) & (points <= upper))
    if outside.any():
        row, col = np.argwhere(outside)[0]
        raise ConfigError(f"x0: point {row} has x[{col}] = {points[row, col]}, outside the bounds "
                          f"[{lower[col]}, {upper[col]}]")
    return points


#: environment variable naming modules that run and experiment files may reference (comma-separated)
ALLOW_MODULES_VARIABLE = "METASWARM_ALLOW_MODULES"
_DOTTED_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")


def _module_names(names: Iterable[str], where: str) -> frozenset[str]:
    out = set()
    for name in names:
        name = name.strip() if isinstance(name, str) else name
        if not isinstance(name, str) or not _DOTTED_NAME.fullmatch(name):
            raise ConfigError(f"{where}: {shorten(repr(name), 60)} is not a module name (e.g. mymodel or pkg.models)")
        out.add(name)
    return frozenset(out)


def allowed_modules(extra: Iterable[str] = ()) -> frozenset[str]:
    """The modules the user allowed run and experiment files to reference: ``extra`` (the
    commands' ``--allow-module NAME``) and those named in ``METASWARM_ALLOW_MODULES``
    (comma-separated); a name that is not a module name is refused, naming where it came from."""
    raw = os.environ.get(ALLOW_MODULES_VARIABLE, "")
    names = [n for n in raw.split(",") if n.strip()]
    return _module_names(extra, "--allow-module") | _module_names(names, f"environment variable {ALLOW_MODULES_VARIABLE}")


def _is_allowed(module: str, allowed: frozenset[str]) -> bool:
    return any(module == name or module.startswith(name + ".") for name in allowed)


def _beside(top: str, base_dir: Path) -> Path | None:
    """The file of top-level module ``top`` in ``base_dir`` (``top.py`` or ``top/__init__.py``), if any."""
    for candidate in (base_dir / f"{top}.py", base_dir / top / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def check_reference(reference: str, *, allowed: Iterable[str] = (), base_dir: str | Path | None = None) -> None:
    """Refuse a ``module:attribute`` reference of a run or experiment file unless the user allowed
    its module: one beside the file (in ``base_dir``, found there first) or one in ``allowed``
    (see :func:`allowed_modules`). Nothing is imported: this is the check made while the file is
    read, so that no code named by data runs before the user allowed it (see docs/experiments.md,
    "What a file can do"). A module beside the file has its folder added to the module search
    path, so that the runs (in this process and in workers) import it from there."""
    import importlib.util
    import sys

    module_name, _, attribute = reference.partition(":")
    where = f"problem '{shorten(reference, 80)}'"
    if not _DOTTED_NAME.fullmatch(module_name) or not _DOTTED_NAME.fullmatch(attribute):
        raise ConfigError(f"{where}: a reference is written 'module:function' (names of letters, digits and _)")
    if any(part.startswith("_") for part in attribute.split(".")):
        raise ConfigError(f"{where}: names starting with '_' cannot be referenced")
    allowed = frozenset(allowed)
    if _is_allowed(module_name, allowed):
        return
    top = module_name.split(".")[0]
    hint = (f"a run or experiment file may name a function only from a module in its own folder, or from one you "
            f"allow: --allow-module {top} (or {ALLOW_MODULES_VARIABLE}={top})")
    if base_dir is None:
        raise ConfigError(f"{where}: module '{module_name}' is not allowed; {hint}")
    base_dir = Path(base_dir).resolve()
    file = _beside(top, base_dir)
    if top in sys.stdlib_module_names or file is None:
        kind = "a standard-library module" if top in sys.stdlib_module_names else f"not in {shorten(base_dir)}"
        raise ConfigError(f"{where}: module '{module_name}' is {kind} and not allowed; {hint}")
    if str(base_dir) not in sys.path:
        sys.path.append(str(base_dir))
    try:
        found = importlib.util.find_spec(top)
    except (ImportError, ValueError):
        found = None
    origin = Path(found.origin).resolve() if found is not None and found.origin else None
    if origin != file.resolve():
        raise ConfigError(f"{where}: the module '{top}' beside the file is shadowed by another module of that name "
                          f"({shorten(origin) if origin else 'not importable'}); rename it")


def problem_from_reference(reference: str, params: dict[str, Any], *, allowed: Iterable[str] | None = None,
                           base_dir: str | Path | None = None) -> Problem:
    """The problem a ``"module:attribute"`` reference names, for run and experiment files.

    The attribute is a :class:`Problem`, a callable returning one (called with ``params``), or a
    plain cost function, which needs ``bounds`` (``[[low, high], ...]``) in ``params`` and may
    take ``vectorized`` (default ``false``: one point at a time) and ``name``. The module is
    imported like any other, with the current directory searched too: this function trusts the
    reference (a name written in code or typed on a command line); a file's references pass
    :func:`check_reference` while the file is read, before this is ever called (or here, given
    ``allowed``, the modules :func:`allowed_modules` returns, and ``base_dir``, the file's folder).
    """
    import importlib
    import sys

    if allowed is not None:  # a reference read from a file: the user's allowance first
        check_reference(reference, allowed=allowed, base_dir=base_dir)
    module_name, _, attribute = reference.partition(":")
    where = f"problem '{reference}'"
    if not module_name or not attribute:
        raise ConfigError(f"{where}: a reference is written 'module:function'")
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.append(os.getcwd())
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ConfigError(f"{where}: cannot import module '{module_name}' ({exc})") from None
    obj = module
    for part in attribute.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ConfigError(f"{where}: module '{module_name}' has no attribute '{attribute}'") from None
    params = dict(params)
    if isinstance(obj, Problem):
        if params:
            raise ConfigError(f"{where} is a Problem object and takes no parameters, got {', '.join(params)}")
        return obj
    if not callable(obj):
        raise ConfigError(f"{where}: is a {type(obj).__name__}, not a problem or a function")
    if isinstance(obj, type) and issubclass(obj, Problem) or "bounds" not in params:
        try:
            built = obj(**params)
        except TypeError as exc:
            raise ConfigError(f"{where}: {exc}; a plain cost function needs 'bounds' = [[low, high], ...]") from None
        if not isinstance(built, Problem):
            raise ConfigError(f"{where}: a plain cost function needs the parameter 'bounds' = [[low, high], ...]")
        return built
    lower, upper = function_bounds(params.pop("bounds"))
    vectorized = params.pop("vectorized", False)
    name = params.pop("name", reference)
    if not isinstance(vectorized, bool):
        raise ConfigError(f"{where}: vectorized = {vectorized!r} is invalid: must be true or false")
    if params:
        raise ConfigError(f"{where}: unknown parameter(s) {', '.join(sorted(params))}; a cost function takes "
                          f"bounds, vectorized and name")
    return FunctionProblem(obj, lower, upper, vectorized=vectorized, name=str(name))
