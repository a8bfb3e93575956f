"""``shelfrelay crowds``: the crowd sweep: large fleets with the defaults.

Every large preset (``large-20x20``, ``large-50x50``, ``large-100x50``) x flow (two-way,
one-way) x strategy (individual, cooperative, adaptive) x robots (20, 50, 100, 200 where the
parking places allow) x seeds 1-5, with the defaults and the paper's batch orders; then lifelong
runs (Poisson orders over the default horizon of 100,000 steps) with 20 robots per preset, flow
and strategy, at a rate the fleet can serve (:data:`LIFELONG_RATE`).

Each run is classified (:func:`classify`): ``finished`` (batch: every cargo delivered),
``served`` (lifelong: ran to its horizon keeping up), ``saturated`` (lifelong: ran to its horizon
with the orders outrunning the fleet, its backlog growing: a capacity limit, not a gridlock),
``jam`` (no robot made progress for ``jam_steps``), ``livelock`` (robots kept picking, dropping
or moving, but no cargo was delivered for the livelock window: docs/model.md) or ``unfinished``
(the step budget ran out while cargo still reached destinations). The command writes
``DIR/crowds.csv`` (one row per run, ``results.csv``'s columns and ``class``) as each case ends,
and prints a table per case; it exits 3 when a run jammed or livelocked.

:func:`subset` is the part the test suite runs (tests/test_crowds.py): every preset, flow and
strategy once.
"""

from __future__ import annotations

import argparse
import csv
import os
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from shelfrelay._options import add_jobs
from shelfrelay.experiments.grid import make_grid, parse_seeds
from shelfrelay.exceptions import ParameterError
from shelfrelay.experiments.runner import (
    ID_COLUMNS,
    METRIC_COLUMNS,
    ORDER_COLUMNS,
    check_output_dir,
    run_grid,
)

#: Robots per preset: 20, 50, 100, 200 where the parking places allow.
PRESETS: dict[str, list[int]] = {
    "large-20x20": [20],
    "large-50x50": [20, 50, 100],
    "large-100x50": [20, 50, 100, 200],
}
FLOWS = ["two-way", "one-way"]
STRATEGIES = ["individual", "cooperative", "adaptive"]
#: Lifelong orders per 1000 steps for 20 robots, a rate they serve: 20 individual and 20
#: cooperative robots kept up with it (two-way, seed 1, horizon 100,000), while 20 per 1000 on
#: large-20x20 and 5 per 1000 on large-100x50 saturated some (docs/performance.md, "Crowds").
LIFELONG_RATE: dict[str, float] = {"large-20x20": 10, "large-50x50": 5, "large-100x50": 3}
LIFELONG_ROBOTS = 20


@dataclass
class Case:
    """One block of the sweep: a preset in one flow, its strategies x robots x seeds."""

    preset: str
    flow: str
    robots: list[int]
    seeds: list[int]
    strategies: list[str] = field(default_factory=lambda: list(STRATEGIES))
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """What the table calls this case."""
        kind = f"lifelong {self.params['order_rate']}/1000" if self.params.get("orders") else "batch"
        return f"{self.preset} {self.flow} {kind}"


def cases(seeds: Sequence[int] = (1, 2, 3, 4, 5)) -> list[Case]:
    """The whole crowd sweep: every batch case, then every lifelong case."""
    batch = [Case(p, f, r, list(seeds)) for p, r in PRESETS.items() for f in FLOWS]
    lifelong = [
        Case(p, f, [LIFELONG_ROBOTS], list(seeds), params={"orders": "poisson", "order_rate": LIFELONG_RATE[p]})
        for p in PRESETS for f in FLOWS
    ]
    return batch + lifelong


def subset() -> list[Case]:
    """The test suite's part: every preset, flow and strategy once (seed 1, 20 robots): batch on
    ``large-20x20``, lifelong over 20,000 steps on the others (``jam_steps`` 5,000 so that a jam
    shows within the horizon)."""
    out = [Case("large-20x20", f, [20], [1]) for f in FLOWS]
    for p in ("large-50x50", "large-100x50"):
        out += [Case(p, f, [20], [1], params={"orders": "poisson", "order_rate": LIFELONG_RATE[p],
                                              "horizon": 20000, "jam_steps": 5000}) for f in FLOWS]
    return out


def classify(row: dict[str, Any]) -> str:
    """``finished``, ``served``, ``saturated``, ``jam``, ``livelock`` or ``unfinished`` (see the
    module)."""
    if row["outcome"] in ("jam", "livelock"):
        return row["outcome"]
    if row["outcome"] == "finished":
        return "finished"
    if row["outcome"] == "horizon":
        return "saturated" if str(row.get("saturated")).lower() in ("true", "1") else "served"
    return "unfinished"


def run_case(case: Case, jobs: int | None = None) -> list[dict[str, Any]]:
    """The rows of one case, each with its ``class``."""
    grid = make_grid([case.preset], case.strategies, case.robots, case.seeds, case.params, flows=[case.flow])
    rows = run_grid(grid, jobs=jobs)
    for r in rows:
        r["class"] = classify(r)
    return rows


def table(case: Case, rows: Sequence[dict[str, Any]]) -> list[str]:
    """The printed lines of one case: per strategy and robots, how the runs ended and their mean
    steps."""
    lines = [case.label]
    for s in case.strategies:
        for n in case.robots:
            mine = [r for r in rows if r["strategy"] == s and r["robots"] == n]
            counts = Counter(r["class"] for r in mine)
            steps = sum(int(r["steps"]) for r in mine) / max(1, len(mine))
            said = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
            lines.append(f"  {s:<12}{n:>4} robots: {said}; mean steps {steps:,.0f}")
    return lines


def cmd_crowds(args: argparse.Namespace) -> int:
    """``shelfrelay crowds``."""
    seeds = parse_seeds(args.seeds, "invalid --seeds")
    chosen = [c for c in cases(seeds) if args.only is None or args.only in c.label]
    if not chosen:
        raise ParameterError(f"no case matches --only {args.only!r}; the cases are: "
                             + ", ".join(c.label for c in cases(seeds)))
    out = check_output_dir(args.out)
    path = out / "crowds.csv"
    jams = 0
    columns = ["case", *ID_COLUMNS, *METRIC_COLUMNS, *ORDER_COLUMNS, "class"]
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, columns, extrasaction="ignore")
        writer.writeheader()
        for case in chosen:
            rows = run_case(case, args.jobs)
            for r in rows:
                writer.writerow({"case": case.label, **r})
            f.flush()
            os.fsync(f.fileno())
            jams += sum(r["class"] in ("jam", "livelock") for r in rows)
            print("\n".join(table(case, rows)), flush=True)
    print(f"\n{jams} jam(s) or livelock(s); every run in {path}")
    return 3 if jams else 0


def register(subparsers: Any) -> None:
    """Adds the ``crowds`` subcommand to the ``shelfrelay`` parser."""
    p = subparsers.add_parser(
        "crowds",
        help="the crowd sweep: large presets x flows x strategies x fleets, with the defaults",
        description=(
            "Run every large preset (large-20x20, large-50x50, large-100x50) in both flows (two-way, "
            "one-way) with every strategy (individual, cooperative, adaptive), 20/50/100/200 robots where "
            "the parking places allow, the paper's batch orders, then lifelong Poisson runs of 20 robots "
            "at a rate the fleet can serve, all with the defaults. Each run is classified: finished, "
            "served or saturated (lifelong: the orders outrun the fleet; not a jam), jam, livelock (no "
            "delivery for the livelock window while robots kept on), unfinished (the step budget ran out "
            "while deliveries went on). Writes DIR/crowds.csv as each case ends and prints a table per "
            "case; exit status 3 if a run jammed or livelocked. The whole sweep takes CPU hours (large-100x50 with 200 robots): use --only and "
            "--seeds for a part."
        ),
    )
    p.add_argument("--seeds", default="1-5", help="seeds of every case: a range A-B, a list 1,5,9, or a count N for seeds 1-N (default 1-5)")
    p.add_argument("--only", metavar="TEXT", help="run only the cases whose label contains TEXT "
                   "(e.g. large-20x20, one-way, lifelong)")
    add_jobs(p)
    p.add_argument("--out", default="out/crowds", help="output folder (default out/crowds)")
    p.set_defaults(func=cmd_crowds)

