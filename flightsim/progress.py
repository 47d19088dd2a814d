"""Progress of long batch runs on stderr.

The command line turns reporting on with :func:`to_stderr` and hands the library a
:func:`callback`; the runner calls it with the share of a batch done.
Nothing is printed unless stderr is a terminal and the run has lasted :data:`DELAY_S`, and the
line is cleared when the run ends, so logs and pipes never see it.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import TextIO

DELAY_S = 2.0
EVERY_S = 0.25


class Reporter:
    """Rewrites one status line on ``stream``, at most every :data:`EVERY_S` seconds."""

    def __init__(self, stream: TextIO, delay: float | None = None):
        self.stream = stream
        self.delay = DELAY_S if delay is None else delay
        self.started = time.monotonic()
        self.last = 0.0
        self.width = 0

    def update(self, label: str, fraction: float) -> None:
        now = time.monotonic()
        if now - self.started < self.delay or now - self.last < EVERY_S:
            return
        self.last = now
        fraction = min(max(fraction, 0.0), 1.0)
        elapsed = now - self.started
        text = f"{label}: {100 * fraction:5.1f} %  ({elapsed:.0f} s{eta(elapsed, fraction)})"
        self.stream.write("\r" + text.ljust(self.width))
        self.stream.flush()
        self.width = len(text)

    def close(self) -> None:
        """Clear the status line (before other output, and at the end)."""
        if self.width:
            self.stream.write("\r" + " " * self.width + "\r")
            self.stream.flush()
            self.width = 0


def eta(elapsed: float, fraction: float) -> str:
    """``, about 40 s left``: the time still to go at the pace so far (once 1 % is done)."""
    if not 0.01 <= fraction < 1:
        return ""
    left = elapsed * (1 - fraction) / fraction
    return f", about {left:.0f} s left" if left < 120 else f", about {left / 60:.0f} min left"


_current: ContextVar[Reporter | None] = ContextVar("flightsim_progress", default=None)


@contextmanager
def to_stderr(stream: TextIO | None = None) -> Iterator[None]:
    """Report progress on ``stream`` (stderr) within the block, if it is a terminal."""
    stream = sys.stderr if stream is None else stream
    if not stream.isatty():
        yield
        return
    reporter = Reporter(stream)
    token = _current.set(reporter)
    try:
        yield
    finally:
        _current.reset(token)
        reporter.close()


def clear() -> None:
    """Clear the status line, if one is showing, so that a normal line can be printed."""
    reporter = _current.get()
    if reporter is not None:
        reporter.close()


def report(label: str, fraction: float) -> None:
    """Tell the current reporter, if any, that ``label`` is ``fraction`` done."""
    reporter = _current.get()
    if reporter is not None:
        reporter.update(label, fraction)


def callback(label: str):
    """``progress(fraction)`` for the runner: reports ``label`` to the current reporter, if any."""

    def progress(fraction: float) -> None:
        report(label, fraction)

    return progress
