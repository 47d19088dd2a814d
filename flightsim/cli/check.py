"""``flightsim check``: validate case files and their ``expect:`` paths without running anything."""

from __future__ import annotations

import click

from flightsim.cli._options import PathArg, merged, set_option
from flightsim.cli._run import EXIT_BAD_INPUT, reports_errors


@click.command("check")
@click.argument("cases", nargs=-1, required=True, type=PathArg())
@click.option("-q", "--quiet", is_flag=True, help="Print only the files that are not valid.")
@set_option("dispersion.n=1000000")
@reports_errors
def command(cases, quiet, settings):
    """Validate case files (a folder: every *.yaml and *.yml in it) as `run` does, running nothing.

    Every key and every `expect:` path is checked against what the case's study will give,
    with the --set keys; exit 2 if a file is not valid, with every error.
    """
    from flightsim import suite

    files, skipped_files = suite.case_files(cases)
    for path, why in skipped_files:
        click.echo(f"skipped {path}: {why}", err=True)
    loaded = suite.load_all(files, merged(settings))
    bad = [item for item in loaded if item.error]
    for item in loaded:
        if item.error:
            click.echo(f"INVALID {item.name}: {item.path}", err=False)
            click.echo(f"Error: {item.error}", err=True)
        elif not quiet:
            n = len(item.case.expect)
            click.echo(f"ok {item.name}: {item.path}, {n} check{'' if n == 1 else 's'}")
    click.echo(f"{len(loaded) - len(bad)}/{len(loaded)} case files valid")
    raise SystemExit(EXIT_BAD_INPUT if bad else 0)
