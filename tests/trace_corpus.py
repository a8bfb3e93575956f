"""A corpus of good and bad traces that the Python checker (``shelfrelay.viewer.parse_trace``) and
the page's checker (``checkTrace`` in ``static/trace.js``) must judge alike.

Each case is built from a real trace (``base``) by one change; ``good`` says whether both checkers
must accept it. Cases given as text test what only text can say (NaN, a byte order mark, deep
nesting, duplicate keys, huge numbers, ``1.0`` for 1).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from shelfrelay import _core

#: A payload for every string field: it runs script wherever it is parsed as HTML.
PAYLOAD = (
    "\"'><img src=x onerror=\"window.__pwned='img';alert('img')\">"
    "<script>window.__pwned='script';alert('script')</script>"
    "<svg onload=\"window.__pwned='svg'\"></svg></script><!--"
)


@dataclass
class Case:
    """One trace of the corpus: its name, its text and whether it must be accepted."""

    name: str
    text: str
    good: bool


def _first(trace: dict[str, Any], kind: str) -> dict[str, Any]:
    return next(ev for ev in trace["events"] if ev["e"] == kind)


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """A change that sets ``trace[a][b]...`` (path "a.b.0.c") to ``value``."""

    def change(t: dict[str, Any]) -> None:
        *keys, last = path.split(".")
        obj: Any = t
        for k in keys:
            obj = obj[int(k)] if isinstance(obj, list) else obj[k]
        if isinstance(obj, list):
            obj[int(last)] = value
        else:
            obj[last] = value

    return change


def _drop(key: str) -> Callable[[dict[str, Any]], None]:
    return lambda t: t.pop(key)


def _event(kind: str, **fields: Any) -> Callable[[dict[str, Any]], None]:
    """A change that updates the first event of ``kind``."""
    return lambda t: _first(t, kind).update(fields)


def _append(ev: dict[str, Any]) -> Callable[[dict[str, Any]], None]:
    return lambda t: t["events"].append(ev)


def _nested(depth: int) -> Any:
    v: Any = 0
    for _ in range(depth):
        v = [v]
    return v


def evil_but_valid(base: dict[str, Any]) -> dict[str, Any]:
    """``base`` with :data:`PAYLOAD` in every string field the checkers leave free (the layout's
    name, the result's reason and outcome, parameter names and values, a robot's strategy name,
    unknown keys, unknown event kinds): the page must show them as text."""
    t = copy.deepcopy(base)
    t["layout"]["name"] = PAYLOAD
    t["result"]["reason"] = PAYLOAD
    t["result"]["outcome"] = PAYLOAD
    t["params"][PAYLOAD] = PAYLOAD
    t["params"]["after_wait"] = PAYLOAD
    t[PAYLOAD] = PAYLOAD
    t["robots"][0]["id"] = PAYLOAD
    t["robots"][0]["strategy"] = PAYLOAD  # a strategy written in Python may be named anything
    t["cargo"][0]["note"] = PAYLOAD
    t["events"][0]["note"] = PAYLOAD
    t["events"].append({"e": PAYLOAD, "t": t["events"][-1]["t"], "r": 0, PAYLOAD: PAYLOAD})
    return t


#: Changes that put :data:`PAYLOAD` where only known names are allowed: each must be refused.
EVIL_REFUSED: dict[str, Callable[[dict[str, Any]], None]] = {
    "robot port": _set("robots.0.port", PAYLOAD),
    "task": _event("task", task=PAYLOAD),
    "drop into": _event("drop", into=PAYLOAD),
    "move port": _event("move", port=PAYLOAD),
    "map row": _set("layout.map.0", PAYLOAD),
    "format": _set("format", PAYLOAD),
    "version": _set("version", PAYLOAD),
}


def corpus(base: dict[str, Any]) -> list[Case]:
    """The cases, built from the real trace ``base`` (figure-4, two cooperative robots)."""
    w, h = base["layout"]["width"], base["layout"]["height"]
    nd, nc, nr = len(base["layout"]["destinations"]), len(base["cargo"]), len(base["robots"])
    last_t = base["events"][-1]["t"]
    text = json.dumps(base)
    changes: list[tuple[str, Callable[[dict[str, Any]], None], bool]] = [
        # -- accepted
        ("the real trace", lambda t: None, True),
        *[(f"strategy {s}", _set("robots.0.strategy", s), True) for s in _core.strategy_names()],
        ("no seed, params or result", lambda t: [t.pop(k) for k in ("seed", "params", "result")], True),
        ("seed null", _set("seed", None), True),
        ("seed 2^64 - 1", _set("seed", 2**64 - 1), True),
        ("seed 0", _set("seed", 0), True),
        ("no cargo and no events", lambda t: (t.update(cargo=[], events=[])), True),
        ("an event of an unknown kind", _append({"e": "beep", "t": last_t, "r": 0, "x": -5}), True),
        ("a move with port null", _event("move", port=None), True),
        ("a task without a cell", _event("task", x=None, y=None), True),
        ("a task without replan", lambda t: _first(t, "task").pop("replan"), True),
        ("an event at step 10^12", _append({"e": "wait", "t": 10**12, "r": 0, "x": 0, "y": 0, "d": 1}), True),
        ("an event at the last step allowed", _append({"e": "wait", "t": 10**15, "r": 0, "x": 0, "y": 0, "d": 0}), True),
        ("a wait of 10^15 steps", _event("wait", d=10**15), True),
        ("nested 32 levels in an unknown key", _set("extra", _nested(31)), True),
        ("params of every kind", _set("params", {"a": 1, "b": -2.5, "c": "x", "d": True}), True),
        ("a payload in every free string", lambda t: t.update(evil_but_valid(t)), True),
        ("layout without a name", lambda t: t["layout"].pop("name"), True),
        ("a map drawn with spaces", lambda t: t["layout"]["map"].__setitem__(2, " " * w), True),
        ("truncated at a step", _set("truncated_at", last_t), True),
        ("a robot waiting in the depot", _set("robots.0.depot", True), True),
        # -- refused: the outline
        ("truncated_at negative", _set("truncated_at", -1), False),
        ("truncated_at a string", _set("truncated_at", "5"), False),
        ("version true", _set("version", True), False),
        ("version 2", _set("version", 2), False),
        ("version as a string", _set("version", "1"), False),
        ("no version", _drop("version"), False),
        ("another format", _set("format", "other"), False),
        ("no robots", _set("robots", []), False),
        ("no events key", _drop("events"), False),
        ("events not a list", _set("events", {}), False),
        ("layout is a list", _set("layout", []), False),
        ("layout without map", lambda t: t["layout"].pop("map"), False),
        ("width 0", _set("layout.width", 0), False),
        ("width 2.5", _set("layout.width", 2.5), False),
        ("width as a string", _set("layout.width", str(w)), False),
        ("more than 4,000,000 cells", _set("layout.width", 4_000_001), False),
        ("layout name a number", _set("layout.name", 5), False),
        ("a map row too short", _set("layout.map.0", "+" * (w - 1)), False),
        ("a map row with an unknown character", _set("layout.map.0", "X" * w), False),
        ("a map row not a string", _set("layout.map.0", 5), False),
        ("a map row missing", lambda t: t["layout"]["map"].pop(), False),
        ("a destination of one number", _set("layout.destinations.0", [w - 1]), False),
        ("a destination of three numbers", _set("layout.destinations.0", [w - 1, 0, 0]), False),
        ("a destination outside", _set("layout.destinations.0", [w, 0]), False),
        # -- refused: seed, params, result (shown beside the map)
        ("seed -1", _set("seed", -1), False),
        ("seed 1.5", _set("seed", 1.5), False),
        ("seed beyond 2^64", _set("seed", 2**64 + 10**6), False),
        ("seed as a string", _set("seed", "3"), False),
        ("params a list", _set("params", [1]), False),
        ("a param that is an object", _set("params.gt", {"a": 1}), False),
        ("a param that is null", _set("params.gt", None), False),
        ("result a list", _set("result", []), False),
        ("result.steps -1", _set("result.steps", -1), False),
        ("result.steps a string", _set("result.steps", "9"), False),
        ("result.reason a number", _set("result.reason", 5), False),
        ("result.outcome an object", _set("result.outcome", {}), False),
        ("result.finished a string", _set("result.finished", "no"), False),
        # -- refused: robots and cargo
        ("a robot outside", _set("robots.0.x", w), False),
        ("a robot at x 0.5", _set("robots.0.x", 0.5), False),
        ("a robot without a cell", lambda t: t["robots"][0].pop("y"), False),
        ("a robot that is a list", _set("robots.0", [0, 0]), False),
        # A robot's strategy is any name (a strategy written in Python has its own), shown as text.
        ("a Python strategy's name", _set("robots.0.strategy", "rules.py:Greedy"), True),
        ("strategy in capitals", _set("robots.0.strategy", "Cooperative"), True),
        ("strategy toString", _set("robots.0.strategy", "toString"), True),
        ("strategy of 4096 characters", _set("robots.0.strategy", "x" * 4096), True),
        ("strategy of 4097 characters", _set("robots.0.strategy", "x" * 4097), False),
        ("strategy empty", _set("robots.0.strategy", ""), False),
        ("strategy a number", _set("robots.0.strategy", 5), False),
        ("robot port toString", _set("robots.0.port", "toString"), False),
        ("robot port Q", _set("robots.0.port", "Q"), False),
        ("depot as a string", _set("robots.0.depot", "yes"), False),
        ("depot as a number", _set("robots.0.depot", 1), False),
        ("cargo to a destination that does not exist", _set("cargo.0.to", nd), False),
        ("cargo to -1", _set("cargo.0.to", -1), False),
        ("cargo outside", _set("cargo.0.y", h), False),
        ("cargo without to", lambda t: t["cargo"][0].pop("to"), False),
        # -- refused: events
        ("an event at step 0", _set("events.0.t", 0), False),
        ("an event at step 1.5", _set("events.0.t", 1.5), False),
        ("an event beyond the last step allowed", _append({"e": "wait", "t": 10**15 + 1, "r": 0, "x": 0, "y": 0, "d": 1}), False),
        ("events out of order", _append({"e": "wait", "t": 1, "r": 0, "x": 0, "y": 0, "d": 1}), False),
        ("an event of a robot that does not exist", _set("events.0.r", nr), False),
        ("robot as a string", _set("events.0.r", "0"), False),
        ("an event without a kind", lambda t: t["events"][0].pop("e"), False),
        ("an event kind that is a number", _set("events.0.e", 3), False),
        ("an event that is a list", _set("events.0", [1, 2]), False),
        ("an event that is null", _set("events.0", None), False),
        ("a move without d", lambda t: _first(t, "move").pop("d"), False),
        ("a move with d -1", _event("move", d=-1), False),
        ("a move with d as a string", _event("move", d="1"), False),
        ("a move outside", _event("move", x=w), False),
        ("a move with port Q", _event("move", port="Q"), False),
        ("a turn with port constructor", _event("turn", port="constructor"), False),
        ("a pick of a cargo that does not exist", _event("pick", c=nc), False),
        ("a pick with c null", _event("pick", c=None), False),
        ("a drop into the floor", _event("drop", into="floor"), False),
        ("a wait without a cell", lambda t: _first(t, "wait").pop("x"), False),
        ("a task name in small letters", _event("task", task="goto_pick"), False),
        ("a task name of 41 letters", _event("task", task="A" * 41), False),
        ("a task cell outside", _event("task", x=w), False),
        ("a task with only x", _event("task", y=None), False),
        ("a task with replan yes", _event("task", replan="yes"), False),
        ("nested 33 levels in an unknown key", _set("extra", _nested(32)), False),
        *[(f"payload in {field}", change, False) for field, change in EVIL_REFUSED.items()],
    ]
    cases = []
    for name, change, good in changes:
        t = copy.deepcopy(base)
        change(t)
        cases.append(Case(name, json.dumps(t), good))
    head = text[: text.index('"version"')]
    cases += [
        Case("version written 1.0", text.replace('"version": 1', '"version": 1.0', 1), True),
        Case("numbers written 1.0 and 1e0", text.replace('"t": 1,', '"t": 1.0,', 1).replace('"d": 1,', '"d": 1e0,', 1), True),
        Case("a 5,000-digit number in an unknown key", text[:-1] + ', "big": ' + "9" * 5000 + "}", True),
        Case("a 5,000-digit step", text.replace('"t": 1,', '"t": ' + "1" * 5000 + ",", 1), False),
        Case("duplicate keys: the last counts", head + '"version": 2, ' + text[len(head):], True),
        Case("a 5,000-digit robot index", text.replace('"r": 0,', '"r": ' + "1" * 5000 + ",", 1), False),
        Case("NaN in an unknown key", text[:-1] + ', "x": NaN}', False),
        Case("Infinity as a seed", text.replace('"seed": 3', '"seed": Infinity', 1), False),
        Case("a byte order mark first", "\ufeff" + text, False),
        Case("nested 5,000 levels", text[:-1] + ', "x": ' + "[" * 5000 + "]" * 5000 + "}", False),
        Case("truncated", text[: len(text) // 2], False),
        Case("not JSON", "shelfrelay", False),
        Case("a list", "[]", False),
        Case("null", "null", False),
        Case("a trailing comma", text[:-1] + ",}", False),
    ]
    for c in cases[len(changes):]:
        assert c.text != text, c.name  # each text change found its place
    return cases
