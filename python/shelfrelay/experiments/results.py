"""The output files of a sweep: the output directory's checks and its lock
(:func:`output_lock`), atomic writes, and :class:`ResultsFile`, the incremental ``results.csv``
(rows appended and fsynced as chunks finish, resumed, rewritten in grid order at the end);
:func:`read_results` reads one back. Uses :mod:`shelfrelay.experiments.columns`.
"""

from __future__ import annotations

import csv
import io
import os
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

from shelfrelay.exceptions import ParameterError
from shelfrelay.experiments.columns import _from_text, _to_text
from shelfrelay.experiments.grid import Run


def check_output_dir(out: str | os.PathLike[str]) -> Path:
    """Creates the output directory if needed and checks that files can be written into it.

    Raises :class:`ParameterError` naming the directory when it cannot be written.
    """
    d = Path(out)
    try:
        d.mkdir(parents=True, exist_ok=True)
        probe = d / ".shelfrelay-write-test"
        probe.write_text("", encoding="utf-8")
        probe.unlink()
    except OSError as e:
        raise ParameterError(
            f"cannot write to the output directory {d}: {e.strerror or e}"
        ) from None
    return d


#: The lock file of an output directory (see :func:`output_lock`).
LOCK_NAME = ".shelfrelay.lock"


@contextmanager
def output_lock(out: str | os.PathLike[str]) -> Iterator[Path]:
    """Holds the output directory ``out`` for this process while the block runs.

    A second sweep writing to the same directory would interleave rows and race on the temporary
    files, so it is refused with :class:`ParameterError` "DIR is in use by process N". The lock is
    an ``flock`` on ``DIR/.shelfrelay.lock`` (which holds the owner's pid, for that message): the
    kernel drops it when the owner exits, even by SIGKILL, so a lock left by a dead process never
    blocks (the pid in its file is ignored then). The file is removed when the block ends (a
    process that finds the file it locked removed or replaced meanwhile locks the new one).
    Where ``fcntl`` is missing (Windows) there is no lock.
    """
    d = Path(out)
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield d
        return
    path = d / LOCK_NAME
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise ParameterError(f"cannot create the lock file {path}: {e.strerror or e}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            os.close(fd)
            who = f"process {owner}" if owner.isdigit() else "another process"
            raise ParameterError(
                f"{d} is in use by {who} (another reproduce or sweep writing there); wait until it "
                "ends, or use another --out directory"
            ) from None
        except BaseException:
            os.close(fd)
            raise
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except OSError:
            same = False
        if same:
            break
        os.close(fd)  # the owner before us removed this file as it ended: lock the new one
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        try:
            yield d
        finally:
            with suppress(OSError):
                os.unlink(path)  # still locked by us: nobody else holds this file
    finally:
        os.close(fd)  # releases the flock


def _fsync_dir(d: Path) -> None:
    """Makes a rename in ``d`` durable (a no-op where directories cannot be opened)."""
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    """This process's umask (read from /proc where it can be, without changing it; else set and
    put back at once)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write(path: Path, write: Callable[[io.TextIOBase], None]) -> None:
    """Replaces ``path`` with what ``write`` writes, atomically: a temporary file in the same
    directory, fsynced, then renamed over ``path``. A kill at any moment leaves either the old file
    or the new one, whole (and maybe a stray ``.*.tmp`` file, removed by the next
    :class:`ResultsFile` in that directory)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        # mkstemp makes the file 0600; the result gets the mode any new file of the user gets.
        with suppress(OSError, AttributeError):
            os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)


def check_output_file(path: str | os.PathLike[str], what: str | None = None) -> Path:
    """Checks, before a long computation, that the file ``path`` can be written later: its folder
    exists, it is not a folder, and it (or its folder, for a new file) is writable.

    Raises :class:`ParameterError` "cannot write WHAT: why" (``what`` defaults to the path).
    """
    p = Path(path)
    name = what or str(p)
    if p.is_dir():
        raise ParameterError(f"cannot write {name}: it is a directory")
    if not p.parent.is_dir():
        raise ParameterError(f"cannot write {name}: the folder {p.parent} does not exist")
    if not os.access(p if p.exists() else p.parent, os.W_OK):
        raise ParameterError(f"cannot write {name}: permission denied")
    return p


class ResultsFile:
    """``results.csv`` written as runs finish, never losing a finished row.

    The file holding finished rows is never truncated nor rewritten in place: new rows are appended
    after the old ones (flushed and fsynced per chunk), and :meth:`finalize` writes the grid-ordered
    file to a temporary file and renames it over the old one. So a kill at any moment (SIGKILL
    included) keeps every row that was written; ``resume`` reads them back (a line cut off by the
    kill is dropped and its run done again).

    Without ``resume``, an existing ``results.csv`` with rows is refused unless ``force`` (then it
    is replaced when the first new rows are written). With ``resume``, :meth:`kept_rows` refuses a
    file holding runs that are not part of the grid (keeping them would mean dropping them).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        columns: Sequence[str],
        *,
        resume: bool = False,
        force: bool = False,
    ):
        """Checks ``path`` for ``columns``; with ``resume`` reads the rows already there.

        Nothing is written until rows are appended or :meth:`finalize` runs.
        """
        self.path = Path(path)
        self.columns = list(columns)
        self.resume = resume
        self.existing: list[dict[str, Any]] = []
        self._text_ok = True  # the file ends with a whole line (nothing to repair before appending)
        self._fh: Any = None
        self._writer: Any = None
        for stray in self.path.parent.glob(f".{self.path.name}.*.tmp"):
            with suppress(OSError):
                stray.unlink()  # left by a process killed inside atomic_write
        if resume:
            if self.path.exists():
                self.existing = self._read()
        elif not force and self._has_rows():
            raise ParameterError(
                f"{self.path} already exists and holds results; use --resume (resume=True) to keep "
                "its rows and run only the missing ones, or --force (force=True) to replace it"
            )

    def _has_rows(self) -> bool:
        """Whether the file exists with anything after its first line (a header alone is not
        worth keeping)."""
        try:
            with self.path.open("rb") as fh:
                head = fh.read(1 << 16)
        except FileNotFoundError:
            return False
        except OSError as e:
            raise ParameterError(f"cannot read {self.path}: {e.strerror or e}") from None
        end = head.find(b"\n")
        return bool(head) and (end == -1 or len(head) > end + 1)

    def _read(self) -> list[dict[str, Any]]:
        try:
            data = self.path.read_bytes()
        except OSError as e:
            raise ParameterError(f"cannot resume: cannot read {self.path}: {e.strerror or e}") from None
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as e:
            raise ParameterError(
                f"cannot resume: {self.path} is not UTF-8 text (byte {e.start} is 0x{data[e.start]:02x}), "
                "so it is not a shelfrelay results file; use another --out directory, or --force to "
                "replace it"
            ) from None
        if text and not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]  # drop a line cut off by an interruption
            self._text_ok = False
        reader = csv.DictReader(io.StringIO(text))
        if reader.fieldnames is None:
            return []
        if list(reader.fieldnames) != self.columns:
            raise ParameterError(
                f"cannot resume: {self.path} has the columns {','.join(reader.fieldnames)}, "
                f"but this sweep writes {','.join(self.columns)}; it comes from another sweep "
                "(use another --out directory, or remove the file)"
            )
        rows = []
        for raw in reader:
            try:
                rows.append({c: _from_text(c, raw[c]) for c in self.columns})
            except (TypeError, ValueError, KeyError):
                continue  # a damaged line: that run is done again
        return rows

    def kept_rows(self, runs: Sequence[Run], param_columns: Sequence[str]) -> dict[int, dict[str, Any]]:
        """The rows read from the file, by the index of their run in ``runs``.

        Raises :class:`ParameterError` when the file holds runs that are not among ``runs``
        (resuming with a different grid): rewriting the file in grid order would drop them.
        """
        wanted = {r.key(param_columns): r for r in runs}
        kept: dict[int, dict[str, Any]] = {}
        foreign: list[dict[str, Any]] = []
        for row in self.existing:
            key = (row["layout"], row["strategy"], str(row["robots"]), str(row["seed"]),
                   *(str(row[c]) for c in param_columns))
            run = wanted.get(key)
            if run is None:
                foreign.append(row)
            else:
                kept.setdefault(run.index, {**row, "run": run.index})
        if foreign:
            r = foreign[0]
            raise ParameterError(
                f"cannot resume: {self.path} holds {len(foreign)} of its {len(self.existing)} rows "
                f"for runs that are not part of this grid (the first: layout {r['layout']}, strategy "
                f"{r['strategy']}, {r['robots']} robot(s), seed {r['seed']}); resume with the grid "
                "that wrote it (or a larger one), or use another --out directory"
            )
        return kept

    def _line(self, row: dict[str, Any]) -> dict[str, str]:
        return {c: _to_text(row.get(c)) for c in self.columns}

    def _open(self) -> None:
        """Gets the file ready for appending: created (or replaced) with the header unless resuming
        a file that has one; a line cut off by an earlier kill removed (atomically)."""
        if self.resume and self.path.exists():
            if not self._text_ok:
                good = self.path.read_bytes()
                good = good[: good.rfind(b"\n") + 1]
                atomic_write(self.path, lambda fh: fh.write(good.decode("utf-8")))
            fresh = self.path.stat().st_size == 0
        else:
            fresh = True
        if fresh:
            atomic_write(self.path, lambda fh: csv.DictWriter(
                fh, fieldnames=self.columns, lineterminator="\n").writeheader())
        try:
            self._fh = self.path.open("a", encoding="utf-8", newline="")
        except OSError as e:
            raise ParameterError(f"cannot write {self.path}: {e.strerror or e}") from None
        self._writer = csv.DictWriter(self._fh, fieldnames=self.columns, lineterminator="\n")

    def append(self, rows: Sequence[dict[str, Any]]) -> None:
        """Appends finished rows after the ones already in the file, and fsyncs them."""
        if self._fh is None:
            self._open()
        for row in rows:
            self._writer.writerow(self._line(row))
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def finalize(self, rows: Sequence[dict[str, Any]]) -> None:
        """Replaces the file with exactly ``rows`` in grid order (atomically, see
        :func:`atomic_write`)."""
        self.close()

        def write(fh: io.TextIOBase) -> None:
            w = csv.DictWriter(fh, fieldnames=self.columns, lineterminator="\n")
            w.writeheader()
            for row in sorted(rows, key=lambda r: r["run"]):
                w.writerow(self._line(row))

        atomic_write(self.path, write)

    def close(self) -> None:
        """Closes the file (the rows appended so far stay)."""
        if self._fh is not None and not self._fh.closed:
            self._fh.close()


def read_results(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Reads a ``results.csv`` back as typed rows (parameter columns are whatever the header has)."""
    with Path(path).open(encoding="utf-8", newline="") as fh:
        reader = csv.DictReader(fh)
        return [{c: _from_text(c, v) for c, v in raw.items()} for raw in reader]
