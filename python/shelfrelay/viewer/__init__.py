"""The web viewer: replays a ``shelfrelay-trace`` (see ``docs/trace.md``) in the browser.

``shelfrelay view`` starts :func:`shelfrelay.viewer.server.make_server` and opens its page;
``shelfrelay export-html`` writes one self-contained HTML file with
:func:`shelfrelay.viewer.export.export_html`. The page itself (``static/``) is plain JavaScript that
loads nothing from the internet. This module holds what both need: reading and checking a trace,
of version 1 (one JSON object) or version 2 (gzip-compressed lines of JSON, read as a stream:
:func:`read_stream_header`, :func:`iter_stream`, :func:`read_stream`).

The checks here are the page's (``checkTrace`` in ``static/trace.js``), rule for rule, so a trace the
command line accepts is one the page plays, and a trace it refuses is one the page refuses;
``tests/test_viewer_traces.py`` runs one corpus of good and bad traces through both. Numbers are
judged as JavaScript reads them: as doubles (``1.0`` is the whole number 1, a 400-digit number is a
double like any other).

The version-1 checks live in :mod:`shelfrelay.viewer.tracecheck` (re-exported here); this module
keeps the page's assets (:data:`STATIC_DIR`, :data:`SCRIPTS`) and the version-2 stream readers.
"""

from __future__ import annotations

import gzip
import os
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from shelfrelay.exceptions import ShelfrelayError
from shelfrelay.viewer.tracecheck import (  # noqa: F401  (re-exported: they were defined here)
    MAX_CELLS,
    MAX_DEPTH,
    MAX_STEP,
    STRATEGIES,
    STREAM_VERSION,
    TRACE_FORMAT,
    TRACE_VERSION,
    _show,
    _whole,
    check_trace,
    parse_json,
    parse_trace,
)

__all__ = [
    "MAX_DEPTH",
    "MAX_STEP",
    "SCRIPTS",
    "STATIC_DIR",
    "STREAM_VERSION",
    "TRACE_FORMAT",
    "TRACE_VERSION",
    "check_stream",
    "check_trace",
    "is_stream",
    "iter_stream",
    "load_trace",
    "parse_json",
    "parse_trace",
    "read_stream",
    "read_stream_header",
]

#: Where the page's assets live inside the package.
STATIC_DIR = Path(__file__).resolve().parent / "static"
#: The page's scripts, in the order they load (``static/index.html`` lists them so, one a line):
#: checking a trace, the replay (with its event columns), the canvas view, the add-ons (each on
#: ``shelfrelay.addons``), the page's parts (panel, form, controls) and the page (which starts the
#: add-ons). They share ``window.shelfrelay``.
SCRIPTS = (
    "trace.js",
    "columns.js",
    "replay.js",
    "view.js",
    "params.js",
    "stage.js",
    "analysis.js",
    "heatmap.js",
    "charts.js",
    "events.js",
    "trails.js",
    "compare.js",
    "snapshot.js",
    "panels.js",
    "form.js",
    "controls.js",
    "app.js",
)
#: Longest line of a streamed trace (its header holds the map: 4,000,000 cells at most).
MAX_LINE = 64_000_000
#: Most bytes of trace text a page (``view``, ``export-html``) reads from one ``.trace.gz``.
MAX_PAGE_BYTES = 4_000_000_000
#: Most events a page reads from one ``.trace.gz`` (a real trace has ~22 bytes per event).
MAX_PAGE_EVENTS = 100_000_000
#: Beyond the first :data:`_RATIO_FREE` bytes, trace text more than this many times the file's
#: compressed size is taken for a gzip bomb (real traces are about 5 times their file).
MAX_RATIO = 50
_RATIO_FREE = 64_000_000
_HEADER_FREE = 4_000_000
#: Most events :func:`read_stream` holds in memory (each is a dict).
MAX_READ_EVENTS = 2_000_000


def is_stream(path: str | os.PathLike[str]) -> bool:
    """Whether the file at ``path`` is gzip-compressed (a version 2 trace), by its first bytes."""
    try:
        with open(path, "rb") as f:
            return f.read(2) == b"\x1f\x8b"
    except OSError:
        return False


def _stream_lines(path: str | os.PathLike[str], source: str) -> Iterator[str]:
    """The lines of a gzip-compressed text file, each at most :data:`MAX_LINE` characters."""
    try:
        with gzip.open(path, "rt", encoding="utf-8") as f:
            while True:
                line = f.readline(MAX_LINE + 1)
                if not line:
                    return
                if len(line) > MAX_LINE:
                    raise ShelfrelayError(f"{source} has a line over {MAX_LINE} characters (is it a trace?)")
                yield line
    except (EOFError, zlib.error, gzip.BadGzipFile) as e:
        raise ShelfrelayError(
            f"{source} is not a whole gzip file (cut off while it was written?): {e}"
        ) from None
    except UnicodeDecodeError:
        raise ShelfrelayError(f"{source} is not UTF-8 text inside its gzip (is it a trace?)") from None
    except OSError as e:
        raise ShelfrelayError(f"cannot read {source}: {e.strerror or e}") from None


def read_stream_header(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The checked header line of the version 2 trace at ``path`` (reads that line only).

    Raises:
        ShelfrelayError: the file is missing, not gzip, or its first line is not a version 2
            header the page plays; the message names the file and the problem.
    """
    source = f"trace file {Path(path)}"
    for line in _stream_lines(path, source):
        packed = max(1, os.path.getsize(path))
        if len(line) > _HEADER_FREE and len(line) > MAX_RATIO * packed:
            # Parsed, such a line would take ~30 times its size in memory before any check.
            raise ShelfrelayError(
                f"{source}: its header line of {len(line)} characters is more than {MAX_RATIO} times "
                f"the file's {packed} bytes (a trace unpacks to about 5 times): it is not a trace "
                "shelfrelay wrote"
            )
        return check_trace(parse_json(line, source + " (its header line)"), source, stream=True)
    raise ShelfrelayError(f"{source} is empty inside its gzip: no header line")


def check_stream(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Checks the version 2 trace at ``path`` without reading its events one by one: its header
    line (:func:`read_stream_header`), that the gzip stream is whole, and that its last line holds
    the result and the number of event lines there are. Fast (it counts lines); the page checks
    each event as it reads it.

    Returns:
        The header.

    Raises:
        ShelfrelayError: not a version 2 trace, or cut off (no last line, a count that differs).
    """
    source = f"trace file {Path(path)}"
    head = read_stream_header(path)
    lines, tail, total = 0, b"", 0  # tail: the bytes of the last line so far
    packed = max(1, os.path.getsize(path))
    try:
        with gzip.open(path, "rb") as f:
            while block := f.read(1 << 20):
                lines += block.count(b"\n")
                total += len(block)
                _check_page_size(source, total, lines, packed)
                buf = tail + block
                tail = buf[buf.rfind(b"\n", 0, len(buf) - 1) + 1:]
                if len(tail) > MAX_LINE:
                    raise ShelfrelayError(f"{source} has a line over {MAX_LINE} characters (is it a trace?)")
    except (EOFError, zlib.error, gzip.BadGzipFile) as e:
        raise ShelfrelayError(f"{source} is not a whole gzip file (cut off while it was written?): {e}") from None
    except OSError as e:
        raise ShelfrelayError(f"cannot read {source}: {e.strerror or e}") from None
    last_line = tail.rstrip(b"\n").rsplit(b"\n", 1)[-1]
    if not last_line.startswith(b"{"):
        raise ShelfrelayError(
            f"{source} ends without its last line (the result): it was cut off while it was "
            "written; run the simulation again"
        )
    try:
        last = parse_json(last_line.decode("utf-8"), f"{source} (its last line)")
    except UnicodeDecodeError:
        raise ShelfrelayError(f"{source} is not UTF-8 text inside its gzip (is it a trace?)") from None
    if not isinstance(last, dict) or "result" not in last or last.get("events") != lines - 2:
        raise ShelfrelayError(
            f"{source}: its last line must hold the result and the number of events ({lines - 2} "
            f"lines of events), found {_show(last)}"
        )
    return head


def _check_page_size(source: str, total: int, lines: int, packed: int) -> None:
    """Refuses, as soon as it shows, a ``.trace.gz`` that unpacks to more than a page reads
    (:data:`MAX_PAGE_BYTES`, :data:`MAX_PAGE_EVENTS`) or far more than a trace of its size."""
    if total > MAX_PAGE_BYTES:
        raise ShelfrelayError(
            f"{source} unpacks to more than {MAX_PAGE_BYTES // 1_000_000_000} GB of trace, more than "
            "the viewer reads; read it in Python with shelfrelay.viewer.iter_stream"
        )
    if lines > MAX_PAGE_EVENTS + 2:
        raise ShelfrelayError(
            f"{source} has more than {MAX_PAGE_EVENTS} events, more than the viewer reads; "
            "record a shorter run, or read it in Python with shelfrelay.viewer.iter_stream"
        )
    if total > _RATIO_FREE and total > MAX_RATIO * packed:
        raise ShelfrelayError(
            f"{source} unpacks to more than {MAX_RATIO} times its {packed} bytes (a trace unpacks to "
            "about 5 times): it is not a trace shelfrelay wrote (a gzip bomb?)"
        )


def iter_stream(path: str | os.PathLike[str]) -> Iterator[dict[str, Any]]:
    """The events of the version 2 trace at ``path``, one at a time as version 1 writes them
    (``{"e": kind, "t": ..., "r": ..., fields...}``, no ``r`` for an arrival), decoded by the header's ``kinds``; then, last,
    ``{"e": "end", "result": ..., "events": N}`` from its last line. Memory stays that of one line.

    Raises:
        ShelfrelayError: not a version 2 trace, a line that is not JSON or names no known kind
            number, or a file that ends before its last line (cut off).
    """
    source = f"trace file {Path(path)}"
    lines = _stream_lines(path, source)
    head = None
    n = t = 0
    for no, line in enumerate(lines, 1):
        if not line.endswith("\n"):
            raise ShelfrelayError(
                f"{source} ends in the middle of line {no}, after {n} events, without its last line "
                "(the result): it was cut off while it was written; run the simulation again"
            )
        if head is None:
            head = check_trace(parse_json(line, source + " (its header line)"), source, stream=True)
            kinds = head["kinds"]
            continue
        if line.startswith("{"):
            last = parse_json(line, f"{source} line {no}")
            if not isinstance(last, dict) or "result" not in last:
                raise ShelfrelayError(f"{source} line {no}: an object line must be the last one, with the result")
            if last.get("events") != n:
                raise ShelfrelayError(f"{source} says it has {_show(last.get('events'))} events but holds {n}")
            for _ in lines:  # nothing may follow the last line, not even a blank one (as the page reads it)
                raise ShelfrelayError(f"{source} line {no + 1} comes after the last line (the result)")
            yield {"e": "end", "result": last["result"], "events": n}
            return
        a = parse_json(line, f"{source} line {no}")
        if not isinstance(a, list) or len(a) < 3 or not _whole(a[0], 0, len(kinds) - 1):
            raise ShelfrelayError(
                f"{source} line {no}: an event line is [kind, t, r, ...] with a kind from 0 to "
                f"{len(kinds) - 1}, found {_show(a)}"
            )
        if not _whole(a[1], 0, MAX_STEP):
            raise ShelfrelayError(f"{source} line {no}: the steps since the event before must be a whole number, found {_show(a[1])}")
        t += int(a[1])
        kind = kinds[int(a[0])]
        ev = {"e": kind[0], "t": t}
        if a[2] is not None:  # an event without a robot (an arrival) has no "r"
            ev["r"] = a[2]
        ev.update(zip(kind[1:], a[3:]))
        n += 1
        yield ev
    if head is None:
        raise ShelfrelayError(f"{source} is empty inside its gzip: no header line")
    raise ShelfrelayError(
        f"{source} ends after {n} events without its last line (the result): it was cut off "
        "while it was written; run the simulation again"
    )


def read_stream(path: str | os.PathLike[str], max_events: int = MAX_READ_EVENTS) -> dict[str, Any]:
    """The whole version 2 trace at ``path`` as one version 1 trace (a dict with ``events`` and
    ``result``), checked as :func:`check_trace` checks version 1. For small traces and tests:
    it holds every event in memory (:func:`iter_stream` does not), at most ``max_events``.

    Raises:
        ShelfrelayError: as :func:`iter_stream`, or more than ``max_events`` events.
    """
    head = check_stream(path)  # bounded: a gzip bomb is refused before any event is held
    events = []
    for ev in iter_stream(path):
        if ev["e"] == "end":
            break
        if len(events) >= max_events:
            raise ShelfrelayError(
                f"trace file {Path(path)} has more than {max_events} events, more than read_stream "
                "holds in memory; read it event by event with shelfrelay.viewer.iter_stream"
            )
        events.append(ev)
    data = {k: v for k, v in head.items() if k != "kinds"}
    data.update(version=TRACE_VERSION, events=events, result=ev["result"])
    return check_trace(data, f"trace file {Path(path)}")


def load_trace(path: str | os.PathLike[str]) -> tuple[str, dict[str, Any]]:
    """Reads and checks the version 1 trace file at ``path`` (UTF-8, a byte order mark is
    allowed).

    Returns:
        ``(text, data)``: the file's text (served and inlined as it is) and the parsed trace.

    Raises:
        ShelfrelayError: the file is missing or unreadable, is not JSON (truncated, say), or is not
            a version 1 ``shelfrelay-trace`` the page plays; the message names the file and the
            problem.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ShelfrelayError(f"trace file {p} does not exist") from None
    except IsADirectoryError:
        raise ShelfrelayError(f"trace file {p} is a directory") from None
    except UnicodeDecodeError:
        raise ShelfrelayError(f"trace file {p} is not UTF-8 text (is it a trace?)") from None
    except OSError as e:
        raise ShelfrelayError(f"cannot read trace file {p}: {e.strerror}") from None
    return text, parse_trace(text, source=f"trace file {p}")
