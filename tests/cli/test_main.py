"""The `flightsim` group (flightsim/cli/__init__.py): version, help, `python -m flightsim`."""

from __future__ import annotations

import subprocess
import sys

from flightsim import __version__


def test_version_and_help(cli):
    assert cli("--version").output.strip() == f"flightsim, version {__version__}"
    result = cli("--help")
    assert result.exit_code == 0
    for command in ("glider", "run"):
        assert command in result.output


def test_python_dash_m_works():
    done = subprocess.run(
        [sys.executable, "-m", "flightsim", "--version"], capture_output=True, text=True, check=True
    )
    assert __version__ in done.stdout
