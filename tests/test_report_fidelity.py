"""The report against the paper: the shipped Table 3 values, the side-by-side cells (recomputed here
from results.csv), the statistics behind them, the findings' tests, the paper's contradictions, the
targets, the figures' marks, and ``shelfrelay readings``."""

from __future__ import annotations

import csv
import html
import io
import math
import re
import statistics
import sys
import tomllib
from pathlib import Path

import pytest
from shelfrelay import cli
from shelfrelay.report import paper as paper_mod
from shelfrelay.report.findings import FINDINGS, check_findings
from shelfrelay.report.stats import (
    bootstrap_ci,
    clopper_pearson,
    contrast,
    mean_ci,
    t_cdf,
    t_quantile,
    welch,
)

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "python" / "shelfrelay" / "report" / "paper_table3.csv"
#: Known two-sided 95% t quantiles (t_{0.975, df}), from printed tables.
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 9: 2.262, 19: 2.093, 29: 2.045, 30: 2.042}
SECTION = {"T_total": "T_total (Figure 8)", "TR": "TR (Figure 9)", "TRtotal": "TRtotal (Figure 10)",
           "EU": "%EU (Figure 11)"}
DECIMALS = {"T_total": 0, "TR": 0, "TRtotal": 0, "EU": 1}
SHORT = {"individual": "Ind", "cooperative": "Coop"}


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def shipped_values() -> dict[tuple[str, str, str, int], float]:
    """Table 3 as shipped, read without the package's loader."""
    layout = {"1": "paper-1", "2": "paper-2"}
    return {(r["metric"], r["strategy"], layout[r["configuration"]], int(r["robots"])): float(r["value"])
            for r in read_csv(SHIPPED)}


def md_section_rows(text: str, heading_start: str) -> list[list[str]]:
    """The body rows of the Markdown table under the ``## heading`` starting with ``heading_start``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"## {heading_start}"))
    rows = []
    for line in lines[start + 1:]:
        if line.startswith("## "):
            break
        if line.startswith("|") and not set(line) <= set("|-: "):
            rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows[1:]  # without the header


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """``shelfrelay reproduce --seeds 3`` (every robot count, 3 runs a cell), through the CLI."""
    out = tmp_path_factory.mktemp("fidelity")
    mp = pytest.MonkeyPatch()
    buf = io.StringIO()
    mp.setattr(sys, "stdout", buf)
    try:
        assert cli.main(["reproduce", "--out", str(out), "--seeds", "3", "--jobs", "2"]) == 0
    finally:
        mp.undo()
    return out, buf.getvalue()


# --- the shipped values ----------------------------------------------------------------------


def test_paper_values_are_the_shipped_table3_with_our_names() -> None:
    values = paper_mod.paper_values()
    assert values == shipped_values()
    assert len(values) == 60  # the whole Table 3
    assert values[("T_total", "individual", "paper-1", 1)] == 5145
    assert values[("T_total", "cooperative", "paper-1", 4)] == 1853
    assert values[("T_total", "cooperative", "paper-2", 5)] == 2736
    assert values[("TR", "cooperative", "paper-2", 1)] == 1848
    assert values[("TRtotal", "individual", "paper-2", 1)] == 1443
    assert values[("TR", "individual", "paper-1", 5)] == 1198
    assert values[("TRtotal", "cooperative", "paper-2", 3)] == 2592
    # Every TRtotal cell is RN x TR; %EU has no table.
    for (m, s, lay, rn), v in values.items():
        if m == "TRtotal":
            assert v == rn * values[("TR", s, lay, rn)]
    assert not any(k[0] == "EU" for k in values)


def test_shipped_table_is_the_shared_table3() -> None:
    shared = Path("/work/shared/table3.csv")
    if not shared.exists():
        pytest.skip("the shared copy of Table 3 is not on this machine")
    assert SHIPPED.read_text(encoding="utf-8") == shared.read_text(encoding="utf-8")


def test_shipped_table_is_package_data() -> None:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    include = tomllib.loads(text)["tool"]["maturin"]["include"]
    assert any(i["path"] == "python/shelfrelay/report/paper_table3.csv" and "wheel" in i["format"] for i in include)


# --- statistics ------------------------------------------------------------------------------


@pytest.mark.parametrize(("df", "expected"), sorted(T975.items()))
def test_t_quantile_matches_printed_tables(df: int, expected: float) -> None:
    assert t_quantile(0.975, df) == pytest.approx(expected, abs=5e-4)
    assert t_quantile(0.025, df) == pytest.approx(-expected, abs=5e-4)
    assert t_cdf(t_quantile(0.975, df), df) == pytest.approx(0.975, abs=1e-9)


def test_t_distribution_limits_and_a_fractional_df() -> None:
    assert t_quantile(0.975, 1e6) == pytest.approx(1.95996, abs=1e-4)  # the normal's
    assert t_cdf(0.0, 5) == pytest.approx(0.5)
    # df = 1 is the Cauchy distribution: CDF 1/2 + atan(t)/pi.
    for t in (-3.0, -0.5, 0.7, 12.0):
        assert t_cdf(t, 1) == pytest.approx(0.5 + math.atan(t) / math.pi, abs=1e-10)
    # df = 2 has the closed form 1/2 + t / (2 sqrt(2 + t^2)).
    for t in (-2.0, 0.3, 4.0):
        assert t_cdf(t, 2) == pytest.approx(0.5 + t / (2 * math.sqrt(2 + t * t)), abs=1e-10)
    lo, hi = t_quantile(0.975, 7), t_quantile(0.975, 8)
    assert hi < t_quantile(0.975, 7.5) < lo
    with pytest.raises(ValueError):
        t_quantile(1.0, 3)


def test_mean_ci_is_t_based() -> None:
    vals = [3.0, 7.0, 8.0, 10.0, 12.0]
    ci = mean_ci(vals)
    half = 2.776 * statistics.stdev(vals) / math.sqrt(5)
    assert ci.mean == 8.0 and ci.n == 5
    assert ci.low == pytest.approx(8.0 - half, abs=1e-3) and ci.high == pytest.approx(8.0 + half, abs=1e-3)
    assert mean_ci([4.0]).low is None and mean_ci([]).mean is None


def _t_pdf(x: float, df: float) -> float:
    c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)
    return c * (1 + x * x / df) ** (-(df + 1) / 2)


def test_welch_matches_a_hand_computation() -> None:
    a, b = [1.0, 2.0, 3.0, 4.0, 5.0], [3.0, 4.0, 5.0, 6.0, 7.5]
    c = welch(a, b)
    va, vb = 2.5 / 5, 3.05 / 5  # sample variances over n
    df = (va + vb) ** 2 / (va**2 / 4 + vb**2 / 4)
    t = -2.1 / math.sqrt(va + vb)
    # Two-sided p by Simpson integration of the t density (independent of the package's CDF).
    n, upper = 20000, 200.0
    h = (upper - abs(t)) / n
    tail = h / 3 * sum((1 if i in (0, n) else 4 if i % 2 else 2) * _t_pdf(abs(t) + i * h, df) for i in range(n + 1))
    assert c.estimate == pytest.approx(-2.1)
    assert c.df == pytest.approx(df)
    assert c.p == pytest.approx(2 * tail, abs=1e-4)
    half = t_quantile(0.975, df) * math.sqrt(va + vb)
    assert (c.low, c.high) == pytest.approx((-2.1 - half, -2.1 + half))


def test_contrast_and_zero_variance() -> None:
    same = contrast([[5.0, 5.0], [3.0, 3.0]], [1, -1])
    assert (same.estimate, same.low, same.high, same.p) == (2.0, 2.0, 2.0, 0.0)
    # A contrast of 4 groups equals Welch's test when two of the weights are 0 ... nearly: the
    # zero-weight groups add nothing.
    a, b = [1.0, 2.0, 4.0], [2.0, 5.0, 6.0]
    assert contrast([a, b, [9.0, 1.0], [3.0, 3.5]], [1, -1, 0, 0]) == welch(a, b)
    with pytest.raises(ValueError):
        welch([1.0], [2.0, 3.0])


def test_bootstrap_is_seeded_and_clopper_pearson_matches_known_values() -> None:
    a, b = [10.0, 12.0, 11.0, 13.0], [7.0, 8.0, 6.5, 9.0]
    first = bootstrap_ci(a, b, lambda x, y: x - y)
    assert first == bootstrap_ci(a, b, lambda x, y: x - y)
    est, lo, hi = first
    assert est == pytest.approx(11.5 - 7.625) and lo < est < hi
    assert clopper_pearson(3, 10) == pytest.approx((0.0667, 0.6525), abs=1e-4)
    assert clopper_pearson(10, 10) == pytest.approx((0.6915, 1.0), abs=1e-4)
    assert clopper_pearson(0, 10) == pytest.approx((0.0, 0.3085), abs=1e-4)


# --- findings decided by a test ----------------------------------------------------------------


def _rows(layout: str, strategy: str, robots: int, values: list[float], metric: str = "T_total") -> list[dict]:
    return [{"layout": layout, "strategy": strategy, "robots": robots, "seed": i + 1, "finished": True,
             "T_total": v, "TR": v, "TRtotal": v, "EU": 50.0, "robots_working": robots, metric: v}
            for i, v in enumerate(values)]


@pytest.mark.parametrize(("ind", "coop", "status"), [
    ([4000, 4100, 3900, 4050], [4500, 4600, 4400, 4550], "holds"),          # clearly lower
    ([4500, 4600, 4400, 4550], [4000, 4100, 3900, 4050], "does not hold"),  # clearly higher
    ([4000, 4600, 3900, 4550], [4150, 4550, 4050, 4500], "inconclusive"),   # overlapping
    ([4000, 4500, 3950, 4400], [4300, 4800, 4200, 4700], "inconclusive"),   # lower by less than the noise
])
def test_a_finding_is_decided_by_welch_not_by_the_means(ind: list[float], coop: list[float], status: str) -> None:
    rows = _rows("paper-2", "individual", 5, ind) + _rows("paper-2", "cooperative", 5, coop)
    f = {f.key: f for f in check_findings(rows)}["c2_5_ind_faster"]
    assert f.status == status, f.measured
    c = welch(ind, coop)
    assert f"95% CI [{c.low:.0f}, {c.high:.0f}]" in f.measured and "Welch p" in f.measured
    assert statistics.fmean(ind) != statistics.fmean(coop)  # a means comparison would always decide


def test_about_thirty_percent_uses_a_bootstrap_interval() -> None:
    ind = [1000.0, 1010.0, 990.0, 1005.0, 995.0]
    for coop, status in (([700.0, 705.0, 695.0, 702.0, 698.0], "holds"),
                         ([450.0, 455.0, 445.0, 452.0, 448.0], "does not hold"),
                         ([600.0, 900.0, 650.0, 850.0, 700.0], "inconclusive")):
        rows = _rows("paper-1", "individual", 4, ind) + _rows("paper-1", "cooperative", 4, coop)
        f = {f.key: f for f in check_findings(rows)}["c1_4_thirty_percent"]
        assert f.status == status, f.measured
        assert "bootstrap" in f.measured


def test_findings_are_data_with_unique_keys() -> None:
    keys = [s.key for s in FINDINGS]
    assert len(keys) == len(set(keys)) == 15
    found = check_findings([])
    assert [f.key for f in found] == keys
    assert {f.status for f in found} == {"not checked"}


def table3_rows() -> list[dict[str, object]]:
    """Three runs per cell of Table 3 itself (the paper's value -1%, exact, +1%)."""
    paper = shipped_values()
    rows = []
    for (m, s, lay, rn), v in paper.items():
        if m != "T_total":
            continue
        for k, f in enumerate((0.99, 1.0, 1.01)):
            rows.append({"layout": lay, "strategy": s, "robots": rn, "seed": k + 1, "finished": True,
                         "T_total": f * v, "TR": f * paper[("TR", s, lay, rn)],
                         "TRtotal": f * paper[("TRtotal", s, lay, rn)], "EU": 50.0, "robots_working": rn})
    return rows


def test_findings_decided_on_table3_itself() -> None:
    """The findings as Table 3 shows them: the "few robots" claim holds in Configuration 2 and not in
    Configuration 1 (a contradiction of the paper), 4 cooperative robots are Configuration 1's optimum,
    and Configuration 1's individual TR rises from 2 robots on (1156, 867, 887, 906, 1198)."""
    got = {f.key: f for f in check_findings(table3_rows())}
    assert got["c1_few_robots_ind_better"].status == "does not hold"
    assert got["c2_few_robots_ind_better"].status == "holds"
    assert got["c1_coop_optimum_four"].status == "holds"
    assert got["c1_ind_tr_grows"].status == "holds"
    assert got["c2_5_ind_faster"].status == "does not hold"  # the other contradiction
    assert got["c1_4_coop_faster"].status == "holds" and got["c1_4_thirty_percent"].status == "holds"
    assert got["trtotal_grows"].status == "holds" and got["tr_optimum"].status == "holds"
    # What the old test of "TR increases" asked (every step up) Table 3 itself fails at 1 -> 2 robots.
    assert "2: 867" in got["c1_ind_tr_grows"].measured and "1: " not in got["c1_ind_tr_grows"].measured
    # A model whose fifth cooperative robot is faster than its fourth fails the optimum.
    rows = [{**r, "T_total": r["T_total"] * (0.8 if (r["layout"], r["strategy"], r["robots"])
                                             == ("paper-1", "cooperative", 5) else 1.0)} for r in table3_rows()]
    assert {f.key: f for f in check_findings(rows)}["c1_coop_optimum_four"].status == "does not hold"


# --- the report ------------------------------------------------------------------------------


def test_side_by_side_cells_recomputed_from_results_csv(small: tuple[Path, str]) -> None:
    out, _ = small
    rows = [r for r in read_csv(out / "results.csv") if r["finished"] == "true"]
    paper = shipped_values()
    text = (out / "table.md").read_text(encoding="utf-8")
    page = (out / "report.html").read_text(encoding="utf-8")
    for metric, heading in SECTION.items():
        body = md_section_rows(text, heading)
        assert len(body) == 20, metric  # every cell of the grid, given or not
        dec = DECIMALS[metric]
        for layout, short, rn, mean, ci, n, pv, dev, inside in body:
            strategy = {v: k for k, v in SHORT.items()}[short]
            vals = [float(r[metric]) for r in rows
                    if r["layout"] == layout and r["strategy"] == strategy and r["robots"] == rn]
            m = statistics.fmean(vals)
            half = T975[len(vals) - 1] * statistics.stdev(vals) / math.sqrt(len(vals))
            assert n == str(len(vals)) == "3"
            assert float(mean) == pytest.approx(m, abs=0.5 * 10**-dec)
            low, high = (float(x) for x in ci.strip("[]").split(","))
            assert low == pytest.approx(m - half, abs=0.01 * half + 10**-dec)
            assert high == pytest.approx(m + half, abs=0.01 * half + 10**-dec)
            given = paper.get((metric, strategy, layout, int(rn)))
            if given is None:
                assert (pv, dev, inside) == ("not given", "-", "-")
            else:
                assert float(pv) == given
                assert float(dev.rstrip("%")) == pytest.approx(100 * (m - given) / given, abs=0.051)
                if abs(given - (m - half)) > 1 and abs(given - (m + half)) > 1:  # not on the edge
                    assert inside == ("yes" if m - half <= given <= m + half else "no")
            assert f"<td>{html.escape(pv)}</td>" in page
    counts = {metric: sum(1 for r in md_section_rows(text, h) if r[6] != "not given") for metric, h in SECTION.items()}
    assert counts == {"T_total": 20, "TR": 20, "TRtotal": 20, "EU": 0}


def test_targets_in_table_report_and_output(small: tuple[Path, str]) -> None:
    out, printed = small
    rows = [r for r in read_csv(out / "results.csv") if r["finished"] == "true"]
    paper = shipped_values()

    def dev(metric: str, strategy: str, layout: str, rn: int) -> float:
        vals = [float(r[metric]) for r in rows
                if r["layout"] == layout and r["strategy"] == strategy and r["robots"] == str(rn)]
        return 100 * abs(statistics.fmean(vals) - paper[(metric, strategy, layout, rn)]) / paper[(metric, strategy, layout, rn)]

    every = {k: dev(*k) for k in paper}
    tt = {k: d for k, d in every.items() if k[0] == "T_total"}
    within15 = sum(d <= 15 for d in tt.values())
    one_t = sum(d <= 5 for k, d in tt.items() if k[3] == 1)
    one_tr = sum(d <= 5 for k, d in every.items() if k[0] == "TR" and k[3] == 1)
    mad = statistics.fmean(tt.values())
    expected = [
        f"cells within 15% of the paper: {sum(d <= 15 for d in every.values())} of 60",
        f"one-robot cells within 5%: {sum(d <= 5 for k, d in every.items() if k[3] == 1)} of 12 (T_total, TR, "
        "TRtotal)",
        f"T_total cells within 15% of the paper: {within15} of 20",
        f"one-robot T_total cells within 5%: {one_t} of 4",
        f"one-robot TR cells within 5%: {one_tr} of 4",
        f"mean absolute deviation: {mad:.1f}% over the 20 T_total cells",
        "unfinished runs: 0 of 60 (0 jammed)",
    ]
    text = (out / "table.md").read_text(encoding="utf-8")
    page = (out / "report.html").read_text(encoding="utf-8")
    for line in expected:
        assert line in text and line in page and line in printed, line
    # Printed after the tables, before the findings.
    first_finding = re.search(r"^\[(holds|does not hold|inconclusive|not checked)\] ", printed, re.MULTILINE)
    assert printed.index("T_total Ind") < printed.index(expected[0]) < first_finding.start()


def test_contradictions_section(small: tuple[Path, str]) -> None:
    out, _ = small
    text = (out / "table.md").read_text(encoding="utf-8")
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "## Where the paper contradicts itself" in text
    assert "<h2>Where the paper contradicts itself</h2>" in page
    section = text.split("## Where the paper contradicts itself")[1].split("\n## ")[0]
    lines = [ln for ln in section.splitlines() if ln.startswith("- ")]
    assert len(lines) == 2
    assert "Configuration 1" in lines[0] and "individual" in lines[0] and "every robot count" in lines[0]
    assert "3134" in lines[1] and "2736" in lines[1] and "5 robots" in lines[1]
    for c in paper_mod.CONTRADICTIONS:
        assert f"<li>{html.escape(c.line())}</li>" in page
    # Every number quoted is a cell of Table 3, and every size is recomputed from it.
    paper = shipped_values()
    given = {int(v) for v in paper.values()}
    quoted = {int(n) for c in paper_mod.CONTRADICTIONS for n in re.findall(r"\b\d{3,5}\b", c.text + c.other)}
    assert quoted <= given

    def lower(rn: int, lay: str) -> str:
        ind, coop = paper[("T_total", "individual", lay, rn)], paper[("T_total", "cooperative", lay, rn)]
        return f"{100 * (ind - coop) / ind:.1f}% lower"

    c1, c2 = paper_mod.CONTRADICTIONS
    assert c1.size == f"cooperative {lower(1, 'paper-1')} with 1 robot and {lower(2, 'paper-1')} with 2"
    assert c2.size == f"cooperative {lower(5, 'paper-2')}"
    assert "(size: " in lines[0] and "(size: " in lines[1]

    # The cells no reading reaches: in both files, and their paper numbers are Table 3's.
    from shelfrelay.report.table import UNREACHED_HEADING

    assert f"## {UNREACHED_HEADING}" in text and f"<h2>{html.escape(UNREACHED_HEADING)}</h2>" in page
    for u in paper_mod.UNREACHED:
        assert f"- {u.line()} On this run outside their band: " in text
        assert f"<li>{html.escape(u.line())} On this run outside their band: " in page
    # Every value of a series "a -> b -> c" is a cell of Table 3.
    pairs = [p for u in paper_mod.UNREACHED for p in re.findall(r"\b(\d{3,5}) -> (\d{3,5})\b", u.paper)]
    series = {int(n) for p in pairs for n in p}
    assert series and series <= given

    def entry(key: tuple[str, str, str, int]) -> paper_mod.Unreached:
        (u,) = [u for u in paper_mod.UNREACHED if key in u.keys]
        return u

    five = entry(("TR", "individual", "paper-1", 5)).paper
    for lay, s in (("paper-1", "individual"), ("paper-1", "cooperative"), ("paper-2", "individual"),
                   ("paper-2", "cooperative")):
        tr4, tr5 = paper[("TR", s, lay, 4)], paper[("TR", s, lay, 5)]
        assert f"{tr4:.0f} -> {tr5:.0f}, +{100 * (tr5 / tr4 - 1):.1f}%" in five
        assert f"{paper[('TRtotal', s, lay, 5)] - paper[('TRtotal', s, lay, 4)]:.0f}" in five
    c2_ind = entry(("T_total", "individual", "paper-2", 3)).paper
    t = [paper[("T_total", "individual", "paper-2", rn)] for rn in (1, 2, 3, 4, 5)]
    assert " -> ".join(f"{v:.0f}" for v in t[1:]) in c2_ind
    for a, b in ((1, 2), (2, 3), (3, 4)):
        assert f"{100 * (1 - t[b] / t[a]):.1f}%" in c2_ind
    t1 = [paper[("T_total", "individual", "paper-1", rn)] for rn in (1, 2)]
    assert f"T(2)/T(1) {t1[1] / t1[0]:.3f} there, {t[1] / t[0]:.3f} here" in c2_ind
    c1_ind = entry(("T_total", "individual", "paper-1", 4)).paper
    tr = [paper[("TR", "individual", "paper-1", rn)] for rn in (2, 3, 4)]
    tt = [paper[("T_total", "individual", "paper-1", rn)] for rn in (2, 3, 4)]
    assert " -> ".join(f"{v:.0f}" for v in tr) in c1_ind and " -> ".join(f"{v:.0f}" for v in tt) in c1_ind
    c2_coop = entry(("T_total", "cooperative", "paper-2", 4)).paper
    tc = [paper[("T_total", "cooperative", "paper-2", rn)] for rn in (3, 4, 5)]
    assert " -> ".join(f"{v:.0f}" for v in tc) in c2_coop
    assert f"{100 * (1 - tc[1] / tc[0]):.1f}%" in c2_coop and f"{100 * (1 - tc[2] / tc[1]):.1f}%" in c2_coop
    one = entry(("T_total", "individual", "paper-2", 1)).paper
    assert f"{paper[('T_total', 'individual', 'paper-2', 1)]:.0f}" in one
    assert f"{paper[('TR', 'individual', 'paper-2', 1)]:.0f}" in one


def test_no_cell_of_the_reproduce_run_is_out_of_its_band_unlisted() -> None:
    # The shipped reproduce run (shelfrelay reproduce: the paper's grid, seeds 1-10, the defaults):
    # every cell outside its band (15%, 5% for one robot) is listed by an entry of UNREACHED, so the
    # list cannot go stale when a rule moves the results. A cell that comes inside may stay listed
    # (it is out on other seed sets; shelfrelay readings --sets 5 shows on which).
    import shelfrelay

    rows = shelfrelay.sweep(["paper-1", "paper-2"], ["individual", "cooperative"], "1-5", list(range(1, 11)))
    assert all(r["finished"] for r in rows)
    cells = paper_mod.compare(rows, ["T_total", "TR", "TRtotal"])
    out = [c for c in cells if not c.in_band]
    assert out, "the defaults put no cell outside its band: the list of cells no reading reaches may shrink"
    missing = paper_mod.unlisted(cells)
    assert not missing, "cells outside their band that no entry of UNREACHED lists (add them, with the evidence): " + \
        ", ".join(f"{c.metric} {c.layout} {c.strategy} {c.robots} {c.deviation:+.1f}%" for c in missing)
    lines = paper_mod.unreached_lines(cells)
    assert len(lines) == len(paper_mod.UNREACHED)  # no line of unlisted cells
    for c in out:
        assert sum(f"{c.metric} C{c.layout[-1]} {c.strategy} {c.robots} {c.deviation:+.1f}%" in line
                   for line in lines) == 1


def test_unreached_entries_name_cells_of_table3_once_and_the_check_can_fail() -> None:
    paper = paper_mod.paper_values()
    keys = [k for u in paper_mod.UNREACHED for k in u.keys]
    assert len(keys) == len(set(keys)) and set(keys) <= set(paper)
    assert {u.kind for u in paper_mod.UNREACHED} == {paper_mod.INCONSISTENT, paper_mod.MISSED}
    # A cell outside its band that no entry lists is named, one that is inside or listed is not.
    from shelfrelay.report.stats import mean_ci

    def cell(key: tuple[str, str, str, int], factor: float) -> paper_mod.Cell:
        m, s, lay, rn = key
        return paper_mod.Cell(m, lay, s, rn, mean_ci([paper[key] * factor] * 3), paper[key])

    free = next(k for k in paper if k not in set(keys) and k[3] == 1)
    listed = keys[0]
    cells = [cell(free, 1.06), cell(listed, 1.5), cell(("T_total", "individual", "paper-1", 2), 1.14)]
    assert [c.key for c in paper_mod.unlisted(cells)] == [free]
    assert paper_mod.unreached_lines(cells)[-1].startswith("Outside their band on this run and listed above by no entry: ")
    assert paper_mod.unlisted(cells[1:]) == []


def test_findings_in_report_name_their_test(small: tuple[Path, str]) -> None:
    out, _ = small
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "decided by a test at 95%" in page
    statuses = re.findall(r'<td class="(holds|not-hold|inconclusive|not-checked)">', page)
    assert len(statuses) == len(FINDINGS)


def test_figures_mark_the_paper_and_show_intervals() -> None:
    from matplotlib.container import ErrorbarContainer
    from shelfrelay.report.plots import draw
    from shelfrelay.report.table import METRICS

    rows = []
    for lay in ("paper-1", "paper-2"):
        for s in ("individual", "cooperative"):
            for rn in (1, 2):
                rows += _rows(lay, s, rn, [1000.0 * rn, 1100.0 * rn, 1050.0 * rn])
    metric = {m.column: m for m in METRICS}
    fig = draw(rows, metric["T_total"], paper=paper_mod.paper_values())
    for ax, lay in zip(fig.axes, ("paper-1", "paper-2"), strict=True):
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels == ["Ind", "Coop", "runs", "mean, 95% CI", "paper (Table 3)"]
        bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
        assert len(bars) == 2  # one per strategy
        marked = sorted(float(y) for coll in ax.collections for _, y in coll.get_offsets()
                        if coll.get_offsets().shape[0] == 2 and len(coll.get_facecolors()) and
                        tuple(coll.get_facecolors()[0][:3]) == (1.0, 1.0, 1.0))
        want = sorted(paper_mod.paper_values()[("T_total", s, lay, rn)] for s in ("individual", "cooperative")
                      for rn in (1, 2))
        assert marked == want
    eu = draw(rows, metric["EU"], paper=paper_mod.paper_values())
    assert "paper (Table 3)" not in [t.get_text() for t in eu.axes[0].get_legend().get_texts()]


# --- readings --------------------------------------------------------------------------------


def test_readings_list_holds_only_values_this_build_accepts() -> None:
    from shelfrelay.experiments import readings

    for alt in readings.READINGS:
        readings._grid(alt, [1])  # validates every parameter value and layout text
    labels = [(a.reading, a.label) for a in readings.READINGS]
    assert len(labels) == len(set(labels))
    names = {a.reading for a in readings.READINGS}
    assert {"coop_hold", "replan_avoid", "after_wait", "withdraw_after", "withdraw length", "coop_pick",
            "T_total", "C2 destinations"} <= names


def test_seven_destinations_is_paper_2_with_one_more_destination() -> None:
    from shelfrelay import Layout
    from shelfrelay.experiments.readings import PAPER_2_SEVEN

    shipped = tomllib.loads((ROOT / "layouts" / "paper-2.toml").read_text(encoding="utf-8"))
    seven = tomllib.loads(PAPER_2_SEVEN)
    assert {k for k in shipped if shipped[k] != seven.get(k)} == {"description", "destinations"}
    assert (shipped["destinations"], seven["destinations"]) == (6, 7)
    assert len(Layout.from_text(PAPER_2_SEVEN, fmt="toml").destinations) == 7 == Layout.named("paper-2").height


def test_readings_on_a_reduced_grid(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from shelfrelay.experiments.readings import READINGS

    out = tmp_path / "readings"
    only = ["coop_hold", "T_total", "C2 destinations"]
    assert cli.main(["readings", "--seeds", "1", "--only", ",".join(only), "--out", str(out), "--jobs", "2"]) == 0
    printed = capsys.readouterr().out
    got = read_csv(out / "readings.csv")
    expected = [("defaults", "-")] + [(a.reading, a.label) for a in READINGS if a.reading in only and not a.is_default()]
    assert [(r["reading"], r["alternative"]) for r in got] == expected
    assert len(expected) == 4  # one alternative each of the three readings
    for r in got:
        assert r["runs"] == "20" and r["t_total_cells"] == "20" and r["one_robot_tr_cells"] == "4"
        assert 0 <= int(r["t_total_within_15"]) <= 20 and int(r["findings"]) == len(FINDINGS)
    # Recompute the defaults row and the T_parked evaluation from the defaults' runs.
    runs = read_csv(out / "runs" / "0-defaults.csv")
    paper = shipped_values()

    def within(column: str) -> tuple[int, float]:
        devs = []
        for (metric, s, lay, rn), v in paper.items():
            if metric == "T_total":
                (r,) = [r for r in runs if (r["layout"], r["strategy"], r["robots"]) == (lay, s, str(rn))]
                devs.append(100 * abs(float(r[column]) - v) / v)
        return sum(d <= 15 for d in devs), statistics.fmean(devs)

    by = {(r["reading"], r["alternative"]): r for r in got}
    for key, column in ((("defaults", "-"), "T_total"), (("T_total", "all parked"), "T_parked")):
        if key in by:
            n, mad = within(column)
            assert by[key]["t_total_within_15"] == str(n)
            assert float(by[key]["mad_t_total_pct"]) == pytest.approx(mad, abs=0.006)
    seven = next(r for r in got if r["reading"] == "C2 destinations")
    assert seven["changes"] == "paper-2 as tables=10, places=5, destinations=7"
    assert (out / "runs" / f"{len(got) - 1}-c2-destinations-7.csv").exists()
    md = (out / "readings.md").read_text(encoding="utf-8")
    assert md.count("\n| ") == len(got) + 1  # header + one row each
    assert "Defaults: " in md and "coop_hold" in md.split("Defaults: ")[1].splitlines()[0]
    for reading, label in expected:
        assert reading in printed and label in printed
    assert max(len(line) for line in printed.splitlines()) <= 80
    assert "…" not in printed  # no column cut to fit
    cells = read_csv(out / "cells.csv")
    assert len(cells) == 60 * len(got)  # every cell of Table 3, per row
    for c in cells:
        if c["ours"]:
            ours, pv = float(c["ours"]), float(c["paper"])
            assert float(c["deviation_pct"]) == pytest.approx(100 * (ours - pv) / pv, abs=0.06)
    d = [c for c in cells if c["reading"] == "defaults"]
    assert int(by[("defaults", "-")]["cells_within_15"]) == sum(abs(float(c["deviation_pct"])) <= 15 for c in d)


@pytest.mark.parametrize(("args", "message"), [
    (["--only", "nonsense"], "unknown reading 'nonsense'; valid readings are: tr_count, turntable_handling, parking, coop_hold"),
    (["--only", ","], "invalid --only: no reading names"),
    (["--jobs", "0"], "invalid jobs: 0; allowed: 1 or more"),
    (["--seeds", "0"], "invalid seeds: 0; give at least 1 seed"),
])
def test_readings_rejects_bad_options(args: list[str], message: str, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["readings", *args, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"shelfrelay: error: {message}")
    assert "Traceback" not in err and not (tmp_path / "x").exists()


def test_readings_help_says_what_it_is_for(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        cli.main(["readings", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for word in ("one change at a time", "readings.md", "readings.csv", "--seeds", "--only", "--jobs", "--out",
                 "out/readings", "coop_hold", "Table 3"):
        assert word in text


def test_readings_on_several_seed_sets(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sets"
    assert cli.main(["readings", "--seeds", "1", "--sets", "2", "--only", "defaults", "--out", str(out),
                     "--jobs", "2"]) == 0
    printed = capsys.readouterr().out
    rows = read_csv(out / "sets.csv")
    assert [(r["reading"], r["seeds"]) for r in rows] == [("defaults", "1"), ("defaults", "2")]
    # Each set's count is the one its own readings.csv (seeds 1, then seed 2) has.
    own = [read_csv(out / f"seeds-{s}" / "readings.csv")[0] for s in (1, 2)]
    assert [r["cells_within_15"] for r in rows] == [o["cells_within_15"] for o in own]
    per_set = "/".join(o["cells_within_15"] for o in own)
    assert per_set in printed and per_set in (out / "sets.md").read_text(encoding="utf-8")
    cells = read_csv(out / "cells-by-set.csv")
    assert len(cells) == 60
    one = {(c["metric"], c["layout"], c["strategy"], c["robots"]): c["deviation_pct"]
           for c in read_csv(out / "seeds-2" / "cells.csv")}
    for c in cells:
        assert c["deviation_pct_2"] == one[(c["metric"], c["layout"], c["strategy"], c["robots"])]
    assert max(len(line) for line in printed.splitlines()) <= 80


def test_seed_sets_shift_by_their_span() -> None:
    from shelfrelay.experiments.seedsets import seed_sets

    assert seed_sets(list(range(1, 11)), 3) == [list(range(1, 11)), list(range(11, 21)), list(range(21, 31))]
    assert seed_sets([1, 5, 9], 2) == [[1, 5, 9], [10, 14, 18]]
    from shelfrelay.exceptions import ParameterError

    with pytest.raises(ParameterError, match="invalid sets: 0; allowed: 1 to 20"):
        seed_sets([1], 0)


def test_readings_name_each_cell_out_of_its_band_and_what_brings_it_in(tmp_path: Path,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sets"
    assert cli.main(["readings", "--seeds", "1", "--sets", "2", "--only", "C2 destinations", "--out", str(out),
                     "--jobs", "2"]) == 0
    printed = capsys.readouterr().out
    assert "cells outside their band with the defaults" in printed
    assert max(len(line) for line in printed.splitlines()) <= 80
    by = {}
    for c in read_csv(out / "cells-by-set.csv"):
        key = (c["metric"], c["layout"], c["strategy"], int(c["robots"]))
        by.setdefault(c["reading"], {})[key] = [float(c["deviation_pct_1"]), float(c["deviation_pct_2"])]

    def n_out(key: tuple[str, str, str, int], devs: list[float]) -> int:
        return sum(abs(d) > (5 if key[3] == 1 else 15) for d in devs)

    base, seven = by["defaults"], by["C2 destinations"]
    inside = {k for k, d in base.items() if not n_out(k, d)}
    rows = read_csv(out / "cells-out.csv")
    assert [(r["metric"], r["layout"], r["strategy"], int(r["robots"])) for r in rows] == \
        [k for k, d in base.items() if n_out(k, d)]
    listed = {k: i + 1 for i, u in enumerate(paper_mod.UNREACHED) for k in u.keys}
    for r in rows:
        key = (r["metric"], r["layout"], r["strategy"], int(r["robots"]))
        assert r["band_pct"] == ("5" if key[3] == 1 else "15") and int(r["sets_out"]) == n_out(key, base[key])
        reached = n_out(key, seven[key]) == 0
        assert (r["reached_by"] == "C2 destinations 7") == reached
        if reached:
            assert int(r["pushes_out"]) == sum(1 for k in inside if n_out(k, seven[k]))
        assert r["listed"] == str(listed.get((key[0], key[2], key[1], key[3]), ""))
    md = (out / "sets.md").read_text(encoding="utf-8")
    assert "## Cells outside their band with the defaults, and the readings that bring them in" in md
    assert md.count("\n| T") + md.count("\n| none") >= len(rows)
