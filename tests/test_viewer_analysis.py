"""The viewer as an analysis tool (issue 23), in a headless Chromium: the heatmap against waits
and occupancy counted here from the trace, the charts against ``RunResult.series()``, the event
list, go-to-step, trails, the parameters panel, the file dialog's types and fit zoom on a wide
map. One page load per test, a paper run and a short run of the 202-column large layout."""

from __future__ import annotations

from collections import Counter
from typing import Any

import pytest
import shelfrelay
from test_viewer_ui import open_page, open_trace_file, shown_step

RESULT_KEYS = ("moving", "handling", "waiting", "idle", "parked", "waits", "delivered")


RUN = {"layout": "paper-1", "strategy": "cooperative", "robots": 4, "seed": 1}


@pytest.fixture(scope="module")
def run() -> Any:
    """paper-1, cooperative, 4 robots, seed 1 (waits, withdrawals, handovers), with its trace."""
    return shelfrelay.simulate(**RUN, trace=True)


@pytest.fixture(scope="module")
def series() -> Any:
    """The same run's time series, every step (a run records a series or a trace, not both)."""
    return shelfrelay.simulate(**RUN, series=1).series()


def hottest(trace: dict[str, Any], lo: int = 0, hi: float = float("inf")) -> tuple[list[int], int]:
    """The cell with most waits for it in steps lo..hi (the first in reading order on a tie)."""
    w = trace["layout"]["width"]
    c = Counter(e["y"] * w + e["x"] for e in trace["events"] if e["e"] == "wait" and lo <= e["t"] <= hi)
    most = max(c.values())
    cell = min(k for k, v in c.items() if v == most)
    return [cell % w, cell // w], most


def wait_analysis(page: Any) -> None:
    page.wait_for_function("window.shelfrelay.notable && window.shelfrelay.notable.ready()", timeout=30_000)


def test_heatmap_charts_events_and_go_to_step_follow_the_trace(serve: Any, viewer_page: Any, run: Any, series: Any) -> None:
    page, console = viewer_page
    trace = run.trace
    open_page(page, serve(trace))
    wait_analysis(page)

    # Heatmap: the hottest cell is the one with most waits; over a window, that window's.
    page.check("#heat-on")
    info = page.evaluate("window.shelfrelay.heatmap.info()")
    cell, most = hottest(trace)
    assert (info["hot"], info["max"], info["total"]) == (cell, most, run.metrics["waits"])
    assert page.is_visible("#heat-legend") and f"most {most} at ({cell[0]},{cell[1]})" in page.text_content("#heat-text")
    # Pointing at the cell says its count.
    assert f"heatmap: {most} waits for the cell" in page.evaluate(f"window.shelfrelay.describeCell({cell[0]}, {cell[1]})")[-1]
    page.fill("#heat-from", "200")
    page.fill("#heat-to", "900")
    page.press("#heat-to", "Enter")
    page.wait_for_function("window.shelfrelay.heatmap.info().from === 200 && window.shelfrelay.heatmap.info().done")
    info = page.evaluate("window.shelfrelay.heatmap.info()")
    assert (info["hot"], info["max"]) == hottest(trace, 200, 900)
    # Occupancy: every robot is on some cell at every step (no depot): robots x steps in all.
    page.fill("#heat-from", "")
    page.fill("#heat-to", "")
    page.press("#heat-to", "Enter")
    page.select_option("#heat-kind", "occupancy")
    page.wait_for_function("window.shelfrelay.heatmap.info().done && window.shelfrelay.heatmap.info().from === 0")
    end = page.evaluate("window.shelfrelay.state().maxStep")
    assert page.evaluate("window.shelfrelay.heatmap.info().total") == len(trace["robots"]) * end

    # Charts: the samples are RunResult.series() at the same steps; the last delivered count is the run's.
    data = page.evaluate("window.shelfrelay.charts.data()")
    at = {t: i for i, t in enumerate(series["t"])}
    assert data["t"][-1] == end and data["delivered"][-1] == run.delivered == len(trace["cargo"])
    common = [j for j, t in enumerate(data["t"]) if t in at]
    assert len(common) > 100
    for key in RESULT_KEYS:
        assert [data[key][j] for j in common] == [series[key][at[data["t"][j]]] for j in common], key
    assert [c["id"] for c in page.evaluate("window.shelfrelay.charts.shown()")] == ["delivered", "states", "waits"]
    # A click on the middle of a chart shows the step there.
    box = page.locator("canvas[data-chart=delivered]").bounding_box()
    plot_left, plot_w = box["x"] + 40, box["width"] - 48  # charts.js: PAD_L, PAD_L + PAD_R
    page.mouse.click(plot_left + plot_w / 2, box["y"] + box["height"] / 2)
    assert abs(shown_step(page) - end / 2) <= end / plot_w + 1
    cap = page.text_content("canvas[data-chart=delivered] >> xpath=preceding-sibling::figcaption")
    assert cap.startswith("delivered: ")

    # Events: every WITHDRAWAL_MOVE task, the last delivery at T_total; a click shows its step.
    marks = page.evaluate("window.shelfrelay.notable.list()")
    withdrawals = [e["t"] for e in trace["events"] if e["e"] == "task" and e["task"] == "WITHDRAWAL_MOVE"]
    assert [m["step"] for m in marks if m["kind"] == "withdrawal"] == withdrawals
    assert [m["step"] for m in marks if m["kind"] == "delivery"] == [run.t_total]
    assert any(m["kind"] == "deadlock" for m in marks) and run.metrics["deadlocks"] > 0
    page.select_option("#event-kind", "delivery")
    page.click("#event-list button.delivery")
    assert shown_step(page) == run.t_total

    # Go to step.
    page.fill("#goto", "777")
    page.press("#goto", "Enter")
    assert shown_step(page) == 777
    page.fill("#goto", "-3")
    page.press("#goto", "Enter")
    assert "Go to step: a whole number from 0" in page.text_content("#message")

    # Trails: each robot's cells of the last 40 steps, counted here from its move events.
    page.check("#trails-on")
    page.fill("#trail-steps", "40")
    page.press("#trail-steps", "Enter")
    for i in range(len(trace["robots"])):
        moves = [e for e in trace["events"] if e["r"] == i and e["e"] == "move" and e["t"] <= 777]
        inside = [m for m in moves if m["t"] > 777 - 40]
        before = moves[len(moves) - len(inside) - 1] if len(moves) > len(inside) else trace["robots"][i]
        want = [[before["x"], before["y"]]] + [[m["x"], m["y"]] for m in inside]
        assert page.evaluate(f"window.shelfrelay.trails.cells({i})") == want
    assert console.errors == []


def test_parameters_panel_marks_changes_and_hides_what_the_run_does_not_use(serve: Any, viewer_page: Any) -> None:
    page, console = viewer_page
    open_page(page, serve(), loaded=False)
    assert ".trace.gz" in page.get_attribute("#trace-file", "accept").split(",")
    ind = shelfrelay.simulate(layout="paper-1", strategy="individual", robots=2, seed=3, trace=True, gt=10, max_steps=400).trace
    open_trace_file(page, ind)
    rows = page.eval_on_selector_all("#params tr[data-param]", "els => els.map(e => [e.dataset.param, e.className])")
    names = [n for n, _ in rows]
    assert "gt" in names and not {"coop_pick", "coop_hold"} & set(names)
    assert [n for n, cls in rows if "changed" in cls] == ["gt", "max_steps"]
    assert page.text_content("#params tr[data-param=gt] td") == "10"
    page.click("#params-all")
    shown = page.eval_on_selector_all("#params tr.unused", "els => els.map(e => e.dataset.param)")
    assert {"coop_pick", "coop_hold"} <= set(shown)
    # The form: only what the chosen strategy uses; a field set differently from its default is marked.
    page.click("#param-box summary")
    page.select_option("#strategy", "individual")
    assert page.is_hidden("#param-grid [data-param=coop_pick]") and page.is_hidden("#param-grid [data-param=coop_hold]")
    page.select_option("#strategy", "adaptive")
    assert page.is_visible("#param-grid [data-param=coop_pick]") and page.is_visible("#param-grid [data-param=coop_hold]")
    assert "changed" in page.get_attribute("xpath=//*[@data-param='gt']/ancestor::label", "class")
    assert console.errors == []


def test_a_wide_map_fills_the_canvas_at_fit_zoom(serve: Any, viewer_page: Any) -> None:
    page, console = viewer_page
    big = shelfrelay.simulate(layout="large-100x50", strategy="individual", robots=8, seed=1, trace=True, max_steps=1500).trace
    assert big["layout"]["width"] == 202
    open_page(page, serve(big))
    page.wait_for_function("document.getElementById('main').classList.contains('wide')")
    page.evaluate("window.shelfrelay.seek(0)")
    shown_step(page)
    size = page.evaluate("[document.getElementById('world').clientWidth, document.getElementById('world').clientHeight]")
    scale = page.evaluate("window.shelfrelay.state().scale")
    w, h = big["layout"]["width"] * scale, big["layout"]["height"] * scale
    # The map spans the window's width (the panel is below it) and most of the canvas's height.
    assert size[0] >= 1270 and w >= 0.97 * size[0] - 24 and h >= 0.9 * (size[1] - 24)
    # The heatmap on the large trace: its hottest cell is the one with most waits.
    wait_analysis(page)
    page.check("#heat-on")
    info = page.evaluate("window.shelfrelay.heatmap.info()")
    assert (info["hot"], info["max"]) == hottest(big)
    assert console.errors == []


LIFELONG = {"layout": "paper-1", "strategy": "cooperative", "robots": 4, "seed": 1, "orders": "poisson",
            "order_rate": 40, "horizon": 3000}


def test_a_lifelong_run_charts_arrivals_and_backlog_and_marks_saturation(serve: Any, viewer_page: Any) -> None:
    page, console = viewer_page
    res = shelfrelay.simulate(**LIFELONG, trace=True)
    series = shelfrelay.simulate(**LIFELONG, series=1).series()
    assert res.orders["saturated"]
    open_page(page, serve(res.trace))
    wait_analysis(page)
    assert [c["id"] for c in page.evaluate("window.shelfrelay.charts.shown()")] == ["delivered", "states", "waits", "orders"]
    data = page.evaluate("window.shelfrelay.charts.data()")
    at = {t: i for i, t in enumerate(series["t"])}
    common = [j for j, t in enumerate(data["t"]) if t in at]
    for key in ("delivered", "waiting", "waits"):
        assert [data[key][j] for j in common] == [series[key][at[data["t"][j]]] for j in common], key
    # Arrived: cargo put on a shelf by the step (the trace's arrive events); the core's series also
    # counts the orders still at the dock, so it is never below the page's.
    arrive = [e["t"] for e in res.trace["events"] if e["e"] == "arrive"]
    n0 = len(res.trace["cargo"])
    assert data["arrived"] == [n0 + sum(t <= s for t in arrive) for s in data["t"]]
    assert all(data["arrived"][j] <= series["arrived"][at[data["t"][j]]] for j in common)
    assert data["backlog"] == [a - d for a, d in zip(data["arrived"], data["delivered"], strict=True)]
    sat = [m for m in page.evaluate("window.shelfrelay.notable.list()") if m["kind"] == "saturation"]
    assert len(sat) == 1 and sat[0]["step"] >= res.orders["warmup"]
    # From there on the backlog never falls below its value there.
    j = data["t"].index(sat[0]["step"])
    assert min(data["backlog"][j:]) == data["backlog"][j] < data["backlog"][-1]
    assert console.errors == []
