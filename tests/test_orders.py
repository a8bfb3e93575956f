"""Orders that arrive over time (issue 14): the order models through the API, the command line
and sweeps, their errors, and ``shelfrelay capacity``. The simulation itself is tested in the core
(crates/shelfrelay-core/tests/it.rs, ``mod orders``)."""

from __future__ import annotations

import csv
import json

import pytest
import shelfrelay
from shelfrelay.cli import main
from shelfrelay.exceptions import ParameterError, UnknownNameError


def test_batch_is_the_default_and_has_no_order_metrics():
    r = shelfrelay.simulate("paper-1", "cooperative", 4, 1)
    assert r.orders is None and r.outcome == "finished"
    assert r.to_dict() == shelfrelay.simulate("paper-1", "cooperative", 4, 1, orders="batch").to_dict()


def test_a_poisson_run_ends_at_its_horizon_with_lifelong_metrics():
    r = shelfrelay.simulate("paper-1", "individual", 3, 2, orders="poisson", order_rate=8.5,
                            initial_fill=0.25, horizon=30_000, warmup=3_000, series=1000)
    o = r.orders
    assert (r.outcome, r.steps, r.finished) == ("horizon", 30_000, True)
    assert o["horizon"] == 30_000 and o["warmup"] == 3_000 and o["order_rate"] == 8.5
    assert o["arrived"] == o["delivered"] + o["backlog"]
    assert o["lead_p50"] <= o["lead_p95"] <= o["lead_max"]
    assert abs(o["throughput"] - o["offered"]) < 0.1 * o["offered"]
    assert abs(sum(o["utilization"].values()) - 1) < 1e-9
    ts = r.series()
    # 0.25 * 50 = 12.5 shelves, rounded half away from zero: 13.
    assert ts["arrived"][0] == 13 and ts["arrived"][-1] == o["arrived"]
    assert [a - b for a, b in zip(ts["arrived"], ts["delivered"], strict=True)] == ts["backlog"]
    # Same seed, same arrivals and results.
    again = shelfrelay.simulate("paper-1", "individual", 3, 2, orders="poisson", order_rate=8.5,
                                initial_fill=0.25, horizon=30_000, warmup=3_000)
    assert again.orders == o


def test_an_order_file_replays_and_the_viewer_trace_has_the_arrivals(tmp_path):
    shelves = shelfrelay.Layout.named("paper-1").shelves
    (x, y) = shelves[5]
    f = tmp_path / "orders.csv"
    f.write_text(f"step,shelf,destination\n0,any,D3\n40,{x}:{y},D1\n900,any,12\n")
    r = shelfrelay.simulate("paper-1", "cooperative", 2, 1, orders=f, horizon=5000, trace=True)
    t = r.trace
    assert len(t["cargo"]) == 1 and t["cargo"][0]["to"] == 2
    arrive = [(e["t"], e["to"]) for e in t["events"] if e["e"] == "arrive"]
    assert arrive == [(40, 0), (900, 11)]
    assert [e for e in t["events"] if e["e"] == "arrive"][0]["x"] == x
    assert r.orders["arrived"] == 3 and t["orders"]["horizon"] == 5000


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("5,1:1\n", r"orders.csv:1: 2 fields; allowed: 3, step,shelf,destination"),
        ("0,any,1\nsoon,any,1\n", r'orders.csv:2: step "soon" is not a whole number'),
        ("0,0:0,1\n", r'orders.csv:1: cell 0:0 is not a shelf of layout "paper-1"'),
        ("0,any,D13\n", r'orders.csv:1: destination 13 does not exist; layout "paper-1" has destinations 1 to 12'),
        ("0,any,north\n", r'orders.csv:1: destination "north" is not a destination number'),
    ],
)
def test_bad_order_files_name_the_line(tmp_path, text, message):
    f = tmp_path / "orders.csv"
    f.write_text(text)
    with pytest.raises(ParameterError, match=message):
        shelfrelay.simulate("paper-1", "individual", 2, 1, orders=str(f))


@pytest.mark.parametrize(
    ("params", "error", "message"),
    [
        ({"orders": "poisson", "order_rate": -2}, ParameterError, r"order_rate: -2 is out of range; allowed: 0 to"),
        ({"orders": "poisson", "horizon": 0}, ParameterError, r"horizon: 0 is out of range; allowed: 1 to"),
        ({"orders": "poisson", "initial_fill": 1.5}, ParameterError, r"initial_fill: 1.5 is out of range"),
        ({"orders": "poisson", "inbound": "0:0"}, ParameterError, r"inbound: cell 0:0 .* is not a shelf"),
        ({"orders": "poisson", "horizon": 50, "warmup": 60}, ParameterError, r"warmup: 60 is not below horizon = 50"),
        ({"orders": "poisson", "order_rate": float("nan")}, ParameterError, r"order_rate: nan is not a finite number"),
        ({"orders": ""}, ParameterError, r"orders: empty; allowed: batch, poisson or the path"),
        ({"order_rat": 5}, UnknownNameError, r'unknown parameter "order_rat"; valid parameters are: .*order_rate'),
    ],
)
def test_bad_order_parameters_are_clear(params, error, message):
    with pytest.raises(error, match=message):
        shelfrelay.simulate("paper-1", "individual", 2, 1, **params)


def test_run_command_with_orders(tmp_path, capsys):
    assert main(["run", "--strategy", "individual", "--orders", "poisson", "--order-rate", "6",
                 "--horizon", "20000", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["outcome"] == "horizon" and d["orders"]["order_rate"] == 6.0
    assert main(["run", "--orders", "poisson", "--horizon", "20000"]) == 0
    out = capsys.readouterr().out
    assert "throughput" in out and "lead time  mean" in out
    assert main(["run", "--orders", str(tmp_path / "none.csv")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("shelfrelay: error: cannot read") and "Traceback" not in err
    assert main(["run", "--orders", "poisson", "--order-rate", "-1"]) == 2
    assert "order_rate: -1 is out of range" in capsys.readouterr().err


def test_a_sweep_with_orders_writes_the_order_columns(tmp_path):
    rows = shelfrelay.sweep(layouts=["paper-1"], strategies=["individual"], robots=[2], seeds=1,
                            params={"orders": ["batch", "poisson"], "order_rate": 7.5, "horizon": 10_000},
                            out=tmp_path)
    assert [r["outcome"] for r in rows] == ["finished", "horizon"]
    with open(tmp_path / "results.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert "lead_p95" in table[0] and "saturated" in table[0]
    assert table[0]["throughput"] == "" and float(table[1]["throughput"]) > 0
    assert table[1]["order_rate"] == "7.5"
    back = shelfrelay.experiments.read_results(tmp_path / "results.csv")
    assert back[1]["saturated"] is False and back[0]["lead_p95"] is None


def test_capacity_answers_and_writes_its_files(tmp_path, capsys):
    cap = shelfrelay.capacity("paper-1", ["individual", "cooperative"], robots=[1, 3], rates=[4, 30],
                              seeds=1, horizon=15_000, lead_target=1500, out=tmp_path, jobs=1)
    assert {f.name for f in cap.files} == {"results.csv", "capacity.csv", "capacity.png", "lead_time.png"}
    assert len(cap.table) == 2 * 2 * 2
    with open(tmp_path / "capacity.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 8
    by = {(a.strategy, a.rate): a for a in cap.answers}
    # One robot keeps up with 4 orders per 1000 steps; at 30 one cooperative robot cannot.
    assert by[("individual", 4.0)].robots == 1
    sat = {(t["strategy"], t["order_rate"], t["robots"]): t["saturated_share"] for t in cap.table}
    assert sat[("cooperative", 30.0, 1)] == 1.0
    assert by[("cooperative", 30.0)].robots != 1
    for a in cap.answers:
        if a.robots is not None:
            assert a.lead_p95 < 1500
    assert main(["capacity", "--robots", "1", "--rates", "0", "--seeds", "1", "--out", str(tmp_path / "c")]) == 2
    assert "invalid rates: '0'; allowed: numbers above 0" in capsys.readouterr().err


def test_the_viewer_replays_arriving_cargo(viewer_url, viewer_page):
    """The page shows cargo appearing: not there before its arrive event, on its shelf from its
    step, and the side panel counts delivered of arrived with the backlog."""
    from shelfrelay.viewer import check_trace

    r = shelfrelay.simulate("paper-1", "individual", 2, 3, orders="poisson", order_rate=10,
                            initial_fill=0.1, horizon=3000, trace=True)
    t = check_trace(r.trace)
    arrivals = [e for e in t["events"] if e["e"] == "arrive"]
    assert len(t["cargo"]) == 5 and len(arrivals) == r.orders["arrived"] - 5
    first = arrivals[0]
    page, console = viewer_page
    page.goto(viewer_url)
    page.wait_for_selector("#layout option", state="attached")
    page.set_input_files("#trace-file", files=[{"name": "lifelong.json", "mimeType": "application/json",
                                                "buffer": r.trace_json.encode()}])
    page.wait_for_function("window.shelfrelay && window.shelfrelay.loaded()", timeout=20_000)

    def cargo_at(step):
        page.evaluate(f"window.shelfrelay.seek({step})")
        page.wait_for_function(f"document.getElementById('world').dataset.step === '{step}'")
        return page.evaluate("window.shelfrelay.state()")

    before = cargo_at(first["t"] - 1)
    assert before["cargo"][first["c"]]["where"] == "pending" and before["arrived"] == 5
    at = cargo_at(first["t"])
    c = at["cargo"][first["c"]]
    assert (c["where"], c["x"], c["y"]) == ("shelf", first["x"], first["y"]) and at["arrived"] == 6
    end = cargo_at(r.steps)
    assert end["arrived"] == r.orders["arrived"] and end["delivered"] == r.delivered
    assert page.text_content("#delivered-value") == (
        f"{r.delivered}/{r.orders['arrived']} arrived, backlog {r.orders['backlog']}")
    assert console.errors == []


def test_sweep_command_with_orders_writes_capacity_files_and_reproduce_refuses_them(tmp_path, capsys):
    f = tmp_path / "s.toml"
    (tmp_path / "o.csv").write_text("0,any,1\n100,any,2\n")
    f.write_text('layouts = ["paper-1"]\nstrategies = ["individual"]\nrobots = [2]\nseeds = 1\n'
                 '[params]\norders = ["poisson", "o.csv"]\norder_rate = 6\nhorizon = 5000\n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "out"), "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert "capacity.csv" in out and "throughput" in out
    with open(tmp_path / "out" / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    # The order file is read beside the sweep file.
    assert [r["orders"] for r in rows] == ["poisson", str(tmp_path / "o.csv")]
    assert rows[1]["outcome"] == "horizon" and int(rows[1]["delivered"]) == 2
    assert main(["reproduce", "--param", "orders=poisson", "--out", str(tmp_path / "rep")]) == 2
    assert "orders other than batch end at a horizon" in capsys.readouterr().err
