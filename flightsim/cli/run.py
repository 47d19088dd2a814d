"""``flightsim run``: case files (or folders of them), one line per case, and an index."""

from __future__ import annotations

from pathlib import Path

import click

from flightsim.cli._options import cluster_options, plots_option
from flightsim.cli._run import cluster, reports_errors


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
@cluster_options
@reports_errors
def command(cases, out, jobs, no_plots, scheduler, workers):
    """Run case files (a folder: every *.yaml in it), one line per case; exit 1 if a check fails."""
    from flightsim import progress, suite

    if jobs > 1 and (scheduler or workers):
        raise click.UsageError("--jobs runs cases in local processes; with a Dask cluster give --jobs 1.")
    loaded = suite.load_all(suite.case_files(cases))
    results = []
    with progress.to_stderr(), cluster(scheduler, workers):
        for result in suite.run_all(loaded, out, jobs=jobs, plots=not no_plots):
            progress.clear()
            click.echo(result.summary_line())
            if result.error:
                click.echo(f"Error: {result.error}", err=True)
            results.append(result)
    index = suite.write_index(out, results)
    passed = sum(r.status == "passed" for r in results)
    click.echo(f"{passed}/{len(results)} cases passed; index in {index}", err=True)
    raise SystemExit(max(r.exit_code for r in results))
