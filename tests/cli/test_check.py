"""`flightsim check`: every file and every `expect:` path validated, nothing run."""

from __future__ import annotations

import pytest

from tests.conftest import CONFIGS


@pytest.fixture
def no_simulation(monkeypatch):
    """Any attempt to run a study fails the test."""
    from flightsim import studies

    def refuse(*args, **kwargs):
        raise AssertionError("check ran a study")

    monkeypatch.setattr(studies, "study", refuse)
    monkeypatch.setattr(studies, "execute", refuse)


def test_the_shipped_configs_are_valid(cli, no_simulation):
    result = cli("check", CONFIGS)
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[-1] == f"{len(list(CONFIGS.glob('*.yaml')))}/12 case files valid"
    assert lines[0] == f"ok autopilot: {CONFIGS / 'autopilot.yaml'}, 10 checks"


def test_a_misspelt_expect_path_exits_2_before_any_simulation(cli, tmp_path, no_simulation):
    (tmp_path / "a.yaml").write_text("model: glider\nexpect:\n  t_touchdwn_s: {min: 500}\n")
    (tmp_path / "b.yaml").write_text("model: b727\nexpect:\n  final.h_ft: {min: 0}\n")
    result = cli("check", tmp_path)
    assert result.exit_code == 2
    error = f"{tmp_path / 'a.yaml'}: `expect.t_touchdwn_s` names no result; did you mean `t_touchdown_s`?"
    assert result.stderr == f"Error: {error}\n"
    assert result.stdout.splitlines() == [
        f"INVALID a: {tmp_path / 'a.yaml'}",
        f"ok b: {tmp_path / 'b.yaml'}, 1 check",
        "1/2 case files valid",
    ]
    run = cli("run", tmp_path, "--no-plots")  # run refuses it the same way, before anything runs
    assert run.exit_code == 2 and "`expect.t_touchdwn_s` names no result" in run.stderr
    assert not (tmp_path / "out" / "b").exists()


def test_paths_of_sweeps_and_dispersions_are_known_too(cli, tmp_path, no_simulation):
    (tmp_path / "s.yaml").write_text(
        "model: glider\nsweep: {h_ft: [1000, 2000]}\nexpect:\n  max.at.h_ft: 2000\n  min.valu: 1\n"
    )
    (tmp_path / "d.yaml").write_text(
        "model: glider\ndispersion: {n: 10, seed: 1, cl: {dist: normal, mean: 0.9, std: 0.01}}\n"
        "expect:\n  probability_reaches_land.value: 1\n  percentiles.x_touchdown_ft.p50: {min: 0}\n"
    )
    result = cli("check", tmp_path)
    assert result.exit_code == 2
    assert "s.yaml: `expect.min.valu` names no result; did you mean `min.value`?" in result.stderr
    assert result.stdout.splitlines()[0].startswith("ok d:")


def test_check_validates_with_the_keys_run_would_set(cli, tmp_path, no_simulation):
    config = CONFIGS / "glider_monte_carlo.yaml"
    assert cli("check", config, "--set", "dispersion.n=1000000").exit_code == 0
    result = cli("check", config, "--set", "dispersion.n=0")
    assert result.exit_code == 2
    assert result.stderr == (
        f"Error: {config}, option --set dispersion.n: "
        "`dispersion.n` must be between 1 and 10,000,000, got 0.\n"
    )
