"""``simulation.kernel``: the compiled kernel chosen from a case file or ``--set``, and refused cleanly.

The answer of a glider CL sweep and of a dispersion through the compiled kernel agrees with the
numpy batch's; a case asking for it where it cannot run (no numba, another method, a model
without a kernel) exits 2 naming the key, and writes nothing.
"""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

from tests.conftest import ROOT

COMPILED = "simulation.kernel=compiled"
DOUBLET = ROOT / "configs" / "b727_rudder_doublet.yaml"
TABLE = "{kind: table, points: [[0, 0], [1, 0.01], [2, 0]]}"


def results(tmp_path, name):
    return json.loads((tmp_path / "out" / name / "summary.json").read_text())


@pytest.mark.parametrize(
    "args",
    [
        ("glider", "--sweep-cl", "0.4:1.6:0.05", "--no-plots"),
        (
            "glider",
            "--no-plots",
            "--set",
            "dispersion={n: 500, seed: 7, cl: {dist: normal, mean: 0.9, std: 0.1}}",
        ),
    ],
    ids=["sweep", "dispersion"],
)
def test_the_compiled_kernel_gives_the_numpy_batchs_answer(cli, tmp_path, args):
    pytest.importorskip("numba", reason='the compiled kernel needs numba: pip install "flightsim[fast]"')
    assert cli(*args, "--out", "out/numpy").exit_code == 0
    result = cli(*args, "--out", "out/compiled", "--set", COMPILED)
    assert result.exit_code == 0, result.output
    ours, theirs = results(tmp_path, "compiled"), results(tmp_path, "numpy")
    assert ours["case"]["simulation"]["kernel"] == "compiled"
    assert theirs["case"]["simulation"]["kernel"] == "numpy"
    for key, value in theirs["results"].items():
        if isinstance(value, float):
            assert ours["results"][key] == pytest.approx(value, rel=1e-8, abs=1e-9), key
        elif not isinstance(value, dict):
            assert ours["results"][key] == value, key
    if "dispersion" in args[-1]:
        table = np.genfromtxt(tmp_path / "out" / "compiled" / "dispersion.csv", delimiter=",", names=True)
        again = np.genfromtxt(tmp_path / "out" / "numpy" / "dispersion.csv", delimiter=",", names=True)
        np.testing.assert_allclose(table["x_touchdown_ft"], again["x_touchdown_ft"], rtol=1e-8)


def test_without_numba_the_compiled_kernel_is_refused_with_the_install_command(cli, tmp_path, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "numba" else real(name, *a)
    )
    result = cli("glider", "--sweep-cl", "0.4:1.6:0.05", "--set", COMPILED)
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "Error: option --set simulation.kernel: `simulation.kernel` is compiled, which needs numba "
        '(not installed): pip install "flightsim[fast]".'
    )
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("args", "why"),
    [
        (
            ("glider", "--set", "simulation.method=RK23", "--set", COMPILED),
            "is compiled, which runs RK45 only, but `simulation.method` is RK23",
        ),
        (
            ("b727", "--set", f"inputs.rudder_rad={TABLE}", "--set", COMPILED),
            "is compiled, which holds each input constant between its switching times, but "
            "`inputs.rudder_rad` is a table (it ramps between its points); fly it with the numpy kernel",
        ),
        (
            (
                "b727",
                "--set",
                f"inputs.rudder_rad={TABLE}",
                "--set",
                "dispersion={n: 50, beta_rad: {dist: normal, mean: 0, std: 0.01}}",
                "--set",
                COMPILED,
            ),
            "option --set simulation.kernel: `simulation.kernel` is compiled, which holds each input",
        ),
        (("glider", "--set", "simulation.kernel=numba"), "must be one of 'numpy', 'compiled'"),
    ],
    ids=["method", "table-input", "table-input-dispersion", "value"],
)
def test_a_kernel_that_cannot_run_exits_2_naming_the_key(cli, tmp_path, args, why):
    result = cli(*args)
    assert result.exit_code == 2
    assert "simulation.kernel" in result.stderr and why in result.stderr, result.stderr
    assert not (tmp_path / "out").exists()


def test_a_model_without_a_compiled_kernel_refuses_it(cli, tmp_path, monkeypatch):
    import dataclasses

    from flightsim import models

    b727 = models.get("b727")
    without = dataclasses.replace(b727, ode=dataclasses.replace(b727.ode, kernel=None))
    monkeypatch.setitem(models._registered, "b727", without)
    result = cli("b727", "--set", COMPILED)
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "Error: option --set simulation.kernel: `simulation.kernel` is compiled, but the b727 model "
        "has no compiled kernel."
    )
    assert not (tmp_path / "out").exists()


def test_the_b727_dispersion_through_the_kernel_passes_its_checks_with_the_numpy_answer(cli, tmp_path):
    pytest.importorskip("numba", reason='the compiled kernel needs numba: pip install "flightsim[fast]"')
    config = ROOT / "configs" / "b727_beta_dispersion.yaml"
    assert cli("b727", "--config", config, "--no-plots", "--out", "out/numpy").exit_code == 0
    result = cli("b727", "--config", config, "--no-plots", "--out", "out/compiled", "--set", COMPILED)
    assert result.exit_code == 0, result.output  # the file's own `expect:` checks
    ours, theirs = results(tmp_path, "compiled"), results(tmp_path, "numpy")
    assert ours["case"]["simulation"]["kernel"] == "compiled"
    assert ours["results"]["percentiles"].keys() == theirs["results"]["percentiles"].keys()
    for name, values in theirs["results"]["percentiles"].items():
        for key, value in values.items():  # atol: the runs' 1e-8 on a heading of 0.4 rad
            assert ours["results"]["percentiles"][name][key] == pytest.approx(value, rel=1e-8, abs=1e-7)


def test_a_b727_dispersion_with_a_doublet_through_the_kernel_gives_the_numpy_answer(cli, tmp_path):
    # The kernel restarts at the doublet's switching times as the single flight does.
    pytest.importorskip("numba", reason='the compiled kernel needs numba: pip install "flightsim[fast]"')
    dispersion = "dispersion={n: 200, seed: 3, beta_rad: {dist: normal, mean: 0, std: 0.01}}"
    args = ("b727", "--config", DOUBLET, "--no-plots", "--set", "expect={}", "--set", dispersion)
    assert cli(*args, "--out", "out/numpy").exit_code == 0
    result = cli(*args, "--out", "out/compiled", "--set", COMPILED)
    assert result.exit_code == 0, result.output
    ours = np.genfromtxt(tmp_path / "out" / "compiled" / "dispersion.csv", delimiter=",", names=True)
    theirs = np.genfromtxt(tmp_path / "out" / "numpy" / "dispersion.csv", delimiter=",", names=True)
    assert ours.dtype.names == theirs.dtype.names and ours.size == 200
    for name in theirs.dtype.names:  # atol: the runs' 1e-8 on rates of 1e-4 rad/s
        np.testing.assert_allclose(ours[name], theirs[name], rtol=1e-8, atol=5e-7, err_msg=name)
