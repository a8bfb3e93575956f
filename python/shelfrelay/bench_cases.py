"""The cases of ``shelfrelay bench`` (see :mod:`shelfrelay.bench` for what each measures): the
runs of each case as (layout, jobs) groups, the reference model's paper grid, and the sections
that time through Python (the Python copy of a strategy, the RL API)."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shelfrelay import _core
from shelfrelay.exceptions import ShelfrelayError

__all__ = ["Case", "Job", "cases", "scale_cases", "refmodel_case", "python_strategy_case", "rl_case"]

Job = tuple[list[str], int, list[tuple[str, str]]]


@dataclass
class Case:
    """One benchmark case: runs, grouped by layout (one ``simulate_many`` call per layout)."""

    name: str
    group: str
    work: list[tuple[Any, list[Job]]]
    #: For the growth table: the series (strategy) and what this case doubles.
    series: str = ""
    doubles: str = ""
    threads: int = 1


def fleet(strategy: str, n: int) -> list[str]:
    """``n`` robots of one strategy, or ``mixed``: cooperative and individual in turn."""
    if strategy == "mixed":
        return ["cooperative" if i % 2 == 0 else "individual" for i in range(n)]
    return [strategy] * n


def family(name: str, tables: int, places: int, robots: int, every: int) -> Any:
    """A family warehouse (cross-corridor every 10 places) with every ``every``-th shelf stocked."""
    toml = (
        f"tables = {tables}\nplaces = {places}\ncorridor_every = 10\n"
        f"destinations = {min(places, 20)}\nparking = {max(2 * tables + 1, robots)}\n"
    )
    full = _core.Layout.from_text(toml, fmt="toml", name=name)
    out, k = [], 0
    for ch in full.to_map():
        if ch == "S":
            out.append("S" if k % every == 0 else "s")
            k += 1
        else:
            out.append(ch)
    return _core.Layout.from_text("".join(out), fmt="map", name=name)


def cases(quick: bool = False, jobs: int = 1) -> list[Case]:
    """The benchmark cases (see the module's doc)."""
    seeds = range(1, 3) if quick else range(1, 11)
    out: list[Case] = []
    grid: list[tuple[Any, list[Job]]] = []
    for name in ("paper-1", "paper-2"):
        js: list[Job] = [
            (fleet(s, n), seed, [])
            for s in ("individual", "cooperative")
            for n in range(1, 6)
            for seed in seeds
        ]
        grid.append((_core.Layout.named(name), js))
    out.append(Case("paper-grid", "paper", grid))
    if jobs > 1:
        out.append(Case(f"paper-grid/{jobs}-threads", "paper", grid, threads=jobs))
    p1 = _core.Layout.named("paper-1")
    for s in ("individual", "cooperative"):
        out.append(Case(f"paper-1/{s}/4", "paper", [(p1, [(fleet(s, 4), 1, [])])]))
    t, p, r = (10, 10, 5) if quick else (20, 20, 10)
    for s in ("individual", "cooperative"):
        for doubles, tables, robots, every in (
            ("base", t, r, 2),
            ("cells", 2 * t, r, 4),
            ("robots", t, 2 * r, 2),
            ("cargo", t, r, 1),
        ):
            name = f"grow/{s}/{doubles}"
            lay = family(name, tables, p, robots, every)
            out.append(
                Case(name, "growth", [(lay, [(fleet(s, robots), 1, [])])], series=s, doubles=doubles)
            )
    large = [("large-20x20", 20)] if quick else [
        ("large-20x20", 20),
        ("large-50x50", 50),
        ("large-100x50", 50),
        ("large-100x50", 100),
    ]
    for name, robots in large:
        lay = _core.Layout.named(name)
        strategies = ["individual", "cooperative"] + (["mixed"] if robots == 100 or quick else [])
        for s in strategies:
            # The defaults (zone control, docs/model.md) let crowds flow: no override.
            out.append(Case(f"{name}/{s}/{robots}", "large", [(lay, [(fleet(s, robots), 1, [])])]))
    if not quick:
        out.extend(scale_cases())
    # A lifelong run: Poisson orders, 20 per 1000 steps, on large-20x20 with 20
    # cooperative robots (a rate they keep up with), over 1,000,000 steps (100,000 quick).
    horizon = 100_000 if quick else 1_000_000
    lifelong = [("orders", "poisson"), ("order_rate", "20"), ("horizon", str(horizon))]
    out.append(Case(f"large-20x20/lifelong/cooperative/20/{horizon}", "lifelong",
                    [(_core.Layout.named("large-20x20"), [(fleet("cooperative", 20), 1, lifelong)])]))
    return out


#: The scale cases' warehouse: a one-way family of 500 tables x 20 places, 200
#: destinations along the bottom, the whole bottom corridor parking places.
DOCKS_TOML = (
    'tables = 500\nplaces = 20\ncorridor_every = 10\ndestinations = 200\nparking = 1001\n'
    'flow = "one-way"\ndestination_side = "bottom"\n'
)


def scale_cases() -> list[Case]:
    """The scale cases, with the defaults: 200 individual robots on large-100x50 (two-way, and
    one-way: issue 25's case), and 1,000 robots of each strategy on the docks family, its first
    3,000 steps and its whole run."""
    out = [Case("large-100x50/individual/200/defaults", "scale",
                [(_core.Layout.named("large-100x50"), [(fleet("individual", 200), 1, [])])]),
           Case("large-100x50/one-way/individual/200", "scale",
                [(_core.Layout.named("large-100x50", flow="one-way"),
                  [(fleet("individual", 200), 1, [])])])]
    docks = _core.Layout.from_text(DOCKS_TOML, fmt="toml", name="docks-500x20")
    for s in ("individual", "cooperative"):
        out.append(Case(f"docks-500x20/{s}/1000/3000-steps", "scale",
                        [(docks, [(fleet(s, 1000), 1, [("max_steps", "3000")])])]))
    for s in ("individual", "cooperative"):
        out.append(Case(f"docks-500x20/{s}/1000", "scale", [(docks, [(fleet(s, 1000), 1, [])])]))
    return out


def refmodel_dir() -> Path | None:
    """The pure-Python reference model's folder (``$SHELFRELAY_REFMODEL``, else ``shared/refmodel``
    beside the checkout or beside its parent folder), or ``None``."""
    env = os.environ.get("SHELFRELAY_REFMODEL")
    root = Path(__file__).resolve().parents[2]
    for d in ([Path(env)] if env else []) + [root.parent / "shared" / "refmodel", root.parent.parent / "shared" / "refmodel"]:
        if (d / "refsim.py").is_file():
            return d
    return None


def refmodel_case(grid_cpu_s: float) -> dict[str, Any] | None:
    """Times the reference model's paper grid (200 runs, as its README does, CPU time of this
    process) and its ratio to ``grid_cpu_s``, the ``paper-grid`` case's CPU time; ``None`` when
    the folder is not there."""
    d = refmodel_dir()
    if d is None or grid_cpu_s <= 0:
        return None
    sys.path.insert(0, str(d))
    try:
        import refsim  # type: ignore[import-not-found]

        t = time.process_time()
        for cfg in (1, 2):
            for st in ("ind", "coop"):
                for rn in range(1, 6):
                    for rep in range(10):
                        refsim.simulate(cfg, st, rn, rep)
        ref = time.process_time() - t
    finally:
        sys.path.remove(str(d))
    return {"folder": str(d), "reference_cpu_s": ref, "grid_cpu_s": grid_cpu_s, "ratio": ref / grid_cpu_s}


#: The Python copy of Algorithm 1 the ``python-strategy`` case runs (shipped in the package).
PY_INDIVIDUAL = Path(__file__).resolve().parent / "examples" / "strategies" / "individual.py"


def python_strategy_case(quick: bool = False) -> dict[str, Any] | None:
    """Times the paper grid's individual runs with the built-in strategy and with its Python copy
    (best of 3 rounds each, ``quick``: 1 seed, 1 round); ``None`` when the example file is not
    there (an installed package)."""
    if not PY_INDIVIDUAL.is_file():
        return None
    import runpy

    from shelfrelay.world import World

    individual = runpy.run_path(str(PY_INDIVIDUAL))["Individual"]
    seeds = range(1, 2 if quick else 11)
    runs = [(lay, n, s) for lay in ("paper-1", "paper-2") for n in range(1, 6) for s in seeds]
    layouts = {name: _core.Layout.named(name) for name in ("paper-1", "paper-2")}

    def grid(strategy: Any) -> float:
        t0 = time.perf_counter()
        for lay, n, s in runs:
            World(layouts[lay], strategy, n, s, series_every=0).run()
        return time.perf_counter() - t0

    rounds = 1 if quick else 3
    builtin = min(grid("individual") for _ in range(rounds))
    python = min(grid(individual) for _ in range(rounds))
    return {"runs": len(runs), "builtin_s": builtin, "python_s": python, "ratio": python / builtin}


def rl_case(quick: bool = False) -> list[dict[str, Any]] | None:
    """Decisions per second through the AEC API with a random policy (seeded; it parks only when
    nothing else is allowed, since a parked robot is not asked again and a fleet that parked itself
    out would measure the world's idle steps, not decisions), whole episodes
    (``quick``: up to 2,000 decisions each), by wall time and by the CPU time of this process (the
    world runs on the calling thread); ``None`` without the ``rl`` extra. Both layouts run with the
    defaults."""
    try:
        import numpy as np

        from shelfrelay.rl import aec_env
    except (ImportError, ShelfrelayError):
        return None
    rows = []
    for layout, robots, params in (("paper-1", 4, {}), ("large-20x20", 20, {})):
        env = aec_env(layout, robots, **params)
        rng = np.random.default_rng(0)
        limit = 2_000 if quick else 200_000
        decisions, episodes = 0, 0
        t0, c0 = time.perf_counter(), time.process_time()
        while decisions < limit and (episodes == 0 or time.perf_counter() - t0 < (0.5 if quick else 3.0)):
            env.reset(seed=episodes + 1)
            episodes += 1
            for _agent in env.agent_iter():
                obs, _r, term, trunc, _info = env.last()
                if term or trunc:
                    env.step(None)
                    continue
                mask = obs["action_mask"]
                work = np.flatnonzero(mask[:-1])
                env.step(int(rng.choice(work)) if len(work) else len(mask) - 1)
                decisions += 1
                if decisions >= limit:
                    break
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        env.close()
        rows.append({"layout": layout, "robots": robots, "params": params, "episodes": episodes,
                     "decisions": decisions, "wall_s": wall, "cpu_s": cpu,
                     "decisions_per_s": decisions / wall, "decisions_per_cpu_s": decisions / max(cpu, 1e-9)})
    return rows
