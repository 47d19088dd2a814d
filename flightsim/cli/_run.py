"""What every model command does once its flags are read: build the case, run it, print, exit.

Library errors become one plain sentence on stderr and the exit code of SPEC §2.1, here and
nowhere else.
"""

from __future__ import annotations

import contextlib
import functools
import os
import signal
import sys
import threading
import warnings
from collections.abc import Iterator
from pathlib import Path

import click

from flightsim.cli._options import merged
from flightsim.errors import CaseError, IntegrationError, WorkerMismatch

EXIT_CHECK_FAILED, EXIT_BAD_INPUT, EXIT_NUMERICAL = 1, 2, 3
EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143  # 128 + SIGINT, 128 + SIGTERM, as a shell reports them


class Terminated(BaseException):
    """SIGTERM arrived: raised in the main thread so that every ``finally`` runs (staged files
    deleted, worker processes stopped) before the exit."""


def _terminate(signum, frame) -> None:
    raise Terminated


class Main(click.Group):
    """The ``flightsim`` group: Ctrl-C and SIGTERM end a run with one line and 130 / 143, output
    that cannot be written (``--help > /dev/full``) is one line, not a traceback, and Python's
    warnings (numpy's overflows, a glyph a font lacks) are not printed unless asked for with
    ``-W`` or ``PYTHONWARNINGS``: what matters of them is reported in words."""

    def main(self, *args, **kwargs):
        previous = None
        if threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGTERM, _terminate)
        try:
            with warnings.catch_warnings():
                if not sys.warnoptions:
                    warnings.simplefilter("ignore")
                return super().main(*args, **kwargs)
        except OSError as err:  # click handles EPIPE itself; this is ENOSPC, EIO ...
            _quiet_stdout()
            click.echo(f"Error: cannot write the output: {err.strerror or err}.", err=True)
            raise SystemExit(EXIT_BAD_INPUT) from None
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            _stopped("interrupted", EXIT_INTERRUPTED)
        except Terminated:
            _stopped("terminated", EXIT_TERMINATED)


def _stopped(how: str, code: int) -> None:
    click.echo(f"\nStopped: {how}; no file was left half-written.", err=True)
    raise SystemExit(code)


def _quiet_stdout() -> None:
    """Send what is still to be printed to /dev/null (stdout was closed or is full)."""
    with contextlib.suppress(OSError, ValueError):  # no stdout at all, or not a real file
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def say(text: str) -> None:
    """Print a line of the answer; a reader that went away (``| head``) does not fail the run."""
    try:
        click.echo(text)
    except BrokenPipeError:
        _quiet_stdout()


def fail(message: str, code: int) -> None:
    click.echo(f"Error: {message}", err=True)
    raise SystemExit(code)


def reports_errors(command):
    """Turn library errors into one plain sentence on stderr and the exit code of SPEC §2.1."""

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        try:
            return command(*args, **kwargs)
        except CaseError as err:
            fail(str(err), EXIT_BAD_INPUT)
        except IntegrationError as err:
            fail(f"numerical failure: {err}", EXIT_NUMERICAL)
        except BrokenPipeError:
            # stdout was closed early (`flightsim ... | head`): the files are written; stop quietly.
            _quiet_stdout()
            raise SystemExit(0) from None
        except OSError as err:
            where = f" {err.filename}" if err.filename else ""
            fail(f"cannot write the results{where}: {err.strerror or err}.", EXIT_BAD_INPUT)

    return wrapper


def build(model: str, flags: dict, config: Path | None, *groups: dict) -> tuple:
    """The case to run and the overrides it was built with (for :func:`run_case` to name the
    option of a key the run refuses): ``config`` if given, else the bundled scenario the
    ``flags`` choose, else the model's defaults; the flags' keys (the model's table) and
    ``groups`` of overrides on top. A case file of another model is refused."""
    from flightsim import models
    from flightsim.cases import bundled_case, default_case, load_case
    from flightsim.studies import check_expect

    spec = models.get(model)
    overrides = merged(spec.overrides(flags, lambda name: "--" + name.replace("_", "-")), *groups)
    if "model" in overrides and overrides["model"].value != model:
        raise CaseError(
            f"`model` is this command's own ({model}); run another model's case with its own command "
            "or `flightsim run FILE`",
            key="model",
            option=overrides["model"].option,
        )
    scenario = spec.scenario(flags)
    if config is not None:
        case = load_case(config, overrides)
    elif scenario is not None:
        case = bundled_case(model, scenario, overrides)
    else:
        case = default_case(model, overrides)
    if case.model != model:
        raise CaseError(
            f"`model` is {case.model!r}, but this is `flightsim {command_of(model)}`; run it with "
            f"`flightsim {command_of(case.model)} --config {config}` or `flightsim run {config}`",
            key="model",
            file=str(config),
        )
    try:
        return check_expect(case, overrides), overrides
    except CaseError as err:
        raise err.located(file=str(config) if config else "the command line") from None


def command_of(model: str) -> str:
    """The command that runs ``model``'s cases (``flightsim run`` for a model without one)."""
    from flightsim.cli import main

    for name, command in main.commands.items():
        if getattr(command, "model", None) == model:
            return name
    return "run"


@contextlib.contextmanager
def cluster(scheduler: str | None, workers: int | None) -> Iterator[None]:
    """The Dask cluster ``--scheduler`` or ``--workers`` asks for (nothing of Dask without them).

    A scheduler that does not answer and workers that would not give this process's answer
    (:func:`flightsim.integrate.distributed.check_workers`, on connecting or before the first
    compiled batch) are bad input.
    """
    if scheduler is None and workers is None:
        yield
        return
    if scheduler is not None and workers is not None:
        raise click.UsageError(
            "--scheduler and --workers exclude each other: an existing cluster, or a local one."
        )
    from flightsim.integrate import distributed

    stack = contextlib.ExitStack()
    try:
        try:
            stack.enter_context(distributed.cluster(scheduler, workers))
        except ImportError as err:  # Dask is an optional extra
            fail(str(err), EXIT_BAD_INPUT)
        except (OSError, TimeoutError) as err:
            fail(f"--scheduler {scheduler}: no Dask scheduler answers there ({err}).", EXIT_BAD_INPUT)
        except ValueError as err:  # a malformed address, in distributed.cluster's words
            fail(f"--scheduler {scheduler}: {err}.", EXIT_BAD_INPUT)
        with stack:
            yield
    except WorkerMismatch as err:  # on connecting, or before the first compiled batch
        fail(f"--scheduler {scheduler}: {err}", EXIT_BAD_INPUT)


def run_case(
    built: tuple,
    config: Path | None,
    out: Path | None,
    plots: bool,
    rendering=None,
    scheduler: str | None = None,
    workers: int | None = None,
) -> None:
    """Run the case :func:`build` ``built``, print the answer and the checks, write the files,
    exit with the verdict.

    ``rendering`` (a :class:`flightsim.plots.Rendering`) says the figures' format, dpi and title;
    ``scheduler`` and ``workers`` where a large batch runs (:func:`cluster`).
    """
    from flightsim import progress, text
    from flightsim.cases import set_by
    from flightsim.studies import execute

    case, overrides = built
    out = out or Path("out") / case.name
    try:
        with progress.to_stderr(), cluster(scheduler, workers):
            report = execute(
                case, out, plots=plots, rendering=rendering, progress=progress.callback(case.name)
            )
    except CaseError as err:  # a key the run refuses (a trim it cannot find): who set it
        where = str(config) if config else "the command line"
        raise err.located(file=where, option=set_by(err.key or "", overrides)) from None
    say(text.answer(case, report.study))
    for failure in report.study.failures:
        say(f"  FAIL  {failure}")
    for check in report.checks:
        say(f"  {'pass' if check.passed else 'FAIL'}  expect `{check.path}`: {check.detail}")
    say(f"Wrote {out}/: {', '.join(p.name for p in report.files)}")
    if report.removed:
        say(f"Removed what the previous run there left: {', '.join(p.name for p in report.removed)}")
    raise SystemExit(report.exit_code)
