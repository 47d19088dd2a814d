"""Dask: a real scheduler and two workers on localhost give the local answer to the last bit, and
nothing of Dask is imported unless a cluster is asked for."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import flightsim

pytest.importorskip("distributed")

# 100,000 draws, but short flights (a low launch): every case touches down within seconds, so
# the check costs little while every chunk of the batch goes to the workers.
SHORT_DISPERSION = {
    "model": "glider",
    "initial": {"h_ft": 40.0},
    "dispersion": {
        "n": 100_000,
        "seed": 12,
        "cl": {"dist": "normal", "mean": 0.9, "std": 0.05},
        "initial.vx_ftps": {"dist": "uniform", "low": 45, "high": 57},
    },
}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """A `dask scheduler` and two single-threaded `dask worker` processes on 127.0.0.1."""
    from dask.distributed import Client

    dask = str(Path(sys.executable).parent / "dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    log = tmp_path_factory.mktemp("dask")
    quiet = ["--no-dashboard"]
    worker = [dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--host", "127.0.0.1", *quiet]
    commands = {"scheduler": [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), *quiet]}
    commands.update({"worker0": worker, "worker1": worker})
    started, logs = [], []
    try:
        for name, command in commands.items():
            logs.append(open(log / f"{name}.log", "w"))  # noqa: SIM115 - closed below
            started.append(subprocess.Popen(command, stdout=logs[-1], stderr=subprocess.STDOUT))
        deadline = time.monotonic() + 120
        while True:
            try:
                with Client(address, timeout="5s") as client:
                    client.wait_for_workers(2, timeout=120)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        yield address
    finally:
        for process in reversed(started):
            process.terminate()
        for process in started:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
        for file in logs:
            file.close()


def test_a_dispersion_on_two_dask_workers_is_the_local_one_to_the_last_bit(scheduler):
    from dask.distributed import Client

    local = flightsim.run(SHORT_DISPERSION)
    told = []
    remote = flightsim.run(SHORT_DISPERSION, scheduler=scheduler, progress=told.append)
    mine, theirs = local.tables["dispersion.csv"], remote.tables["dispersion.csv"]
    assert list(mine) == list(theirs) and len(mine["draw"]) == 100_000
    for column in mine:
        np.testing.assert_array_equal(np.asarray(theirs[column]), np.asarray(mine[column]), err_msg=column)
    assert remote.results == local.results
    assert told and told[-1] == 1.0
    with Client(scheduler, timeout="5s") as client:  # the chunks really ran on both workers
        done = client.run(lambda dask_worker: dask_worker.state.transition_counter)
        assert len(done) == 2 and all(count > 0 for count in done.values())


def test_a_worker_with_another_flightsim_is_refused_by_name(scheduler, monkeypatch, cli, tmp_path):
    # The two workers share this environment; this process pretends to another flightsim.
    from importlib import metadata

    from flightsim.integrate import distributed

    theirs = metadata.version("flightsim")
    monkeypatch.setattr(distributed, "local_versions", lambda names=(): {"flightsim": "0.0.1"})
    with pytest.raises(distributed.WorkerMismatch) as refused:
        flightsim.run(SHORT_DISPERSION, scheduler=scheduler)
    assert "the Dask worker tcp://127.0.0.1:" in str(refused.value)
    assert f"has flightsim {theirs}, this process flightsim 0.0.1" in str(refused.value)
    out = tmp_path / "o"
    result = cli("glider", "--sweep-cl", "0.8:1.0:0.1", "--out", out, "--scheduler", scheduler)
    assert result.exit_code == 2
    assert result.output.startswith(f"Error: --scheduler {scheduler}: the Dask worker tcp://")
    assert "every worker needs this process's flightsim, numpy, scipy" in result.output
    assert not out.exists()


def test_a_compiled_batch_is_refused_where_a_worker_has_another_numba(scheduler, monkeypatch, cli, tmp_path):
    # The compiled kernel's answer depends on numba too: before the first compiled batch the
    # workers are asked theirs (this process pretends to another; the workers share its numba).
    pytest.importorskip("numba")
    from flightsim.integrate import distributed

    theirs = distributed.imported_version("numba")
    real = distributed.local_versions
    pretend = lambda names=distributed.SHARED: {"numba": "0.0.1"} if "numba" in names else real(names)  # noqa: E731
    monkeypatch.setattr(distributed, "local_versions", pretend)
    compiled = {**SHORT_DISPERSION, "simulation": {"kernel": "compiled"}}
    with pytest.raises(distributed.WorkerMismatch) as refused:
        flightsim.run(compiled, scheduler=scheduler)
    assert f"has numba {theirs}, this process numba 0.0.1; every worker needs this process's numba" in str(
        refused.value
    )
    flightsim.run(SHORT_DISPERSION, scheduler=scheduler)  # the numpy batch does not ask
    out = tmp_path / "o"
    result = cli(
        "glider", "--sweep-cl", "0.3:1.8:0.0005", "--set", "simulation.kernel=compiled", "--out", out,
        "--scheduler", scheduler,
    )  # fmt: skip
    assert result.exit_code == 2
    assert result.output.startswith(f"Error: --scheduler {scheduler}: the Dask worker tcp://127.0.0.1:")
    assert "Traceback" not in result.output
    assert not out.exists()


def test_nothing_of_dask_is_imported_without_a_cluster():
    code = (
        "import sys, flightsim\n"
        "flightsim.run({'model': 'glider', 'initial': {'h_ft': 40.0}, 'dispersion': {'n': 3000, "
        "'cl': {'dist': 'normal', 'mean': 0.9, 'std': 0.05}}})\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed'))\n"
        "assert 'flightsim.integrate.distributed' not in sys.modules and not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_scheduler_that_does_not_answer_is_bad_input(tmp_path):
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightsim",
            "glider",
            "--sweep-cl",
            "0.8:1.0:0.1",
            "--out",
            str(tmp_path / "o"),
            "--scheduler",
            f"tcp://127.0.0.1:{free_port()}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2, result.stderr
    assert "no Dask scheduler answers there" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("address", "dask_says"),
    [
        ("nonsense", "missing port number in address 'nonsense'"),
        ("foo://127.0.0.1:1", "unknown address scheme 'foo'"),
        ("tls://127.0.0.1:1", ""),  # Dask's TypeError: TLS needs a security configuration
    ],
)
def test_a_scheduler_address_that_is_no_address_is_bad_input(tmp_path, address, dask_says):
    result = flightsim_cli("glider", "--sweep-cl", "0.8:1.0:0.1", "--scheduler", address, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith(f"Error: --scheduler {address}: not the address of a Dask scheduler (")
    assert dask_says in result.stderr and "tcp://10.0.0.5:8786" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def flightsim_cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "flightsim", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


def test_run_with_a_local_dask_cluster_writes_the_local_files(tmp_path):
    import yaml

    case = {**SHORT_DISPERSION, "name": "short", "dispersion": {**SHORT_DISPERSION["dispersion"], "n": 3000}}
    (tmp_path / "short.yaml").write_text(yaml.safe_dump(case))
    here = flightsim_cli("run", "short.yaml", "--no-plots", "--out", "here", cwd=tmp_path)
    there = flightsim_cli("run", "short.yaml", "--no-plots", "--out", "there", "--workers", "2", cwd=tmp_path)
    assert here.returncode == there.returncode == 0, there.stderr
    table = Path("short", "dispersion.csv")
    assert (tmp_path / "there" / table).read_bytes() == (tmp_path / "here" / table).read_bytes()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ("glider", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"),
            "--scheduler and --workers exclude",
        ),
        (("run", "case.yaml", "--jobs", "2", "--workers", "2"), "with a Dask cluster give --jobs 1"),
        (("b727", "--workers", "0"), "Invalid value for '--workers'"),
    ],
)
def test_cluster_options_that_cannot_go_together_are_usage_errors(tmp_path, args, message):
    result = flightsim_cli(*args, cwd=tmp_path)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("n", "threads", "size"),
    [
        (20_000, 2, 5_000),  # two tasks a worker: not 16,384 + 3,616
        (1_000_000, 2, 16_384),  # many tasks, none over DASK_CHUNK_CASES
        (5_000, 2, 4_096),  # none under MIN_TASK_CASES
        (100_000, 0, 16_384),  # a cluster that reports no threads yet
    ],
)
def test_a_batch_is_cut_into_two_tasks_a_worker_thread_within_the_bounds(n, threads, size):
    from flightsim.integrate import distributed

    assert distributed.chunk_cases(n, threads) == size
    tasks = -(-n // size)
    assert distributed.MIN_TASK_CASES <= size <= distributed.DASK_CHUNK_CASES
    assert tasks >= min(2 * max(threads, 1), n // distributed.MIN_TASK_CASES)
