"""The steppable world (shelfrelay.World) and the time series (RunResult.series, World.series)."""

from __future__ import annotations

import pytest
import shelfrelay
from shelfrelay import ParameterError, ShelfrelayError, World

PAPER_GRID = [
    (layout, strategy, robots, seed)
    for layout in ("paper-1", "paper-2")
    for strategy in ("individual", "cooperative")
    for robots in range(1, 6)
    for seed in range(1, 11)
]


def test_world_run_equals_simulate_on_the_paper_grid():
    for layout, strategy, robots, seed in PAPER_GRID:
        a = shelfrelay.simulate(layout, strategy, robots, seed)
        b = World(layout, strategy, robots, seed, series_every=0).run()
        assert a == b, (layout, strategy, robots, seed)


def test_stepping_in_pieces_equals_one_run():
    whole = shelfrelay.simulate("paper-2", "cooperative", 4, 3, max_steps=50_000)
    w = World("paper-2", "cooperative", 4, 3, max_steps=50_000)
    assert (w.t, w.done, w.outcome) == (0, False, None)
    assert w.step() == 1 and w.t == 1
    made = 1
    while not w.done:
        made += w.step(97)
        w.check_invariants()
    assert made == whole.steps == w.t
    assert w.outcome == "finished"
    assert w.result() == whole
    assert w.metrics() == whole.metrics
    # One call steps as far as asked, and stops at the end of the run.
    w2 = World("paper-2", "cooperative", 4, 3, max_steps=50_000)
    assert w2.step(100_000) == whole.steps and w2.done


def test_stepping_a_finished_world_is_an_error_and_run_a_no_op():
    w = World("paper-1", "individual", 1, 1)
    r = w.run()
    with pytest.raises(ShelfrelayError, match=r"the world is over \(it ended at step \d+: finished\)"):
        w.step()
    assert w.run() == r
    with pytest.raises(ParameterError, match="invalid parameter n: 0; allowed"):
        World("paper-1").step(0)


def test_a_world_that_runs_out_of_steps_says_so():
    w = World("paper-1", "cooperative", 4, 1, max_steps=300)
    assert w.step(10_000) == 300
    assert (w.done, w.outcome) == (True, "step_budget")
    assert not w.result().finished


def test_bad_world_arguments_are_clear_errors():
    with pytest.raises(ParameterError, match="invalid parameter robots"):
        World("paper-1", robots=0)
    with pytest.raises(ParameterError, match="invalid parameter seed"):
        World("paper-1", seed=-1)
    with pytest.raises(ParameterError, match="series_every"):
        World("paper-1", series_every=-1)
    with pytest.raises(shelfrelay.UnknownNameError, match="strategy"):
        World("paper-1", strategy="nope")


def test_snapshot_shows_robots_cargo_and_alleys():
    w = World("paper-1", "cooperative", 3, 2)
    s = w.snapshot()
    assert s["t"] == 0 and len(s["robots"]) == 3 and len(s["cargo"]) == 50
    assert all(r["task"] == "IDLE" and r["activity"] == "parked" for r in s["robots"])
    assert all(c["place"] == "shelf" and c["taken_by"] is None for c in s["cargo"])
    w.step(200)
    s = w.snapshot()
    assert s["t"] == 200
    cells = [(r["x"], r["y"]) for r in s["robots"]]
    assert len(set(cells)) == 3, "one robot per cell"
    held = {a["holder"] for a in s["alleys"]} - {None}
    assert held, "cooperative robots hold alleys"
    for a, alley in enumerate(s["alleys"]):
        if alley["holder"] is not None:
            assert s["robots"][alley["holder"]]["hold"] == a
    for r in s["robots"]:
        if r["carrying"] is not None:
            c = s["cargo"][r["carrying"]]
            assert c["place"] == "robot" and c["robot"] == r["id"] and (c["x"], c["y"]) == (r["x"], r["y"])
        if r["task"] == "GOTO_PICK":
            assert s["cargo"][r["task_cargo"]]["taken_by"] == r["id"]
    assert sum(r["moves"] for r in s["robots"]) == w.metrics()["moves"]
    assert s["delivered"] == sum(c["place"] == "delivered" for c in s["cargo"])


def test_series_columns_add_up_and_match_the_result():
    r = shelfrelay.simulate("paper-1", "individual", 4, 2, series=1)
    s = r.series()
    assert list(s) == list(shelfrelay.world.SERIES_COLUMNS)
    assert s["t"] == list(range(r.steps + 1))
    for k in range(s.rows):
        assert sum(s[c][k] for c in ("moving", "handling", "waiting", "idle", "parked")) == 4
    assert s["delivered"][-1] == r.delivered == 50
    assert s["waits"][-1] == r.metrics["waits"]
    # T_total is the first step with every cargo delivered.
    assert s["delivered"].index(50) == r.t_total
    every10 = r.series(every=10)
    assert every10["t"] == list(range(0, r.steps + 1, 10)) + ([r.steps] if r.steps % 10 else [])
    # Recording the series changes nothing else.
    assert r == shelfrelay.simulate("paper-1", "individual", 4, 2)


def test_world_series_so_far_and_every_n():
    w = World("paper-2", "cooperative", 3, 1, series_every=5)
    w.step(23)
    s = w.series()
    assert s["t"] == [0, 5, 10, 15, 20, 23] and s.every == 5
    assert w.series(every=10)["t"] == [0, 10, 20, 23]
    with pytest.raises(ParameterError, match="a multiple of 5"):
        w.series(every=7)
    with pytest.raises(ParameterError, match="records no time series"):
        World("paper-1", series_every=0).series()
    with pytest.raises(ParameterError, match=r"recorded no time series; run it with simulate\(\.\.\., series=1\)"):
        shelfrelay.simulate("paper-1").series()


def test_series_as_frame():
    w = World("paper-1", "individual", 2, 1)
    w.run()
    df = w.series(every=50).as_frame()
    assert df.index.name == "t" and list(df.columns) == list(shelfrelay.world.SERIES_COLUMNS[1:])
    assert df["delivered"].iloc[-1] == 50


def test_series_counts_what_each_robot_did_in_each_step():
    # A state per robot and step, as the core's per-robot counters count steps: the series'
    # moving + handling over all steps equal the busy steps, waiting the wait steps, idle + parked
    # the idle steps (the row at step 0 is the start).
    r = shelfrelay.simulate("paper-1", "individual", 4, seed=2, series=1)
    ts = r.series()
    rows = range(1, ts.rows)
    assert all(sum(ts[k][i] for k in ("moving", "handling", "waiting", "idle", "parked")) == 4 for i in rows)
    stats = r.robot_stats
    assert sum(ts["moving"][i] + ts["handling"][i] for i in rows) == sum(s["busy_steps"] for s in stats)
    assert sum(ts["waiting"][i] for i in rows) == sum(s["wait_steps"] for s in stats)
    assert sum(ts["idle"][i] + ts["parked"][i] for i in rows) == sum(s["idle_steps"] for s in stats)
    # One-step MOVEs count as moving: a lone robot is never idle between its first move and parking.
    lone = shelfrelay.simulate("paper-1", "individual", 1, seed=2, series=1).series()
    busy = [i for i in range(1, lone.rows) if lone["parked"][i] == 0]
    assert all(lone["idle"][i] == 0 for i in busy)


def test_occupied_cost_prices_the_tracks_other_robots_are_on():
    # Two individual robots on Configuration 2, seed 1: without a price their fresh plans run
    # into each other head on (160 waits); priced at a wait's mean, plans pass round (52).
    runs = {v: shelfrelay.simulate("paper-2", "individual", 2, 1, occupied_cost=v) for v in ("none", "plans", "all")}
    for v, r in runs.items():
        assert r.outcome == "finished" and r.params["occupied_cost"] == v
    assert runs["plans"].metrics["waits"] < runs["none"].metrics["waits"]
    assert runs["plans"].metrics["t_total"] < runs["none"].metrics["t_total"]
    assert shelfrelay.simulate("paper-2", "individual", 2, 1) == runs["none"]
    with pytest.raises(ParameterError, match="occupied_cost.*allowed: none, plans, all"):
        shelfrelay.simulate("paper-2", "individual", 2, 1, occupied_cost="wall")
