"""Shared fixtures: the repository's paths, a helper to run the CLI in-process, the default tune.

``default_tune`` tunes the default autopilot case (4-12 s) once per session; tests that need
its answer take the fixture, and CLI tests that run a command tuning those very inputs take
``reuse_default_tune`` so the command hands its tuner call to the same answer.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from flightsim.cli import main

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


@pytest.fixture
def cli(tmp_path, monkeypatch):
    """Run ``flightsim ARGS`` in ``tmp_path``; returns click's Result (stdout and stderr apart)."""
    monkeypatch.chdir(tmp_path)

    def invoke(*args: str):
        return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)

    return invoke


@pytest.fixture
def broken_rhs(monkeypatch):
    """``broken_rhs(model_name, rhs)``: run ``model_name`` with the right-hand side ``rhs`` in this test."""
    import dataclasses

    from flightsim import models

    def patch(name: str, rhs) -> None:
        model = models.get(name)
        monkeypatch.setitem(
            models._registered, name, dataclasses.replace(model, ode=dataclasses.replace(model.ode, rhs=rhs))
        )

    return patch


def files_under(folder: Path) -> list[str]:
    """Every file below ``folder`` (hidden ones included), relative, sorted."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


@pytest.fixture(scope="session")
def default_tune():
    """The default autopilot case evaluated and tuned, once per session: ``flightsim.tune_pid()``.

    A :class:`flightsim.api.Result`: ``.results`` is ``summary.json``'s results, ``.study.data``
    the :class:`~flightsim.models.autopilot.study.Tune` (``.tuning`` the tuner's answer).
    """
    import flightsim

    return flightsim.tune_pid()


@pytest.fixture
def reuse_default_tune(default_tune, monkeypatch):
    """``pid.tune`` called with exactly the default case's inputs returns the session's answer.

    For CLI tests whose subject is what a command prints and writes (``flightsim tune-pid``,
    ``flightsim run configs/autopilot.yaml``): the command runs whole, only the optimiser's
    seconds for inputs this session has already tuned are skipped. Any other input, or an
    input the command got wrong, runs the real tuner. The tuner is deterministic
    (``test_tuner_is_deterministic``), so the answer is the one the command would compute.
    """
    from flightsim.models.autopilot import pid

    case = default_tune.case
    key = (case.plant, case.controller.gains, case.specification, case.tuning)
    real = pid.tune
    calls = []

    def tune(*args, **kwargs):
        calls.append(args == key and set(kwargs) <= {"progress"})  # progress changes no answer
        return default_tune.study.data.tuning if calls[-1] else real(*args, **kwargs)

    monkeypatch.setattr(pid, "tune", tune)
    return calls


@pytest.fixture(scope="session")
def shipped_run(tmp_path_factory) -> Path:
    """``flightsim run configs/ --no-plots --junit junit.xml`` once a session: its ``--out`` folder.

    The shipped cases' ``summary.json`` (docs, result paths), ``index.json`` and ``junit.xml``.
    """
    out = tmp_path_factory.mktemp("shipped")
    args = ["run", str(CONFIGS), "--out", str(out), "--no-plots", "--junit", str(out / "junit.xml")]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    return out
