"""The command line: run, layouts, help and errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from shelfrelay.cli import build_parser, main


def test_run_prints_a_summary(capsys):
    assert main(["run", "--layout", "paper-1", "--strategy", "cooperative", "--robots", "4", "--seed", "1"]) == 0
    out = capsys.readouterr().out
    assert "layout paper-1, 4 robot(s) (cooperative), seed 1" in out
    assert "T_total" in out and "%EU" in out and "R4" in out


def test_run_json_and_trace(tmp_path, capsys):
    trace = tmp_path / "t.json"
    assert main(["run", "--layout", "figure-4", "--robots", "2", "--json", "--trace", str(trace)]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["finished"] is True and result["robots"] == 2
    t = json.loads(trace.read_text())
    assert t["format"] == "shelfrelay-trace" and t["result"]["metrics"] == result["metrics"]


def test_unfinished_run_exits_3(capsys):
    assert main(["run", "--max-steps", "100"]) == 3
    assert "did not finish: step budget of 100 steps" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--layout", "nope"], 'unknown layout "nope"; valid layouts are: paper-1'),
        (["run", "--strategy", "lazy"], 'unknown strategy "lazy"'),
        (["run", "--robots", "0"], "at least 1 robot"),
        (["run", "--param", "gt=0"], "gt: 0 is out of range"),
        (["run", "--param", "gt"], "write NAME=VALUE"),
        (["run", "--param", "warp=9"], 'unknown parameter "warp"'),
        (["run", "--layout", "missing/file.txt"], "cannot read missing/file.txt"),
        (["run", "--trace", "/nonexistent-dir/t.json"], "cannot write the trace to /nonexistent-dir/t.json"),
    ],
)
def test_bad_input_exits_2_with_a_message(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("shelfrelay: error: ") and message in err
    assert "Traceback" not in err


def test_layouts_list_and_show(capsys):
    assert main(["layouts"]) == 0
    out = capsys.readouterr().out
    for name in ("paper-1", "paper-2", "figure-4"):
        assert name in out
    assert main(["layouts", "--show", "figure-4"]) == 0
    shown = capsys.readouterr().out.splitlines()
    assert shown[1] == "+-+-+-+-+-+D" and shown[-1] == "PPPPPP+-+-+."


def test_every_subcommand_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        assert p.description or p.format_help(), name
        text = p.format_help()
        assert "usage:" in text


def test_module_entry_point_runs():
    out = subprocess.run(
        [sys.executable, "-m", "shelfrelay", "run", "--layout", "figure-4", "--robots", "1"],
        capture_output=True, text=True, timeout=60, check=False,
    )
    assert out.returncode == 0, out.stderr
    assert "all 25 cargo delivered" in out.stdout


def test_run_says_when_its_trace_was_cut(tmp_path, capsys):
    # A one-lane gridlock (crates/shelfrelay-core/tests/it.rs) run on with the jam check off makes
    # more than 1,000,000 events: the trace stops there and the summary says at which step.
    lane = tmp_path / "jam.txt"
    lane.write_text("S|D\nS|D\nS|D\n.P.\n.P.\n.P.\n")
    out = tmp_path / "t.json"
    argv = ["run", "--layout", str(lane), "--robots", "2", "--strategy", "individual", "--seed", "5",
            "--param", "parking=depot", "--param", "jam_steps=0", "--param", "max_steps=1500000",
            "--trace", str(out)]
    assert main(argv) == 3
    trace = json.loads(out.read_text())
    assert len(trace["events"]) == 1_000_000
    cut = trace["truncated_at"]
    assert f"the trace stops at step {cut} of 1500000" in capsys.readouterr().out


def test_a_shared_option_means_the_same_in_every_subcommand(capsys):
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    users = {"--jobs": ["reproduce", "sweep", "readings", "bench"], "--seeds": ["reproduce", "readings"],
             "--out": ["reproduce", "sweep", "readings"], "--param": ["run", "reproduce"]}
    for option, names in users.items():
        actions = [sub[n]._option_string_actions[option] for n in names]
        assert len({(a.type, a.metavar, a.nargs, type(a)) for a in actions}) == 1, option
        assert all(a.help for a in actions), option
    assert sub["reproduce"]._option_string_actions["--seeds"].help == sub["readings"]._option_string_actions["--seeds"].help
    for argv in (["reproduce"], ["sweep", "s.toml"], ["readings"], ["bench"]):
        with pytest.raises(SystemExit) as e:
            main([*argv, "--jobs", "x"])
        assert e.value.code == 2
        assert "argument --jobs: 'x' is not a whole number" in capsys.readouterr().err, argv
    with pytest.raises(SystemExit) as e:
        main(["view", "--port", "x"])
    assert e.value.code == 2 and "argument --port: 'x' is not a whole number" in capsys.readouterr().err


def test_layouts_json(capsys):
    assert main(["layouts", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [d["name"] for d in listed][:3] == ["paper-1", "paper-2", "figure-4"]
    p1 = listed[0]
    assert (p1["width"], p1["height"], p1["cargo"], p1["destinations"], p1["parking"]) == (12, 12, 50, 12, 6)
    assert main(["layouts", "--show", "paper-2", "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert one["name"] == "paper-2" and len(one["map"]) == one["height"] == 7
