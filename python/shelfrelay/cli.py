"""The ``shelfrelay`` command line: turns arguments into config objects and calls the package.

Subcommands: ``run`` (one simulation), ``layouts`` (the shipped layouts), and the subcommands the
experiments, viewer and benchmark modules register (``reproduce``, ``sweep``, ``readings``,
``view``, ``export-html``, ``bench``). The options several of them share (``--param``, ``--seeds``,
``--jobs``, ``--out``) are declared and parsed in ``shelfrelay._options``. No simulation logic
lives here.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from shelfrelay import _core
from shelfrelay._options import (
    PYTHON_STRATEGY_WARNING,
    add_no_python,
    add_orders,
    add_param,
    order_params,
    params_help,
    parse_params,
    whole_number,
)
from shelfrelay.exceptions import ParameterError, ShelfrelayError
from shelfrelay.simulation import FLOWS, RunResult, resolve_layout, simulate

# Modules that add their own subcommands with a `register(subparsers)` function.
PLUGINS = [
    "shelfrelay.experiments.cli",
    "shelfrelay.experiments.readings",
    "shelfrelay.experiments.crowds",
    "shelfrelay.viewer.cli",
    "shelfrelay.bench",
    "shelfrelay.importmap",
]


#: What TR counts under each ``tr_count`` reading (docs/model.md), for the run summary.
TR_COUNTS = {
    "busy": "busy steps",
    "ops": "operations",
    "move": "MOVEs",
    "move_handling": "MOVEs + 2 per pick or drop",
}


def summary(r: RunResult) -> str:
    """A readable summary of one run."""
    m = r.metrics
    fleet = ", ".join(sorted(set(r.strategies)))
    counted = TR_COUNTS.get(str(r.params.get("tr_count")), "moves")
    lines = [
        f"layout {r.layout}, {r.robots} robot(s) ({fleet}), seed {r.seed}",
        f"outcome: {r.reason}",
        f"T_total   {m['t_total'] if m['t_total'] is not None else '-':>8}  steps until the last cargo was delivered",
        f"T_parked  {m['t_parked'] if m['t_parked'] is not None else '-':>8}  steps until every robot was parked too",
        f"TR        {m['tr']:>8.1f}  mean per robot of {counted}",
        f"TRtotal   {m['tr_total']:>8}  {counted} of all robots",
        f"%EU       {m['eu']:>8.1f}  % of them without cargo",
        f"waits {m['waits']}, replans {m['replans']}, withdrawals {m['withdrawals']}, "
        f"hand-overs {m['handovers']}, delivered {r.delivered}/{r.cargo}",
        "",
        f"{'robot':<6}{'strategy':<13}{'moves':>7}{'busy':>7}{'empty%':>8}{'waits':>7}"
        f"{'picks':>7}{'handover':>9}{'deliver':>8}",
    ]
    if r.orders is not None:
        lines[-2:-2] = order_lines(r.orders)
    for s in r.robot_stats:
        empty = 100.0 * s["busy_empty"] / s["busy_steps"] if s["busy_steps"] else 0.0
        lines.append(
            f"R{s['id'] + 1:<5}{s['strategy']:<13}{s['moves']:>7}{s['busy_steps']:>7}{empty:>8.1f}"
            f"{s['waits']:>7}{s['picks']:>7}{s['handovers']:>9}{s['deliveries']:>8}"
        )
    return "\n".join(lines)


def order_lines(o: dict[str, Any]) -> list[str]:
    """The lifelong metrics of a run with arriving orders, as summary lines."""
    def num(v: object, fmt: str = "") -> str:
        return "-" if v is None else format(v, fmt)

    u = o["utilization"]
    return [
        f"orders {o['model']}: after a warm-up of {o['warmup']} steps of {o['horizon']}",
        f"throughput {num(o['throughput'], '.2f'):>8}  deliveries per 1000 steps "
        f"(offered {num(o['offered'], '.2f')})",
        f"lead time  mean {num(o['lead_mean'], '.0f')}, p50 {num(o['lead_p50'])}, "
        f"p95 {num(o['lead_p95'])}, max {num(o['lead_max'])} steps (arrival to delivery)",
        f"backlog    {o['backlog']} at the end ({o['at_dock']} waiting for a shelf), mean "
        f"{num(o['backlog_mean'], '.1f')}, max {o['backlog_max']}; oldest waiting "
        f"{num(o['oldest_waiting'])} steps"
        + ("; SATURATED: the fleet cannot keep up" if o["saturated"] else ""),
        "robots     " + ", ".join(f"{k} {100 * float(v):.0f}%" for k, v in u.items()),
    ]


def cmd_run(args: argparse.Namespace) -> int:
    """``shelfrelay run``."""
    params = parse_params(args.param)
    params.update(order_params(args))
    if args.max_steps is not None:
        params["max_steps"] = str(args.max_steps)
    # FILE.json: the version-1 JSON trace, built in memory (at most 1,000,000 events); FILE.gz:
    # version 2, gzip-compressed lines of JSON written as the run goes (docs/trace.md).
    json_trace = args.trace is not None and args.trace.lower().endswith(".json")
    if args.trace is not None and not json_trace and not args.trace.lower().endswith(".gz"):
        raise ParameterError(
            f"invalid --trace {args.trace}: the name says the form: FILE.trace.gz (compressed, the "
            "whole run, any length) or FILE.json (one JSON object, at most 1,000,000 events)"
        )
    if args.trace is not None:
        from shelfrelay.experiments.runner import check_output_file

        check_output_file(args.trace, f"the trace to {args.trace}")  # before the run, not after it
    r = simulate(
        layout=args.layout,
        flow=args.flow,
        strategy=args.strategy,
        robots=args.robots,
        seed=args.seed,
        trace=json_trace or (args.trace if args.trace is not None else False),
        **params,
    )
    if json_trace:
        try:
            Path(args.trace).write_text(r.trace_json or "", encoding="utf-8")
        except OSError as e:
            raise ShelfrelayError(f"cannot write the trace to {args.trace}: {e.strerror}") from None
    if args.json:
        echo(json.dumps(r.to_dict(), indent=2))
    else:
        echo(summary(r))
        if args.trace is not None:
            echo(f"\ntrace written to {args.trace} (view it with: shelfrelay view {args.trace})")
            cut = (r.trace or {}).get("truncated_at") if json_trace else None
            if cut is not None:
                stem = args.trace[: -len(".json")]
                echo(f"the trace stops at step {cut} of {r.steps}: a .json trace holds at most 1,000,000 "
                     f"events; for the whole run write a compressed one: --trace {stem}.trace.gz (docs/trace.md)")
    return 0 if r.finished else 3


def flows_of(name: str) -> list[str]:
    """The flows a shipped layout can be run with (``--flow``): both for a family layout."""
    out = []
    for flow in FLOWS:
        try:
            _core.Layout.named(name, flow=flow)
        except ShelfrelayError:
            continue
        out.append(flow)
    return out


def layout_info(lay: _core.Layout, flows: list[str] | None = None) -> dict[str, object]:
    """What ``layouts --json`` says of a layout (with ``flows``, the flows ``--flow`` takes)."""
    info: dict[str, object] = {
        "name": lay.name, "description": lay.description, "width": lay.width, "height": lay.height,
        "cargo": lay.cargo, "destinations": len(lay.destinations), "parking": len(lay.parking),
        "flow": "one-way" if lay.one_way else "two-way",
    }
    if flows is not None:
        info["flows"] = flows
    return info


def cmd_layouts(args: argparse.Namespace) -> int:
    """``shelfrelay layouts``: the shipped layouts with the flows each takes, or one layout drawn
    (``--show``, with ``--flow``); ``--json`` for a program."""
    if args.show:
        lay = resolve_layout(args.show, args.flow)
        if args.json:
            echo(json.dumps({**layout_info(lay), "map": lay.to_map().splitlines()}, indent=2))
            return 0
        echo(f"# {lay.name}: {lay.description}".rstrip(": "))
        echo(lay.to_map().rstrip("\n"))
        return 0
    if args.flow is not None:
        raise ParameterError("--flow goes with --show LAYOUT (the listing shows the flows each layout takes)")
    shipped = [(_core.Layout.named(name), flows_of(name)) for name in _core.layout_names()]
    if args.json:
        echo(json.dumps([layout_info(lay, flows) for lay, flows in shipped], indent=2))
        return 0
    for lay, flows in shipped:
        echo(
            f"{lay.name:<12} {lay.width:>4} x {lay.height:<4} {lay.cargo:>5} cargo "
            f"{len(lay.destinations):>3} destinations {len(lay.parking):>3} parking  "
            f"--flow {'|'.join(flows) or '-'}  {lay.description}"
        )
    return 0


def add_flow(p: argparse.ArgumentParser) -> None:
    """The ``--flow`` option (of ``run`` and ``layouts --show``)."""
    p.add_argument(
        "--flow", choices=FLOWS, default=None,
        help="one-way | two-way: the flow of a family layout (every shipped preset, or a TOML file "
             "of tables/places/destinations) over what its file says; default: as the file says. "
             "A drawn map is refused: draw one-way tracks with ^ v < > (docs/layouts.md)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    p = argparse.ArgumentParser(
        prog="shelfrelay",
        description="Simulate non-communicating warehouse robots (individual, cooperative, adaptive and relay strategies).",
    )
    p.add_argument("--version", action="version", version=f"shelfrelay {_core.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    run = sub.add_parser(
        "run",
        help="run one simulation and print its metrics",
        description="Run one simulation and print its metrics. Exit status 3 if it did not finish. "
        + PYTHON_STRATEGY_WARNING,
        epilog=params_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("--layout", default="paper-1", help="shipped layout name or map/TOML file (default paper-1)")
    add_flow(run)
    run.add_argument(
        "--strategy",
        default="cooperative",
        help="individual | cooperative | adaptive | relay, or a strategy written in Python as FILE.py:NAME or "
        "MODULE:NAME (this runs that file's or module's code); or one per robot separated by "
        "commas (default cooperative)",
    )
    add_no_python(run)
    run.add_argument("--robots", type=whole_number, default=4, help="number of robots (default 4)")
    run.add_argument("--seed", type=whole_number, default=1, help="seed of the run (default 1)")
    run.add_argument("--max-steps", type=whole_number, default=None, help="step budget (default 1000000)")
    add_param(run)
    add_orders(run)
    run.add_argument("--json", action="store_true", help="print the full result as JSON")
    run.add_argument(
        "--trace", metavar="FILE",
        help="write the event trace for the viewer: FILE.trace.gz (any name ending in .gz) is "
             "written as the run goes, gzip-compressed, whole however long the run; FILE.json is "
             "one JSON object of at most 1,000,000 events (docs/trace.md)",
    )
    run.set_defaults(func=cmd_run)

    lay = sub.add_parser("layouts", help="list the shipped layouts, or draw one", description="List the shipped layouts; --show NAME|FILE prints a layout's map.")
    lay.add_argument("--show", metavar="LAYOUT", help="print this layout as a text map")
    add_flow(lay)
    lay.add_argument("--json", action="store_true",
                     help="print JSON: a list of the shipped layouts (name, description, size, cargo, "
                          "destinations, parking places, flow, flows it takes), or with --show the layout with its map rows")
    lay.set_defaults(func=cmd_layouts)

    for mod in PLUGINS:
        try:
            m = importlib.import_module(mod)
        except ModuleNotFoundError as e:
            if e.name and (mod == e.name or mod.startswith(e.name + ".")):
                continue
            raise
        m.register(sub)
    return p


def _drop_stdout() -> None:
    """Points standard output at /dev/null, so that the interpreter's flush at exit does not fail
    again on what could not be written."""
    try:
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
        os.close(fd)
    except (OSError, ValueError):  # no real stdout (an embedding, a test's capture)
        pass


class _StdoutError(ShelfrelayError):
    """Standard output cannot be written (a full disk, an I/O error)."""


def echo(text: str = "") -> None:
    """Prints a line of the command's output; a failed write becomes a one-line error (a closed
    pipe is left to :func:`main`, which stops quietly)."""
    try:
        print(text)
    except BrokenPipeError:
        raise
    except OSError as e:
        raise _StdoutError(f"cannot write to standard output: {e.strerror or e}") from None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``shelfrelay`` command.

    Exit status: the command's (0 on success), 2 for bad input or an error (one line
    ``shelfrelay: error: ...`` on stderr), 130 on Ctrl-C, 141 when the reader of the output went
    away (``shelfrelay run --json | head``; quiet, as Unix tools stopped by SIGPIPE).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "no_python_strategies", False):
        from shelfrelay.plugins import allow_python_strategies

        before = allow_python_strategies(False)
        try:
            return _run(args)
        finally:
            allow_python_strategies(before)
    return _run(args)


def _run(args: argparse.Namespace) -> int:
    """Runs the parsed command; turns its errors into the exit statuses of :func:`main`."""
    try:
        code = int(args.func(args) or 0)
        try:
            sys.stdout.flush()  # a full disk or a closed pipe shows here, not at exit
        except BrokenPipeError:
            raise
        except OSError as e:
            raise _StdoutError(f"cannot write to standard output: {e.strerror or e}") from None
        return code
    except BrokenPipeError:
        _drop_stdout()
        return 141
    except ShelfrelayError as e:
        print(f"shelfrelay: error: {e}", file=sys.stderr)
        if isinstance(e, _StdoutError):
            _drop_stdout()
        return 2
    except KeyboardInterrupt:
        _core.interrupt_all()  # runs still going on in other threads stop too
        print("shelfrelay: interrupted", file=sys.stderr)
        return 130
    except OSError as e:  # a write the command did not expect to fail (e.g. to a full disk)
        where = f": {e.filename}" if e.filename is not None else ""
        print(f"shelfrelay: error: {e.strerror or e}{where}", file=sys.stderr)
        _drop_stdout()
        return 2


if __name__ == "__main__":
    sys.exit(main())
