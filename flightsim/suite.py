"""Many case files, each into its own folder, with an index of them all (``flightsim run``).

Every file is validated before any case runs (all of them: every bad file is reported, and
``index.json`` lists them); cases then run one after another or in ``jobs`` worker processes,
and their results come back in the order the files were given. The reports a CI system reads
(:mod:`flightsim.reports`) are written from :func:`index`, the same data as ``index.json``.
A run that stops before its end puts back what it had replaced (:func:`restoring`).
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
import shutil
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from flightsim.cases import Case, Overrides, load_case
from flightsim.errors import CaseError, IntegrationError
from flightsim.integrate import pool
from flightsim.output import atomic_write, json_text, signals_held

STATUS_EXIT = {"passed": 0, "failed": 1, "invalid": 2, "error": 3, "skipped": 0}
STATUS_WORD = {"passed": "PASS", "failed": "FAIL", "invalid": "INVALID", "error": "ERROR", "skipped": "SKIP"}
SUFFIXES = (".yaml", ".yml")


@dataclass
class CaseResult:
    """How one case of a batch went (one entry of ``index.json``)."""

    name: str
    file: str
    model: str | None
    out_dir: str | None
    status: str  # passed | failed | invalid | error | skipped
    line: str = ""
    checks: list[dict] = field(default_factory=list)
    study_failures: list[str] = field(default_factory=list)
    error: str | None = None
    wall_time_s: float = 0.0
    files: list[str] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        return STATUS_EXIT[self.status]

    @property
    def failures(self) -> list[str]:
        """Every reason the case failed: the model's own verdicts, then each failed check."""
        failed = [f"`{c['key']}` {c['detail']}" for c in self.checks if not c["passed"]]
        return [*self.study_failures, *failed]

    def summary_line(self) -> str:
        text = f"{STATUS_WORD[self.status]} {self.name}: {self.line}"
        if self.failures:
            text += "; " + "; ".join(self.failures)
        elif self.checks:
            text += f"; {len(self.checks)}/{len(self.checks)} checks passed"
        return text

    def to_plain(self) -> dict:
        return {
            **{k: v for k, v in self.__dict__.items() if k != "study_failures"},
            "failures": self.failures,
            "study_failures": self.study_failures,
            "exit_code": self.exit_code,
        }


@dataclass
class Loaded:
    """One case file after validation: its case, or why it is invalid."""

    path: Path
    case: Case | None = None
    error: str | None = None

    @property
    def name(self) -> str:
        return self.case.name if self.case is not None else self.path.stem

    def invalid(self) -> CaseResult:
        return CaseResult(
            self.name, str(self.path), None, None, "invalid", self.error or "", error=self.error
        )


def case_files(paths: Sequence[str | Path]) -> tuple[list[Path], list[tuple[Path, str]]]:
    """The case files named by ``paths`` (files as given, folders as their ``*.yaml`` and ``*.yml``,
    sorted), and the files of those folders that were skipped, each with the reason."""
    files, skipped = [], []
    for path in map(Path, paths):
        if path.is_dir():
            found = sorted(
                p for p in path.iterdir() if p.suffix in SUFFIXES and p.is_file() and not _is_hidden(p)
            )
            if not found:
                raise CaseError("the folder holds no *.yaml or *.yml case files", file=str(path))
            files += found
            skipped += [(p, _why_skipped(p)) for p in sorted(path.iterdir()) if p not in found]
        elif path.exists():
            files.append(path)
        else:
            raise CaseError("no such file or folder", file=str(path))
    return list(dict.fromkeys(files)), [(p, why) for p, why in skipped if why]


def _is_hidden(path: Path) -> bool:
    """A hidden file (.gitkeep, an editor's swap file, a tool's .pre-commit-config.yaml)."""
    return path.name.startswith(".")


def _why_skipped(path: Path) -> str | None:
    if _is_hidden(path):
        return None  # skipped quietly
    if path.is_dir():
        return "a folder (folders are not searched recursively)"
    if path.is_symlink() and not path.exists():
        return "a link to nothing"
    if path.suffix in SUFFIXES:
        return "not a regular file"
    return "not a *.yaml or *.yml file"


def validate(path: Path, overrides: Overrides | None = None) -> Case:
    """The case in ``path`` with ``overrides`` (dotted keys, as ``--set`` gives them), validated,
    its ``expect:`` paths included, without running anything."""
    from flightsim.studies import check_expect

    return check_expect(load_case(path, overrides), overrides)


BATCH_FILES = ("index.json", "report.html")
"""What a batch writes in its folder beside the cases' folders: no case may take these names."""


def load_all(files: Sequence[Path], overrides: Overrides | None = None) -> list[Loaded]:
    """Validate every file with ``overrides`` (:func:`validate`); refuse two cases that would share
    an output folder, and a case whose folder would be one of :data:`BATCH_FILES`."""
    loaded = []
    for path in files:
        try:
            loaded.append(Loaded(path, validate(path, overrides)))
        except CaseError as err:
            err = err.located(file=str(path))
            # An option (--set) is named in place of the file: with many files, name both.
            loaded.append(Loaded(path, error=str(err) if err.option is None else f"{path}, {err}"))
    seen: dict[str, Path] = {}
    for item in loaded:
        if item.case is None:
            continue
        why = None
        if item.name in BATCH_FILES:
            why = "is the file a batch writes beside its cases' folders; rename the case"
        elif item.name in seen:
            why = f"is also the name of {seen[item.name]}; each case needs its own output folder"
        else:
            seen[item.name] = item.path
        if why is not None:
            error = CaseError(f"`name` {item.name!r} {why}", key="name", file=str(item.path))
            item.case, item.error = None, str(error)
    return loaded


def select(loaded: Sequence[Loaded], pattern: str | None) -> list[Loaded]:
    """The cases whose name matches ``pattern`` (``-k``): a substring, or a glob if it has ``*?[``,
    case-insensitive either way; every case without a pattern."""
    if not pattern:
        return list(loaded)
    wanted = pattern.lower()
    glob = any(c in wanted for c in "*?[")
    return [
        item
        for item in loaded
        if (fnmatch.fnmatchcase(item.name.lower(), wanted) if glob else wanted in item.name.lower())
    ]


def run_one(path: Path, case: Case, out_root: Path, plots: bool, progress=None, rendering=None) -> CaseResult:
    """Run one case of a batch; turn its failures into a result instead of an exception."""
    from flightsim import text
    from flightsim.studies import execute

    out_dir = out_root / case.name
    result = CaseResult(case.name, str(path), case.model, str(out_dir), "passed")
    started = time.perf_counter()
    try:
        report = execute(case, out_dir, plots=plots, progress=progress, rendering=rendering)
    except CaseError as err:
        result.status = "invalid"
        result.error = result.line = str(err.located(file=str(path)))
    except IntegrationError as err:
        result.status, result.error, result.line = "error", str(err), str(err)
    else:
        result.line = text.line(case, report.study)
        lines = _check_lines(path)
        result.checks = [{**c.numbers(), "line": lines.get(c.path)} for c in report.checks]
        result.study_failures = list(report.study.failures)
        result.files = [p.name for p in report.files]
        result.status = "failed" if report.exit_code else "passed"
    result.wall_time_s = time.perf_counter() - started
    return result


def _check_lines(path: Path) -> dict[str, int]:
    from flightsim.cases.yamlsafe import key_lines

    return {key[len("expect.") :]: n for key, n in key_lines(path).items() if key.startswith("expect.")}


Progress = Callable[[str, float], None]


def run_all(
    loaded: Sequence[Loaded],
    out_root: Path,
    *,
    jobs: int = 1,
    plots: bool = True,
    progress: Progress | None = None,
    rendering=None,
) -> Iterator[CaseResult]:
    """Run the cases, yielding each result in input order as soon as it and those before it are done.

    ``progress(label, fraction)`` hears how much of the whole batch is done, the label naming
    the case that runs. Closing the iterator early (``--fail-fast``) cancels the cases not
    started. ``rendering`` (a :class:`flightsim.plots.Rendering`) says the figures' format, dpi
    and title.
    """
    args = [(item.path, item.case, out_root, plots) for item in loaded]
    n = len(args)
    if jobs <= 1 or n <= 1:
        for i, a in enumerate(args):
            label = f"{a[1].name} (case {i + 1} of {n})"
            tick = None if progress is None else _share(progress, label, i, n)
            yield run_one(*a, progress=tick, rendering=rendering)
        return
    with pool.executor(min(jobs, n)) as running:  # workers killed if the run stops or is closed early
        futures = [running.submit(run_one, *a, rendering=rendering) for a in args]
        for i, future in enumerate(futures):
            if progress is not None:
                progress(f"{i} of {n} cases done", i / n)
            yield future.result()


def _share(progress: Progress, label: str, i: int, n: int):
    def tick(fraction: float) -> None:
        progress(label, (i + min(max(fraction, 0.0), 1.0)) / n)

    return tick


def skipped(item: Loaded, why: str) -> CaseResult:
    """A valid case that did not run (``--fail-fast`` stopped the batch first)."""
    return CaseResult(item.name, str(item.path), item.case.model, None, "skipped", why)


def index(results: Sequence[CaseResult], skipped_files: Sequence[tuple[Path, str]] = ()) -> dict:
    """What ``index.json`` holds: the tally and every case, in input order."""
    from flightsim import __version__

    count = {s: sum(r.status == s for r in results) for s in STATUS_EXIT}
    return {
        "flightsim_version": __version__,
        "n_cases": len(results),
        "n_passed": count["passed"],
        "n_failed": count["failed"],
        "n_invalid": count["invalid"],
        "n_error": count["error"],
        "n_skipped": count["skipped"],
        "exit_code": max((r.exit_code for r in results), default=0),
        "wall_time_s": sum(r.wall_time_s for r in results),
        "skipped_files": [{"file": str(p), "reason": why} for p, why in skipped_files],
        "cases": [r.to_plain() for r in results],
    }


def write_index(out_root: Path, data: dict) -> Path:
    """Write ``data`` (:func:`index`) as ``out_root/index.json``, atomically."""
    out_root.mkdir(parents=True, exist_ok=True)
    path = out_root / "index.json"
    atomic_write(path, json_text(data).encode())
    return path


@contextlib.contextmanager
def restoring(paths: Sequence[Path]) -> Iterator[None]:
    """Within the block ``paths`` (case folders, ``index.json``, ...) may be replaced; if it ends
    with an exception (Ctrl-C, SIGTERM, a full disk) they are put back as they were.

    Each path that exists is first copied beside itself as a hidden backup of hard links
    (``.NAME.PID.flightsim-backup``: the writer replaces files by renames and never rewrites
    one, so a link keeps the old file), deleted when the block ends normally. On an exception
    each path is swapped back by renames and the paths that did not exist are deleted, with
    Ctrl-C and SIGTERM held off meanwhile; the folders that held them are removed too if the
    block created them and they are left empty. Worker processes that write into ``paths``
    must be stopped before the block ends.
    """
    paths = [Path(p) for p in paths]
    created = _missing_folders(paths)
    backups = {path: _backup(path) for path in paths if os.path.lexists(path)}
    try:
        yield
    except BaseException:
        with signals_held():
            for path in paths:
                _put_back(path, backups.get(path))
            for folder in created:
                with contextlib.suppress(OSError):
                    folder.rmdir()
        raise
    for backup in backups.values():
        _remove(backup)


def _missing_folders(paths: Sequence[Path]) -> list[Path]:
    """The folders above ``paths`` that do not exist yet, deepest first."""
    missing: dict[Path, None] = {}
    for path in paths:
        for parent in path.parents:
            if parent.exists():
                break
            missing[parent] = None
    return sorted(missing, key=lambda p: len(p.parts), reverse=True)


def _hidden(path: Path, what: str) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.flightsim-{what}")


def _link(source: str, target: str) -> None:
    try:
        os.link(source, target, follow_symlinks=False)
    except OSError:  # a file system without hard links
        shutil.copy2(source, target, follow_symlinks=False)


def _backup(path: Path) -> Path:
    backup = _hidden(path, "backup")
    _remove(backup)
    if path.is_dir() and not path.is_symlink():
        shutil.copytree(path, backup, symlinks=True, copy_function=_link)
    else:
        _link(str(path), str(backup))
    return backup


def _put_back(path: Path, backup: Path | None) -> None:
    """``path`` as its ``backup`` holds it (renamed into place), or gone if it had none."""
    if backup is None:
        _remove(path)
        return
    discarded = _hidden(path, "discard")
    if os.path.lexists(path):
        _remove(discarded)
        os.rename(path, discarded)
    os.rename(backup, path)
    _remove(discarded)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif os.path.lexists(path):
        path.unlink()
