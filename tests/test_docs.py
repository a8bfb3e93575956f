"""The docs cannot rot: every output block in README.md and docs/*.md is what its command prints
now (tools/docs.py; ``make docs`` regenerates them), the tutorial's code runs, and the API
reference builds with pdoc without warnings, every public name documented."""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import docs  # noqa: E402


def test_every_output_block_is_what_its_command_prints_now(capsys: pytest.CaptureFixture[str]) -> None:
    # Runs every tutorial block too (their output blocks are filled from them).
    stale = docs.regenerate(check=True)
    assert stale == 0, f"stale output blocks (regenerate with: make docs):\n{capsys.readouterr().err}"
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    first = docs.blocks(readme)[0]
    assert first["cmd"].startswith("shelfrelay run"), "the README's first example is a generated block"


def test_the_tutorial_has_code_and_runs_it() -> None:
    import tutorial

    text = (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    assert len(tutorial.code_blocks(text)) >= 6
    # Every code block's printed output is shown under it (and so checked by the test above).
    assert len(docs.blocks(text)) == len(tutorial.code_blocks(text))


def test_the_api_reference_builds_without_warnings(tmp_path: Path) -> None:
    pytest.importorskip("pdoc")
    docs.build_api(tmp_path)
    pages = {p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*.html")}
    assert {"shelfrelay.html", "shelfrelay/rl.html", "shelfrelay/importmap.html"} <= pages


def test_every_public_name_of_the_api_is_documented() -> None:
    pdoc_doc = pytest.importorskip("pdoc.doc")
    missing = []

    def walk(d: object, seen: set[str], variables: bool) -> None:
        for m in d.members.values():  # type: ignore[attr-defined]
            if m.name.startswith("_") or m.fullname in seen:
                continue
            seen.add(m.fullname)
            if isinstance(m, pdoc_doc.Variable) and not variables:
                continue  # class attributes: described in their class's docstring
            if not m.docstring.strip():
                missing.append(m.fullname)
            if isinstance(m, pdoc_doc.Class):
                walk(m, seen, variables=False)

    for name in docs.API_MODULES:
        walk(pdoc_doc.Module(importlib.import_module(name)), set(), variables=name != "shelfrelay.rl")
    assert missing == []


def test_the_readme_is_short_enough_for_a_newcomer() -> None:
    # A README for users, at most about 1,200 words of text: generated output and code blocks are
    # what a user runs and sees, not reading, so they are not counted; tables are.
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    prose = re.sub(r"```.*?```", "", readme, flags=re.S)
    words = len(prose.split())
    assert words <= 1200, f"README.md has {words} words outside code blocks (at most 1,200)"
    # Measurements and their history belong in docs/, not in the user's path.
    for internal in ("issue ", "Issue ", "on main", "before the fidelity"):
        assert internal not in prose, f"README.md mentions {internal!r}: internal history goes to docs/"


@pytest.mark.parametrize(
    "name", ["tutorial", "layouts", "model", "sweeps", "stepping", "rl", "viewer", "trace", "readings"]
)
def test_user_documents_cite_no_internal_issue_numbers(name: str) -> None:
    # A user reads what the software does, not the project's history; the engineering logs
    # (performance.md, robustness.md) and architecture.md, for contributors, may cite issues.
    text = (ROOT / "docs" / f"{name}.md").read_text(encoding="utf-8")
    found = re.findall(r"\bissues? \d+", text, flags=re.I)
    assert found == [], f"docs/{name}.md cites {found}: say what it is, not which issue built it"
