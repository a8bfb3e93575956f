"""`shelfrelay sweep` and `shelfrelay.sweep()`: the sweep file, the grid, bad input, resume."""

from __future__ import annotations

import csv
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import shelfrelay
from shelfrelay import (
    LayoutError,
    ParameterError,
    ShelfrelayError,
    UnknownNameError,
    cli,
)
from shelfrelay.experiments import load_sweep_file, make_grid
from shelfrelay.experiments.runner import (
    METRIC_COLUMNS,
    ResultsFile,
    columns_for,
    run_grid,
)

ROOT = Path(__file__).resolve().parents[1]


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def test_sweep_file_grid_with_relative_layout_and_parameter_product(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "maps").mkdir()
    shutil.copy(ROOT / "layouts" / "figure-4.toml", tmp_path / "maps" / "f4.toml")
    sweep_file = write(tmp_path / "sweeps" / "s.toml", """
title = "test"
layouts = ["paper-1", "../maps/f4.toml"]
strategies = ["cooperative", "individual"]
robots = [1, 3]
seeds = [4, 7]
[params]
gt = [11, 22]
max_steps = 200000
""")
    out = tmp_path / "out"
    monkeypatch.chdir(tmp_path / "maps")  # relative paths are read from the sweep file's folder, not here
    assert cli.main(["sweep", str(sweep_file), "--out", str(out), "--jobs", "2"]) == 0
    rows = read_csv(out / "results.csv")
    assert len(rows) == 2 * 2 * 2 * 2 * 2
    assert list(rows[0]) == ["run", "layout", "strategy", "robots", "seed", "gt", "max_steps", *METRIC_COLUMNS]
    # Grid order: layout, parameter values, strategy, robots, seed.
    keys = [(r["layout"], r["gt"], r["strategy"], r["robots"], r["seed"]) for r in rows]
    assert keys[:4] == [("paper-1", "11", "cooperative", "1", "4"), ("paper-1", "11", "cooperative", "1", "7"),
                        ("paper-1", "11", "cooperative", "3", "4"), ("paper-1", "11", "cooperative", "3", "7")]
    assert keys[8][1] == "22" and keys[16][0] == "../maps/f4.toml"
    assert {r["max_steps"] for r in rows} == {"200000"}
    # gt changes the times: the parameter really reaches the core.
    t = {(r["layout"], r["gt"], r["strategy"], r["robots"], r["seed"]): int(r["T_total"]) for r in rows}
    assert t[("paper-1", "11", "individual", "1", "4")] < t[("paper-1", "22", "individual", "1", "4")]
    # One run equals a single simulate() call with the same inputs.
    one = shelfrelay.simulate("paper-1", "individual", 3, seed=7, gt=11, max_steps=200000)
    row = next(r for r in rows if r["layout"] == "paper-1" and r["gt"] == "11" and r["strategy"] == "individual"
               and r["robots"] == "3" and r["seed"] == "7")
    assert int(row["T_total"]) == one.t_total and int(row["TRtotal"]) == one.tr_total
    assert float(row["EU"]) == one.eu
    table = (out / "table.md").read_text(encoding="utf-8")
    for heading in ("## Configuration 1 (paper-1), gt=11, max_steps=200000", "## ../maps/f4.toml, gt=22, max_steps=200000"):
        assert heading in table
    for name in ("ttotal.png", "tr.png", "trtotal.png", "eu.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "shelfrelay sweep: test" in page and "<td>gt</td><td>11, 22</td>" in page


def test_shipped_example_sweep_files_are_valid_and_run_by_name(capsys: pytest.CaptureFixture[str]) -> None:
    from shelfrelay.experiments.cli import EXAMPLES_DIR, example_names

    assert example_names() == ["adaptive", "large-fleets", "sweep"]
    grid = load_sweep_file(EXAMPLES_DIR / "sweep.toml")
    assert [s.label for s in grid.layouts] == ["paper-1", "paper-2", "figure-4"]
    assert grid.params == {"gt": ["11", "22", "44"]} and grid.robots == [1, 2, 3, 4]
    assert len(grid.runs()) == 3 * 3 * 2 * 4 * 5
    for name in example_names():
        load_sweep_file(EXAMPLES_DIR / f"{name}.toml")
    assert cli.main(["sweep", "--example", "nope", "--out", "/nonexistent/x"]) == 2
    assert "unknown example 'nope'; the shipped examples are: adaptive, large-fleets, sweep" in capsys.readouterr().err
    assert cli.main(["sweep", "--out", "/nonexistent/x"]) == 2
    assert "give a sweep file" in capsys.readouterr().err


def test_python_sweep_returns_rows_in_grid_order() -> None:
    rows = shelfrelay.sweep(layouts=["paper-1"], strategies="individual,cooperative", robots="1-2", seeds=2,
                            params={"gt": [22, 30]}, jobs=2)
    assert "sweep" in shelfrelay.__all__
    assert len(rows) == 16 and [r["run"] for r in rows] == list(range(1, 17))
    assert rows[0]["seed"] == 1 and rows[0]["gt"] == 22 and isinstance(rows[0]["TR"], float)
    assert rows[0]["finished"] is True and rows[-1]["gt"] == 30 and rows[-1]["strategy"] == "cooperative"
    assert shelfrelay.sweep(layouts="paper-1", strategies="individual", robots=1, seeds=[3])[0]["seed"] == 3


def test_as_frame_without_pandas_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas raises ImportError
    with pytest.raises(ShelfrelayError, match=r"sweep\(as_frame=True\) needs pandas.*shelfrelay\[frames\]"):
        shelfrelay.sweep(layouts=["paper-1"], robots=1, seeds=1, as_frame=True)


BAD_FILES = [
    ("robot = [1]\n", ParameterError, r"s\.toml: unknown key 'robot'; allowed keys: flows, layouts, params"),
    ("robots = [0, 1]\n", ParameterError, r"s\.toml: invalid robots: 0 is out of range"),
    ("robots = []\n", ParameterError, r"s\.toml: invalid robots: the list is empty"),
    ("robots = 2.5\n", ParameterError, r"s\.toml: invalid robots: 2\.5 is a float"),
    ("seeds = []\n", ParameterError, r"s\.toml: invalid seeds: the list is empty"),
    ("seeds = 0\n", ParameterError, r"s\.toml: invalid seeds: 0; give at least 1 seed"),
    ("strategies = []\n", ParameterError, r"s\.toml: invalid strategies: the list is empty"),
    ("strategies = ['greedy']\n", UnknownNameError, r"s\.toml: strategies: unknown strategy \"greedy\"; valid strategies are: individual, cooperative"),
    ("layouts = []\n", ParameterError, r"s\.toml: invalid layouts: the list is empty"),
    ("layouts = ['paper-9']\n", UnknownNameError, r"s\.toml: layouts: unknown layout \"paper-9\"; valid layouts are: paper-1"),
    ("layouts = ['nope.txt']\n", LayoutError, r"s\.toml: layouts: layout file .*nope\.txt does not exist"),
    ("layouts = ['bad.txt']\n", LayoutError, r"s\.toml: layouts: .*bad\.txt:1:1: unknown map character"),
    ("layouts = 3\n", ParameterError, r"s\.toml: invalid layouts"),
    ("robots = '1-8'\nlayouts = ['paper-1']\n", ParameterError, r"8 robots but layout 'paper-1' has only 6 parking places"),
    ("[params]\ngtt = 3\n", UnknownNameError, r"s\.toml: params: unknown parameter \"gtt\"; valid parameters are: gt"),
    ("[params]\ngt = []\n", ParameterError, r"s\.toml: params: parameter gt: the list of values is empty"),
    ("[params]\ngt = 'fast'\n", ParameterError, r"s\.toml: params: invalid parameter gt: \"fast\" is not a whole number"),
    ("[params]\ngt = 1.5\n", ParameterError, r"s\.toml: params: parameter gt: 1\.5 is a float"),
    ("[params]\nwait_empty_min = [1, 9]\n", ParameterError, r"s\.toml: params: invalid parameter wait_empty_min: 9 is above"),
    ("params = 3\n", ParameterError, r"s\.toml: params: expected a table"),
    ("robots = [1, 1]\n", ParameterError, r"s\.toml: invalid robots: 1 is given twice"),
    ("robots = [1\n", ParameterError, r"s\.toml: not a valid TOML file"),
]


@pytest.mark.parametrize(("text", "error", "message"), BAD_FILES)
def test_bad_sweep_file_names_the_file_and_key(tmp_path: Path, text: str, error: type, message: str) -> None:
    write(tmp_path / "bad.txt", "garbage\n")
    f = write(tmp_path / "s.toml", text)
    with pytest.raises(error, match=message):
        load_sweep_file(f)


def test_bad_sweep_file_on_the_command_line_exits_2_before_any_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = write(tmp_path / "s.toml", "robots = [0]\n")
    out = tmp_path / "out"
    assert cli.main(["sweep", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("shelfrelay: error: ") and "s.toml: invalid robots: 0" in err
    assert not out.exists()
    assert cli.main(["sweep", str(tmp_path / "missing.toml")]) == 2
    assert "cannot read sweep file" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--layouts", "paper-9"], r'unknown layout "paper-9"; valid layouts are: paper-1, paper-2'),
        (["--strategies", "individual,greedy"], r'unknown strategy "greedy"'),
        (["--param", "gtt=3"], r'unknown parameter "gtt"; valid parameters are'),
        (["--param", "gt=-1"], r"invalid parameter gt"),
        (["--param", "gt"], r"invalid --param 'gt'; write NAME=VALUE"),
        (["--robots", "0-2"], r"invalid robots: 0 is out of range"),
        (["--robots", "3-1"], r"invalid robots: range '3-1' is empty"),
        (["--robots", "x"], r"invalid robots: 'x' is not a number"),
        (["--seeds", "0"], r"invalid seeds: 0; give at least 1 seed"),
        (["--jobs", "0"], r"invalid jobs: 0"),
        (["--scheduler", "tcp://127.0.0.1:1"], r"a scheduler address needs the dask backend"),
    ],
)
def test_bad_reproduce_arguments_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str) -> None:
    import re

    out = tmp_path / "out"
    assert cli.main(["reproduce", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("shelfrelay: error: ")
    assert re.search(message, err), err
    assert not (out / "results.csv").exists()  # nothing ran


def test_unwritable_output_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = write(tmp_path / "file", "x")
    with pytest.raises(ParameterError, match=r"cannot write to the output directory .*file/sub"):
        shelfrelay.sweep(layouts=["paper-1"], robots=1, seeds=1, out=blocker / "sub")
    assert cli.main(["reproduce", "--out", str(blocker), "--seeds", "1"]) == 2
    assert "cannot write to the output directory" in capsys.readouterr().err


def test_python_api_bad_input() -> None:
    with pytest.raises(UnknownNameError, match=r'unknown layout "nope"'):
        shelfrelay.sweep(layouts=["nope"])
    with pytest.raises(UnknownNameError, match=r'unknown strategy "coop"'):
        shelfrelay.sweep(strategies=["coop"])
    with pytest.raises(UnknownNameError, match=r'unknown parameter "speed"'):
        shelfrelay.sweep(params={"speed": [1, 2]})
    with pytest.raises(ParameterError, match=r"invalid backend 'ray'; allowed: local, dask"):
        shelfrelay.sweep(layouts=["paper-1"], robots=1, seeds=1, backend="ray")
    with pytest.raises(ParameterError, match=r"invalid robots: True is not a whole number"):
        shelfrelay.sweep(robots=[True])


SMALL = {"layouts": ["paper-1", "paper-2"], "strategies": ["individual", "cooperative"], "robots": [1, 2], "seeds": 3}


def test_resume_after_truncation_gives_the_same_csv(tmp_path: Path) -> None:
    full, part = tmp_path / "full", tmp_path / "part"
    shelfrelay.sweep(**SMALL, out=full)
    reference = (full / "results.csv").read_text(encoding="utf-8")
    lines = reference.splitlines(keepends=True)
    assert len(lines) == 25
    part.mkdir()
    # The first 7 rows, then half a line, as an interrupted write would leave it.
    (part / "results.csv").write_text("".join(lines[:8]) + lines[8][:20], encoding="utf-8")
    grid = make_grid(**SMALL)
    results = ResultsFile(part / "results.csv", columns_for(grid), resume=True)
    assert len(results.existing) == 7
    ran = []
    rows = run_grid(grid, results=results, progress=ran.append)
    assert sum(ran) == 24 and ran[0] == 7  # 7 counted as done, 17 run
    assert (part / "results.csv").read_text(encoding="utf-8") == reference
    assert rows == shelfrelay.sweep(**SMALL)
    # Rows kept in finish order (not grid order) resume just as well.
    shuffled = [lines[0], *reversed(lines[1:20])]
    (part / "results.csv").write_text("".join(shuffled), encoding="utf-8")
    shelfrelay.sweep(**SMALL, out=part, resume=True)
    assert (part / "results.csv").read_text(encoding="utf-8") == reference


def test_resume_refuses_a_file_of_another_sweep(tmp_path: Path) -> None:
    shelfrelay.sweep(layouts=["paper-1"], robots=1, seeds=1, out=tmp_path)
    with pytest.raises(ParameterError, match=r"cannot resume: .*results\.csv has the columns .* another sweep"):
        shelfrelay.sweep(layouts=["paper-1"], robots=1, seeds=1, params={"gt": 30}, out=tmp_path, resume=True)


def test_interrupted_sweep_keeps_finished_rows_and_resume_completes_it(tmp_path: Path) -> None:
    sweep_file = write(tmp_path / "long.toml", """
layouts = ["paper-2"]
strategies = ["individual"]
robots = [4, 5]
seeds = 60
""")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "shelfrelay.cli", "sweep", str(sweep_file), "--out", str(out), "--jobs", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    csv_path = out / "results.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if csv_path.exists() and len(csv_path.read_text(encoding="utf-8").splitlines()) > 10:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)  # Ctrl-C
    _, err = proc.communicate(timeout=60)
    kept = read_csv(csv_path)
    if proc.returncode == 0:
        pytest.fail("the sweep ended before it could be interrupted; make it longer")
    assert proc.returncode == 130 and "interrupted" in err and "--resume" in err
    assert 10 <= len(kept) < 120
    assert all(r["finished"] == "true" for r in kept)
    assert cli.main(["sweep", str(sweep_file), "--out", str(out), "--resume"]) == 0
    reference = tmp_path / "reference"
    assert cli.main(["sweep", str(sweep_file), "--out", str(reference)]) == 0
    assert csv_path.read_text(encoding="utf-8") == (reference / "results.csv").read_text(encoding="utf-8")
    # The rows kept from before the interruption are the same rows the full run has.
    final = {r["run"]: r for r in read_csv(csv_path)}
    assert all(final[r["run"]] == r for r in kept)


def test_sweep_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--help"])
    text = capsys.readouterr().out
    assert "FILE.toml" in text and "docs/sweeps.md" in text and "--resume" in text and "[params]" in text


def test_huge_grids_are_refused_before_any_work():
    from shelfrelay.exceptions import ParameterError

    with pytest.raises(ParameterError, match=r"range '1-1000000000' has 1000000000 values; the limit is 1000000"):
        shelfrelay.sweep(layouts=["paper-1"], strategies=["individual"], robots=[1], seeds="1-1000000000")
    with pytest.raises(ParameterError, match=r"the grid has 2000000 runs; the limit is 1000000"):
        shelfrelay.sweep(layouts=["paper-1", "paper-2"], strategies=["individual"], robots=[1], seeds="1-1000000")
    with pytest.raises(ParameterError, match=r"3 is given twice"):
        shelfrelay.sweep(layouts=["paper-1"], strategies=["individual"], robots=[1], seeds=[1, 3, 3])
