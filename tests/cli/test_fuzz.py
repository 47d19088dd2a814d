"""Property test of the command line (issue 11): mutated case files and command lines.

Whatever is typed, ``flightsim`` exits 0, 1, 2 or 3, prints no traceback and at most a few
lines on stderr, leaves no result files after exit 2 or 3, and finishes within a bound. Each
example runs in-process through click's CliRunner; runs are held to a small
``simulation.max_wall_time_s`` and tuning to a small budget so that a few hundred examples
take about a minute.
"""

from __future__ import annotations

import contextlib
import math
import signal
import traceback
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, Phase, event, given, settings
from hypothesis import strategies as st

from flightsim import cases
from flightsim.cli import main
from flightsim.schema import to_plain
from tests.conftest import CONFIGS

BOUND_S = 30
"""Seconds one example may take (a wall-time guard of 2 s a case, plus start-up and files)."""
WALL = 2.0

NASTY = [
    "0",
    "-1",
    "1e300",
    "-1e300",
    "1e-300",
    "5e-324",
    "1" + "0" * 400,
    "1" * 4400,
    ".nan",
    ".inf",
    "-.inf",
    "null",
    "true",
    "''",
    "[]",
    "{}",
    "[1, 2]",
    "{a: 1}",
    "abc",
    "'" + "x" * 5000 + "'",
    "!!python/object:os.system ls",
    "&a [*a]",
    "1e9",
    "2147483648",
    "0.5",
    "-0.0",
    "99.999",
    "1e6",
]
DATA = [
    0,
    -1,
    1e300,
    -1e300,
    5e-324,
    10**400,
    math.nan,
    math.inf,
    None,
    True,
    "",
    [],
    {},
    [1, 2],
    {"a": 1},
    "abc",
]
"""Values a mutated case file's data takes (the YAML text of most of them is in NASTY)."""
VALUES = st.one_of(
    st.sampled_from(NASTY), st.floats(allow_nan=False, width=64).map(repr), st.integers().map(str)
)


def _keys(model: str) -> list[str]:
    def walk(value, prefix):
        if isinstance(value, dict) and value:
            for key, item in value.items():
                yield from walk(item, f"{prefix}{key}.")
        else:
            yield prefix[:-1]

    plain = to_plain(cases.default_case(model))
    return [k for k in walk(plain, "") if not k.startswith(("tuning", "model", "name"))]


COMMANDS = {"glider": "glider", "b727": "b727", "tune-pid": "autopilot"}
KEYS = {
    command: [*_keys(model), "parameters.bogus", "sweep.cl", "nowhere.x", "simulation"]
    for command, model in COMMANDS.items()
}
FLAGS = {
    "glider": ["--cl", "--sweep-cl"],
    "b727": ["--alpha", "--beta", "--t-final", "--initial", "--input"],
    "tune-pid": ["--gains"],
}


class _TooLong(Exception):
    pass


@contextlib.contextmanager
def _bounded(seconds: float):
    def expire(signum, frame):
        raise _TooLong

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def check(args: list[str], folder: Path) -> None:
    """Run ``flightsim ARGS`` in ``folder`` and check the promises of every run."""
    with _bounded(BOUND_S):
        try:
            result = CliRunner().invoke(main, args, catch_exceptions=True)
        except _TooLong:
            pytest.fail(f"flightsim {' '.join(a[:80] for a in args)} ran over {BOUND_S} s")
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        trace = "".join(traceback.format_exception(result.exception))
        pytest.fail(f"flightsim {' '.join(a[:80] for a in args)} raised:\n{trace}")
    shown = " ".join(a[:80] for a in args)
    event(f"exit {result.exit_code}")  # pytest --hypothesis-show-statistics shows the spread
    assert result.exit_code in {0, 1, 2, 3}, (shown, result.exit_code, result.stderr[-2000:])
    assert "Traceback" not in result.stderr, (shown, result.stderr[-2000:])
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) <= 4, (shown, lines[:10])
    assert all(len(line) <= 600 for line in lines), (shown, [line[:200] for line in lines])
    if result.exit_code in {2, 3}:
        written = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())
        # `flightsim run` reports every run, a refused one too (index.json, report.html: issue 10);
        # no case's result file may be left.
        batch_reports = {"out/index.json", "out/report.html"}
        leftovers = [p for p in written if not p.endswith(".yaml") and p not in batch_reports]
        assert leftovers == [], (shown, leftovers)


def _fresh(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@st.composite
def command_lines(draw) -> list[str]:
    command = draw(st.sampled_from(list(COMMANDS)))
    args = [command, "--no-plots", "--set", f"simulation.max_wall_time_s={WALL}"]
    if command == "tune-pid":
        args = [command, "--no-plots", "--no-tune"]
    for _ in range(draw(st.integers(1, 3))):
        if draw(st.booleans()):
            key = draw(st.sampled_from(KEYS[command]))
            args += ["--set", f"{key}={draw(VALUES)}"]
        else:
            flag = draw(st.sampled_from(FLAGS[command]))
            if flag in ("--initial", "--input"):
                value = f"{draw(st.sampled_from(['h_ft', 'u_ftps', 'elevator_rad', 'bogus']))}={draw(VALUES)}"
            elif flag in ("--sweep-cl", "--gains"):
                value = ":".join(draw(VALUES) for _ in range(draw(st.integers(1, 4))))
            else:
                value = draw(VALUES)
            args += [flag, value]
    return args


def _dump(data) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


@st.composite
def case_texts(draw) -> str:
    """A shipped case file, its data mutated (a value replaced, a key dropped or added), or its
    text mutated (bytes inserted, lines dropped or doubled, cut short)."""
    file = draw(st.sampled_from(sorted(CONFIGS.glob("*.yaml"))))
    data = yaml.safe_load(file.read_text())
    # The bounds go first, so that a file cut short keeps them (a default tune takes 4-12 s),
    # and are never mutated.
    if data.get("model") == "autopilot":
        data = {"tuning": {"starts": 0, "max_evaluations": 10}, **data}
    else:
        data = {"simulation": {**data.get("simulation", {}), "max_wall_time_s": WALL}, **data}
    for _ in range(draw(st.integers(0, 3))):
        paths = [(k,) for k in data if k not in ("simulation", "tuning")]
        paths += [(k, j) for k, v in data.items() if isinstance(v, dict) and k != "tuning" for j in v]
        paths = [p for p in paths if p != ("simulation", "max_wall_time_s")]
        where = draw(st.sampled_from(paths))
        holder = data if len(where) == 1 else data[where[0]]
        action = draw(st.sampled_from(["replace", "drop", "add"]))
        if action == "replace":
            holder[where[-1]] = draw(st.sampled_from(DATA)) if draw(st.booleans()) else draw(st.floats())
        elif action == "drop":
            del holder[where[-1]]
        elif holder is not data.get("tuning"):
            holder[draw(st.sampled_from(["extra", "cl", "t_final", "h_ft", "sweep"]))] = draw(st.floats())
    text = _dump(data)
    lines = text.splitlines(keepends=True)
    for _ in range(draw(st.integers(0, 2))):
        kind = draw(st.sampled_from(["insert", "drop", "double", "cut", "none"]))
        at = draw(st.integers(0, max(0, len(lines) - 1)))
        if kind == "insert":
            lines.insert(at, draw(st.text(min_size=1, max_size=8)))
        elif kind == "drop" and len(lines) > 1:
            del lines[at]
        elif kind == "double":
            lines.insert(at, lines[at])
        elif kind == "cut":
            lines = lines[:at]
    return "".join(lines)


# The same examples every CI run (derandomize): a red build then means a change broke a promise,
# not that a new seed found an old gap (set derandomize=False to search further). No
# shrinking: a failing example is reported as generated, instead of minutes spent re-running
# slow variants of it.
FUZZ = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    phases=(Phase.explicit, Phase.reuse, Phase.generate),
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.function_scoped_fixture,
        HealthCheck.data_too_large,
    ],
)


@FUZZ
@given(args=command_lines())
def test_any_command_line_keeps_the_promises(tmp_path_factory, monkeypatch, args):
    folder = _fresh(tmp_path_factory)
    monkeypatch.chdir(folder)
    check([*args, "--out", "out/case"], folder)


@FUZZ
@given(text=case_texts())
def test_any_case_file_keeps_the_promises(tmp_path_factory, monkeypatch, text):
    folder = _fresh(tmp_path_factory)
    monkeypatch.chdir(folder)
    (folder / "case.yaml").write_text(text, encoding="utf-8", errors="surrogatepass")
    check(["run", "case.yaml", "--out", "out", "--no-plots"], folder)
