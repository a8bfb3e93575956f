"""What the commands print on a terminal or into a log: tables that fit 80 columns without cutting
a number, progress lines in a log file, one count of runs."""

from __future__ import annotations

import io

import pytest
from rich.console import Console
from shelfrelay import cli
from shelfrelay.experiments.cli import LogProgress, runs_text
from shelfrelay.experiments.runner import read_results
from shelfrelay.report import compare, comparison_sections, sections, to_rich


@pytest.fixture(scope="module")
def rows(tmp_path_factory: pytest.TempPathFactory) -> list[dict]:
    out = tmp_path_factory.mktemp("r")
    assert cli.main(["reproduce", "--out", str(out), "--seeds", "2"]) == 0
    return read_results(out / "results.csv")


@pytest.mark.parametrize("width", [80, 120])
def test_tables_fit_the_terminal_and_cut_no_cell(rows: list[dict], width: int) -> None:
    secs = sections(rows) + comparison_sections([c for c in compare(rows) if c.paper is not None])
    console = Console(file=io.StringIO(), width=width, record=True)
    for t in to_rich(secs, width=width):
        console.print(t)
    text = console.export_text()
    assert max(len(line) for line in text.splitlines()) <= width
    assert "…" not in text
    for s in secs:
        for row in s.rows:
            for cell in row:
                assert cell in text, cell


def test_a_log_file_gets_a_line_every_tenth_and_at_the_end() -> None:
    now = [0.0]
    err = Console(file=io.StringIO(), width=200)
    p = LogProgress(err, every=10.0, clock=lambda: now[0])
    p.update(None, total=100)
    for _ in range(100):  # one run every 0.5 s: 10% every 5 s
        now[0] += 0.5
        p.advance(None, 1)
    lines = err.file.getvalue().splitlines()
    assert len(lines) == 10
    assert lines[0] == "runs: 10/100 (10%), 5.0 s elapsed, about 45 s left"
    assert lines[-1] == "runs: 100/100 (100%), 50.0 s elapsed, about 0 s left"


def test_a_slow_run_still_shows_life_every_few_seconds() -> None:
    now = [0.0]
    err = Console(file=io.StringIO(), width=200)
    p = LogProgress(err, every=10.0, clock=lambda: now[0])
    p.update(None, total=1000)
    for _ in range(30):  # one run every 2 s: 10% would take 200 s
        now[0] += 2.0
        p.advance(None, 1)
    assert len(err.file.getvalue().splitlines()) == 6  # every 10 s


def test_one_count_of_runs_names_the_extra_ones(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    assert runs_text(600, 0) == "600 runs"
    assert runs_text(600, 30).startswith("630 runs (600 of the grid + 30 extra cooperative 6-robot")
    assert cli.main(["reproduce", "--out", str(tmp_path / "r"), "--seeds", "1"]) == 0
    c = capsys.readouterr()
    assert "21 runs (20 of the grid + 1 extra" in c.err
    assert "for 21 runs (20 of the grid + 1 extra" in c.out
