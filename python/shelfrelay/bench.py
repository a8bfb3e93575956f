"""``shelfrelay bench``: how fast shelfrelay runs and how its cost grows.

For each case it prints (and with ``--json FILE`` writes) the wall time and the CPU time of the
simulating thread(s) (the machines are shared: CPU time is what the run itself cost), the simulated
steps, the robot-steps (steps x robots) per second, the plans made and their mean time, and the
peak memory:

* ``paper-grid``: the paper's grid of 200 runs (2 layouts x 2 strategies x 1-5 robots x 10 seeds);
  with ``--jobs N`` also on N threads (``simulate_many`` releases the GIL), with the speed-up;
* ``paper-1/<strategy>``: one run of 4 robots per strategy;
* ``grow/<strategy>/...``: a base warehouse, then its cells, its robots and its cargo each doubled
  in turn (cargo grows by stocking more of the same shelves), and a table of the growth factors;
* ``large-*``: the large presets with fleets of 20 to 100 robots;
* ``large-100x50/individual/200/defaults``, ``large-100x50/one-way/individual/200`` and
  ``docks-500x20/<strategy>/1000``: the scale cases with the project's defaults: 200 individual
  robots on large-100x50 (its two-way layout, and its one-way reading: issue 25's case), and
  1,000 robots on a one-way family of 500 tables x 20 places with 200 destinations along the
  bottom (``destination_side = "bottom"``, 1,001 parking places), its first 3,000 steps and its
  whole run (left out of ``--quick``);
* ``large-20x20/lifelong/...``: a run whose orders arrive over time (Poisson, 20 per 1000 steps, 20
  cooperative robots) over 1,000,000 steps (100,000 with ``--quick``): its time, and its peak memory,
  which stays flat over the horizon;
* ``python-strategy``: the paper grid's individual runs (2 layouts x 1-5 robots x 10 seeds) with the
  built-in ``individual`` and with its Python copy ``shelfrelay/examples/strategies/individual.py`` (both
  through ``shelfrelay.World``), and the ratio of their times (found next to a source checkout);
* ``rl``: decisions per second through the PettingZoo AEC API (``shelfrelay.rl.aec_env``) with a
  random policy over the action mask, on ``paper-1`` with 4 robots and ``large-20x20`` with 20
  (needs the ``rl`` extra; left out without it).

Every case also prints robot-steps per CPU-second and CPU milliseconds per delivered cargo. When
the pure-Python reference model is there (``$SHELFRELAY_REFMODEL``, or ``shared/refmodel`` beside
the checkout or its parent folder), the full bench also times its paper grid in this process and
prints the ratio of its CPU time to the ``paper-grid`` case's.

``--quick`` runs a short version (seconds); ``--only TEXT`` the cases whose name contains TEXT;
``--compare OLD.json`` prints, after the run, each case's wall and CPU time in that earlier JSON
(of ``shelfrelay bench`` or of ``cargo run --example bench``, e.g. of the previous build) beside
this run's, and the speed-up. Timings are of the native core through the binding;
the same cases without Python: ``cargo run --release --example bench``. Peak memory is the
process's resident high-water mark during the case (reset before it through
``/proc/self/clear_refs`` on Linux; elsewhere the high-water mark of the whole process).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

from shelfrelay import _core
from shelfrelay._options import add_jobs
from shelfrelay.bench_cases import Case, Job, cases, python_strategy_case, refmodel_case, rl_case
from shelfrelay.exceptions import ShelfrelayError

__all__ = ["Case", "cases", "measure", "register", "run_bench"]


@dataclass
class Measure:
    """What one case measured."""

    case: str
    group: str
    runs: int
    robots: int
    cells: int
    cargo: int
    threads: int
    wall_s: float
    #: CPU time of the thread(s) that simulated (``time.thread_time``, summed over the threads).
    cpu_s: float
    steps: int
    robot_steps: int
    robot_steps_per_s: float
    plans: int
    plan_nodes: int
    mean_plan_us: float
    plan_time_share: float
    peak_rss_mb: float
    peak_delta_mb: float
    finished: int
    #: Cargo delivered over the runs, robot-steps per CPU-second, CPU milliseconds per delivery.
    delivered: int = 0
    robot_steps_per_cpu_s: float = 0.0
    cpu_ms_per_cargo: float = 0.0
    outcomes: dict[str, int] = field(default_factory=dict)
    series: str = ""
    doubles: str = ""


def _status_kb(key: str) -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(key):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def _reset_peak() -> bool:
    """Resets the resident high-water mark (Linux); whether it worked."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def _maxrss_kb() -> int:
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r // 1024 if sys.platform == "darwin" else r


def _run_jobs(case: Case) -> tuple[list[tuple[str, int]], float]:
    """Runs the case's jobs on ``case.threads`` threads; returns the ``(result_json, plan_ns)``s
    and the CPU seconds of the simulating threads (the binding simulates on the calling thread,
    with the GIL released)."""
    work = case.work
    if case.threads <= 1:
        c0 = time.thread_time()
        out = [r for lay, js in work for r in _core.simulate_many_timed(lay, js)]
        return out, time.thread_time() - c0
    # Interleave the jobs over the threads so each gets a share of every kind of run.
    chunks: list[list[tuple[Any, list[Job]]]] = [[] for _ in range(case.threads)]
    for lay, js in work:
        for k in range(case.threads):
            part = js[k :: case.threads]
            if part:
                chunks[k].append((lay, part))
    results: list[list[tuple[str, int]]] = [[] for _ in range(case.threads)]
    cpu = [0.0] * case.threads
    errors: list[Exception] = []

    def worker(k: int) -> None:
        c0 = time.thread_time()
        try:
            for lay, js in chunks[k]:
                results[k].extend(_core.simulate_many_timed(lay, js))
        except Exception as e:  # noqa: BLE001 (re-raised in the caller's thread)
            errors.append(e)
        cpu[k] = time.thread_time() - c0

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(case.threads)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    if errors:
        raise errors[0]
    return [r for part in results for r in part], sum(cpu)


def measure(case: Case) -> Measure:
    """Runs one case and measures it."""
    exact = _reset_peak()
    rss0 = _status_kb("VmRSS:") or _maxrss_kb()
    t0 = time.perf_counter()
    out, cpu = _run_jobs(case)
    wall = time.perf_counter() - t0
    peak = (_status_kb("VmHWM:") if exact else None) or _maxrss_kb()
    steps = robot_steps = plans = nodes = plan_ns = finished = delivered = 0
    outcomes: dict[str, int] = {}
    robots = cargo = 0
    for text, ns in out:
        r = json.loads(text)
        steps += r["steps"]
        robot_steps += r["steps"] * r["robots"]
        plans += r["plans"]
        nodes += r["plan_nodes"]
        plan_ns += ns
        finished += bool(r["finished"])
        delivered += r["delivered"]
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
        robots = max(robots, r["robots"])
        cargo = max(cargo, r["cargo"])
    cells = max(lay.width * lay.height for lay, _ in case.work)
    return Measure(
        case=case.name,
        group=case.group,
        runs=len(out),
        robots=robots,
        cells=cells,
        cargo=cargo,
        threads=case.threads,
        wall_s=wall,
        cpu_s=cpu,
        steps=steps,
        robot_steps=robot_steps,
        robot_steps_per_s=robot_steps / wall if wall > 0 else 0.0,
        plans=plans,
        plan_nodes=nodes,
        mean_plan_us=plan_ns / max(plans, 1) / 1e3,
        plan_time_share=plan_ns / 1e9 / wall / max(case.threads, 1) if wall > 0 else 0.0,
        peak_rss_mb=peak / 1024,
        peak_delta_mb=max(peak - rss0, 0) / 1024,
        finished=finished,
        delivered=delivered,
        robot_steps_per_cpu_s=robot_steps / cpu if cpu > 0 else 0.0,
        cpu_ms_per_cargo=1e3 * cpu / delivered if delivered else 0.0,
        outcomes=outcomes,
        series=case.series,
        doubles=case.doubles,
    )


def growth(rows: Sequence[Measure]) -> list[dict[str, Any]]:
    """For each growth series, each doubling against its base: how robot-steps, wall time, time
    per robot-step and plans grew."""
    out = []
    for series in sorted({r.series for r in rows if r.series}):
        base = next((r for r in rows if r.series == series and r.doubles == "base"), None)
        if base is None:
            continue
        for r in rows:
            if r.series != series or r.doubles == "base":
                continue
            per = (r.wall_s / r.robot_steps) / (base.wall_s / base.robot_steps)
            out.append(
                {
                    "series": series,
                    "doubled": r.doubles,
                    "robot_steps_x": r.robot_steps / base.robot_steps,
                    "wall_x": r.wall_s / base.wall_s,
                    "time_per_robot_step_x": per,
                    "plans_x": r.plans / max(base.plans, 1),
                    "mean_plan_time_x": r.mean_plan_us / max(base.mean_plan_us, 1e-9),
                }
            )
    return out


HEADER = (
    f"{'case':<34}{'runs':>5}{'wall s':>9}{'cpu s':>9}{'steps':>10}{'robot-steps':>13}{'M r-st/s':>10}"
    f"{'plans':>9}{'plan us':>9}{'peak MB':>9}{'M r-st/cpu-s':>13}{'cpu ms/cargo':>13}  finished"
)


def row(m: Measure) -> str:
    """One line of the results table."""
    return (
        f"{m.case:<34}{m.runs:>5}{m.wall_s:>9.3f}{m.cpu_s:>9.3f}{m.steps:>10}{m.robot_steps:>13}"
        f"{m.robot_steps_per_s / 1e6:>10.2f}{m.plans:>9}{m.mean_plan_us:>9.2f}{m.peak_rss_mb:>9.1f}"
        f"{m.robot_steps_per_cpu_s / 1e6:>13.2f}{m.cpu_ms_per_cargo:>13.3f}"
        f"  {m.finished}/{m.runs}"
        + ("" if m.finished == m.runs else f" ({', '.join(f'{k} {v}' for k, v in m.outcomes.items())})")
    )


def load_compare(path: str) -> dict[str, dict[str, Any]]:
    """The cases of an earlier bench's JSON (``shelfrelay bench --json`` or ``cargo run --example
    bench -- --json``), by case name; a :class:`ShelfrelayError` saying what is wrong otherwise."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as e:
        raise ShelfrelayError(f"cannot read --compare {path}: {e.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ShelfrelayError(f"--compare {path} is not JSON: {e}") from None
    rows = doc.get("cases") if isinstance(doc, dict) else None
    if not isinstance(rows, list) or not all(
        isinstance(r, dict) and isinstance(r.get("case"), str) and isinstance(r.get("wall_s"), (int, float))
        for r in rows
    ):
        raise ShelfrelayError(
            f"--compare {path} is not a bench result: it needs a 'cases' list of objects with "
            "'case' and 'wall_s' (the JSON of shelfrelay bench --json or cargo run --example bench -- --json)"
        )
    return {r["case"]: r for r in rows}


def compare(old: dict[str, dict[str, Any]], rows: Sequence[Measure]) -> list[dict[str, Any]]:
    """Each case of ``rows`` also in ``old``: old and new wall time and CPU time (``None`` where the
    old file has none), their speed-ups (old / new), and whether the simulated steps are the same
    (different steps: the builds ran different simulations, the times are not like for like)."""
    out = []
    for m in rows:
        o = old.get(m.case)
        if o is None:
            continue
        old_cpu = o.get("cpu_s")
        out.append(
            {
                "case": m.case,
                "old_wall_s": o["wall_s"],
                "new_wall_s": m.wall_s,
                "wall_x": o["wall_s"] / m.wall_s if m.wall_s > 0 else 0.0,
                "old_cpu_s": old_cpu,
                "new_cpu_s": m.cpu_s,
                "cpu_x": old_cpu / m.cpu_s if old_cpu is not None and m.cpu_s > 0 else None,
                "same_steps": o.get("steps") == m.steps,
            }
        )
    return out


def _print_compare(path: str, rows: Sequence[dict[str, Any]], missing: int, out: TextIO) -> None:
    print(
        f"\n{'compared with ' + path:<34}{'old wall':>10}{'new wall':>10}{'x':>7}"
        f"{'old cpu':>10}{'new cpu':>10}{'x':>7}  steps",
        file=out,
    )
    for r in rows:
        cpu = (
            f"{r['old_cpu_s']:>10.3f}{r['new_cpu_s']:>10.3f}{r['cpu_x']:>7.2f}"
            if r["cpu_x"] is not None
            else f"{'-':>10}{r['new_cpu_s']:>10.3f}{'-':>7}"
        )
        print(
            f"{r['case']:<34}{r['old_wall_s']:>10.3f}{r['new_wall_s']:>10.3f}{r['wall_x']:>7.2f}{cpu}"
            f"  {'same' if r['same_steps'] else 'DIFFERENT'}",
            file=out,
        )
    if missing:
        print(f"({missing} case(s) of this run are not in {path})", file=out)


def run_bench(
    quick: bool = False,
    jobs: int = 1,
    out: TextIO | None = None,
    only: str | None = None,
    compare_with: str | None = None,
) -> dict[str, Any]:
    """Runs every case (``only``: those whose name contains the text, and the python-strategy and
    rl sections only if their names do), prints the tables to ``out`` (standard output by default)
    and returns the JSON document; ``compare_with``: an earlier bench JSON to compare each case
    with (read before the benchmark runs)."""
    out = out or sys.stdout
    old = load_compare(compare_with) if compare_with else None
    rows: list[Measure] = []
    print(HEADER, file=out, flush=True)
    for c in cases(quick=quick, jobs=jobs):
        if only is not None and only not in c.name:
            continue
        m = measure(c)
        rows.append(m)
        print(row(m), file=out, flush=True)
    doc: dict[str, Any] = {
        "tool": "shelfrelay bench",
        "version": _core.__version__,
        "quick": quick,
        "jobs": jobs,
        "machine": {
            "python": platform.python_version(),
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
        },
        "cases": [asdict(m) for m in rows],
        "growth": growth(rows),
    }
    single = next((m for m in rows if m.case == "paper-grid"), None)
    multi = next((m for m in rows if m.case.startswith("paper-grid/")), None)
    if single and multi:
        doc["speedup"] = {"threads": multi.threads, "x": single.wall_s / multi.wall_s}
        print(
            f"\npaper grid: {single.wall_s:.3f} s on 1 thread, {multi.wall_s:.3f} s on "
            f"{multi.threads} threads: speed-up x{single.wall_s / multi.wall_s:.2f}",
            file=out,
        )
    ref = refmodel_case(single.cpu_s) if single and not quick else None
    if ref is not None:
        doc["refmodel"] = ref
        print(
            f"\nreference model ({ref['folder']}): paper grid {ref['reference_cpu_s']:.2f} CPU-s, "
            f"shelfrelay's {ref['grid_cpu_s']:.3f} CPU-s: x{ref['ratio']:.1f}",
            file=out,
        )
    if doc["growth"]:
        print(
            f"\n{'growth (vs base)':<28}{'robot-steps x':>14}{'wall x':>9}{'per r-step x':>14}"
            f"{'plans x':>9}{'plan time x':>12}",
            file=out,
        )
    for g in doc["growth"]:
        print(
            f"{g['series'] + ', ' + g['doubled'] + ' x2':<28}{g['robot_steps_x']:>14.2f}"
            f"{g['wall_x']:>9.2f}{g['time_per_robot_step_x']:>14.2f}{g['plans_x']:>9.2f}"
            f"{g['mean_plan_time_x']:>12.2f}",
            file=out,
        )
    py = python_strategy_case(quick=quick) if only is None or only in "python-strategy" else None
    if py is not None:
        doc["python_strategy"] = py
        print(
            f"\npython-strategy: {py['runs']} individual runs of the paper grid: built-in "
            f"{py['builtin_s']:.3f} s, Python copy (shelfrelay.examples.strategies.individual) "
            f"{py['python_s']:.3f} s: x{py['ratio']:.2f}",
            file=out,
        )
    rl = rl_case(quick=quick) if only is None or only in "rl" else None
    if rl is not None:
        doc["rl"] = rl
        for r in rl:
            print(
                f"rl: {r['layout']} with {r['robots']} robots"
                + "".join(f", {k}={v}" for k, v in r["params"].items())
                + f", random policy through the AEC API: {r['decisions']} decisions in "
                f"{r['wall_s']:.2f} s wall, {r['cpu_s']:.2f} s CPU ({r['episodes']} episodes): "
                f"{r['decisions_per_s']:,.0f} decisions/s, {r['decisions_per_cpu_s']:,.0f} per CPU-second",
                file=out,
            )
    if old is not None and compare_with is not None:
        doc["compare"] = {"file": compare_with, "cases": compare(old, rows)}
        _print_compare(compare_with, doc["compare"]["cases"], len(rows) - len(doc["compare"]["cases"]), out)
    return doc


def cmd_bench(args: argparse.Namespace) -> int:
    """``shelfrelay bench``."""
    if args.jobs < 1:
        raise ShelfrelayError(f"invalid --jobs {args.jobs}; allowed: 1 or more threads")
    if args.json:
        from shelfrelay.experiments.runner import check_output_file

        check_output_file(args.json)  # before the benchmark, not after it
    doc = run_bench(quick=args.quick, jobs=args.jobs, only=args.only, compare_with=args.compare)
    if args.json:
        try:
            Path(args.json).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
        except OSError as e:
            raise ShelfrelayError(f"cannot write {args.json}: {e.strerror}") from None
        print(f"\nresults written to {args.json}")
    return 0


def register(subparsers: Any) -> None:
    """Adds the ``bench`` subcommand."""
    p = subparsers.add_parser(
        "bench",
        help="measure speed and memory, and how they grow with the warehouse",
        description=__doc__.split("\n\n")[0].replace("``", ""),
    )
    p.add_argument("--quick", action="store_true", help="a short version (a few seconds)")
    p.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    p.add_argument("--only", metavar="TEXT", help="run only the cases whose name contains TEXT (e.g. large-)")
    p.add_argument(
        "--compare",
        metavar="OLD.json",
        help="an earlier run's --json (e.g. of the previous build): print old and new wall and CPU "
        "time and the speed-up per case",
    )
    add_jobs(p, default=min(2, os.cpu_count() or 1),
             help="threads for the parallel paper grid case (default: 2, or 1 on one CPU)")
    p.set_defaults(func=cmd_bench)
