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
    "cpu_s",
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


def test_only_and_compare_print_old_new_and_speed_up_per_case(tmp_path, capsys):
    old = tmp_path / "old.json"
    assert main(["bench", "--quick", "--only", "paper-1/", "--json", str(old)]) == 0
    first = json.loads(old.read_text(encoding="utf-8"))
    assert [c["case"] for c in first["cases"]] == ["paper-1/individual/4", "paper-1/cooperative/4"]
    assert "python_strategy" not in first and "rl" not in first, "--only leaves out the other sections"
    capsys.readouterr()
    new = tmp_path / "new.json"
    assert main(["bench", "--quick", "--only", "paper-1/", "--compare", str(old), "--json", str(new)]) == 0
    doc = json.loads(new.read_text(encoding="utf-8"))
    rows = doc["compare"]["cases"]
    assert [r["case"] for r in rows] == ["paper-1/individual/4", "paper-1/cooperative/4"]
    for r, o in zip(rows, first["cases"]):
        assert r["old_wall_s"] == o["wall_s"] and r["old_cpu_s"] == o["cpu_s"]
        assert r["wall_x"] == o["wall_s"] / r["new_wall_s"] and r["cpu_x"] == o["cpu_s"] / r["new_cpu_s"]
        assert r["same_steps"] is True, "the same build simulates the same steps"
    printed = capsys.readouterr().out
    assert f"compared with {old}" in printed and "same" in printed


def test_compare_with_a_file_that_is_not_a_bench_result_is_an_error_before_running(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"cases": [{"name": "x"}]}', encoding="utf-8")
    assert main(["bench", "--quick", "--compare", str(bad)]) == 2
    captured = capsys.readouterr()
    assert "is not a bench result" in captured.err and "'case' and 'wall_s'" in captured.err
    assert "paper-grid" not in captured.out, "checked before the benchmark"
    bad.write_text("{not json", encoding="utf-8")
    assert main(["bench", "--quick", "--compare", str(bad)]) == 2
    assert "is not JSON" in capsys.readouterr().err
    assert main(["bench", "--quick", "--compare", str(tmp_path / "missing.json")]) == 2
    assert "cannot read --compare" in capsys.readouterr().err
