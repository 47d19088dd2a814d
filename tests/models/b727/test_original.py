"""The original's plot for case (b) is reproduced by one slip, and only one (docs/b727_original.py)."""

from __future__ import annotations

import importlib.util
import sys

import pytest

from tests.conftest import ROOT
from tests.references import ref


@pytest.fixture(scope="module")
def original():
    spec = importlib.util.spec_from_file_location("b727_original", ROOT / "docs" / "b727_original.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


@pytest.fixture(scope="module")
def bands(original):
    return {slip.name: original.Band.of(original.fly(slip, rtol=1e-7)) for slip in original.SLIPS}


def test_only_rotating_the_perturbation_velocities_gives_the_originals_plot(bands):
    assert [name for name, band in bands.items() if band.like_the_original] == ["perturbation_velocities"]
    slip = bands["perturbation_velocities"]
    assert slip.y_min_ft == ref("b727.original.perturbation_velocities.y_min_ft").approx()
    assert slip.h_min_ft == ref("b727.original.perturbation_velocities.h_min_ft").approx()


def test_the_equations_themselves_give_a_turn_of_492_000_ft(bands):
    correct = bands["correct"]
    # Flown at rtol = 1e-7, not the case's 1e-8: the references hold here to a looser tolerance.
    assert correct.y_min_ft == ref("b727.beta.final.y_ft").approx(abs=1)  # the drift only grows
    assert correct.h_min_ft == ref("b727.beta.extremes.h_ft.min").approx(abs=0.1)
    assert correct.h_max_ft == ref("b727.beta.extremes.h_ft.max").approx(abs=0.1)
    assert correct.psi_final_rad == pytest.approx(bands["perturbation_velocities"].psi_final_rad, rel=1e-6)


def test_the_docs_figure_of_the_slip_keeps_the_figure_rules(original):
    """The comparison the docs show (docs/images/b727_original_slip.png) is held to the rules of
    every figure (tests/test_plots.py): no offset such as ``+2.7e4``, symbols, separators."""
    from tests.test_plots import _problems

    slip = next(s for s in original.SLIPS if s.name == "perturbation_velocities")
    assert _problems(original.figure({slip.name: original.fly(slip, rtol=1e-7)})) == []
