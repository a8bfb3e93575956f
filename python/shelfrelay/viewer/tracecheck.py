"""Reading and checking a version-1 trace (one JSON object; ``docs/trace.md``): :func:`parse_json`
(strict JSON, numbers read as JavaScript reads them), :func:`check_trace` (the page's
``checkTrace`` in ``static/trace.js``, rule for rule) and :func:`parse_trace`; the limits they
apply. A streamed trace's header and events are checked with the same rules
(:mod:`shelfrelay.viewer`'s stream readers). Uses only the native core and the exceptions.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

from shelfrelay import _core
from shelfrelay.exceptions import ShelfrelayError

#: The trace format and version the viewer reads (``docs/trace.md``).
TRACE_FORMAT = "shelfrelay-trace"
TRACE_VERSION = 1
#: The version of the streamed trace (gzip-compressed lines of JSON; ``docs/trace.md``).
STREAM_VERSION = _core.trace_stream_format()[0]
#: Deepest nesting of lists and objects in a trace (a real one has 4 levels).
MAX_DEPTH = 32
#: Largest step (``t``, ``d``, ``result.steps``) a trace may name: sums stay exact in a double.
MAX_STEP = 10**15
#: Largest layout of a trace, in cells (the simulator's own limit).
MAX_CELLS = 4_000_000
#: The strategies a robot of a trace may have: the simulator's (trace.js lists the same).
STRATEGIES = tuple(_core.strategy_names())
_MAX_LABEL = 4096

_LONG_DIGITS = re.compile(r"[0-9]{4001}")
_MAP_ROW = re.compile(r"[-|+<>^vSsDP. ]*")
_TASK = re.compile(r"[A-Z][A-Z0-9_]{0,39}")
_PORTS = ("N", "E", "S", "W")
_SEED_MAX = float(2**64 - 1)
# The fields every event kind needs (besides e, t, r), as in trace.js.
_EVENT_FIELDS = {
    "move": ("x", "y", "d"),
    "straight": ("d",),
    "turn": ("d",),
    "pick": ("c", "x", "y", "d"),
    "drop": ("c", "x", "y", "d", "into"),
    "wait": ("x", "y", "d"),
    "task": ("task",),
    # A run with arriving orders: cargo c appears on shelf (x, y) for destination "to"; no robot.
    "arrive": ("c", "x", "y", "to"),
}


def _parse_int(text: str) -> int | float:
    """A JSON integer; one too long for ``int()`` (over 4,300 digits) becomes the double
    JavaScript would read (``inf``), so such a file is judged as the page judges it."""
    return int(text) if len(text) <= 4000 else float(text)


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON value")


def parse_json(text: str, source: str) -> Any:
    """Parses ``text`` as strict JSON (what the browser's ``JSON.parse`` accepts: no ``NaN`` or
    ``Infinity``) nested at most :data:`MAX_DEPTH` levels.

    Raises:
        ShelfrelayError: naming ``source`` and what was wrong (with line and column).
    """
    too_deep = False
    try:
        # Only a text with a run of over 4,000 digits needs the (slower) hook.
        hook = _parse_int if _LONG_DIGITS.search(text) else None
        data = json.loads(text, parse_int=hook, parse_constant=_no_constant)
    except RecursionError:
        too_deep = True
    except json.JSONDecodeError as e:
        raise ShelfrelayError(
            f"{source} is not valid JSON (truncated?): {e.msg} at line {e.lineno} column {e.colno}"
        ) from None
    except ValueError as e:
        raise ShelfrelayError(f"{source} is not valid JSON: {e}") from None
    if too_deep or _too_deep(data):
        raise ShelfrelayError(
            f"{source} is nested too deeply: more than {MAX_DEPTH} levels of lists and objects"
        )
    return data


def _too_deep(data: Any) -> bool:
    """Whether lists/objects nest more than :data:`MAX_DEPTH` levels (the top one is level 1)."""
    level = [data] if isinstance(data, (dict, list)) else []
    for _ in range(MAX_DEPTH):
        inner: list[Any] = []
        for v in level:
            inner += [c for c in (v.values() if isinstance(v, dict) else v) if isinstance(c, (dict, list))]
        if not inner:
            return False
        level = inner
    return True


def _num(v: Any) -> float | None:
    """``v`` as the double JavaScript holds for it, or None if it is not a number."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        return float(v)
    except OverflowError:
        return math.inf


def _whole(v: Any, lo: float, hi: float) -> bool:
    """Whether ``v`` is a whole number from ``lo`` to ``hi`` (JavaScript's ``Number.isInteger``)."""
    f = _num(v)
    return f is not None and math.isfinite(f) and f.is_integer() and lo <= f <= hi


def _show(v: Any) -> str:
    """A short JSON rendering of a value for a message."""
    try:
        text = json.dumps(v)
    except (TypeError, ValueError):
        text = repr(v)
    return text if len(text) <= 120 else text[:120] + "..."


def check_trace(data: Any, source: str = "the trace", stream: bool = False) -> dict[str, Any]:
    """Checks that ``data`` (a parsed trace) is a ``shelfrelay-trace`` version 1 the page plays,
    or with ``stream`` the header line of a version 2 trace (the same fields without ``events``
    and ``result``, with the table of event ``kinds``).

    Every field the page uses or shows is checked, by the same rules as ``checkTrace`` in
    ``static/trace.js``: the layout (size, map rows drawn with the legend, destination cells), the
    robots (start cells, sides, known strategies), the cargo (cells, destinations), every event
    (kind, step, robot, cell, cargo, duration, in step order) and the seed, parameters and result
    shown beside the map. Events of unknown kinds are allowed (the page skips them).

    Args:
        data: the parsed JSON.
        source: how to name the trace in a message (e.g. its path).

    Returns:
        ``data`` itself.

    Raises:
        ShelfrelayError: with a message saying what was wrong and where.
    """

    def bad(message: str) -> ShelfrelayError:
        return ShelfrelayError(f"{source} is not a trace this viewer reads: {message}")

    if not isinstance(data, dict):
        found = "an array" if isinstance(data, list) else "null" if data is None else type(data).__name__
        raise ShelfrelayError(f"{source} is not a shelfrelay trace: expected a JSON object, found {found}")
    fmt = data.get("format")
    if fmt != TRACE_FORMAT or not isinstance(fmt, str):
        raise ShelfrelayError(
            f"{source} is not a shelfrelay trace: format is {_show(fmt)}, expected \"{TRACE_FORMAT}\""
        )
    version = STREAM_VERSION if stream else TRACE_VERSION
    if _num(data.get("version")) != version:
        raise ShelfrelayError(
            f"{source} has trace version {_show(data.get('version'))}; this viewer reads version "
            f"1 (one JSON object, .json) and version 2 (gzip-compressed lines, .trace.gz), and "
            f"this {'gzip-compressed' if stream else 'JSON'} file must be version {version}"
        )
    missing = [k for k in ("layout", "robots", "cargo", "kinds" if stream else "events") if k not in data]
    if missing:
        raise ShelfrelayError(f"{source} is incomplete: missing key(s) {', '.join(missing)}")
    cut = data.get("truncated_at")
    if cut is not None and not _whole(cut, 0, MAX_STEP):
        raise bad(f"truncated_at must be a step from 0 to {MAX_STEP}, found {_show(cut)}")
    lay = data["layout"]
    if not isinstance(lay, dict):
        raise bad("'layout' is not an object")
    missing = [k for k in ("width", "height", "map", "destinations") if k not in lay]
    if missing:
        raise ShelfrelayError(f"{source} is incomplete: layout is missing key(s) {', '.join(missing)}")
    w, h = lay["width"], lay["height"]
    if not _whole(w, 1, MAX_CELLS) or not _whole(h, 1, MAX_CELLS) or w * h > MAX_CELLS:
        raise bad(
            f"layout width and height must be whole numbers from 1 with at most {MAX_CELLS} cells, "
            f"found {_show(w)} x {_show(h)}"
        )
    w, h = int(w), int(h)
    if lay.get("name") is not None and not isinstance(lay["name"], str):
        raise bad(f"layout.name must be a string, found {_show(lay['name'])}")
    rows = lay["map"]
    if not isinstance(rows, list) or len(rows) != h:
        raise bad(f"layout.map must be a list of {h} rows, found {_show(rows)[:40]}")
    for y, row in enumerate(rows):
        if not isinstance(row, str) or len(row) != w or not _MAP_ROW.fullmatch(row):
            raise bad(
                f"layout.map row {y} must be {w} characters of the map legend (- | < > ^ v + S s D P . space), "
                f"found {_show(row)}"
            )

    def cell(x: Any, y: Any) -> bool:
        return _whole(x, 0, w - 1) and _whole(y, 0, h - 1)

    dests = lay["destinations"]
    if not isinstance(dests, list):
        raise bad("layout.destinations is not a list")
    for k, d in enumerate(dests):
        if not isinstance(d, list) or len(d) != 2 or not cell(d[0], d[1]):
            raise bad(f"layout.destinations[{k}] is not a cell [x, y] of the layout: {_show(d)}")
    seed = data.get("seed")
    if seed is not None and not _whole(seed, 0, _SEED_MAX):
        raise bad(f"seed must be a whole number from 0 to 2^64 - 1, found {_show(seed)}")
    params = data.get("params")
    if params is not None:
        if not isinstance(params, dict):
            raise bad("params is not an object")
        for k, v in params.items():
            f = _num(v)
            if not (isinstance(v, (str, bool)) or (f is not None and math.isfinite(f))):
                raise bad(f"params.{k} must be a number, a string or true/false, found {_show(v)}")
    res = data.get("result")
    if res is not None:
        if not isinstance(res, dict):
            raise bad("result is not an object")
        if res.get("steps") is not None and not _whole(res["steps"], 0, MAX_STEP):
            raise bad(f"result.steps must be a whole number from 0 to {MAX_STEP}, found {_show(res['steps'])}")
        for k in ("reason", "outcome"):
            if res.get(k) is not None and not isinstance(res[k], str):
                raise bad(f"result.{k} must be a string, found {_show(res[k])}")
        if res.get("finished") is not None and not isinstance(res["finished"], bool):
            raise bad(f"result.finished must be true or false, found {_show(res['finished'])}")
    for k in ("robots", "cargo", "kinds" if stream else "events"):
        if not isinstance(data[k], list):
            raise bad(f"'{k}' is not a list")
    if stream:
        for k, kind in enumerate(data["kinds"]):
            if not isinstance(kind, list) or not kind or not all(isinstance(f, str) for f in kind):
                raise bad(f"kinds[{k}] must be a list of strings (an event kind and its fields), found {_show(kind)}")
            # A field may not stand for what every event has (its kind, step and robot), nor twice.
            fields = kind[1:]
            if any(f in ("e", "t", "r") or fields.index(f) != i for i, f in enumerate(fields)):
                raise bad(f"kinds[{k}] {_show(kind)}: a field may not be named e, t or r, nor be given twice")
    robots, cargo = data["robots"], data["cargo"]
    if not robots:
        raise bad("the trace has no robots")
    for i, r in enumerate(robots):
        if not isinstance(r, dict) or not cell(r.get("x"), r.get("y")):
            raise bad(f"robots[{i}] has no start cell inside the layout: {_show(r)}")
        if r.get("port") is not None and r["port"] not in _PORTS:
            raise bad(f"robots[{i}].port must be N, E, S, W or null, found {_show(r['port'])}")
        if r.get("depot") is not None and not isinstance(r["depot"], bool):
            raise bad(f"robots[{i}].depot must be true or false, found {_show(r['depot'])}")
        label = r.get("strategy")
        # A built-in tag, or a strategy written in Python by its name (shown as text only).
        if label is not None and not (isinstance(label, str) and 1 <= len(label) <= _MAX_LABEL):
            raise bad(
                f"robots[{i}].strategy must be a strategy's name ({', '.join(STRATEGIES)}, or a Python "
                f"strategy's, at most {_MAX_LABEL} characters), found {_show(label)}"
            )
    nr, nd = len(robots), len(dests)
    for i, c in enumerate(cargo):
        if not isinstance(c, dict) or not cell(c.get("x"), c.get("y")) or not _whole(c.get("to"), 0, nd - 1):
            raise bad(
                f"cargo[{i}] needs a shelf cell x, y and a destination 'to' from 0 to {nd - 1}: {_show(c)}"
            )
    if stream:
        return data
    # Cargo that arrive during the run (an "arrive" event each) follow the initial ones.
    nc = len(cargo) + sum(1 for ev in data["events"] if isinstance(ev, dict) and ev.get("e") == "arrive")
    last = 1.0
    for i, ev in enumerate(data["events"]):
        if not isinstance(ev, dict):
            raise bad(f"event {i} {_show(ev)} is not an object")
        t = ev.get("t")
        if not _whole(t, 1, MAX_STEP):
            raise bad(f'event {i} {_show(ev)}: "t" must be a step from 1 to {MAX_STEP}')
        if ev.get("e") != "arrive" and not _whole(ev.get("r"), 0, nr - 1):
            raise bad(f'event {i} {_show(ev)}: "r" must be a robot from 0 to {nr - 1}')
        if t < last:
            raise bad(f"event {i} {_show(ev)} is out of order: step {_show(t)} after step {_show(last)}")
        last = t
        kind = ev.get("e")
        if not isinstance(kind, str):
            raise bad(f'event {i} {_show(ev)}: "e" (the event kind) must be a string')
        need = _EVENT_FIELDS.get(kind)
        if need is None:
            continue
        for f in need:
            if ev.get(f) is None:
                raise bad(f'event {i} {_show(ev)}: a "{kind}" event needs "{f}"')
        if "d" in need and not _whole(ev["d"], 0, MAX_STEP):
            raise bad(f'event {i} {_show(ev)}: "d" must be a whole number of steps')
        if "x" in need and not cell(ev["x"], ev["y"]):
            raise bad(f"event {i} {_show(ev)}: cell is outside the layout")
        if "c" in need and not _whole(ev["c"], 0, nc - 1):
            raise bad(f'event {i} {_show(ev)}: "c" must be a cargo from 0 to {nc - 1}')
        if kind == "arrive" and not _whole(ev["to"], 0, nd - 1):
            raise bad(f'event {i} {_show(ev)}: "to" must be a destination from 0 to {nd - 1}')
        if kind == "drop" and ev["into"] not in ("shelf", "destination"):
            raise bad(f'event {i} {_show(ev)}: "into" must be "shelf" or "destination"')
        if kind in ("move", "straight", "turn") and ev.get("port") is not None and ev["port"] not in _PORTS:
            raise bad(f'event {i} {_show(ev)}: "port" must be N, E, S, W or null')
        if kind == "task":
            if not isinstance(ev["task"], str) or not _TASK.fullmatch(ev["task"]):
                raise bad(f'event {i} {_show(ev)}: "task" must be a task name such as GOTO_PICK')
            x, y = ev.get("x"), ev.get("y")
            if not (x is None and y is None) and not cell(x, y):
                raise bad(f"event {i} {_show(ev)}: the task's cell is outside the layout")
            if ev.get("replan") is not None and not isinstance(ev["replan"], bool):
                raise bad(f'event {i} {_show(ev)}: "replan" must be true or false')
    return data


def parse_trace(text: str, source: str = "the trace") -> dict[str, Any]:
    """Parses and checks trace text, as the page does (:func:`parse_json`, :func:`check_trace`).

    Raises:
        ShelfrelayError: the text is not JSON or not a trace the page plays; the message says why.
    """
    return check_trace(parse_json(text, source), source)
