"""``python -m shelfrelay.experiments.fit``: the fit tables of docs/model.md, checked against the
reproduce report's own scoring of the same runs, and its refusals of bad input."""

from __future__ import annotations

import pytest
import shelfrelay
from shelfrelay.experiments import fit
from shelfrelay.report.findings import FINDINGS, check_findings
from shelfrelay.report.paper import targets


def test_each_set_is_scored_as_the_reproduce_report_scores_its_runs() -> None:
    fits = fit.fit_sets("1-2", 2, {})
    assert [f.label for f in fits] == ["1-2", "3-4"]
    for f, seeds in zip(fits, ([1, 2], [3, 4]), strict=True):
        rows = shelfrelay.sweep(["paper-1", "paper-2"], ["individual", "cooperative"], "1-5", seeds)
        six = shelfrelay.sweep(["paper-1"], ["cooperative"], [6], seeds)
        assert f.targets == targets(rows)
        assert [(x.key, x.status) for x in f.findings] == [(x.key, x.status) for x in check_findings(rows, six)]
        ind = [r["T_total"] for r in rows if r["layout"] == "paper-1" and r["robots"] == 4
               and r["strategy"] == "individual"]
        coop = [r["T_total"] for r in rows if r["layout"] == "paper-1" and r["robots"] == 4
                and r["strategy"] == "cooperative"]
        assert f.decrease == pytest.approx(100 * (sum(ind) - sum(coop)) / sum(ind))


def test_tables_give_every_set_and_every_finding(capsys: pytest.CaptureFixture[str]) -> None:
    assert fit.main(["--seeds", "1-2", "--sets", "2", "--param", "gt=22"]) == 0
    out = capsys.readouterr().out
    targets_table, findings_table = out.strip().split("\n\n")
    rows = targets_table.splitlines()
    assert rows[0].startswith("| seeds | cells within 15% (of 60) | one-robot cells within 5% (of 12)")
    assert [r.split(" | ")[0] for r in rows[2:]] == ["| 1-2", "| 3-4"]
    assert all(r.endswith("| 0 of 40 |") for r in rows[2:])
    lines = findings_table.splitlines()
    assert lines[0] == "| finding | 1-2 | 3-4 |"
    assert [line.split(" | ")[0] for line in lines[2:]] == [f"| `{s.key}`" for s in FINDINGS]
    thirty = next(line for line in lines if "c1_4_thirty_percent" in line)
    assert "%)" in thirty  # the measured decrease beside the verdict
    assert fit.main(["--seeds", "1-2", "--sets", "1", "--targets-only"]) == 0
    assert "| finding |" not in capsys.readouterr().out


@pytest.mark.parametrize(("args", "message"), [
    (["--sets", "0"], "invalid sets: 0"),
    (["--seeds", "x"], "invalid --seeds"),
    (["--param", "gt"], "invalid --param 'gt'"),
    (["--param", "nope=1"], "unknown parameter"),
])
def test_bad_input_is_a_clear_error(args: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert fit.main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and "Traceback" not in err


def test_cells_lists_every_cell_out_of_its_band_on_some_set(capsys: pytest.CaptureFixture[str]) -> None:
    from shelfrelay.report.paper import UNREACHED

    assert fit.main(["--seeds", "1-2", "--sets", "2", "--cells"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0] == "| cell | paper | band | 1-2 | 3-4 | out | listed as |"
    fits = fit.fit_sets("1-2", 2, {})
    want = []
    for cells in zip(*(f.cells for f in fits), strict=True):
        c = cells[0]
        n = sum(not x.in_band for x in cells)
        if n:
            want.append((f"{c.metric} C{c.layout[-1]} {c.strategy} {c.robots}", n, c.key))
    assert [line.split(" | ")[0].lstrip("| ") for line in lines[2:]] == [w[0] for w in want]
    for line, (_, n, key) in zip(lines[2:], want, strict=True):
        assert f"| {n} of 2 |" in line
        entry = next((i for i, u in enumerate(UNREACHED) if key in u.keys), None)
        assert line.endswith("| not listed |" if entry is None else f"| {entry + 1}: {UNREACHED[entry].kind.lower()} |")
        assert line.count("**") == 2 * n  # each deviation outside the band in bold
