"""The one writer of result files: CSV, JSON and figures, each written atomically.

:class:`Outputs` stages every file of a run under a hidden temporary name in the output folder
and renames them into place only when the whole run has succeeded, so a failed run leaves no
result files behind and a reader never sees a half-written one.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import signal
import socket
import tempfile
import threading
import time
import weakref
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from types import TracebackType

import numpy as np

CSV_CHUNK_ROWS = 20_000
"""Rows formatted at a time: a 2,000,000-row table is never held as text whole."""


def csv_text(columns: Mapping[str, Sequence]) -> str:
    """Columns of equal length as CSV text: a header row, then numbers at full precision.

    Floats are written with 15 significant digits, booleans as ``true``/``false`` and missing
    values (None or NaN) as empty fields.
    """
    text = io.StringIO()
    write_csv_to(text, columns)
    return text.getvalue()


def write_csv_to(handle, columns: Mapping[str, Sequence], header: bool = True) -> None:
    """Write :func:`csv_text` of ``columns`` to the text ``handle``, :data:`CSV_CHUNK_ROWS` rows at
    a time; without its header row if ``header`` is false (more rows of a table begun)."""
    names = list(columns)
    lengths = {name: len(columns[name]) for name in names}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"columns differ in length: {lengths}")
    rows = next(iter(lengths.values()), 0)
    if header:
        handle.write(",".join(names) + "\n")
    for start in range(0, rows, CSV_CHUNK_ROWS):
        cells = [_cells(columns[name][start : start + CSV_CHUNK_ROWS]) for name in names]
        handle.write("\n".join(map(",".join, zip(*cells, strict=True))) + "\n")


def _cells(values: Sequence) -> list[str]:
    """:func:`_cell` of each value; numpy float, int and bool arrays without a call per value."""
    if isinstance(values, np.ndarray):
        if values.dtype.kind == "f":
            return ["" if v != v else f"{v:.15g}" for v in values.tolist()]
        if values.dtype.kind == "b":
            return ["true" if v else "false" for v in values.tolist()]
        if values.dtype.kind in "iu":
            return [str(v) for v in values.tolist()]
    return [_cell(v) for v in values]


PARQUET_GROUP_ROWS = 131_072
"""Rows of one Parquet row group."""
PARQUET_MIN_ROWS = 100_000
"""A per-case table of this many rows or more is written as Parquet when pyarrow is installed."""
PER_CASE_TABLES = ("sweep.csv", "dispersion.csv")
"""The tables of one row per case, which may be written as Parquet (a ``timeseries.csv`` stays
CSV, however long: its format is the SPEC's)."""


def _pyarrow():
    """pyarrow's parquet module, or None (it is optional: ``flightsim[distributed]``)."""
    try:
        import pyarrow.parquet
    except ImportError:
        return None
    return pyarrow.parquet


def table_name(name: str, rows: int) -> str:
    """The file a table called ``name`` (``dispersion.csv``) of ``rows`` rows is written to."""
    if name in PER_CASE_TABLES and rows >= PARQUET_MIN_ROWS and _pyarrow() is not None:
        return name[: -len(".csv")] + ".parquet"
    return name


class TableRows:
    """A table of ``rows`` rows given a block of rows at a time (:meth:`append`, columns of
    equal length), for a per-case table too long to hold.

    A table of fewer than :data:`PARQUET_MIN_ROWS` rows is held and :meth:`done` returns its
    columns; a longer one goes to a :class:`SpooledTable` as its rows come.
    """

    def __init__(self, rows: int):
        self.spool = SpooledTable() if rows >= PARQUET_MIN_ROWS else None
        self.blocks: list[Mapping[str, Sequence]] = []

    def append(self, columns: Mapping[str, Sequence]) -> None:
        if self.spool is not None:
            self.spool.append(columns)
        else:
            self.blocks.append(columns)

    def done(self) -> Mapping[str, Sequence]:
        """The table: its columns, or the :class:`SpooledTable` holding them."""
        if self.spool is not None:
            return self.spool
        names = list(self.blocks[0]) if self.blocks else []
        return {name: np.concatenate([np.asarray(b[name]) for b in self.blocks]) for name in names}


SPOOL_PREFIX = "flightsim-table-"
STALE_SPOOL_S = 3600.0
"""A spool folder untouched this long whose process is gone is removed by the next spool."""


def spool_folder() -> Path:
    """A new folder for a :class:`SpooledTable` under ``TMPDIR``, named for this machine and
    process (``flightsim-table-<host>-<pid>-*``).

    A run killed by SIGKILL cannot delete its folder (hundreds of MB for millions of draws), so
    the next one removes the folders of this machine's processes that are gone, if untouched for
    :data:`STALE_SPOOL_S` (a live run appends a window at least every few minutes; the hour
    spares a run in another PID namespace that shares the folder and the host name).
    """
    tag, root = _spool_tag(), Path(tempfile.gettempdir())
    if os.name == "posix":  # os.kill(pid, 0) asks whether pid lives only there
        for old in root.glob(f"{tag}*-*"):
            pid = old.name[len(tag) :].split("-", 1)[0]
            if pid.isdigit() and not _alive(int(pid)) and _untouched(old, STALE_SPOOL_S):
                shutil.rmtree(old, ignore_errors=True)
    return Path(tempfile.mkdtemp(prefix=f"{tag}{os.getpid()}-", dir=root))


def remove_spools(pids: Iterable[int]) -> None:
    """Remove the spool folders (:func:`spool_folder`) of this machine's processes ``pids``, which
    the caller has killed: a worker process stopped mid-job leaves them (a pool's, on Ctrl-C)."""
    tag, root = _spool_tag(), Path(tempfile.gettempdir())
    for pid in pids:
        for folder in root.glob(f"{tag}{pid}-*"):
            shutil.rmtree(folder, ignore_errors=True)


def _spool_tag() -> str:
    return f"{SPOOL_PREFIX}{''.join(c if c.isalnum() else '_' for c in socket.gethostname())}-"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError, ValueError):  # another user's (PermissionError), or no pid
        return True
    return True


def _untouched(folder: Path, seconds: float) -> bool:
    """Whether nothing in ``folder`` (nor the folder) has changed for ``seconds``."""
    try:
        newest = max([folder.stat().st_mtime, *(f.stat().st_mtime for f in folder.iterdir())])
    except OSError:
        return False
    return time.time() - newest > seconds


class SpooledTable(Mapping):
    """A table kept in a temporary folder, one file of raw values per column, appended a block of
    rows at a time; deleted with this object.

    The writer reads it back a block at a time (:meth:`blocks`, :meth:`Outputs.write_table`), so
    writing it never holds it whole either; as a mapping, each column reads back whole (column
    name to ndarray, every value as it was given).
    """

    def __init__(self):
        self.folder = spool_folder()
        self._finalizer = weakref.finalize(self, shutil.rmtree, self.folder, ignore_errors=True)
        self.dtypes: dict[str, np.dtype] = {}
        self.rows = 0

    def append(self, columns: Mapping[str, Sequence]) -> None:
        arrays = {key: np.asarray(values) for key, values in columns.items()}
        if not self.dtypes:
            self.dtypes = {key: a.dtype for key, a in arrays.items()}
        elif list(arrays) != list(self.dtypes):
            raise ValueError(f"columns {list(arrays)} given to a table of {list(self.dtypes)}")
        for k, (key, a) in enumerate(arrays.items()):
            with (self.folder / str(k)).open("ab") as handle:
                handle.write(np.ascontiguousarray(a, dtype=self.dtypes[key]).tobytes())
        self.rows += len(next(iter(arrays.values()), ()))

    def blocks(self, rows: int = PARQUET_GROUP_ROWS) -> Iterator[dict[str, np.ndarray]]:
        """The table ``rows`` rows at a time."""
        for start in range(0, self.rows, rows):
            count = min(rows, self.rows - start)
            yield {key: self._read(key, start, count) for key in self.dtypes}

    def _read(self, key: str, start: int = 0, count: int = -1) -> np.ndarray:
        dtype = self.dtypes[key]
        path = self.folder / str(list(self.dtypes).index(key))
        return np.fromfile(path, dtype=dtype, count=count, offset=start * dtype.itemsize)

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self.dtypes:
            raise KeyError(key)
        return self._read(key)

    def __iter__(self) -> Iterator[str]:
        return iter(self.dtypes)

    def __len__(self) -> int:
        return len(self.dtypes)


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    value = float(value)
    return "" if math.isnan(value) else f"{value:.15g}"


def json_text(data: object) -> str:
    """Pretty JSON; numpy scalars become numbers, non-finite floats become null."""
    return json.dumps(_jsonable(data), indent=2, allow_nan=False) + "\n"


def _jsonable(value: object) -> object:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_jsonable(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def _file_mode() -> int:
    """The mode a plain ``open()`` would give a new file (mkstemp's is 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_FILE_MODE = _file_mode()


def check_writable(path: str | Path, *, folder: bool) -> None:
    """Raise now the OSError that writing ``path`` (a folder of results, or a file) would meet
    at the end of a run.

    Folders that do not exist yet are fine (the writer makes them): the test is of the nearest
    one that does, which must be a writable folder on a writable file system. A path of the
    wrong kind (a file given for a folder, or the reverse) is refused, as is a symbolic link to
    nothing on the way, and a file that is not a regular one (a terminal, a pipe) or is a link
    to a process's file (``/dev/stdout``): a result replaces its file by a rename
    (:func:`atomic_write`), which would replace the link itself.
    """
    import errno

    path = Path(path)

    def refused(code: int, why: str | None = None) -> OSError:
        return OSError(code, why or os.strerror(code), str(path))

    if path.exists():
        if folder != path.is_dir():
            raise refused(errno.ENOTDIR if folder else errno.EISDIR)
        if not folder and not (path.is_file() and _ordinary(path)):
            why = "not a regular file, or a link to a process's file (a result replaces its file by a rename)"
            raise refused(errno.EINVAL, why)
        holder = path if folder else path.parent
    else:
        on_the_way = [path] if folder else []
        for holder in [*on_the_way, *path.parents]:  # ends at "." or "/", which exist
            if holder.exists():
                break
            if os.path.lexists(holder):  # a link to nothing, or a loop of links
                raise refused(errno.ENOENT, f"{holder} is a symbolic link to nothing (or a loop of links)")
    if not holder.is_dir():
        raise refused(errno.ENOTDIR)
    if not os.access(holder, os.W_OK | os.X_OK):
        read_only = os.statvfs(holder).f_flag & os.ST_RDONLY
        raise refused(errno.EROFS if read_only else errno.EACCES)


def _ordinary(path: Path) -> bool:
    """Whether ``path`` is no link into ``/proc`` (``/dev/stdout``, ``/dev/fd/1``: a process's file)."""
    for p in (path, path.parent):
        if os.path.realpath(p).startswith("/proc/") or (
            p.is_symlink() and os.readlink(p).startswith("/proc/")
        ):
            return False
    return True


def _named_as(err: OSError, path: Path) -> OSError:
    """``err`` of the file the user asked for, ``path``, not of its temporary's name."""
    return OSError(err.errno, err.strerror, str(path))


def _temporary(folder: Path, name: str) -> tuple[int, str]:
    """A new temporary file beside ``folder / name`` (its descriptor and path)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
    except OSError as err:
        raise _named_as(err, folder / name) from None
    os.chmod(tmp, _FILE_MODE)
    return fd, tmp


def atomic_write(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename (which
    replaces a symbolic link there, not its target: :func:`flightsim.suite.restoring` can put
    the link back)."""
    path = Path(path)
    fd, tmp = _temporary(path.parent, path.name)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise _named_as(err, path) from None
        raise


class Outputs:
    """The result files of one run, committed together.

    Use as a context manager: files added inside the block are renamed into ``folder`` when it
    ends normally, and deleted (with ``folder`` itself, if this run created it and it is left
    empty) when it ends with an exception.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self._staged: dict[str, Path] = {}
        self._created: list[Path] = []
        self.written: list[Path] = []

    def __enter__(self) -> Outputs:
        missing = []
        for parent in (self.folder, *self.folder.parents):
            if parent.exists():
                break
            missing.append(parent)
        self.folder.mkdir(parents=True, exist_ok=True)
        self._created = missing
        return self

    def __exit__(self, kind: type | None, error: BaseException | None, tb: TracebackType | None) -> None:
        if kind is None:
            self.commit()
            return
        finals = {str(tmp): self.folder / name for name, tmp in self._staged.items()}
        self.discard()
        if isinstance(error, OSError) and error.filename in finals:  # writing a staged file
            raise _named_as(error, finals[error.filename]) from None

    def _stage(self, name: str) -> Path:
        if name in self._staged:
            raise ValueError(f"`{name}` is written twice in one run")
        fd, tmp = _temporary(self.folder, name)
        os.close(fd)
        self._staged[name] = Path(tmp)
        return Path(tmp)

    def write_bytes(self, name: str, data: bytes) -> None:
        self._stage(name).write_bytes(data)

    def write_text(self, name: str, text: str) -> None:
        self.write_bytes(name, text.encode("utf-8"))

    def write_json(self, name: str, data: object) -> None:
        self.write_text(name, json_text(data))

    def write_csv(self, name: str, columns: Mapping[str, Sequence]) -> None:
        """Stream ``columns`` as CSV (:func:`csv_text`'s format) into the staged file."""
        self._write_csv_blocks(name, [columns])

    def write_table(self, name: str, columns: Mapping[str, Sequence]) -> str:
        """Write ``columns`` as CSV, or as Parquet if a long per-case table (:func:`table_name`);
        returns the file's name.

        A :class:`SpooledTable` is read back and written a block of rows at a time.
        """
        if isinstance(columns, SpooledTable):
            rows, blocks = columns.rows, columns.blocks()
        else:
            rows, blocks = len(next(iter(columns.values()), ())), [columns]
        chosen = table_name(name, rows)
        if chosen == name:
            self._write_csv_blocks(name, blocks)
        else:
            self._write_parquet_blocks(chosen, blocks)
        return chosen

    def _write_csv_blocks(self, name: str, blocks: Iterable[Mapping[str, Sequence]]) -> None:
        with self._stage(name).open("w", encoding="utf-8", newline="") as handle:
            for k, columns in enumerate(blocks):
                write_csv_to(handle, columns, header=k == 0)

    def _write_parquet_blocks(self, name: str, blocks: Iterable[Mapping[str, Sequence]]) -> None:
        """Write ``blocks`` of rows as one Parquet file, in row groups of :data:`PARQUET_GROUP_ROWS` rows."""
        import pyarrow

        path, writer = self._stage(name), None
        try:
            for columns in blocks:
                arrays = {key: np.asarray(values) for key, values in columns.items()}
                if writer is None:
                    schema = pyarrow.table({key: a[:0] for key, a in arrays.items()}).schema
                    writer = _pyarrow().ParquetWriter(path, schema)
                n, size = len(next(iter(arrays.values()), ())), PARQUET_GROUP_ROWS
                for start in range(0, n, size):
                    writer.write_table(pyarrow.table({k: a[start : start + size] for k, a in arrays.items()}))
        finally:
            if writer is not None:
                writer.close()

    def write_figure(self, name: str, figure: object, dpi: int = 110, format: str = "png") -> None:
        """Save a matplotlib Figure as ``format`` (png, svg or pdf), without a date in the file."""
        metadata = {"png": {}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}[format]
        figure.savefig(self._stage(name), format=format, dpi=dpi, metadata=metadata)

    @property
    def names(self) -> list[str]:
        return list(self._staged)

    def commit(self) -> list[Path]:
        """Rename every staged file into place; return their final paths."""
        for name, tmp in list(self._staged.items()):
            final = self.folder / name
            try:
                os.replace(tmp, final)
            except OSError as err:
                self.discard()  # the temporaries not yet renamed
                raise _named_as(err, final) from None
            self.written.append(final)
            del self._staged[name]
        return self.written

    def discard(self) -> None:
        """Delete every staged file, and the folders this run created if they are empty."""
        for tmp in self._staged.values():
            tmp.unlink(missing_ok=True)
        self._staged.clear()
        for folder in self._created:
            try:
                folder.rmdir()
            except OSError:
                break


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Ctrl-C and SIGTERM wait until the block is done, then arrive: for the few renames that
    commit a run. Their handlers are swapped for ones that note the signal, and the first noted
    is raised again once the old handlers are back (a mask would not do: another thread of the
    process, numpy's or a pool's, would take the signal). Outside the main thread, nothing is
    held (Python runs handlers there only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {signum: signal.signal(signum, lambda signum, frame: noted.append(signum)) for signum in held}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)  # None: set outside Python
        if noted:
            signal.raise_signal(noted[0])
