"""Resource limits: how much one command may ask for before it allocates or plans anything.

Bad input must not take the machine down or hang a command, so every file size, memory
estimate and number of runs is checked against a documented limit first; a value over it is
refused with a :class:`~metaswarm.base.errors.LimitError` that gives the estimate, the limit and the
environment variable that changes it:

=============================  ===========================================  ==========================
variable                       what it limits                               default
=============================  ===========================================  ==========================
``METASWARM_MAX_INPUT_MB``     size of a file a command reads (run file,    64
                               experiment spec, scenario, path, record)
``METASWARM_MAX_MEMORY_MB``    estimated memory of one run (swarm state),   half the physical memory
                               one problem (e.g. a terrain grid) or the     (4096 where unknown)
                               worker processes a command starts
``METASWARM_MAX_RUNS``         runs one experiment plans                    1,000,000
=============================  ===========================================  ==========================

Nesting of input files is limited to :data:`MAX_DEPTH` levels (no configuration needs more).

:func:`check_environment` validates every environment variable the project reads (these three,
``METASWARM_PROGRESS_SECONDS``, ``METASWARM_ALLOW_MODULES``, ``METASWARM_DISABLE_PLUGINS``) and
names a ``METASWARM_*`` variable it does not know, so that a typo is never ignored silently.
"""

from __future__ import annotations

import math
import os
import re

from metaswarm.base.errors import ConfigError, LimitError

#: Deepest nesting of tables/lists accepted in an input file.
MAX_DEPTH = 64
#: Largest magnitude of a coordinate, length, height or velocity an input may give (a scenario,
#: a flight truth, a path): sums, products and squares of such numbers stay finite far beyond it.
MAX_MAGNITUDE = 1e100

_MB = 1024 * 1024


def _physical_memory_mb() -> int:
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // _MB)
    except (ValueError, OSError, AttributeError):
        return 8192


DEFAULTS = {
    "METASWARM_MAX_INPUT_MB": lambda: 64,
    "METASWARM_MAX_MEMORY_MB": lambda: max(256, _physical_memory_mb() // 2),
    "METASWARM_MAX_RUNS": lambda: 1_000_000,
}


def limit(variable: str) -> int:
    """The current value of a limit: the environment variable if set, else its default."""
    raw = os.environ.get(variable, "").strip()
    if not raw:
        return DEFAULTS[variable]()
    try:
        value = int(raw)
    except ValueError:
        raise ConfigError(f"environment variable {variable}={raw[:40]!r} is invalid: must be a whole number") from None
    if value < 1:
        raise ConfigError(f"environment variable {variable}={value} is invalid: must be >= 1")
    return value


def max_input_bytes() -> int:
    return limit("METASWARM_MAX_INPUT_MB") * _MB


def format_bytes(n: float) -> str:
    for unit, size in (("TB", 1024**4), ("GB", 1024**3), ("MB", _MB), ("kB", 1024)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} bytes"


def check_memory(nbytes: float, what: str) -> None:
    """Refuse ``what`` if its estimated memory ``nbytes`` is over ``METASWARM_MAX_MEMORY_MB``."""
    cap = limit("METASWARM_MAX_MEMORY_MB")
    if nbytes > cap * _MB:
        raise LimitError(
            f"{what} needs about {format_bytes(nbytes)} of memory, over the limit of {format_bytes(cap * _MB)}; "
            f"reduce it, or set METASWARM_MAX_MEMORY_MB to allow more"
        )


#: Float arrays of shape (population, dimension) a run holds at once, counted generously:
#: positions, velocities, personal bests, trial and scratch arrays of the operators, the
#: problem's temporaries for one batch.
RUN_ARRAYS = 12


def run_memory(population_size: int, dimension: int) -> float:
    """Estimated bytes of one run's swarm state: ``RUN_ARRAYS`` float64 arrays of ``(n, d)``."""
    return float(RUN_ARRAYS) * 8.0 * float(population_size) * float(dimension)


def population_size_of(optimizer) -> int | None:
    """The largest ``population_size`` hyperparameter of the optimizer's operators (init and phases)."""
    pipelines = [optimizer.init] + [phase.pipeline for phase in optimizer.schedule.phases]
    sizes = [getattr(getattr(step, "params", None), "population_size", None) for p in pipelines for step in p.steps]
    sizes = [n for n in sizes if isinstance(n, int) and not isinstance(n, bool)]
    return max(sizes, default=None)


def check_run_memory(optimizer, problem) -> None:
    """Refuse a run whose swarm would not fit (checked before the first array is made)."""
    n = population_size_of(optimizer)
    if n is None:
        return
    check_memory(run_memory(n, problem.dimension),
                 f"a run of {getattr(optimizer, 'name', 'the algorithm')} with population_size = {n:,} on "
                 f"{getattr(problem, 'name', 'the problem')} (dimension {problem.dimension:,})")


def check_runs(total: int, what: str = "the experiment") -> None:
    """Refuse planning more than ``METASWARM_MAX_RUNS`` runs (before any task is made)."""
    cap = limit("METASWARM_MAX_RUNS")
    if total > cap:
        raise LimitError(f"{what} plans {total:,} runs, over the limit of {cap:,}; lower runs, or set "
                         f"METASWARM_MAX_RUNS to allow more")


#: every environment variable the project reads (tests and benchmarks read a few of their own)
KNOWN_VARIABLES = frozenset(DEFAULTS) | {
    "METASWARM_PROGRESS_SECONDS", "METASWARM_ALLOW_MODULES", "METASWARM_DISABLE_PLUGINS",
    "METASWARM_REGENERATE_GOLDEN", "METASWARM_MEALPY_PYTHON",
}
_MODULE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")
_PLUGIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def check_environment(environ=None) -> None:
    """Refuse, with a :class:`ConfigError` naming the variable, a ``METASWARM_*`` environment
    variable whose value is invalid or whose name the project does not know (commands call this
    first, before any work)."""
    environ = os.environ if environ is None else environ
    for name in sorted(k for k in environ if k.startswith("METASWARM_")):
        raw = environ[name]
        if name in DEFAULTS:
            if raw.strip():
                try:
                    value = int(raw.strip())
                except ValueError:
                    raise ConfigError(f"environment variable {name}={raw[:40]!r} is invalid: must be a whole number") from None
                if value < 1:
                    raise ConfigError(f"environment variable {name}={value} is invalid: must be >= 1")
        elif name == "METASWARM_PROGRESS_SECONDS":
            try:
                seconds = float(raw) if raw.strip() else 5.0
            except ValueError:
                seconds = math.nan
            if not (math.isfinite(seconds) and seconds >= 0):
                raise ConfigError(f"environment variable {name}={raw[:40]!r} is invalid: must be a number of seconds >= 0")
        elif name in ("METASWARM_ALLOW_MODULES", "METASWARM_DISABLE_PLUGINS"):
            pattern = _MODULE_NAME if name == "METASWARM_ALLOW_MODULES" else _PLUGIN_NAME
            for part in (p.strip() for p in raw.split(",")):
                if part and not pattern.fullmatch(part):
                    raise ConfigError(f"environment variable {name}: {part[:40]!r} is not a "
                                      f"{'module' if pattern is _MODULE_NAME else 'plugin'} name (comma-separated names)")
        elif name not in KNOWN_VARIABLES:
            import difflib

            close = difflib.get_close_matches(name, sorted(KNOWN_VARIABLES), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise ConfigError(f"environment variable {name} is not one metaswarm reads{hint}; known: "
                              f"{', '.join(sorted(KNOWN_VARIABLES - {'METASWARM_REGENERATE_GOLDEN', 'METASWARM_MEALPY_PYTHON'}))}")
