"""The `flightsim` group (flightsim/cli/__init__.py): version, help, `python -m flightsim`."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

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


def _running(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.parametrize(
    ("signum", "code", "how"), [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
)
def test_a_signal_stops_the_run_and_its_workers_and_leaves_the_folder(tmp_path, signum, code, how):
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.txt").write_text("kept")
    # A sweep large enough for worker processes (flightsim.integrate.pool.PARALLEL_MIN_CASES).
    args = ["-m", "flightsim", "glider", "--sweep-cl", "0.4:1.8:0.0001", "--out", str(out), "--no-plots"]
    run = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    workers: list[int] = []
    deadline = time.monotonic() + 60
    while not workers and time.monotonic() < deadline:
        time.sleep(0.2)
        found = subprocess.run(["pgrep", "-P", str(run.pid)], capture_output=True, text=True).stdout
        workers = [int(pid) for pid in found.split()]
    assert workers, "the sweep started no worker processes"
    time.sleep(0.5)
    run.send_signal(signum)
    _, stderr = run.communicate(timeout=60)
    assert run.returncode == code
    last = stderr.decode().replace("\r", "\n").strip().splitlines()[-1]
    assert last == f"Stopped: {how}; no file was left half-written."
    assert "Traceback" not in stderr.decode()
    time.sleep(0.5)
    assert not [pid for pid in workers if _running(pid)]
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"]


def test_help_into_a_full_device_is_one_line():
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "flightsim", "--help"], stdout=full, stderr=subprocess.PIPE, text=True
        )
    assert done.returncode == 2
    assert done.stderr == "Error: cannot write the output: No space left on device.\n"


def test_a_reader_that_goes_away_does_not_fail_a_good_run(tmp_path):
    done = subprocess.run(
        f"{sys.executable} -m flightsim glider --no-plots | head -c 10",
        shell=True,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        executable="/bin/bash",
    )
    assert done.stdout == "With CL = "
    assert "Traceback" not in done.stderr
    closed = subprocess.run(
        [sys.executable, "-m", "flightsim", "glider", "--no-plots"],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        close_fds=True,
    )
    assert closed.returncode == 0


def test_sigterm_stops_run_jobs_and_its_workers(tmp_path):
    from tests.conftest import CONFIGS

    out = tmp_path / "out"
    args = [
        sys.executable,
        "-m",
        "flightsim",
        "run",
        str(CONFIGS),
        "--jobs",
        "2",
        "--out",
        str(out),
        "--no-plots",
    ]
    run = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    workers: list[int] = []
    deadline = time.monotonic() + 60
    while len(workers) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
        found = subprocess.run(["pgrep", "-P", str(run.pid)], capture_output=True, text=True).stdout
        workers = [int(pid) for pid in found.split()]
    assert workers, "run --jobs 2 started no worker processes"
    run.send_signal(signal.SIGTERM)
    _, stderr = run.communicate(timeout=60)
    assert run.returncode == 143, stderr.decode()[-500:]
    time.sleep(0.5)
    assert not [pid for pid in workers if _running(pid)]
    assert not (out / "index.json").exists()
    assert [p for p in out.rglob(".*.tmp")] == []  # nothing half-written
    assert not out.exists()  # the folder it made, removed with the cases it had finished


@pytest.mark.parametrize(
    ("args", "warning"),
    [
        (("tune-pid", "--gains", "1e300,0,0", "--no-tune", "--no-plots"), "RuntimeWarning"),  # numpy's
        (("glider", "--title", "a\x01b"), "UserWarning: Glyph 1"),  # matplotlib's: no glyph for \x01
    ],
    ids=["numpy-overflow", "missing-glyph"],
)
def test_python_warnings_are_not_printed_unless_asked_for(tmp_path, args, warning):
    def run(*python_options):
        command = [sys.executable, *python_options, "-m", "flightsim", *args, "--out", "o"]
        return subprocess.run(command, capture_output=True, text=True, cwd=tmp_path, timeout=120)

    quiet = run()
    assert quiet.returncode in (0, 1) and "Warning" not in quiet.stderr, quiet.stderr
    asked = run("-W", "default")  # the warning is there to be had
    assert warning in asked.stderr, asked.stderr
