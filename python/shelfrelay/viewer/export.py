"""``shelfrelay export-html``: one self-contained HTML file that replays a trace without a server.

The page template (``static/index.html``) has three markers; the stylesheet, the page's scripts
(:data:`shelfrelay.viewer.SCRIPTS`, joined in their order into one script) and the trace are put in
their place. The page's own "Download HTML" button (``standaloneHtml`` in ``static/app.js``)
follows the same rules, so both give the same file.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

from shelfrelay.exceptions import ShelfrelayError
from shelfrelay.viewer import SCRIPTS, STATIC_DIR, load_trace, parse_trace

__all__ = ["build_html", "export_html"]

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


def _render(text: str) -> str:
    """The page with the stylesheet, the script and the (already checked) trace text inlined."""
    page = _asset("index.html")
    css = re.sub(r"</style", r"<\\/style", _asset("style.css"), flags=re.IGNORECASE)
    js = "\n".join(_asset(name) for name in SCRIPTS)
    js = re.sub(r"</script", r"<\\/script", js, flags=re.IGNORECASE)
    parts = {
        CSS_MARKER: f'<style id="sr-style">\n{css}\n</style>',
        TRACE_MARKER: (
            '<script type="application/json" id="shelfrelay-trace">'
            f"{_json_for_script(text)}</script>"
        ),
        JS_MARKER: f'<script id="sr-script">\n{js}\n</script>',
    }
    for marker, replacement in parts.items():
        if marker not in page:
            raise ShelfrelayError(f"the viewer's page template has no {marker!r}")
        page = page.replace(marker, replacement, 1)
    return page


def export_html(trace_path: str | os.PathLike[str], out_path: str | os.PathLike[str]) -> Path:
    """Writes the self-contained page of the trace file ``trace_path`` to ``out_path``.

    Returns:
        The path written.

    Raises:
        ShelfrelayError: the trace is missing, unreadable or malformed, or the output cannot be
            written; the message says which.
    """
    text, _ = load_trace(trace_path)
    html = _render(text)
    out = Path(out_path)
    try:
        out.write_text(html, encoding="utf-8")
    except OSError as e:
        raise ShelfrelayError(f"cannot write {out}: {e.strerror}") from None
    return out
