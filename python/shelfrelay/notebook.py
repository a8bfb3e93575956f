"""Jupyter support: results and time series render as tables (``_repr_html_``), and
:func:`show` embeds the viewer in a notebook cell.

    r = shelfrelay.simulate("paper-1", "cooperative", 4, seed=1, trace=True)
    r                      # a table of the run's metrics in a notebook
    shelfrelay.show(r)     # the viewer, playing the run, in the cell
"""

from __future__ import annotations

import html
import json
import os
from typing import Any

from shelfrelay.exceptions import ParameterError
from shelfrelay.notebook_tables import MAX_ROWS, run_html, series_html  # noqa: F401  (re-exported)

__all__ = ["Viewer", "run_html", "series_html", "show"]

class Viewer:
    """The viewer's self-contained page (``html``) that a notebook shows in an ``<iframe>``
    (``srcdoc``, so it needs no server and no file); ``height`` in pixels."""

    def __init__(self, page: str, height: int = 640) -> None:
        self.html = page
        self.height = height

    def _repr_html_(self) -> str:
        return (
            f'<iframe srcdoc="{html.escape(self.html, quote=True)}" style="width:100%;height:{self.height}px;'
            'border:1px solid #ccc" sandbox="allow-scripts allow-downloads"></iframe>'
        )

    def __repr__(self) -> str:
        return f"Viewer({len(self.html)} characters of HTML)"


def show(what: Any, height: int = 640) -> Viewer:
    """The viewer, playing a run, for a notebook cell: the page ``shelfrelay export-html`` writes,
    in an iframe.

    Args:
        what: a :class:`~shelfrelay.RunResult` recorded with ``trace=True``, a trace dict or its
            JSON text, or the path of a trace file (``.json``, or ``.gz`` as ``trace="run.trace.gz"``
            writes it).
        height: the frame's height in pixels.

    Returns:
        a :class:`Viewer`; a notebook displays it (it has ``_repr_html_``), ``.html`` is the page.

    Raises:
        ParameterError: a result without a trace, or something that is not a trace.
        ShelfrelayError: a trace the viewer would refuse (the message names the field).
    """
    from shelfrelay.result import RunResult
    from shelfrelay.viewer.export import build_html, build_page

    if isinstance(height, bool) or not isinstance(height, int) or not 100 <= height <= 10_000:
        raise ParameterError(f"invalid parameter height: {height!r}; allowed: a whole number of pixels, 100 to 10000")
    if isinstance(what, RunResult):
        if what.trace_json is None:
            raise ParameterError(
                "this run recorded no trace; run it with simulate(..., trace=True) to show it"
            )
        return Viewer(build_html(what.trace_json), height)
    if isinstance(what, dict):
        return Viewer(build_html(what), height)
    if isinstance(what, str) and what.lstrip().startswith("{"):
        return Viewer(build_html(json.loads(what)), height)
    if isinstance(what, (str, os.PathLike)):
        return Viewer(build_page(os.fspath(what)), height)
    raise ParameterError(
        f"show() takes a RunResult (with trace=True), a trace dict or JSON text, or a trace file's path; got {type(what).__name__}"
    )
