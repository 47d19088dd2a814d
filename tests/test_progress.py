"""Progress on stderr: shown on a terminal for long runs, silent otherwise."""

from __future__ import annotations

import io

import numpy as np

from flightsim import progress
from flightsim.integrate import Settings
from flightsim.models.glider import study as glide


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def run_sweep():
    from flightsim.models.glider import equations as model

    cl = np.linspace(0.5, 1.5, 50)
    glide.fly_batch(
        model.GliderParams(),
        model.GliderInitial(),
        Settings(3600.0, 0.1),
        {("parameters", "cl"): cl},
        progress=progress.callback("integrating 50 cases"),
    )


def test_progress_shows_on_a_terminal_and_is_cleared(monkeypatch):
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    monkeypatch.setattr(progress, "EVERY_S", 0.0)
    stream = Terminal()
    with progress.to_stderr(stream):
        run_sweep()
    text = stream.getvalue()
    assert "integrating 50 cases:" in text and "%" in text
    assert text.endswith("\r")  # the last thing written clears the line
    shown = [float(part.split(":")[1].split("%")[0]) for part in text.split("\r") if part.strip()]
    assert shown == sorted(shown) and shown[0] >= 0 and shown[-1] <= 100


def test_progress_is_silent_when_stderr_is_not_a_terminal(monkeypatch):
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    stream = io.StringIO()
    with progress.to_stderr(stream):
        run_sweep()
    assert stream.getvalue() == ""


def test_runs_shorter_than_the_delay_print_nothing_even_on_a_terminal(monkeypatch):
    monkeypatch.setattr(progress, "DELAY_S", 1e9)
    stream = Terminal()
    with progress.to_stderr(stream):
        run_sweep()
    assert stream.getvalue() == ""


def test_the_time_left_is_estimated_from_the_pace_so_far(monkeypatch):
    clock = iter([0.0, 10.0, 20.0, 30.0])
    monkeypatch.setattr(progress.time, "monotonic", lambda: next(clock))
    stream = Terminal()
    reporter = progress.Reporter(stream, delay=0.0)
    reporter.update("run", 0.25)  # 10 s for a quarter: 30 s to go
    reporter.update("run", 0.002)  # too early to tell
    reporter.update("run", 0.1)  # 30 s for a tenth: 270 s to go
    lines = [part.strip() for part in stream.getvalue().split("\r") if part.strip()]
    assert lines == [
        "run:  25.0 %  (10 s, about 30 s left)",
        "run:   0.2 %  (20 s)",
        "run:  10.0 %  (30 s, about 4 min left)",
    ]


def test_a_single_flight_reports_its_progress_through_the_callback(monkeypatch):
    import flightsim

    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    monkeypatch.setattr(progress, "EVERY_S", 0.0)
    stream = Terminal()
    with progress.to_stderr(stream):
        flightsim.glider(progress=progress.callback("one flight"))
    text = stream.getvalue()
    assert "one flight:" in text and text.endswith("\r")
    shown = [float(part.split(":")[1].split("%")[0]) for part in text.split("\r") if part.strip()]
    # The touchdown ends the flight at 514 s of t_final = 3600 s: about 14 % of its span.
    assert shown == sorted(shown) and shown[0] >= 0 and 13 <= shown[-1] <= 15
