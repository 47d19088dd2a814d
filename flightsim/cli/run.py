"""``flightsim run``: case files (or folders of them), one line per case, an index and CI reports.

What a batch writes besides the cases' folders: ``DIR/index.json`` and ``DIR/report.html``
always, JUnit XML with ``--junit``, and under GitHub Actions annotations and a step summary
(:mod:`flightsim.reports`).
"""

from __future__ import annotations

import os
from pathlib import Path

import click

from flightsim.cli._options import PathArg, cluster_options, figure_options, merged, plots_option, set_option
from flightsim.cli._run import EXIT_BAD_INPUT, cluster, fail, reports_errors, say


@click.command("run")
@click.argument("cases", nargs=-1, required=True, type=PathArg())
@click.option(
    "--out",
    type=PathArg(file_okay=False),
    default=Path("out"),
    show_default=True,
    metavar="DIR",
    help="Folder for the cases' folders, index.json and report.html.",
)
@click.option(
    "--jobs",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Cases run in parallel processes.",
)
@click.option(
    "-k",
    "pattern",
    metavar="PATTERN",
    help="Run only the cases whose name contains PATTERN (a glob if it has * ? or [); case-insensitive.",
)
@click.option("--fail-fast", "-x", is_flag=True, help="Stop at the first case that does not pass.")
@click.option(
    "--junit",
    type=PathArg(dir_okay=False),
    metavar="FILE",
    help="Also write JUnit XML (one testcase a case) to FILE, making its folders.",
)
@click.option("-q", "--quiet", count=True, help="Print only the cases that did not pass, and the tally.")
@click.option("-v", "--verbose", count=True, help="Also print every check of every case.")
@set_option("dispersion.n=1000000")
@plots_option
@figure_options
@cluster_options
@reports_errors
def command(
    cases,
    out,
    jobs,
    pattern,
    fail_fast,
    junit,
    quiet,
    verbose,
    settings,
    no_plots,
    rendering,
    scheduler,
    workers,
):
    """Run case files (a folder: every *.yaml and *.yml in it), one line per case; exit 1 if a check fails.

    Every file is validated first, with the --set keys: if one is bad, nothing runs (exit 2).
    """
    from flightsim import progress, suite
    from flightsim.output import check_writable
    from flightsim.reports import github

    if jobs > 1 and (scheduler or workers):
        raise click.UsageError("--jobs runs cases in local processes; with a Dask cluster give --jobs 1.")
    files, skipped_files = suite.case_files(cases)
    for path, why in skipped_files:
        click.echo(f"skipped {path}: {why}", err=True)
    loaded = suite.load_all(files, merged(settings))
    names = [item.name for item in loaded if item.case is not None]
    check_writable(out, folder=True)  # these now, not after the batch has run
    if junit is not None:
        _check_junit(junit, out, names, files)
        check_writable(junit, folder=False)
    if github.active(os.environ) and os.environ.get("GITHUB_STEP_SUMMARY"):
        _check_step_summary(os.environ["GITHUB_STEP_SUMMARY"], out, names, files, junit)
    verbosity = verbose - quiet
    # A run stopped before its end (Ctrl-C, SIGTERM) leaves DIR as it was.
    written = [out / name for name in names]
    written += [out / name for name in suite.BATCH_FILES] + ([junit] if junit else [])
    with suite.restoring(written):
        if any(item.error for item in loaded):
            results = [
                item.invalid() if item.error else suite.skipped(item, "not run: a case file is invalid")
                for item in loaded
            ]
            for result in results:
                _print(result, verbosity)
        else:
            chosen = suite.select(loaded, pattern)
            if not chosen:
                names = ", ".join(item.name for item in loaded)
                fail(f"no case name matches -k {pattern!r} (the cases are {names}).", EXIT_BAD_INPUT)
            for item in chosen:
                check_writable(out / item.name, folder=True)
            with progress.to_stderr(), cluster(scheduler, workers):
                results = _run(suite, chosen, out, jobs, not no_plots, fail_fast, verbosity, rendering)
        code = _finish(suite, results, skipped_files, out, junit)
    raise SystemExit(code)


def _check_junit(junit: Path, out: Path, names: list[str], files: list[Path]) -> None:
    """Refuse a ``--junit`` file that :func:`_clash` finds in the batch's way. (An existing folder
    is click's to refuse.)"""
    why = _clash(junit, out, names, files)
    if why is not None:
        raise click.BadParameter(f"{junit} {why}", param_hint="'--junit'")


def _clash(path: Path, out: Path, names: list[str], files: list[Path]) -> str | None:
    """Why a file the batch writes beside its folder (``--junit``, GitHub's step summary) cannot
    be ``path``, with what to do: it is one of the case ``files``, ``DIR`` or above it, or
    something the batch itself writes (``DIR/index.json``, ``DIR/report.html``, anything in a
    case's folder), and one would overwrite the other. None if it can be."""
    from flightsim import suite

    target, folder = Path(os.path.realpath(path)), Path(os.path.realpath(out))  # realpath: no loop error
    if any(target == Path(os.path.realpath(file)) for file in files):
        return "is one of the case files the batch reads; give another path"
    if folder.is_relative_to(target):
        return f"is the batch's folder {out}, or above it; give a file"
    if any(target.is_relative_to(folder / name) for name in (*suite.BATCH_FILES, *names)):
        return (
            f"is among what the batch writes in {out} ({', '.join(suite.BATCH_FILES)}, the cases' "
            "folders); give another path"
        )
    return None


def _check_step_summary(path: str, out: Path, names: list[str], files: list[Path], junit) -> None:
    """GitHub's step summary is appended to when the batch ends: refuse one in the batch's way
    (:func:`_clash`, or the ``--junit`` file), then open it so now (GitHub makes the file; without
    a reader, a pipe refuses at once rather than wait)."""
    same = junit is not None and os.path.realpath(path) == os.path.realpath(junit)
    why = "is the --junit file; give another path" if same else _clash(Path(path), out, names, files)
    if why is not None:
        fail(f"GITHUB_STEP_SUMMARY (the step summary) names {path}, which {why}.", EXIT_BAD_INPUT)
    try:
        os.close(os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NONBLOCK, 0o666))
    except OSError as err:
        why = f"cannot append to {path}, the step summary GITHUB_STEP_SUMMARY names: {err.strerror or err}."
        fail(why, EXIT_BAD_INPUT)


def _run(suite, chosen, out, jobs, plots, fail_fast, verbosity, rendering) -> list:
    from flightsim import progress

    results = []
    batch = suite.run_all(chosen, out, jobs=jobs, plots=plots, progress=progress.report, rendering=rendering)
    try:
        for result in batch:
            progress.clear()
            _print(result, verbosity)
            results.append(result)
            if fail_fast and result.status != "passed":
                batch.close()
                why = f"not run: --fail-fast stopped the batch after {result.name}"
                for item in chosen[len(results) :]:
                    results.append(suite.skipped(item, why))
                    _print(results[-1], verbosity)
                break
    finally:
        batch.close()  # a signal while printing: the workers stop before the folder is put back
    return results


def _print(result, verbosity: int) -> None:
    if verbosity >= 0 or result.status not in ("passed", "skipped"):
        say(result.summary_line())
    if verbosity > 0:
        for check in result.checks:
            click.echo(
                f"  {'pass' if check['passed'] else 'FAIL'}  expect `{check['key']}`: {check['detail']}"
            )
    if result.error:
        click.echo(f"Error: {result.error}", err=True)


def _finish(suite, results, skipped_files, out: Path, junit: Path | None) -> int:
    """Write the index and the reports; print the tally; return the exit code."""
    from flightsim.reports import github, html
    from flightsim.reports import junit as junit_xml

    data = suite.index(results, skipped_files)
    index = suite.write_index(out, data)
    written = [f"index in {index}", f"report in {html.write(out, data)}"]
    if junit is not None:
        written.append(f"JUnit XML in {junit_xml.write(junit, data)}")
    if github.active(os.environ):
        for line in github.annotations(data):
            click.echo(line)
        if os.environ.get("GITHUB_STEP_SUMMARY"):
            github.append_summary(Path(os.environ["GITHUB_STEP_SUMMARY"]), data)
    others = [f"{data[f'n_{s}']} {word}" for s, word in _TALLY if data[f"n_{s}"]]
    tally = ", ".join([f"{data['n_passed']}/{data['n_cases']} cases passed", *others])
    say(f"{tally}; {', '.join(written)}")
    return data["exit_code"]


_TALLY = (
    ("failed", "failed"),
    ("invalid", "invalid"),
    ("error", "with a numerical failure"),
    ("skipped", "skipped"),
)
