"""The paper's qualitative findings, each checked against measured results.

Every check compares means over the finished runs (the same numbers as the table) and states them.
Where the paper's wording is vague ("the same", "about 30%"), the tolerance used is written in the
finding itself. A finding whose data is not in the results (e.g. the grid lacks 4 robots) is
"not checked", never guessed. Nothing here is tuned to make a finding hold.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["HOLDS", "NOT_CHECKED", "NOT_HOLD", "Finding", "check_findings"]

HOLDS = "holds"
NOT_HOLD = "does not hold"
NOT_CHECKED = "not checked"

C1, C2 = "paper-1", "paper-2"
IND, COOP = "individual", "cooperative"
NAMES = {C1: "Configuration 1", C2: "Configuration 2"}


@dataclass(frozen=True)
class Finding:
    """One finding: what the paper says, what was measured (with numbers), and the verdict."""

    key: str
    claim: str
    measured: str
    status: str

    def line(self) -> str:
        """``[holds] claim: measured``."""
        return f"[{self.status}] {self.claim}: {self.measured}"


class _Means:
    """Means of a metric over the finished runs of one (layout, strategy, robots)."""

    def __init__(self, rows: Sequence[dict[str, Any]]):
        self.rows = rows

    def __call__(self, layout: str, strategy: str, robots: int, metric: str) -> float | None:
        vals = [
            r[metric]
            for r in self.rows
            if r["layout"] == layout and r["strategy"] == strategy and r["robots"] == robots and r["finished"]
        ]
        return statistics.fmean(vals) if vals else None

    def robots(self, layout: str, *strategies: str) -> list[int]:
        """Robot counts with finished runs of every given strategy."""
        sets = [
            {r["robots"] for r in self.rows if r["layout"] == layout and r["strategy"] == s and r["finished"]}
            for s in strategies
        ]
        return sorted(set.intersection(*sets)) if sets else []


def _fmt(v: float, unit: str = "") -> str:
    return f"{v:.1f}{unit}" if abs(v) < 100 else f"{v:.0f}{unit}"


def _missing(key: str, claim: str, what: str) -> Finding:
    return Finding(key, claim, f"not in these results ({what})", NOT_CHECKED)


def _verdict(ok: bool) -> str:
    return HOLDS if ok else NOT_HOLD


def check_findings(rows: Sequence[dict[str, Any]], six_robot_rows: Sequence[dict[str, Any]] = ()) -> list[Finding]:
    """Checks each qualitative finding of the paper against result rows.

    Args:
        rows: result rows of the paper's grid (``paper-1``/``paper-2`` x both strategies x RN).
        six_robot_rows: rows of cooperative runs with 6 robots in ``paper-1`` (for the "one robot
            per alley" finding); taken from ``rows`` as well.

    Returns:
        The findings in the order of the paper's text.
    """
    m = _Means(rows)
    out: list[Finding] = []

    # 1-2. Configuration 1, 4 robots: cooperative T_total 30% lower.
    claim = "Configuration 1, 4 robots: cooperative T_total lower than individual"
    claim30 = "Configuration 1, 4 robots: cooperative decreases T_total by about 30% (paper: 30%; tolerance used: 20-40%)"
    ind, coop = m(C1, IND, 4, "T_total"), m(C1, COOP, 4, "T_total")
    if ind is None or coop is None:
        out.append(_missing("c1_4_coop_faster", claim, "no finished 4-robot runs of both strategies"))
        out.append(_missing("c1_4_thirty_percent", claim30, "no finished 4-robot runs of both strategies"))
    else:
        pct = 100.0 * (ind - coop) / ind
        rel = f"{pct:.1f}% lower" if pct >= 0 else f"{-pct:.1f}% higher"
        text = f"cooperative T_total is {rel} than individual ({coop:.0f} vs {ind:.0f} steps; paper: 30% lower)"
        out.append(Finding("c1_4_coop_faster", claim, text, _verdict(coop < ind)))
        out.append(Finding("c1_4_thirty_percent", claim30, text, _verdict(20.0 <= pct <= 40.0)))

    # 3. Configuration 2, 5 robots: individual faster.
    claim = "Configuration 2, 5 robots: individual T_total lower than cooperative"
    ind, coop = m(C2, IND, 5, "T_total"), m(C2, COOP, 5, "T_total")
    if ind is None or coop is None:
        out.append(_missing("c2_5_ind_faster", claim, "no finished 5-robot runs of both strategies"))
    else:
        pct = 100.0 * (coop - ind) / coop
        rel = f"{pct:.1f}% lower" if pct >= 0 else f"{-pct:.1f}% higher"
        out.append(Finding(
            "c2_5_ind_faster", claim,
            f"individual T_total is {rel} than cooperative ({ind:.0f} vs {coop:.0f} steps)",
            _verdict(ind < coop),
        ))

    # 4. Few robots (1-2): individual better, both configurations.
    claim = "Few robots (1-2): individual T_total lower than cooperative (both configurations)"
    parts, oks = [], []
    for lay in (C1, C2):
        for rn in (1, 2):
            ind, coop = m(lay, IND, rn, "T_total"), m(lay, COOP, rn, "T_total")
            if ind is None or coop is None:
                continue
            oks.append(ind < coop)
            parts.append(f"{NAMES[lay]}, {rn} robot(s): Ind {ind:.0f} vs Coop {coop:.0f} steps")
    if len(oks) < 4:
        out.append(_missing("few_robots_ind_better", claim, "needs finished 1- and 2-robot runs of both configurations"))
    else:
        out.append(Finding("few_robots_ind_better", claim, "; ".join(parts), _verdict(all(oks))))

    # 5. Diminishing gain from one more robot.
    claim = ("The more robots, the smaller the gain from one more robot: T_total drop from the first "
             "added robot larger than from the last (each configuration and strategy)")
    parts, oks = [], []
    for lay in (C1, C2):
        for s in (IND, COOP):
            rns = m.robots(lay, s)
            if len(rns) < 3:
                continue
            first = m(lay, s, rns[0], "T_total") - m(lay, s, rns[1], "T_total")
            last = m(lay, s, rns[-2], "T_total") - m(lay, s, rns[-1], "T_total")
            oks.append(first > last)
            parts.append(f"{NAMES[lay]} {s}: gain {rns[0]}->{rns[1]} robots {first:.0f} steps, "
                         f"{rns[-2]}->{rns[-1]} robots {last:.0f} steps")
    if len(oks) < 4:
        out.append(_missing("diminishing_gain", claim, "needs at least 3 robot counts per configuration and strategy"))
    else:
        out.append(Finding("diminishing_gain", claim, "; ".join(parts), _verdict(all(oks))))

    # 6. Cooperative uses at most 5 robots in Configuration 1 (one per alley).
    claim = ("Cooperative uses at most 5 robots in Configuration 1 (one per alley): with 6 robots, "
             "one robot makes no picks")
    six = [r for r in [*rows, *six_robot_rows]
           if r["layout"] == C1 and r["strategy"] == COOP and r["robots"] == 6]
    six = list({(r["seed"]): r for r in six}.values())
    if not six:
        out.append(_missing("c1_coop_five_robots", claim, "no cooperative 6-robot runs of Configuration 1"))
    else:
        idle = [r for r in six if r["robots_working"] <= 5]
        working = ", ".join(str(r["robots_working"]) for r in sorted(six, key=lambda r: r["seed"]))
        out.append(Finding(
            "c1_coop_five_robots", claim,
            f"in {len(idle)} of {len(six)} runs with 6 robots at least one robot made no picks "
            f"(robots that picked, per seed: {working})",
            _verdict(len(idle) == len(six)),
        ))

    # 7. Configuration 1, individual: TR grows with the number of robots.
    claim = "Configuration 1, individual: average robot operation time TR increases with the number of robots"
    rns = m.robots(C1, IND)
    if len(rns) < 2:
        out.append(_missing("c1_ind_tr_grows", claim, "needs at least 2 robot counts"))
    else:
        vals = [m(C1, IND, rn, "TR") for rn in rns]
        out.append(Finding(
            "c1_ind_tr_grows", claim,
            "TR by robots: " + ", ".join(f"{rn}: {v:.0f}" for rn, v in zip(rns, vals, strict=True)),
            _verdict(all(b > a for a, b in zip(vals, vals[1:], strict=False))),
        ))

    # 8. TR shows an optimum number of robots, especially for individual.
    claim = "TR shows an optimum number of robots (a minimum inside the range) for the individual strategy, in some configuration"
    parts, oks = [], []
    for lay in (C1, C2):
        rns = m.robots(lay, IND)
        if len(rns) < 3:
            continue
        vals = [m(lay, IND, rn, "TR") for rn in rns]
        best = rns[vals.index(min(vals))]
        oks.append(best not in (rns[0], rns[-1]))
        parts.append(f"{NAMES[lay]}: lowest TR {min(vals):.0f} at {best} robots (range {rns[0]}-{rns[-1]})")
    if not oks:
        out.append(_missing("tr_optimum", claim, "needs at least 3 robot counts"))
    else:
        out.append(Finding("tr_optimum", claim, "; ".join(parts), _verdict(any(oks))))

    # 9. TRtotal increases with robots, faster for individual.
    claim = "TRtotal increases with the number of robots (each configuration and strategy)"
    claim_fast = "TRtotal increases faster for individual than for cooperative (each configuration)"
    parts, oks, parts_fast, oks_fast = [], [], [], []
    for lay in (C1, C2):
        rise = {}
        for s in (IND, COOP):
            rns = m.robots(lay, s)
            if len(rns) < 2:
                continue
            vals = [m(lay, s, rn, "TRtotal") for rn in rns]
            oks.append(all(b > a for a, b in zip(vals, vals[1:], strict=False)))
            parts.append(f"{NAMES[lay]} {s}: " + ", ".join(f"{v:.0f}" for v in vals) + f" (robots {rns[0]}-{rns[-1]})")
            rise[s] = (vals[-1] - vals[0], rns[0], rns[-1])
        if len(rise) == 2 and rise[IND][1:] == rise[COOP][1:]:
            oks_fast.append(rise[IND][0] > rise[COOP][0])
            parts_fast.append(
                f"{NAMES[lay]}: rise from {rise[IND][1]} to {rise[IND][2]} robots Ind {rise[IND][0]:+.0f}, "
                f"Coop {rise[COOP][0]:+.0f} moves"
            )
    if len(oks) < 4:
        out.append(_missing("trtotal_grows", claim, "needs at least 2 robot counts per configuration and strategy"))
    else:
        out.append(Finding("trtotal_grows", claim, "; ".join(parts), _verdict(all(oks))))
    if len(oks_fast) < 2:
        out.append(_missing("trtotal_faster_ind", claim_fast, "needs both strategies in both configurations"))
    else:
        out.append(Finding("trtotal_faster_ind", claim_fast, "; ".join(parts_fast), _verdict(all(oks_fast))))

    # 10. Configuration 2: cooperative needs at least 4 robots to beat individual on TRtotal.
    claim = "Configuration 2: cooperative needs at least 4 robots to beat individual on TRtotal"
    rns = m.robots(C2, IND, COOP)
    if 4 not in rns or not any(rn < 4 for rn in rns):
        out.append(_missing("c2_trtotal_four", claim, "needs 4 robots and fewer than 4 robots"))
    else:
        parts, ok = [], True
        for rn in rns:
            ind, coop = m(C2, IND, rn, "TRtotal"), m(C2, COOP, rn, "TRtotal")
            better = coop < ind
            ok = ok and (better == (rn >= 4))
            parts.append(f"{rn} robot(s): Coop {coop:.0f} vs Ind {ind:.0f} ({'Coop lower' if better else 'Coop not lower'})")
        out.append(Finding("c2_trtotal_four", claim, "; ".join(parts), _verdict(ok)))

    # 11. Configuration 2: cooperative %EU lower.
    claim = "Configuration 2: cooperative %EU lower than individual (every robot count)"
    rns = m.robots(C2, IND, COOP)
    if not rns:
        out.append(_missing("c2_eu_lower", claim, "no finished runs of both strategies"))
    else:
        pairs = [(rn, m(C2, COOP, rn, "EU"), m(C2, IND, rn, "EU")) for rn in rns]
        out.append(Finding(
            "c2_eu_lower", claim,
            "; ".join(f"{rn} robot(s): Coop {c:.1f}% vs Ind {i:.1f}%" for rn, c, i in pairs),
            _verdict(all(c < i for _, c, i in pairs)),
        ))

    # 12. Configuration 1, 3-5 robots: %EU the same.
    claim = "Configuration 1, 3-5 robots: %EU about the same for both strategies (tolerance used: within 5 percentage points)"
    rns = [rn for rn in m.robots(C1, IND, COOP) if 3 <= rn <= 5]
    if not rns:
        out.append(_missing("c1_eu_same", claim, "no finished 3-5 robot runs of both strategies"))
    else:
        pairs = [(rn, m(C1, COOP, rn, "EU"), m(C1, IND, rn, "EU")) for rn in rns]
        out.append(Finding(
            "c1_eu_same", claim,
            "; ".join(f"{rn} robots: Coop {c:.1f}% vs Ind {i:.1f}% (difference {abs(c - i):.1f} pp)" for rn, c, i in pairs),
            _verdict(all(abs(c - i) <= 5.0 for _, c, i in pairs)),
        ))
    return out
