"""Running a case end to end: the model's study, ``expect:`` checks, then every file written at once.

:func:`study` runs a case and returns a :class:`Study` (numbers, tables, and what the words
and figures are drawn from); :func:`judge` adds the verdict of the case's ``expect:``
checks; :func:`execute` does both and writes every file through the one writer. The words
come from :mod:`flightsim.text` and the figures from :mod:`flightsim.plots`, rendered from
the study, so nothing here formats a sentence.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from flightsim import models
from flightsim.errors import CaseError

Progress = Callable[[float], None]


@dataclass
class Study:
    """What a study of a case computed.

    Attributes
    ----------
    kind : str
        ``flight``, ``sweep`` or ``dispersion`` (every ODE model), or a model's own kind
        (``cl_sweep``, ``tune``); the text and plot layers render each kind.
    results : dict
        ``summary.json``'s ``results``.
    solver : dict
        ``summary.json``'s ``solver``: how it was computed.
    tables : dict
        CSV file name to its columns (name to a sequence), in order.
    documents : dict
        JSON file name to its content: files besides ``summary.json`` (a linear model, say).
    data : object
        What the words and figures are drawn from (a trajectory, a batch, a tuning ...).
    failures : list of str
        The study's own verdicts against its specification (tuned gains that miss their spec,
        say): like a failed ``expect:`` check, any of them makes the run exit 1.
    """

    kind: str
    results: dict
    solver: dict
    tables: dict[str, dict] = field(default_factory=dict)
    documents: dict[str, object] = field(default_factory=dict)
    data: object = None
    failures: list[str] = field(default_factory=list)


def check_expect(case, overrides=None, file=None):
    """``case``, once its ``expect:`` paths are known to be among the results its run will have
    (:func:`flightsim.cases.expect.check_paths`): a typo is refused before anything runs, naming
    the option of ``overrides`` (dotted keys, as :func:`flightsim.cases.load_case` takes them)
    that set the path, if one did, else the case's ``file``, if given.

    Raises
    ------
    CaseError
        A path that no result of the run will have, with the nearest that it will.
    """
    from flightsim.cases import set_by
    from flightsim.cases.expect import check_paths
    from flightsim.studies.paths import result_paths

    if not case.expect.checks:
        return case  # no need of the paths (a model's may take some working out)
    try:
        check_paths(case.expect, result_paths(case))
    except CaseError as err:
        raise err.located(file=file, option=set_by(err.key or "", overrides)) from None
    return case


def study(case, progress: Progress | None = None) -> Study:
    """Run ``case`` through its model's study; writes nothing.

    ``progress(fraction)`` is told how far a long batch has come.
    """
    from flightsim.studies import flight

    model = models.get(case.model)
    if model.study is not None:
        found = model.study(case, progress)
        if found is not None:
            return found
    return flight.run(model, case, progress)


@dataclass
class Report:
    """A finished run: the case, its study, the verdict of each check, the files written."""

    case: object
    study: Study
    checks: list
    files: list[Path] = field(default_factory=list)
    removed: list[Path] = field(default_factory=list)

    @property
    def failed(self) -> list:
        return [c for c in self.checks if not c.passed]

    @property
    def exit_code(self) -> int:
        return 1 if self.failed or self.study.failures else 0


def judge(case, found: Study) -> Report:
    """``found`` with the verdicts of ``case``'s ``expect:`` checks."""
    from flightsim.cases.expect import evaluate

    return Report(case, found, evaluate(case.expect, found.results))


def summary(report: Report, files: list[str]) -> dict:
    """``summary.json``: version, resolved case, results, solver, checks and the files of the run."""
    from flightsim import __version__
    from flightsim.schema import to_plain

    return {
        "flightsim_version": __version__,
        "case": to_plain(report.case),
        "results": report.study.results,
        "solver": report.study.solver,
        "expect": [c.to_plain() for c in report.checks],
        "files": [*files, "summary.json"],
    }


def execute(
    case,
    out_dir: str | Path,
    *,
    plots: bool = True,
    rendering=None,
    progress: Progress | None = None,
) -> Report:
    """Run ``case``, judge its ``expect:`` checks and write every result file into ``out_dir``.

    Nothing is written unless everything succeeded: an error in the model, in a check's path or
    in a figure leaves ``out_dir`` as it was; an ``out_dir`` that cannot be written is refused
    (OSError) before the case runs. ``rendering`` (a :class:`flightsim.plots.Rendering`) says
    the figures' format, dpi and title.
    """
    from flightsim.output import check_writable

    check_writable(out_dir, folder=True)
    return write(judge(case, study(case, progress)), out_dir, plots=plots, rendering=rendering)


def write(report: Report, out_dir: str | Path, *, plots: bool = True, rendering=None) -> Report:
    """Write ``report``'s tables, figures and ``summary.json`` into ``out_dir``, all or nothing.

    Files that an earlier run listed in the folder's ``summary.json`` and this run does not
    write (its plots, on a rerun with ``--no-plots``) are removed once this run's files are in
    place, so the folder never mixes two runs: Ctrl-C and SIGTERM wait while the files are
    renamed into place and the old ones removed, so a stopped run leaves one run or the other.
    """
    from flightsim import plots as drawing
    from flightsim.output import Outputs, signals_held

    rendering = rendering or drawing.Rendering()
    out_dir = Path(out_dir)
    previous = _previous_files(out_dir)
    with Outputs(out_dir) as out:
        for name, table in report.study.tables.items():
            out.write_table(name, table)
        for name, document in report.study.documents.items():
            out.write_json(name, document)
        if plots:
            for name, draw in drawing.figures(report.case, report.study).items():
                figure = drawing.render(draw, rendering)
                out.write_figure(rendering.file_name(name), figure, rendering.dpi, rendering.format)
        written = summary(report, out.names)
        out.write_json("summary.json", written)
        with signals_held():
            report.files = list(out.commit())
            report.removed = _remove_stale(out_dir, previous - set(written["files"]))
    return report


def _remove_stale(out_dir: Path, names: set[str]) -> list[Path]:
    removed = []
    for name in sorted(names):
        stale = out_dir / name
        if stale.is_file():
            stale.unlink()
            removed.append(stale)
    return removed


def _previous_files(folder: Path) -> set[str]:
    """Names of the files the run before wrote into ``folder`` (plain names only), from its summary."""
    import json

    try:
        listed = json.loads((folder / "summary.json").read_text(encoding="utf-8")).get("files", [])
    except (OSError, ValueError, AttributeError):
        return set()
    if not isinstance(listed, list):
        return set()
    return {n for n in listed if isinstance(n, str) and n == Path(n).name and n not in ("", ".", "..")}
