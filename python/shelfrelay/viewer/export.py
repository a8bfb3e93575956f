"""``shelfrelay export-html``: one self-contained HTML file that replays a trace without a server.

The page template (``static/index.html``) has three markers; the stylesheet, the page's scripts
(:data:`shelfrelay.viewer.SCRIPTS`, joined in their order into one script) and the trace are put in
their place. The page's own "Download HTML" button (``standaloneHtml`` in ``static/controls.js``)
follows the same rules, so both give the same file.
"""

from __future__ import annotations

import base64
import json
import os
import re
from pathlib import Path
from typing import Any

from shelfrelay.exceptions import ShelfrelayError
from shelfrelay.viewer import (
    SCRIPTS,
    STATIC_DIR,
    check_stream,
    is_stream,
    load_trace,
    parse_trace,
)

__all__ = ["MAX_EMBED", "build_html", "build_page", "export_html"]

#: Largest version 2 trace file a page embeds (bytes, compressed): about 130 MB of page, which a
#: browser still opens; a larger run is viewed with ``shelfrelay view TRACE``.
MAX_EMBED = 100_000_000

CSS_MARKER = '<link rel="stylesheet" href="static/style.css">'
# The script tags of the page, one a line, replaced by one inline script.
JS_MARKER = "\n".join(f'<script src="static/{name}"></script>' for name in SCRIPTS)
TRACE_MARKER = "<!-- shelfrelay:trace -->"


def _asset(name: str) -> str:
    """The text of one file of ``static/``."""
    try:
        return (STATIC_DIR / name).read_text(encoding="utf-8")
    except OSError as e:
        raise ShelfrelayError(f"the viewer's asset {name} is missing from the package: {e}") from None


def _json_for_script(text: str) -> str:
    """Trace text for a ``<script type="application/json">`` element.

    In JSON a ``<`` can only stand inside a string, where ``\\u003c`` means the same; so no
    ``</script>`` or ``<!--`` in a layout name can end the element early.
    """
    return text.replace("<", "\\u003c")


def build_html(trace: str | dict[str, Any]) -> str:
    """The self-contained page for one trace (its JSON text or its parsed dict).

    The trace is checked first, by the page's own rules (:func:`shelfrelay.viewer.parse_trace`),
    so a trace the page would refuse fails here with a message instead of in the browser.
    """
    if isinstance(trace, str):
        text = trace
    else:
        try:
            text = json.dumps(trace, separators=(",", ":"), allow_nan=False)
        except (TypeError, ValueError) as e:
            raise ShelfrelayError(f"the trace cannot be written as JSON: {e}") from None
    parse_trace(text)
    return _render(text)


def _render(text: str, gzip_base64: bool = False) -> str:
    """The page with the stylesheet, the script and the (already checked) trace inlined: its JSON
    text, or with ``gzip_base64`` a version 2 trace file's bytes in base64."""
    page = _asset("index.html")
    css = re.sub(r"</style", r"<\\/style", _asset("style.css"), flags=re.IGNORECASE)
    js = "\n".join(_asset(name) for name in SCRIPTS)
    js = re.sub(r"</script", r"<\\/script", js, flags=re.IGNORECASE)
    parts = {
        CSS_MARKER: f'<style id="sr-style">\n{css}\n</style>',
        TRACE_MARKER: (
            '<script type="application/octet-stream" id="shelfrelay-trace" data-encoding="gzip-base64">'
            f"{text}</script>"
            if gzip_base64
            else '<script type="application/json" id="shelfrelay-trace">'
            f"{_json_for_script(text)}</script>"
        ),
        JS_MARKER: f'<script id="sr-script">\n{js}\n</script>',
    }
    for marker, replacement in parts.items():
        if marker not in page:
            raise ShelfrelayError(f"the viewer's page template has no {marker!r}")
        page = page.replace(marker, replacement, 1)
    return page


def build_page(trace_path: str | os.PathLike[str]) -> str:
    """The self-contained page of the trace file ``trace_path`` (version 1 JSON, or version 2
    embedded compressed, at most :data:`MAX_EMBED` bytes), as text.

    Raises:
        ShelfrelayError: the trace is missing, unreadable, malformed or too large; the message
            says which.
    """
    if is_stream(trace_path):
        check_stream(trace_path)
        size = os.path.getsize(trace_path)
        if size > MAX_EMBED:
            raise ShelfrelayError(
                f"trace file {trace_path} is too large for one HTML file: {size / 1e6:.0f} MB "
                f"compressed, the limit is {MAX_EMBED // 1_000_000} MB; view it with: shelfrelay view {trace_path}"
            )
        with open(trace_path, "rb") as f:
            return _render(base64.b64encode(f.read()).decode("ascii"), gzip_base64=True)
    text, _ = load_trace(trace_path)
    return _render(text)


def export_html(trace_path: str | os.PathLike[str], out_path: str | os.PathLike[str]) -> Path:
    """Writes the self-contained page of the trace file ``trace_path`` (:func:`build_page`) to
    ``out_path``.

    Returns:
        The path written.

    Raises:
        ShelfrelayError: the trace is missing, unreadable or malformed, or the output cannot be
            written; the message says which.
    """
    html = build_page(trace_path)
    out = Path(out_path)
    try:
        out.write_text(html, encoding="utf-8")
    except OSError as e:
        raise ShelfrelayError(f"cannot write {out}: {e.strerror}") from None
    return out
