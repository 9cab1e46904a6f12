"""Progress of long work on stderr, for any command or library caller.

:class:`ProgressReport` shows ``done/total`` as a tqdm bar when the stream is a terminal and,
when it is not (CI logs, ``| tee``), one plain line every few seconds with the rate and the
time left::

    pppio on ucav-case1: 5400/30000 FE (18%), 1630 FE/s, ETA 15 s, best 41.27

Use it as a context manager and call :meth:`ProgressReport.update` as work completes::

    with ProgressReport(total=len(tasks), unit="runs", description="report") as progress:
        for task in tasks:
            ...
            progress.update(progress.done + 1)

``mode`` is ``"auto"`` (bar on a terminal, lines otherwise), ``"bar"``, ``"lines"`` or
``"off"`` (``--quiet``). The interval between two lines is 5 s, or the environment variable
``METASWARM_PROGRESS_SECONDS``. The module imports nothing heavy; tqdm is loaded only for a bar.

An ETA is shown only once a rate is known. With ``rate_from_first_update=True`` (the runs of
``metaswarm run``, :func:`run_progress`) the rate is measured from the first update on, not from
the start: the time before the first iteration ends (imports, just-in-time compilation, the
evaluation of the initial population) says nothing of the pace of the rest, so until a second
update has come a line shows no rate and ``ETA pending``. Otherwise (the runs of an experiment,
each a whole run) the rate counts from the start and is known from the first unit done.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from typing import TextIO

MODES = ("auto", "bar", "lines", "off")


def format_seconds(seconds: float) -> str:
    """``"42 s"``, ``"3 min 05 s"``, ``"1 h 02 min"``."""
    seconds = max(0.0, float(seconds))
    if seconds < 60:
        return f"{seconds:.0f} s"
    minutes, s = divmod(int(round(seconds)), 60)
    if minutes < 60:
        return f"{minutes} min {s:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


def default_interval() -> float:
    """Seconds between two progress lines: ``METASWARM_PROGRESS_SECONDS``, else 5."""
    text = os.environ.get("METASWARM_PROGRESS_SECONDS", "")
    try:
        value = float(text)
    except ValueError:
        return 5.0
    return value if value >= 0 else 5.0


class ProgressReport:
    """``done`` out of ``total`` units of work (``total=None``: unknown), reported on ``stream``.

    Parameters
    ----------
    total, unit, description:
        What is counted: ``ProgressReport(30000, "FE", "pppio on sphere")``.
    mode:
        ``"auto"``, ``"bar"``, ``"lines"`` or ``"off"`` (see the module docstring).
    interval:
        Seconds between two plain lines (default: ``METASWARM_PROGRESS_SECONDS`` or 5).
    stream:
        Default ``sys.stderr``.
    clock:
        A monotonic clock in seconds (tests pass their own).
    rate_from_first_update:
        Measure the rate (and the ETA) from the first update rather than from the start (see the
        module docstring).
    """

    def __init__(
        self,
        total: int | None,
        unit: str,
        description: str,
        *,
        mode: str = "auto",
        interval: float | None = None,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
        rate_from_first_update: bool = False,
    ):
        if mode not in MODES:
            raise ValueError(f"mode = {mode!r} is invalid: must be one of {', '.join(MODES)}")
        self.stream = stream if stream is not None else sys.stderr
        if mode == "auto":
            isatty = getattr(self.stream, "isatty", None)
            mode = "bar" if callable(isatty) and isatty() else "lines"
        self.mode = mode
        self.total, self.unit, self.description = total, unit, description
        self.interval = default_interval() if interval is None else float(interval)
        self.clock = clock
        self.done = 0
        self.note = ""
        self.lines = 0
        self._written = None
        self._start = clock()
        self._last_line = self._start
        # (time, done) where the rate starts: the start, or the first update
        self._first: tuple[float, int] | None = None if rate_from_first_update else (self._start, 0)
        self._bar = None
        if mode == "bar":
            from tqdm.auto import tqdm

            self._bar = tqdm(total=total, unit=unit, desc=description, leave=False, file=self.stream)

    def update(self, done: int, note: str = "") -> None:
        """Set the amount of work done so far (not an increment) and an optional short note."""
        if self.total is not None:
            done = min(done, self.total)
        if self._first is None:
            self._first = (self.clock(), done)
        self.done, self.note = done, note
        if self._bar is not None:
            self._bar.update(done - self._bar.n)
            if note:
                self._bar.set_postfix_str(note, refresh=False)
        elif self.mode == "lines":
            now = self.clock()
            if now - self._last_line >= self.interval:
                self._last_line = now
                self._write(now)

    def rate(self, now: float | None = None) -> float | None:
        """Units per second (since the start, or the first update), or ``None`` while it is not known
        (the first update has not come, or no time has elapsed since it)."""
        now = self.clock() if now is None else now
        if self._first is None:
            return None
        since, done_then = self._first
        if now <= since or (self.done <= done_then and done_then > 0):
            return None
        return (self.done - done_then) / (now - since)

    def line(self, now: float | None = None) -> str:
        """The plain progress line as of ``now``."""
        now = self.clock() if now is None else now
        elapsed = max(now - self._start, 1e-9)
        rate = self.rate(now)
        parts = [f"{self.description}: {self.done}"]
        if self.total:
            parts[0] += f"/{self.total} {self.unit} ({100.0 * self.done / self.total:.0f}%)"
        else:
            parts[0] += f" {self.unit}"
        if rate is not None:
            parts.append(f"{rate:.3g} {self.unit}/s")
        if self.total and self.done >= self.total:
            parts.append(f"done in {format_seconds(elapsed)}")
        elif self.total and rate:
            parts.append(f"ETA {format_seconds((self.total - self.done) / rate)}")
        elif self.total and rate is None:
            parts.append("ETA pending")
        if self.note:
            parts.append(self.note)
        return ", ".join(parts)

    def _write(self, now: float) -> None:
        print(self.line(now), file=self.stream, flush=True)
        self.lines += 1
        self._written = self.done

    def close(self) -> None:
        """End the report; in line mode a last line closes a report that printed any."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self.mode == "lines" and self.lines and self._written != self.done:
            self._write(self.clock())
        self.mode = "off"

    def __enter__(self) -> "ProgressReport":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ------------------------------------------------------------------------------ run callbacks
def progress_callback(total: int | None, unit: str, description: str, mode: str = "auto"):
    """A progress report on stderr (a bar on a terminal, a line every few seconds when piped,
    nothing with ``mode="off"``) and the per-iteration callback that feeds it; its rate and ETA
    count from the first iteration's end (``rate_from_first_update``)."""
    report = ProgressReport(total, unit, description, mode=mode, rate_from_first_update=True)

    def callback(state, ctx):
        report.update(state.evaluations if unit == "FE" else state.iteration, f"best {state.best_cost:.6g}")

    return report, callback


def iteration_log(stream=None):
    """``run --verbose``: one line per iteration on stderr (iteration, FEs, best cost, population)."""
    stream = stream if stream is not None else sys.stderr

    def callback(state, ctx):
        # one write of the whole line: a Ctrl-C between a line and its newline would leave the
        # interruption's message at the end of the line
        stream.write(f"iteration {state.iteration:>5}  evaluations {state.evaluations:>8}  best {state.best_cost:.10g}  "
                     f"population {state.X.shape[0]}\n")
        stream.flush()

    return callback


def run_progress(optimizer, problem, termination, mode: str = "auto"):
    """:func:`progress_callback` for one run: counted in FEs when the budget is FEs only, else in
    iterations (the termination's, or the optimizer's planned length)."""
    from metaswarm.core.termination import limits

    max_it, max_fe = limits(termination) if termination is not None else (optimizer.planned_iterations, None)
    unit, total = ("FE", max_fe) if max_fe is not None and max_it is None else ("it", max_it)
    return progress_callback(total, unit, f"{optimizer.name} on {getattr(problem, 'name', 'problem')}", mode)


def end_run(report: ProgressReport, result) -> None:
    """Bring a run's report to the run's end (an FE budget can end a run between two
    iterations, where no callback sees it) and close it."""
    report.update(result.evaluations if report.unit == "FE" else result.iterations, f"best {result.best_cost:.6g}")
    report.close()
