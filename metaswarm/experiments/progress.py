"""Progress of a long phase: a tqdm bar on a terminal, a plain line every few seconds when piped."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Count ``total`` steps of a phase called ``desc``.

    On a terminal (``stream.isatty()``) it draws a tqdm bar; otherwise it writes
    ``"desc: done/total"`` at most every ``every`` seconds and once at the end, so a log of a
    piped run shows that the phase advances. ``show=False`` silences it.
    """

    def __init__(self, total: int, desc: str, unit: str = "item", *, stream: TextIO | None = None,
                 show: bool | None = None, every: float = 5.0):
        self.total, self.desc, self.unit = total, desc, unit
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self.every = every
        self._last = time.monotonic()
        self._bar = None
        self._lines = False
        if show is False or total <= 0:
            return
        if self.stream.isatty():
            from tqdm.auto import tqdm

            self._bar = tqdm(total=total, unit=unit, desc=desc, file=self.stream, smoothing=0.1)
        else:
            self._lines = True

    def update(self, n: int = 1) -> None:
        self.done += n
        if self._bar is not None:
            self._bar.update(n)
        elif self._lines and (time.monotonic() - self._last >= self.every or self.done >= self.total):
            self._last = time.monotonic()
            print(f"{self.desc}: {self.done}/{self.total} {self.unit}s", file=self.stream, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
