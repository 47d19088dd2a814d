"""``flightsim run``: case files (or folders of them), one line per case, and an index."""

from __future__ import annotations

from pathlib import Path

import click

from flightsim.cli._options import plots_option
from flightsim.cli._run import reports_errors, say


@click.command("run")
@click.argument("cases", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("out"),
    show_default=True,
    metavar="DIR",
    help="Folder for the cases' folders and index.json.",
)
@click.option(
    "--jobs",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Cases run in parallel processes.",
)
@plots_option
@reports_errors
def command(cases, out, jobs, no_plots):
    """Run case files (a folder: every *.yaml in it), one line per case; exit 1 if a check fails."""
    from flightsim import progress, suite

    loaded = suite.load_all(suite.case_files(cases))
    results = []
    with progress.to_stderr():
        for result in suite.run_all(loaded, out, jobs=jobs, plots=not no_plots):
            progress.clear()
            say(result.summary_line())
            if result.error:
                click.echo(f"Error: {result.error}", err=True)
            results.append(result)
    index = suite.write_index(out, results)
    passed = sum(r.status == "passed" for r in results)
    click.echo(f"{passed}/{len(results)} cases passed; index in {index}", err=True)
    raise SystemExit(max(r.exit_code for r in results))
