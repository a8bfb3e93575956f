"""Traces the viewer reads: the Python checker and the page's checker judge one corpus alike; no
string of a trace runs as script (through `shelfrelay view TRACE`, *Open trace* and an exported
page); steps up to 10^15 load without allocating per step; *Open trace* refuses a gzip bomb."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path
from typing import Any

import pytest
import shelfrelay
from conftest import start_viewer, stop_viewer
from shelfrelay import _core, cli
from shelfrelay.viewer import SCRIPTS, STATIC_DIR, parse_trace
from shelfrelay.viewer.export import _render
from trace_corpus import EVIL_REFUSED, PAYLOAD, corpus, evil_but_valid


@pytest.fixture(scope="module")
def base() -> dict[str, Any]:
    """A real trace (figure-4, two cooperative robots, seed 3) cut after the first event by which
    every kind of event has occurred."""
    t = shelfrelay.simulate(layout="figure-4", strategy="cooperative", robots=2, seed=3, trace=True).trace
    kinds = {"move", "straight", "turn", "pick", "drop", "wait", "task"}
    seen: set[str] = set()
    for n, ev in enumerate(t["events"]):
        seen.add(ev["e"])
        if seen == kinds:
            break
    t["events"] = t["events"][: n + 1]
    assert {ev["e"] for ev in t["events"]} == kinds
    return t


def python_verdict(text: str) -> str | None:
    """None if the Python checker accepts ``text``, else its message."""
    try:
        parse_trace(text)
    except shelfrelay.ShelfrelayError as e:
        return str(e)
    return None


def test_python_checker_judges_the_corpus(base: dict[str, Any]) -> None:
    verdicts = [(c, python_verdict(c.text)) for c in corpus(base)]
    assert [(c.name, v) for c, v in verdicts if (v is None) != c.good] == []


def test_page_checker_judges_the_corpus_as_python_does(base: dict[str, Any], viewer_url: str, viewer_page: Any) -> None:
    page, console = viewer_page
    page.goto(viewer_url)
    page.wait_for_function("window.shelfrelay && window.shelfrelay.checkTraceText")
    cases = corpus(base)
    js = page.evaluate("(texts) => texts.map((t) => window.shelfrelay.checkTraceText(t))", [c.text for c in cases])
    wrong = [(c.name, verdict) for c, verdict in zip(cases, js, strict=True) if (verdict is None) != c.good]
    assert wrong == []
    assert console.errors == []


def page_scripts() -> str:
    """The text of every script of the page (``static/*.js``, in their order)."""
    return "\n".join((STATIC_DIR / name).read_text() for name in SCRIPTS)


def test_every_strategy_of_the_simulator_is_known_to_the_page() -> None:
    js = page_scripts()
    listed = json.loads(re.search(r"const STRATEGIES = (\[.*?\]);", js).group(1))
    assert listed == _core.strategy_names()


def test_no_html_is_parsed_from_strings_in_the_page() -> None:
    js = page_scripts()
    for sink in ("innerHTML", "insertAdjacentHTML", "document.write", "createContextualFragment"):
        assert sink not in js, sink
    assert not re.search(r"outerHTML\s*=[^=]", js)


# ---------------------------------------------------------------- script injection (S1)


class Watch:
    """Records the dialogs (alert, confirm) a page opens, dismissing them."""

    def __init__(self, page: Any) -> None:
        self.dialogs: list[str] = []
        page.on("dialog", lambda d: (self.dialogs.append(d.message), d.dismiss()))


def assert_no_script_ran(page: Any, watch: Watch) -> None:
    """No payload ran: nothing set window.__pwned, no dialog opened."""
    page.wait_for_timeout(100)  # let an onerror of a broken image fire, had one been made
    assert page.evaluate("window.__pwned === undefined"), page.evaluate("window.__pwned")
    assert watch.dialogs == []
    assert page.evaluate("document.querySelectorAll('#main img, #main script, #panel svg').length") == 0


def play_to_the_end(page: Any) -> None:
    """Shows every step's panel once more: play from step 200 for a moment, then the end (where
    the panel shows the result's reason)."""
    page.wait_for_function("window.shelfrelay && window.shelfrelay.loaded()", timeout=20_000)
    page.evaluate("window.shelfrelay.seek(200)")
    page.select_option("#speed", "max")
    page.click("#btn-play")
    page.wait_for_timeout(100)
    page.evaluate("window.shelfrelay.pause()")
    page.evaluate("window.shelfrelay.seek(Infinity)")
    page.wait_for_function("document.getElementById('stat-step').textContent.startsWith(window.shelfrelay.state().maxStep + ' /')")


def test_payloads_in_a_trace_run_no_script_in_view_open_and_export(
    base: dict[str, Any], tmp_path: Path, chromium: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    evil = tmp_path / "evil.json"
    evil.write_text(json.dumps(evil_but_valid(base)))
    refused = {}
    for field, change in EVIL_REFUSED.items():
        t = copy.deepcopy(base)
        change(t)
        refused[field] = json.dumps(t)
    context = chromium.new_context()
    context.set_default_timeout(15_000)
    page = context.new_page()
    watch = Watch(page)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    v = start_viewer(str(evil))
    try:
        # 1. shelfrelay view evil.json: the free strings are shown, as text.
        page.goto(v.url)
        play_to_the_end(page)
        assert PAYLOAD in page.text_content("#params")
        assert PAYLOAD in page.text_content("#stat-outcome")
        assert_no_script_ran(page, watch)

        # 2. Open trace, in the same page: the valid one plays, each refused one shows why.
        page.set_input_files("#trace-file", files=[{"name": "evil.json", "mimeType": "application/json",
                                                    "buffer": evil.read_bytes()}])
        play_to_the_end(page)
        for field, text in refused.items():
            page.set_input_files("#trace-file", files=[{"name": f"{field}.json", "mimeType": "application/json",
                                                        "buffer": text.encode()}])
            assert_no_script_ran(page, watch)
            page.wait_for_function(
                "(n) => document.getElementById('message').textContent.startsWith('Cannot open ' + n)",
                arg=f"{field}.json",
            )
        assert_no_script_ran(page, watch)

        # 3. An exported page plays the valid one; pages made around the refused ones (which
        # export-html refuses to write) refuse them in the browser too.
        out = tmp_path / "evil.html"
        assert cli.main(["export-html", str(evil), "-o", str(out)]) == 0
        page.goto(out.as_uri())
        play_to_the_end(page)
        assert PAYLOAD in page.text_content("#params")
        assert_no_script_ran(page, watch)
        for field, text in refused.items():
            bad = tmp_path / "bad.json"
            bad.write_text(text)
            assert cli.main(["export-html", str(bad), "-o", str(tmp_path / "bad.html")]) == 2
            assert cli.main(["view", "--no-browser", str(bad)]) == 2
            err = capsys.readouterr().err
            assert err.startswith("shelfrelay: error: trace file") and err.count("\n") == 2, (field, err)
            made = tmp_path / f"made-{len(field)}.html"
            made.write_text(_render(text))
            page.goto(made.as_uri())
            assert_no_script_ran(page, watch)
            page.wait_for_function("document.getElementById('message').textContent.startsWith('Cannot open the embedded trace')")
            assert_no_script_ran(page, watch)
        assert not (tmp_path / "bad.html").exists()
        assert errors == []
    finally:
        context.close()
        stop_viewer(v)


# ---------------------------------------------------------------- steps far apart


@pytest.mark.parametrize("step", [10**9, 10**12])
def test_an_event_far_out_loads_without_a_step_index(step: int, base: dict[str, Any], viewer_url: str, viewer_page: Any) -> None:
    page, console = viewer_page
    t = copy.deepcopy(base)
    t["events"] = t["events"][:40]
    t["result"]["steps"] = 2361
    x, y = t["layout"]["destinations"][0]
    t["events"].append({"e": "move", "t": step, "r": 0, "x": x, "y": y, "port": None, "d": 1})
    page.goto(viewer_url)
    page.wait_for_selector("#layout option", state="attached")
    page.set_input_files("#trace-file", files=[{"name": "far.json", "mimeType": "application/json",
                                                "buffer": json.dumps(t).encode()}])
    page.wait_for_function("window.shelfrelay.loaded()")
    info = page.evaluate("window.shelfrelay.replayInfo()")
    assert info["effects"] <= 2 * len(t["events"]) and info["snapshots"] <= 2001
    assert page.text_content("#step-max") == str(step)
    st = page.evaluate(f"window.shelfrelay.state({step - 1})")
    assert (st["robots"][0]["x"], st["robots"][0]["y"]) != (x, y)
    page.evaluate(f"window.shelfrelay.seek({step})")
    page.wait_for_function(f"document.getElementById('world').dataset.step === '{step}'")
    st = page.evaluate("window.shelfrelay.state()")
    assert (st["robots"][0]["x"], st["robots"][0]["y"]) == (x, y)
    page.keyboard.press("Home")
    page.keyboard.press("End")
    assert console.errors == []


def test_open_trace_refuses_a_gzip_bomb_as_it_unpacks(viewer_url: str, viewer_page: Any) -> None:
    # About 100 KB that unpack to 100 MB: a header line that never ends. The page stops at 50
    # times the file's size past the first 64 MB (as `view` and `export-html` do), with a message.
    import gzip

    bomb = gzip.compress(b'{"format":"shelfrelay-trace","version":2,"params":"' + b" " * 100_000_000, 9)
    assert len(bomb) * 50 < 64_000_000
    page, console = viewer_page
    page.goto(viewer_url)
    page.wait_for_selector("#layout option", state="attached")
    page.set_input_files("#trace-file", files=[{"name": "bomb.trace.gz", "mimeType": "application/gzip", "buffer": bomb}])
    page.wait_for_function("document.getElementById('message').textContent.startsWith('Cannot open bomb.trace.gz')")
    text = page.text_content("#message")
    assert "it unpacks to more than 50 times its" in text and "gzip bomb" in text, text
    assert console.errors == []


# ---------------------------------------------------------------- the command line


def test_export_html_and_view_refuse_what_the_page_refuses(base: dict[str, Any], tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    text = json.dumps(base)
    cases = {
        "version true": (text.replace('"version": 1', '"version": true'), "trace version true"),
        "NaN": (text[:-1] + ', "x": NaN}', "NaN is not a JSON value"),
        "no robots": (json.dumps(base | {"robots": []}), "has no robots"),
        "bad reference": (json.dumps(base | {"cargo": [dict(base["cargo"][0], to=99)]}), "destination 'to'"),
        "nested": (text[:-1] + ', "x": ' + "[" * 5000 + "]" * 5000 + "}", "nested too deeply"),
        "long number": (text.replace('"seed": 3', '"seed": ' + "7" * 5000), "seed must be a whole number"),
    }
    for name, (bad, message) in cases.items():
        path = tmp_path / "t.json"
        path.write_text(bad)
        for argv in (["export-html", str(path), "-o", str(tmp_path / "t.html")], ["view", "--no-browser", str(path)]):
            assert cli.main(argv) == 2, name
            err = capsys.readouterr().err
            assert message in err and "Traceback" not in err, (name, err)
            assert err.count("\n") == 1, err
    assert not (tmp_path / "t.html").exists()
    # A byte order mark is allowed (as the browser allows it).
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert cli.main(["export-html", str(path), "-o", str(tmp_path / "bom.html")]) == 0


@pytest.fixture(scope="module")
def stream_lines(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    """The lines of a real version 2 trace (figure-4, two cooperative robots, seed 3)."""
    import gzip

    path = tmp_path_factory.mktemp("v2") / "run.trace.gz"
    shelfrelay.simulate(layout="figure-4", strategy="cooperative", robots=2, seed=3, trace=str(path), max_steps=60)
    return gzip.open(path, "rt", encoding="utf-8").read().splitlines()


def stream_verdict(text: str, path: Path) -> str | None:
    """None if the Python readers accept the v2 trace ``text`` (check_stream, then every event
    through read_stream), else the message."""
    import gzip

    from shelfrelay.viewer import read_stream

    with gzip.open(path, "wt", encoding="utf-8") as f:
        f.write(text)
    try:
        read_stream(path)
    except shelfrelay.ShelfrelayError as e:
        return str(e)
    return None


def test_python_and_the_page_judge_the_v2_corpus_alike(stream_lines: list[str], tmp_path: Path,
                                                        viewer_url: str, viewer_page: Any) -> None:
    from stream_corpus import stream_corpus

    cases = stream_corpus(stream_lines)
    py = [stream_verdict(c.text, tmp_path / f"c{i}.trace.gz") for i, c in enumerate(cases)]
    assert [(c.name, v) for c, v in zip(cases, py, strict=True) if (v is None) != c.good] == []
    page, console = viewer_page
    page.goto(viewer_url)
    page.wait_for_function("window.shelfrelay && window.shelfrelay.checkStreamText")
    js = page.evaluate("async (texts) => { const out = []; for (const t of texts) out.push(await window.shelfrelay.checkStreamText(t)); return out; }",
                       [c.text for c in cases])
    assert [(c.name, v) for c, v in zip(cases, js, strict=True) if (v is None) != c.good] == []
    assert console.errors == []
