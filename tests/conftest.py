"""Shared fixtures: the repository's paths and a helper to run the CLI in-process."""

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
