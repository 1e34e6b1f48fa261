"""Progress reporting for long work: one callback shape, ``progress(stage, fraction)``.

``stage`` names what is being done (e.g. ``"equilibria"``, ``"streaming"``); ``fraction``
goes from 0 to 1. :class:`StderrProgress` is the printer the CLI passes: on a terminal it
redraws one line per stage; otherwise (logs, CI) it prints a line per stage at every
``step`` of progress, so a log shows that work goes on without flooding it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import TextIO

Progress = Callable[[str, float], None]


class StderrProgress:
    """Print ``wireplan: <stage> <percent> %`` to ``stream`` (default ``sys.stderr``)."""

    def __init__(self, stream: TextIO | None = None, step: float = 0.25):
        if not 0 < step <= 1:
            raise ValueError(f"step must be in (0, 1], got {step!r}")
        self.stream = stream if stream is not None else sys.stderr
        self.step = step
        self._stage: str | None = None
        self._next = 0.0
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, stage: str, fraction: float) -> None:
        fraction = min(max(float(fraction), 0.0), 1.0)
        if stage != self._stage:
            if self._tty and self._stage is not None:
                self.stream.write("\n")
            self._stage, self._next = stage, 0.0
        if self._tty:
            self.stream.write(f"\rwireplan: {stage} {100.0 * fraction:5.1f} %")
            if fraction >= 1.0:
                self.stream.write("\n")
                self._stage = None
            self.stream.flush()
        elif fraction >= self._next:
            self.stream.write(f"wireplan: {stage} {100.0 * fraction:5.1f} %\n")
            self.stream.flush()
            self._next = (int(fraction / self.step) + 1) * self.step if fraction < 1.0 else 2.0


def silent(stage: str, fraction: float) -> None:
    """A progress callback that reports nothing."""


def as_callback(progress: bool | Progress | None) -> Progress:
    """``True`` → a :class:`StderrProgress`; ``False``/``None`` → :func:`silent`; a callable as is."""
    if progress is True:
        return StderrProgress()
    if not progress:
        return silent
    return progress
