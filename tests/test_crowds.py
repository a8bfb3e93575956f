"""Crowds that never gridlock (issue 26): the default rules of motion on large warehouses.

The jam class and its trace are in docs/model.md, "Crowds that never gridlock".
"""

from shelfrelay import simulate


def test_a_crowd_in_the_destinations_alley_flows_with_the_defaults_and_jams_without_zone_control():
    # 40 individual robots on large-20x20: before zone control and the boxed-in rule, the
    # destinations' alley filled from both ends and the run jammed at step 5,518 with 18 of 400
    # cargo delivered.
    before = simulate("large-20x20", "individual", 40, 1, jam_steps=5000,
                      zone_control="off", boxed_replan="wait")
    assert before.outcome == "jam" and before.delivered < 40, before.reason
    now = simulate("large-20x20", "individual", 40, 1, jam_steps=5000)
    assert now.finished and now.delivered == 400, now.reason


# --- `flow`: any family layout one-way without editing a file (issue 26 item 3) -----------------

import json  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402
from shelfrelay import Layout, ParameterError, World, sweep  # noqa: E402
from shelfrelay.cli import main  # noqa: E402
from shelfrelay.exceptions import ShelfrelayError  # noqa: E402
from shelfrelay.experiments import load_sweep_file  # noqa: E402


def test_flow_turns_every_preset_one_way_in_simulate_world_and_layout():
    for name in shelfrelay_names():
        two, one = Layout.named(name), Layout.named(name, flow="one-way")
        assert not two.one_way and one.one_way, name
        assert one.cargo == two.cargo and one.parking == two.parking, name
        assert set("^v<>") & set(one.to_map()) and not set("^v<>") & set(two.to_map()), name
    r = simulate("figure-4", "individual", 2, 1, flow="one-way")
    assert r.finished and r.delivered == r.cargo
    assert r.steps != simulate("figure-4", "individual", 2, 1).steps  # the one-way run differs
    w = World("figure-4", "cooperative", 2, 1, flow="one-way")
    assert w.layout.one_way and w.run().finished


def shelfrelay_names():
    from shelfrelay import _core

    return _core.layout_names()


def test_flow_errors_name_what_was_wrong(tmp_path: Path):
    with pytest.raises(ParameterError, match=r"invalid parameter flow: 'sideways'; allowed: \"two-way\" or \"one-way\""):
        simulate("paper-1", "individual", 1, 1, flow="sideways")
    drawn = tmp_path / "drawn.txt"
    drawn.write_text("+-+D\n|S|.\nP-+.\n")
    with pytest.raises(ShelfrelayError, match=r"drawn.txt, a drawn map; flow applies to the family layouts"):
        simulate(str(drawn), "individual", 1, 1, flow="one-way")
    with pytest.raises(ParameterError, match=r"given with a Layout object"):
        World(Layout.named("paper-1"), "individual", 1, 1, flow="one-way")
    fam = tmp_path / "fam.toml"
    fam.write_text('tables = 3\nplaces = 4\ndestinations = 2\nflow = "one-way"\n')
    assert Layout.from_file(fam).one_way and not Layout.from_file(fam, flow="two-way").one_way


def test_run_and_layouts_take_flow(capsys: pytest.CaptureFixture[str]):
    assert main(["run", "--layout", "figure-4", "--flow", "one-way", "--robots", "2", "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert one["finished"] is True
    assert main(["layouts"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert len(listing) == len(shelfrelay_names()) and all("--flow two-way|one-way" in line for line in listing)
    assert main(["layouts", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert all(i["flows"] == ["two-way", "one-way"] and i["flow"] == "two-way" for i in info)
    assert main(["layouts", "--show", "large-20x20", "--flow", "one-way"]) == 0
    assert "v" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["run", "--flow", "sideways"])
    assert e.value.code == 2
    assert "invalid choice: 'sideways'" in capsys.readouterr().err


def test_sweep_files_take_flows(tmp_path: Path):
    f = tmp_path / "s.toml"
    f.write_text('layouts = ["figure-4"]\nflows = ["two-way", "one-way"]\nstrategies = ["individual"]\n'
                 'robots = 2\nseeds = 1\n')
    grid = load_sweep_file(f)
    assert [s.label for s in grid.layouts] == ["figure-4 (two-way)", "figure-4 (one-way)"]
    rows = sweep(layouts="figure-4", flows="one-way", strategies="individual", robots=2, seeds=1)
    assert rows[0]["layout"] == "figure-4 (one-way)" and rows[0]["finished"] is True
    assert rows[0]["T_total"] == simulate("figure-4", "individual", 2, 1, flow="one-way").t_total
    (tmp_path / "m.txt").write_text("+-+D\n|S|.\nP-+.\n")
    f.write_text('layouts = ["m.txt"]\nflows = ["one-way"]\n')
    with pytest.raises(ShelfrelayError, match=r"s.toml: flows: m.txt: .*a drawn map"):
        load_sweep_file(f)
    f.write_text('layouts = ["paper-1"]\nflows = ["uphill"]\n')
    with pytest.raises(ParameterError, match=r"invalid flows: 'uphill' is not a flow"):
        load_sweep_file(f)


# --- WR-1 of issue 19: giving way never drives a robot into a pocket -----------------------------


def test_giving_way_never_parks_a_robot_in_a_one_way_pocket(tmp_path: Path):
    # owjam.txt: the second robot gave way up through the '^' into the '|' cell above it, whose
    # only exit is the turntable the other robot then waits on; 2 cooperative robots jammed with
    # nothing delivered in 19 of seeds 1-40 (1 or 3 robots, and the two-way map, always finished).
    owjam = tmp_path / "owjam.txt"
    owjam.write_text("+-+D\n|S|.\n|S^.\nPPP.\n")
    for seed in range(1, 41):
        for strategy in ("cooperative", "individual"):
            r = simulate(str(owjam), strategy, 2, seed, jam_steps=2000)
            assert r.finished and r.delivered == 2, (strategy, seed, r.reason)


# --- the crowd sweep's subset (issue 26 item 4): every preset, flow and strategy -----------------


def test_the_crowd_subset_has_no_jam_on_any_preset_flow_or_strategy():
    from shelfrelay.experiments.crowds import PRESETS, STRATEGIES, classify, run_case, subset

    seen = set()
    for case in subset():
        for row in run_case(case, jobs=2):
            seen.add((case.preset, case.flow, row["strategy"]))
            assert row["class"] != "jam", (case.label, row["strategy"], row["reason"])
            assert row["class"] in ("finished", "served", "saturated"), (case.label, row["reason"])
            if case.preset == "large-20x20":
                assert row["class"] == "finished" and row["delivered"] == 400
    assert seen == {(p, f, s) for p in PRESETS for f in ("two-way", "one-way") for s in STRATEGIES}
    # A lifelong run that keeps up ran to its horizon: served, or saturated when its backlog grew;
    # neither is a jam.
    assert classify({"outcome": "horizon", "saturated": True}) == "saturated"
    assert classify({"outcome": "horizon", "saturated": False}) == "served"
    assert classify({"outcome": "jam", "saturated": True}) == "jam"
    assert classify({"outcome": "livelock", "saturated": False}) == "livelock"


class _Shuffler:
    """Picks the nearest free cargo and drops it back onto an empty shelf: picks and drops go on,
    no cargo ever reaches its destination."""

    name = "shuffler"

    def choose_pick(self, view):
        return view.nearest_free_cargo()

    def choose_drop(self, view, cargo):
        shelves = [(x, y) for x in range(1, 10, 2) for y in range(1, 11)]  # paper-1's 5 x 10
        return next(p for p in shelves if view.on_shelf(p) is None)


def test_a_run_that_picks_and_drops_but_never_delivers_ends_as_a_livelock_not_at_the_budget():
    # The jam check sees picks and drops as progress; the livelock check ends the run once no
    # cargo was delivered for its window (one trip over every track cell at a turn's cost, here
    # longer than the jam window of 1,000 steps), long before the step budget.
    r = simulate("paper-1", _Shuffler(), 1, 1, jam_steps=1000)
    assert r.outcome == "livelock", r.reason
    assert r.delivered == 0 and not r.finished
    assert 1000 < r.steps < 10_000, r.steps
    assert "livelock detected, no cargo delivered for" in r.reason
    # The paper's strategy on the same run delivers everything.
    assert simulate("paper-1", "individual", 1, 1, jam_steps=1000).outcome == "finished"
