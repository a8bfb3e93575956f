"""The web viewer: replays a ``shelfrelay-trace`` (see ``docs/trace.md``) in the browser.

``shelfrelay view`` starts :func:`shelfrelay.viewer.server.make_server` and opens its page;
``shelfrelay export-html`` writes one self-contained HTML file with
:func:`shelfrelay.viewer.export.export_html`. The page itself (``static/``) is plain JavaScript that
loads nothing from the internet. This module holds what both need: reading and checking a trace.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from shelfrelay.exceptions import ShelfrelayError

__all__ = ["STATIC_DIR", "TRACE_FORMAT", "TRACE_VERSION", "check_trace", "load_trace"]

#: Where the page's assets live inside the package.
STATIC_DIR = Path(__file__).resolve().parent / "static"
#: The trace format and version the viewer reads (``docs/trace.md``).
TRACE_FORMAT = "shelfrelay-trace"
TRACE_VERSION = 1

# Keys a trace must have, and those of its layout.
_TRACE_KEYS = ("layout", "robots", "cargo", "events")
_LAYOUT_KEYS = ("width", "height", "map", "destinations")


def check_trace(data: Any, source: str = "the trace") -> dict[str, Any]:
    """Checks that ``data`` (a parsed trace) is a ``shelfrelay-trace`` version 1 the viewer reads.

    Only the outline is checked here (format, version, the keys the replay needs); the page checks
    every event again when it loads the trace.

    Args:
        data: the parsed JSON.
        source: how to name the trace in a message (e.g. its path).

    Returns:
        ``data`` itself.

    Raises:
        ShelfrelayError: with a message saying what was wrong (the format or version found, or the
            missing key).
    """
    if not isinstance(data, dict):
        raise ShelfrelayError(
            f"{source} is not a shelfrelay trace: expected a JSON object, found {type(data).__name__}"
        )
    fmt = data.get("format")
    if fmt != TRACE_FORMAT:
        raise ShelfrelayError(
            f"{source} is not a shelfrelay trace: format is {json.dumps(fmt)}, "
            f"expected \"{TRACE_FORMAT}\""
        )
    version = data.get("version")
    if version != TRACE_VERSION:
        raise ShelfrelayError(
            f"{source} has trace version {json.dumps(version)}; this viewer reads version "
            f"{TRACE_VERSION} only"
        )
    missing = [k for k in _TRACE_KEYS if k not in data]
    if missing:
        raise ShelfrelayError(f"{source} is incomplete: missing key(s) {', '.join(missing)}")
    layout = data["layout"]
    if not isinstance(layout, dict):
        raise ShelfrelayError(f"{source} is malformed: 'layout' is not an object")
    missing = [k for k in _LAYOUT_KEYS if k not in layout]
    if missing:
        raise ShelfrelayError(
            f"{source} is incomplete: layout is missing key(s) {', '.join(missing)}"
        )
    for key in ("robots", "cargo", "events"):
        if not isinstance(data[key], list):
            raise ShelfrelayError(f"{source} is malformed: '{key}' is not a list")
    return data


def load_trace(path: str | os.PathLike[str]) -> tuple[str, dict[str, Any]]:
    """Reads and checks the trace file at ``path``.

    Returns:
        ``(text, data)``: the file's text (served and inlined as it is) and the parsed trace.

    Raises:
        ShelfrelayError: the file is missing or unreadable, is not JSON (truncated, say), or is not
            a version 1 ``shelfrelay-trace``; the message names the file and the problem.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ShelfrelayError(f"trace file {p} does not exist") from None
    except IsADirectoryError:
        raise ShelfrelayError(f"trace file {p} is a directory") from None
    except UnicodeDecodeError:
        raise ShelfrelayError(f"trace file {p} is not UTF-8 text (is it a trace?)") from None
    except OSError as e:
        raise ShelfrelayError(f"cannot read trace file {p}: {e.strerror}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ShelfrelayError(
            f"trace file {p} is not valid JSON (truncated?): {e.msg} at line {e.lineno} "
            f"column {e.colno}"
        ) from None
    return text, check_trace(data, source=f"trace file {p}")
