"""``shelfrelay bench``: the quick run writes every case with positive numbers (no timing
assertions: machines are noisy)."""

from __future__ import annotations

import json

from shelfrelay.bench import cases
from shelfrelay.cli import main

POSITIVE = (
    "runs",
    "robots",
    "cells",
    "cargo",
    "wall_s",
    "steps",
    "robot_steps",
    "robot_steps_per_s",
    "plans",
    "plan_nodes",
    "mean_plan_us",
    "peak_rss_mb",
)


def test_quick_bench_writes_every_case_with_positive_numbers(tmp_path, capsys):
    out = tmp_path / "out.json"
    assert main(["bench", "--quick", "--jobs", "2", "--json", str(out)]) == 0
    doc = json.loads(out.read_text(encoding="utf-8"))
    assert doc["tool"] == "shelfrelay bench" and doc["quick"] is True
    names = [c["case"] for c in doc["cases"]]
    assert names == [c.name for c in cases(quick=True, jobs=2)]
    for must in ("paper-grid", "paper-grid/2-threads", "paper-1/individual/4", "paper-1/cooperative/4"):
        assert must in names
    assert any(n.startswith("large-") for n in names)
    for c in doc["cases"]:
        for key in POSITIVE:
            assert c[key] > 0, (c["case"], key, c[key])
        assert c["peak_delta_mb"] >= 0
        assert 0 <= c["finished"] <= c["runs"]
        assert sum(c["outcomes"].values()) == c["runs"]
    grid = next(c for c in doc["cases"] if c["case"] == "paper-grid")
    assert grid["runs"] == 2 * 2 * 5 * 2, "quick: 2 seeds of the 2 x 2 x 5 grid"
    doubled = {(g["series"], g["doubled"]) for g in doc["growth"]}
    assert doubled == {(s, d) for s in ("individual", "cooperative") for d in ("cells", "robots", "cargo")}
    for g in doc["growth"]:
        assert g["robot_steps_x"] > 0 and g["wall_x"] > 0
    assert doc["speedup"]["threads"] == 2 and doc["speedup"]["x"] > 0
    py = doc["python_strategy"]
    assert py["runs"] == 2 * 5 and py["builtin_s"] > 0 and py["ratio"] > 0
    printed = capsys.readouterr().out
    assert "paper-grid" in printed and "growth (vs base)" in printed
    assert "python-strategy: 10 individual runs" in printed
    assert [(r["layout"], r["robots"]) for r in doc["rl"]] == [("paper-1", 4), ("large-20x20", 20)]
    assert all(r["decisions"] > 0 and r["decisions_per_s"] > 0 for r in doc["rl"])
    assert "decisions/s" in printed


def test_full_case_list_has_the_paper_grid_and_the_large_presets():
    full = cases(quick=False, jobs=1)
    grid = next(c for c in full if c.name == "paper-grid")
    assert sum(len(js) for _, js in grid.work) == 200
    names = [c.name for c in full]
    assert "large-100x50/individual/50" in names and "large-100x50/cooperative/50" in names
    assert "large-100x50/mixed/100" in names
    assert not any(n.startswith("paper-grid/") for n in names), "no thread case with --jobs 1"


def test_bad_jobs_is_an_error(capsys):
    assert main(["bench", "--quick", "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err
