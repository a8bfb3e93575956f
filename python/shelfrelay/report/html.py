"""The HTML report: one self-contained page (figures embedded as base64 PNG, no external files)."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path

from shelfrelay.report.findings import HOLDS, INCONCLUSIVE, NOT_HOLD, Finding
from shelfrelay.report.paper import Contradiction
from shelfrelay.report.table import UNREACHED_HEADING, Section, to_html

__all__ = ["render"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: right; }
th:first-child, td:first-child, td.text { text-align: left; }
thead { background: #eee; }
.note { font-size: 0.85em; color: #555; }
.holds { color: #176117; font-weight: bold; }
.not-hold { color: #a31515; font-weight: bold; }
.inconclusive { color: #8a5a00; font-weight: bold; }
.not-checked { color: #777; font-weight: bold; }
.warn { background: #fff3cd; border: 1px solid #e0c36a; padding: 0.5em 1em; }
code, pre { background: #f4f4f4; padding: 0.1em 0.3em; }
pre { padding: 0.6em; overflow-x: auto; }
img { max-width: 100%; }
"""


def _status_class(status: str) -> str:
    return {HOLDS: "holds", NOT_HOLD: "not-hold", INCONCLUSIVE: "inconclusive"}.get(status, "not-checked")


def render(
    *,
    title: str,
    sections: Sequence[Section],
    figures: Sequence[tuple[Path, str]],
    command: str,
    params: dict[str, str],
    version: str,
    runs: int,
    unfinished: Sequence[str],
    findings: Sequence[Finding] | None = None,
    notes: Sequence[str] = (),
    targets: Sequence[str] = (),
    comparison: Sequence[Section] = (),
    contradictions: Sequence[Contradiction] = (),
    unreached: Sequence[str] = (),
) -> str:
    """The report page as HTML text.

    Args:
        title: the page's title.
        sections: the summary tables.
        figures: ``(png path, caption)`` pairs; each PNG is embedded as base64.
        command: the exact command line (or Python call) that produced the results.
        params: every model parameter's value used (name -> text).
        version: ``shelfrelay.__version__``.
        runs: the number of runs.
        unfinished: a description of each unfinished run (empty if every run finished).
        findings: the paper's findings checked against the results (``None``: no such section).
        notes: further remarks (e.g. extra runs made for a finding).
        targets: the targets against the paper, one line each (none: no such section).
        comparison: the side-by-side tables against the paper's Table 3.
        contradictions: where the paper contradicts itself.
        unreached: the lines on the cells of Table 3 no reading of the text reaches, with the
            evidence and those outside their band on this run (:func:`~shelfrelay.report.paper.unreached_lines`).
    """
    e = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{e(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{e(title)}</h1>",
        f"<p>shelfrelay version <code>{e(version)}</code>; {runs} runs.</p>",
        "<h2>Command</h2>",
        f"<pre>{e(command)}</pre>",
        "<h2>Parameters</h2>",
        "<table><thead><tr><th>parameter</th><th>value</th></tr></thead><tbody>",
        *(f"<tr><td>{e(k)}</td><td>{e(str(v))}</td></tr>" for k, v in params.items()),
        "</tbody></table>",
    ]
    if unfinished:
        out.append(
            f'<div class="warn"><p><strong>{len(unfinished)} unfinished run(s)</strong> (step budget '
            "ran out): they are rows of results.csv with finished=false, excluded from the means "
            "and the figures, and counted in the tables' 'unfinished' column.</p><ul>"
        )
        out += [f"<li>{e(u)}</li>" for u in unfinished[:50]]
        if len(unfinished) > 50:
            out.append(f"<li>... and {len(unfinished) - 50} more</li>")
        out.append("</ul></div>")
    else:
        out.append("<p>Every run finished (no unfinished runs).</p>")
    if targets:
        out += ["<h2>Targets against the paper's Table 3</h2>", "<ul>", *(f"<li>{e(t)}</li>" for t in targets), "</ul>"]
    if comparison:
        out += ["<h2>Ours against the paper's Table 3</h2>", to_html(comparison)]
    if findings is not None:
        count = {st: sum(1 for f in findings if f.status == st) for st in (HOLDS, NOT_HOLD, INCONCLUSIVE)}
        out += [
            "<h2>The paper's findings, checked</h2>",
            f"<p>{count[HOLDS]} of {len(findings)} findings hold in these results, {count[NOT_HOLD]} do "
            f"not hold, {count[INCONCLUSIVE]} are inconclusive. Each is decided by a test at 95% over "
            "the finished runs (Welch's t-test unless the text says otherwise), not by comparing two "
            "means; the measured text gives the test's interval and p-value.</p>",
            '<table class="findings"><thead><tr><th>finding (paper)</th><th>measured</th>'
            "<th>verdict</th></tr></thead><tbody>",
        ]
        for f in findings:
            out.append(
                f'<tr><td>{e(f.claim)}</td><td>{e(f.measured)}</td>'
                f'<td class="{_status_class(f.status)}">{e(f.status)}</td></tr>'
            )
        out.append("</tbody></table>")
    for n in notes:
        out.append(f'<p class="note">{e(n)}</p>')
    if contradictions:
        out += ["<h2>Where the paper contradicts itself</h2>", "<ul>",
                *(f"<li>{e(c.line())}</li>" for c in contradictions), "</ul>"]
    if unreached:
        out += [f"<h2>{e(UNREACHED_HEADING)}</h2>", "<ul>", *(f"<li>{e(u)}</li>" for u in unreached), "</ul>"]
    out += ["<h2>Table</h2>", to_html(sections), "<h2>Figures</h2>"]
    for path, caption in figures:
        data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
        out.append(
            f'<figure><img alt="{e(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{e(caption)} ({e(Path(path).name)})</figcaption></figure>"
        )
    out.append("</body></html>")
    return "\n".join(out) + "\n"
