"""Many case files, each into its own folder, with an index of them all (``flightsim run``).

Every file is validated before any case runs; cases then run one after another or in
``jobs`` worker processes, and their lines come back in the order the files were given.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from flightsim.cases import Case, load_case
from flightsim.errors import CaseError, IntegrationError
from flightsim.integrate import pool
from flightsim.output import atomic_write, json_text

STATUS_EXIT = {"passed": 0, "failed": 1, "invalid": 2, "error": 3}


@dataclass
class CaseResult:
    """How one case of a batch went (one entry of ``index.json``)."""

    name: str
    file: str
    model: str
    out_dir: str
    status: str  # passed | failed | invalid | error
    line: str
    checks: list[dict] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    error: str | None = None
    wall_time_s: float = 0.0

    @property
    def exit_code(self) -> int:
        return STATUS_EXIT[self.status]

    def summary_line(self) -> str:
        word = {"passed": "PASS", "failed": "FAIL", "invalid": "INVALID", "error": "ERROR"}[self.status]
        text = f"{word} {self.name}: {self.line}"
        failed = [f"`{c['path']}` {c['detail']}" for c in self.checks if not c["passed"]]
        if failed or self.failures:
            text += "; " + "; ".join([*self.failures, *failed])
        elif self.checks:
            text += f"; {len(self.checks)}/{len(self.checks)} checks passed"
        return text


def case_files(paths: Sequence[str | Path]) -> list[Path]:
    """The case files named by ``paths``: files as given, folders as their ``*.yaml``, sorted."""
    files = []
    for path in map(Path, paths):
        if path.is_dir():
            found = sorted(path.glob("*.yaml"))
            if not found:
                raise CaseError("the folder holds no *.yaml case files", file=str(path))
            files += found
        elif path.exists():
            files.append(path)
        else:
            raise CaseError("no such file or folder", file=str(path))
    return list(dict.fromkeys(files))


def load_all(files: Sequence[Path]) -> list[tuple[Path, Case]]:
    """Validate every file; refuse two cases that would share an output folder."""
    loaded = [(f, load_case(f)) for f in files]
    seen: dict[str, Path] = {}
    for path, case in loaded:
        if case.name in seen:
            raise CaseError(
                f"`name` {case.name!r} is also the name of {seen[case.name]}; "
                "each case needs its own output folder",
                key="name",
                file=str(path),
            )
        seen[case.name] = path
    return loaded


def run_one(path: Path, case: Case, out_root: Path, plots: bool) -> CaseResult:
    """Run one case of a batch; turn its failures into a result instead of an exception."""
    from flightsim import text
    from flightsim.studies import execute

    out_dir = out_root / case.name
    result = CaseResult(case.name, str(path), case.model, str(out_dir), "passed", "")
    started = time.perf_counter()
    try:
        report = execute(case, out_dir, plots=plots)
    except CaseError as err:
        result.status = "invalid"
        result.error = result.line = str(err.located(file=str(path)))
    except IntegrationError as err:
        result.status, result.error, result.line = "error", str(err), str(err)
    else:
        result.line = text.line(case, report.study)
        result.checks = [c.to_plain() for c in report.checks]
        result.failures = list(report.study.failures)
        result.status = "failed" if report.exit_code else "passed"
    result.wall_time_s = time.perf_counter() - started
    return result


def run_all(
    loaded: Sequence[tuple[Path, Case]], out_root: Path, *, jobs: int = 1, plots: bool = True
) -> Iterator[CaseResult]:
    """Run the cases, yielding each result in input order as soon as it and those before it are done."""
    args = [(path, case, out_root, plots) for path, case in loaded]
    if jobs <= 1 or len(args) <= 1:
        for a in args:
            yield run_one(*a)
        return
    with pool.executor(min(jobs, len(args))) as running:  # workers killed if the run stops
        yield from running.map(run_one, *zip(*args, strict=True))


def write_index(out_root: Path, results: Sequence[CaseResult]) -> Path:
    """``index.json``: every case's file, folder, status, checks and error, in input order."""
    from flightsim import __version__

    out_root.mkdir(parents=True, exist_ok=True)
    index = {
        "flightsim_version": __version__,
        "n_cases": len(results),
        "n_passed": sum(r.status == "passed" for r in results),
        "cases": [{**r.__dict__, "exit_code": r.exit_code} for r in results],
    }
    path = out_root / "index.json"
    atomic_write(path, json_text(index).encode())
    return path
