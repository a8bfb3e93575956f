"""The viewer server's API, apart from HTTP: the limits of what a request may ask
(:data:`MAX_BODY`, :data:`MAX_STEPS`, ...), reading and checking a ``POST /api/simulate`` body
(:func:`parse_request`, uploaded orders), the few simulation threads every run goes through
(:func:`simulate_request`), and what ``GET /api/layouts`` answers (:func:`layouts_info`,
:func:`params_info`). :mod:`shelfrelay.viewer.server` serves them (and re-exports these names).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import tempfile
import threading
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from typing import Any

import shelfrelay
from shelfrelay import _core
from shelfrelay.exceptions import InternalError, ShelfrelayError

#: Largest request body accepted (bytes).
MAX_BODY = 1_000_000
#: Largest uploaded order file (``orders_text``, characters); the body's limit bounds it too.
MAX_ORDERS_TEXT = MAX_BODY
#: Most robots a simulation request may ask for.
MAX_ROBOTS = 200
#: Largest layout (width x height cells) a simulation request may use.
MAX_CELLS = 250_000
#: Step budget (`max_steps`) of every simulation the server runs.
MAX_STEPS = 200_000
#: Robot-steps budget of one simulation (robots x steps): bounds the size of a trace, so the
#: step budget of a request is ``min(MAX_STEPS, MAX_ROBOT_STEPS // robots)``.
MAX_ROBOT_STEPS = 2_000_000
#: Step budget of a streamed simulation (``"stream": true``): the core's default ``max_steps``.
MAX_STREAM_STEPS = 1_000_000
#: Seconds between flushes of a streamed simulation's trace (what the page sees of its progress).
STREAM_FLUSH = 0.25
#: Simulations running at once; further requests wait for a slot.
MAX_CONCURRENT = 2
#: Requests that may wait for a slot; beyond that the server answers 503 at once.
MAX_WAITING = 32
#: Seconds a request waits for a slot before a 503.
SLOT_WAIT = 60.0
#: Seconds a client has to send a whole request (headers and body, counted from the end of the
#: previous answer or from connecting) and to take a whole answer; then the connection is closed.
IO_TIMEOUT = 20.0
#: Connections open at once (each holds a thread). A new one beyond closes the connection that
#: waits longest for its client, or is answered 503 if every one is running a simulation.
MAX_CONNECTIONS = 64
#: Bytes of finished answers their clients have not taken yet; while over, simulations get a 503.
MAX_PENDING = 256_000_000
_SEED_MAX = 2**64 - 1
# Seconds between two looks at whether the client of a running simulation has gone.
_GONE_EVERY = 0.25


def _clip(text: str, n: int = 80) -> str:
    """``text`` quoted for a message: control characters escaped, at most ``n`` characters."""
    return json.dumps(text[:n] + ("..." if len(text) > n else ""))


class RequestError(Exception):
    """A request the server refuses: its HTTP status and the message for ``{"error": ...}``."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


def _int_field(body: dict[str, Any], key: str, default: int | None, lo: int, hi: int) -> int:
    """A whole-number field of a request body, checked against ``lo..hi``."""
    v = body.get(key, default)
    if v is None:
        raise RequestError(400, f"missing {key!r}")
    if isinstance(v, bool) or not isinstance(v, int):
        raise RequestError(400, f"{key} must be a whole number, got {json.dumps(v)}")
    if not lo <= v <= hi:
        raise RequestError(400, f"{key} must be from {lo} to {hi}, got {v}")
    return v


# The threads every simulation runs on. Always the same ones: the memory a run frees stays in
# its thread's malloc arena, so the next run there reuses it (with a thread per request, each
# request's thread kept its own ~1 GB of freed memory and the server grew past 6 GB).
_pool = ThreadPoolExecutor(max_workers=MAX_CONCURRENT, thread_name_prefix="shelfrelay-sim")
_waiting_lock = threading.Lock()
_waiting = 0


def _run_in_slot(fn: Any, admit: Any = None) -> Any:
    """Runs ``fn`` on one of the :data:`MAX_CONCURRENT` simulation threads: memory stays bounded
    however many requests arrive; a request that cannot get a thread in time gets a 503.
    ``admit`` (if given) runs when the thread is there and may refuse the run by raising."""
    return _start_in_slot(fn, admit).result()


def _start_in_slot(fn: Any, admit: Any = None) -> Any:
    """As :func:`_run_in_slot`, returning the running job's future once it has a thread."""
    global _waiting
    with _waiting_lock:
        if _waiting >= MAX_WAITING:
            raise RequestError(503, f"the server is busy ({MAX_WAITING} simulations waiting); try again")
        _waiting += 1
    started = threading.Event()

    def job() -> Any:
        started.set()
        if admit is not None:
            admit()
        return fn()

    try:
        future = _pool.submit(job)
        if not started.wait(SLOT_WAIT) and future.cancel():
            raise RequestError(503, f"the server is busy: no simulation slot in {SLOT_WAIT:.0f} s; try again")
    finally:
        with _waiting_lock:
            _waiting -= 1
    return future


def simulate_request(body: Any, admit: Any = None, gone: Any = None) -> bytes:
    """Runs the simulation a ``POST /api/simulate`` body asks for and returns its trace JSON
    (UTF-8, version 1). ``admit`` runs when a simulation slot is free and may refuse the run by
    raising; ``gone`` (if given) is asked a few times a second whether the client has gone, and
    then the run is cancelled (its slot is free again at once).

    Raises:
        RequestError: the body is not a valid request (400) or the simulation would be too big.
        ShelfrelayError: the core refused the input (unknown layout or strategy, bad map, ...).
    """
    run = parse_request(body)
    cancel = _core.Cancel()

    def simulate() -> bytes:
        with with_orders(run) as kw:
            result = shelfrelay.simulate(trace=True, cancel=cancel, **kw)
        if result.trace_json is None:
            raise InternalError("the simulation returned no trace although one was asked for")
        return result.trace_json.encode("utf-8")

    future = _start_in_slot(simulate, admit)
    try:
        while True:
            try:
                return future.result(timeout=_GONE_EVERY)
            except FutureTimeout:
                if gone is not None and gone():
                    cancel.cancel()
                    raise ConnectionResetError("the client went away during its simulation") from None
    finally:
        if not future.done():
            cancel.cancel()


def parse_request(body: Any, stream: bool | None = None) -> dict[str, Any]:
    """The keyword arguments of :func:`shelfrelay.simulate` a ``POST /api/simulate`` body asks
    for (``layout``, ``strategy``, ``robots``, ``seed`` and the parameters, ``max_steps`` within
    the server's budget: :data:`MAX_STREAM_STEPS` for a streamed run, else
    ``min(MAX_STEPS, MAX_ROBOT_STEPS // robots)``). ``stream`` overrides the body's field.

    Raises:
        RequestError: the body is not a valid request (400) or the simulation would be too big.
        ShelfrelayError: the core refused the layout (unknown name, bad map, ...).
    """
    if not isinstance(body, dict):
        raise RequestError(400, "the request body must be a JSON object")
    known = {"layout", "map", "fmt", "name", "strategy", "robots", "seed", "params", "stream",
             "orders_text", "orders_name"}
    unknown = sorted(set(body) - known)
    if unknown:
        raise RequestError(
            400, f"unknown field(s) {', '.join(unknown)}; allowed: {', '.join(sorted(known))}"
        )
    strategy = body.get("strategy", "cooperative")
    if not isinstance(strategy, str) and not (
        isinstance(strategy, list) and all(isinstance(t, str) for t in strategy)
    ):
        raise RequestError(
            400, f"strategy must be a strategy tag or a list of tags (one per robot), got {_clip(json.dumps(strategy))}"
        )
    _check_tags(strategy)
    robots = _int_field(body, "robots", None, 1, MAX_ROBOTS)
    seed = _int_field(body, "seed", 1, 0, _SEED_MAX)
    if stream is None:
        stream = body.get("stream", False)
        if not isinstance(stream, bool):
            raise RequestError(400, f"stream must be true or false, got {_clip(json.dumps(stream))}")
    max_steps = MAX_STREAM_STEPS if stream else min(MAX_STEPS, MAX_ROBOT_STEPS // robots)
    params = body.get("params", {})
    if not isinstance(params, dict):
        raise RequestError(400, f"params must be an object of parameter names and values, got {_clip(json.dumps(params))}")
    names = [n for n, _, _ in shelfrelay.params()]
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise RequestError(
            400, f"unknown parameter(s) {_clip(', '.join(unknown))}; valid parameters: {', '.join(names)}"
        )
    if "max_steps" in params:
        # The server's step budget bounds every run (and so the trace's size).
        max_steps = _int_field(params, "max_steps", None, 1, max_steps)
    params = {**params, "max_steps": max_steps}
    orders = params.get("orders", "batch")
    if orders not in ORDER_MODELS:
        raise RequestError(
            400,
            f"orders must be one of {', '.join(ORDER_MODELS)}, got "
            f"{_clip(orders) if isinstance(orders, str) else _clip(json.dumps(orders))}; "
            "the viewer reads no file the request names: upload an order file's text as orders_text",
        )
    if "orders_text" in body:
        text = body["orders_text"]
        if not isinstance(text, str) or not text.strip():
            raise RequestError(400, "orders_text must be the non-empty text of an order file (CSV: step,shelf,destination)")
        if "orders" in body.get("params", {}):
            raise RequestError(400, "give either params.orders or orders_text, not both")
        oname = body.get("orders_name", "uploaded.csv")
        if not isinstance(oname, str) or not oname.strip():
            oname = "uploaded.csv"
        params["orders"] = UploadedOrders(text, oname[:100])
    elif "orders_name" in body:
        raise RequestError(400, "orders_name names an uploaded order file: give its text as orders_text too")
    if "map" in body:
        text = body["map"]
        fmt = body.get("fmt", "map")
        name = body.get("name", "uploaded")
        if not isinstance(text, str) or not text.strip():
            raise RequestError(400, "map must be the non-empty text of a map or TOML layout")
        if fmt not in ("map", "toml"):
            raise RequestError(400, f"fmt must be \"map\" or \"toml\", got {json.dumps(fmt)}")
        if not isinstance(name, str) or not name:
            name = "uploaded"
        layout = shelfrelay.Layout.from_text(text, fmt=fmt, name=name[:100])
    else:
        name = body.get("layout")
        if not isinstance(name, str):
            raise RequestError(
                400,
                "give 'layout' (one of " + ", ".join(_core.layout_names()) + ") or 'map' "
                "(the text of a map or TOML file)",
            )
        # Only shipped names here: a path would read files of the server's machine.
        layout = shelfrelay.Layout.named(name)
    cells = layout.width * layout.height
    if cells > MAX_CELLS:
        raise RequestError(
            400,
            f"layout {layout.name!r} is too big for the viewer: {layout.width} x {layout.height} "
            f"= {cells} cells, the limit is {MAX_CELLS}",
        )
    return {"layout": layout, "strategy": strategy, "robots": robots, "seed": seed, **params}


#: The order models a request may name (``params.orders``); an order file comes as text.
ORDER_MODELS = ("batch", "poisson")


def _check_tags(strategy: str | list[str]) -> None:
    """Refuses any strategy but the built-in tags: a Python strategy named by file or module
    (``FILE.py:NAME``, ``MODULE:NAME``) would run code on the server's machine."""
    tags = [t.strip() for t in strategy.split(",")] if isinstance(strategy, str) else strategy
    allowed = _core.strategy_names()
    for t in tags:
        if t not in allowed:
            raise RequestError(
                400,
                f"unknown strategy {_clip(t)}; the viewer runs only the built-in strategies: "
                f"{', '.join(allowed)} (one for all robots, or one per robot separated by commas); "
                "Python strategies run from the command line, not from a request",
            )


class UploadedOrders:
    """An order file uploaded as text: :func:`with_orders` writes it to a private temporary file
    for the core, and names it in messages as the user named it."""

    def __init__(self, text: str, name: str) -> None:
        self.text = text
        self.name = name


@contextlib.contextmanager
def with_orders(run: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """The keyword arguments ``run`` with an uploaded order file (if any) written to a temporary
    file the server made (removed afterwards): the one path the core is given is the server's
    own. Errors that name that file name the upload instead."""
    up = run.get("orders")
    if not isinstance(up, UploadedOrders):
        yield run
        return
    fd, tmp = tempfile.mkstemp(prefix="shelfrelay-orders-", suffix=".csv")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(up.text)
        try:
            yield {**run, "orders": tmp}
        except ShelfrelayError as e:
            if tmp not in str(e):
                raise
            raise type(e)(str(e).replace(tmp, up.name)) from None
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


def layouts_info() -> list[dict[str, Any]]:
    """The shipped layouts for the page's form: name, size, cargo, destinations, parking places,
    description and the text map (one string per row, as a trace's ``layout.map``)."""
    out = []
    for name in _core.layout_names():
        lay = _core.Layout.named(name)
        out.append(
            {
                "name": name,
                "width": lay.width,
                "height": lay.height,
                "cargo": lay.cargo,
                "destinations": len(lay.destinations),
                "parking": len(lay.parking),
                "description": lay.description,
                "map": lay.to_map().splitlines(),
            }
        )
    return out


_PAPER_VALUE = re.compile(r"\(paper: ([^)]*)\)")
_CHOICES = re.compile(r"([a-z_]+(?: \| [a-z_]+)+):")


def params_info() -> list[dict[str, Any]]:
    """Every model parameter for the page's form (:func:`shelfrelay.params`): name, default, what
    it is for, the paper's value where the paper gives one (``None`` otherwise) and, for a word
    parameter, the words it takes (``None`` for a number)."""
    out = []
    for name, default, text in shelfrelay.params():
        paper = _PAPER_VALUE.search(text)
        choices = _CHOICES.match(text)
        if name == "orders":  # a request names no file: the page offers the models
            choices = None
            text = f"{' | '.join(ORDER_MODELS)}: {text.split(':', 1)[1].strip()}"
        out.append(
            {
                "name": name,
                "default": default,
                "help": text,
                "paper": paper.group(1) if paper else None,
                "choices": list(ORDER_MODELS) if name == "orders" else (
                    choices.group(1).split(" | ") if choices else None
                ),
            }
        )
    return out
