"""The argument checks shared by :func:`~shelfrelay.simulate`, :class:`~shelfrelay.World` and the
experiments (layout, strategies and fleets, robots, seed, parameters, trace path, optional
extras): each returns the checked value or raises a :class:`ParameterError` (or
:class:`UnknownNameError`) saying what was wrong and what is allowed. It imports no other
module of the package but :mod:`shelfrelay.exceptions` and :mod:`shelfrelay.plugins`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from shelfrelay import _core
from shelfrelay._core import Layout
from shelfrelay.exceptions import ParameterError, ShelfrelayError

__all__ = [
    "FLOAT_PARAMS",
    "FLOWS",
    "MAX_ROBOTS",
    "MAX_SEED",
    "check_flow",
    "check_robots",
    "check_seed",
    "check_strategy_object",
    "check_text",
    "check_trace",
    "is_strategy_object",
    "param_pairs",
    "require_extra",
    "require_pandas",
    "resolve_fleet",
    "resolve_layout",
    "resolve_strategies",
    "shown",
    "strategy_label",
]

MAX_SEED = 2**64 - 1
#: Most robots one run may have (the core's limit; a layout's parking places usually bind first).
MAX_ROBOTS = 100_000


def shown(value: Any, limit: int = 40) -> str:
    """``repr(value)`` for an error message, shortened when long: a 5,000-digit number or a
    megabyte of text is not echoed whole."""
    try:
        text = repr(value)
    except ValueError:  # an int over sys.get_int_max_str_digits() digits
        return "a whole number of more than 4300 digits"
    if len(text) <= limit:
        return text
    size = f"{len(text)} digits" if isinstance(value, int) else (
        f"{len(value)} characters" if isinstance(value, str) else f"{len(text)} characters")
    return f"{text[: limit - 12]}...{text[-8:]} ({size})"


def check_text(value: str, what: str) -> str:
    """Returns ``value`` if it can be passed to the core as UTF-8 text; a lone surrogate (from a
    bad ``\\ud800`` escape, or undecodable bytes in a command-line argument) is a
    :class:`ParameterError` naming ``what``."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError as e:
        raise ParameterError(
            f"invalid {what}: {shown(value)} is not valid text (a lone surrogate "
            f"{value[e.start]!r} at position {e.start})"
        ) from None
    return value


#: The flows a family layout (every shipped preset, or a TOML file of tables/places/destinations)
#: can be given with ``flow=``: ``"two-way"`` tracks (the paper's) or ``"one-way"`` (alleys and
#: corridors alternate direction, docs/layouts.md).
FLOWS = ("two-way", "one-way")


def check_flow(flow: Any) -> str | None:
    """``flow`` if it is ``None`` or one of :data:`FLOWS`; else a :class:`ParameterError`."""
    if flow is None or (isinstance(flow, str) and flow in FLOWS):
        return flow
    raise ParameterError(
        f"invalid parameter flow: {shown(flow)}; allowed: \"two-way\" or \"one-way\" (for a family "
        "layout: every shipped preset, or a TOML file with tables, places, destinations)"
    )


def resolve_layout(layout: str | os.PathLike[str] | Layout, flow: str | None = None) -> Layout:
    """Turns a layout argument into a :class:`Layout`.

    Accepts a ``Layout``, the name of a shipped layout (``"paper-1"``), or the path of a map or
    TOML file. A string that names an existing file, or ends in ``.toml``/``.txt``/``.map`` (any
    case) or contains a path separator, is read as a file (at most 16 MiB; errors name the file);
    any other string as a shipped name. ``flow`` (``"two-way"`` or ``"one-way"``) sets the flow of
    a family layout over what its file says; it is refused for a drawn map and for a ``Layout``
    (give ``Layout.named(name, flow=...)`` instead).
    """
    flow = check_flow(flow)
    if isinstance(layout, Layout):
        if flow is not None:
            raise ParameterError(
                f"invalid parameter flow: {flow!r} given with a Layout object, which is built already; "
                f"give the layout's name or file with flow=, or build it with Layout.named(name, flow={flow!r})"
            )
        return layout
    if isinstance(layout, os.PathLike):
        return Layout.from_file(Path(layout), flow=flow)
    if not isinstance(layout, str):
        raise ParameterError(
            f"invalid parameter layout: {layout!r} is a {type(layout).__name__}; "
            "allowed: a shipped layout name, a file path or a Layout"
        )
    looks_like_path = (
        os.sep in layout or "/" in layout or layout.lower().endswith((".toml", ".txt", ".map"))
    )
    if looks_like_path or (os.path.isfile(layout) and layout not in _core.layout_names()):
        return Layout.from_file(Path(layout), flow=flow)
    return Layout.named(layout, flow=flow)


def is_strategy_object(s: Any) -> bool:
    """Whether ``s`` is given as a strategy written in Python (anything but a tag string)."""
    return not isinstance(s, str)


def check_strategy_object(s: Any) -> Any:
    """``s`` if it is a Python strategy: an object (or a class, made once per robot by the
    caller) with ``choose_pick(view)`` and ``choose_drop(view, cargo)`` methods (``stay(view)``
    optional); else a :class:`ParameterError` naming what is missing."""
    kind = s if isinstance(s, type) else type(s)
    missing = [m for m in ("choose_pick", "choose_drop") if not callable(getattr(s, m, None))]
    if missing:
        raise ParameterError(
            f"invalid parameter strategy: {shown(s)} ({kind.__name__}) has no "
            f"{' and no '.join(m + ('(view)' if m == 'choose_pick' else '(view, cargo)') for m in missing)} "
            "method; allowed: a strategy tag, or an object with choose_pick(view) and "
            "choose_drop(view, cargo) (stay(view) optional)"
        )
    if hasattr(s, "stay") and not callable(s.stay):
        raise ParameterError(f"invalid parameter strategy: {shown(s)} has a stay that is not a method")
    return s


def strategy_label(s: Any) -> str:
    """The name results show for a strategy: its tag, or a Python strategy's ``name`` attribute
    (a string), else its class name."""
    if isinstance(s, str):
        return s
    name = getattr(s, "name", None)
    if isinstance(name, str) and name.strip():
        return check_text(name, "strategy name")
    return (s if isinstance(s, type) else type(s)).__name__


def resolve_fleet(strategy: Any, robots: int) -> tuple[list[Any], list[str]]:
    """The per-robot strategies for :class:`~shelfrelay.World`: tags and Python strategy objects
    (see :func:`check_strategy_object`), one for all robots or one per robot, and their labels. A
    class given is made once per robot; an object given for several robots is shared by them (it
    sees which robot decides as ``view.robot``)."""
    if isinstance(strategy, str):
        items: list[Any] = list(resolve_strategies(strategy, robots))
    else:
        given = list(strategy) if isinstance(strategy, Sequence) else [strategy]
        objects = {i: check_strategy_object(s) for i, s in enumerate(given) if is_strategy_object(s)}
        placeholder = [s if isinstance(s, str) else "individual" for s in given]
        tags = resolve_strategies(placeholder, robots)
        if len(given) == 1:
            items = [given[0]] * robots if 0 in objects else list(tags)
        else:
            items = [objects.get(i, t) for i, t in enumerate(tags)]
    labels = [strategy_label(s) for s in items]
    # A Python strategy named by text (FILE.py:NAME, MODULE:NAME) is labelled by that text.
    from shelfrelay.plugins import is_spec, load_strategy

    loaded = {t: check_strategy_object(load_strategy(t)) for t in set(items) if is_spec(t)}
    items = [loaded.get(s, s) if isinstance(s, str) else s for s in items]
    items = [s() if isinstance(s, type) else s for s in items]
    for s in items:
        if is_strategy_object(s):
            check_strategy_object(s)
    return items, labels


def resolve_strategies(strategy: str | Sequence[str], robots: int) -> list[str]:
    """The per-robot strategy list: one tag for every robot, or one tag per robot.

    ``"cooperative"`` gives every robot that strategy; ``"individual,cooperative"`` or a list gives
    robot ``i`` the ``i``-th tag (the list's length must equal ``robots``). ``robots`` is checked
    (a whole number from 1 to :data:`MAX_ROBOTS`) before the list is built.
    """
    if isinstance(robots, bool) or not isinstance(robots, int):
        raise ParameterError(
            f"invalid parameter robots: {shown(robots)} is not a whole number; allowed: 1 or more"
        )
    if robots < 1:
        raise ParameterError(f"invalid parameter robots: {shown(robots)}; a run needs at least 1 robot")
    if robots > MAX_ROBOTS:
        raise ParameterError(f"invalid parameter robots: {shown(robots)} robots; at most {MAX_ROBOTS}")
    if isinstance(strategy, str):
        tags = [s.strip() for s in strategy.split(",")] if "," in strategy else [strategy]
    elif isinstance(strategy, Sequence):
        tags = list(strategy)
    else:
        raise ParameterError(
            f"invalid parameter strategy: {shown(strategy)}; allowed: a strategy tag or a list of tags"
        )
    if len(tags) > MAX_ROBOTS:
        raise ParameterError(f"invalid parameter strategy: {len(tags)} strategies; at most {MAX_ROBOTS}")
    valid = ", ".join(_core.strategy_names())
    for t in tags:
        if not isinstance(t, str):
            raise ParameterError(f"invalid parameter strategy: {shown(t)} is not a strategy tag")
        if not t.strip():
            raise ParameterError(
                f"invalid parameter strategy: an empty strategy name was given in {shown(strategy)}; "
                f"allowed: {valid}, or one of them per robot separated by commas"
            )
        check_text(t, "parameter strategy")
    if len(tags) == 1:
        return tags * robots
    if len(tags) != robots:
        raise ParameterError(
            f"invalid parameter strategy: {len(tags)} strategies for {robots} robots; "
            "give one for all robots or one per robot"
        )
    return tags


#: The parameters that take a fraction, not only whole numbers.
FLOAT_PARAMS = ("order_rate", "initial_fill")


def param_pairs(params: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Model parameters as ``(name, text)`` pairs for the core, rejecting values of a wrong type."""
    out = []
    for k, v in params.items():
        name = check_text(str(k), "parameter name")
        if isinstance(v, os.PathLike):  # orders=Path("orders.csv")
            v = os.fspath(v)
        if isinstance(v, float) and name in FLOAT_PARAMS:
            if v != v or v in (float("inf"), float("-inf")):
                raise ParameterError(f"invalid parameter {name}: {shown(v)} is not a finite number")
            v = repr(v)
        if isinstance(v, bool) or not isinstance(v, (int, str)):
            raise ParameterError(
                f"invalid parameter {name}: {shown(v)} is a {type(v).__name__}; "
                "allowed: a whole number (a number for order_rate/initial_fill), or a word for "
                "after_wait/coop_pick/orders"
            )
        if isinstance(v, int) and v.bit_length() > 64:
            raise ParameterError(f"invalid parameter {name}: {shown(v)} is too large")
        out.append((name, check_text(str(v), f"parameter {name}")))
    return out


def check_robots(robots: Any, layout: Layout) -> int:
    """``robots`` as a robot count for ``layout``: a whole number from 1 to the layout's parking
    places (checked before anything of that size is built)."""
    if isinstance(robots, bool) or not isinstance(robots, int):
        raise ParameterError(
            f"invalid parameter robots: {shown(robots)} is not a whole number; allowed: 1 or more"
        )
    places = len(layout.parking)
    if robots < 1:
        raise ParameterError(f"invalid parameter robots: {shown(robots)}; a run needs at least 1 robot")
    if robots > places:
        raise ParameterError(
            f"invalid parameter robots: {shown(robots)} robots but layout \"{layout.name}\" has only "
            f"{places} parking places"
        )
    return robots


def check_seed(seed: Any) -> int:
    """``seed`` if it is a whole number from 0 to ``MAX_SEED``, else a :class:`ParameterError`."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ParameterError(
            f"invalid parameter seed: {shown(seed)}; allowed: a whole number from 0 to {MAX_SEED}"
        )
    return seed


def require_extra(module: str, extra: str, who: str) -> Any:
    """The optional ``module`` (imported), or a :class:`ShelfrelayError` saying that ``who``
    (e.g. ``"RunResult.to_frame() needs"``) needs it and naming the extra that installs it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        name = module.split(".")[0]
        raise ShelfrelayError(
            f"{who} {name}, which is not installed; install the {extra} extra: "
            f"pip install 'shelfrelay[{extra}]'"
        ) from None


def require_pandas(what: str) -> Any:
    """The ``pandas`` module, or a :class:`ShelfrelayError` naming the ``frames`` extra that
    ``what`` needs."""
    return require_extra("pandas", "frames", f"{what} needs")


def check_trace(trace: Any, trace_flush: Any) -> int:
    """Checks ``trace`` (``True``/``False`` or the path of a ``.gz`` file) and ``trace_flush``
    (seconds, 0 to 3600); returns the flush interval in milliseconds (0: none)."""
    if not isinstance(trace, bool) and (
        not isinstance(trace, (str, os.PathLike)) or not os.fspath(trace).lower().endswith(".gz")
    ):
        raise ParameterError(
            f"invalid parameter trace: {shown(trace)}; allowed: True, False or the path of a .gz "
            "file to write (e.g. \"run.trace.gz\")"
        )
    if isinstance(trace_flush, bool) or not isinstance(trace_flush, (int, float)) or not 0 <= trace_flush <= 3600:
        raise ParameterError(f"invalid parameter trace_flush: {shown(trace_flush)}; allowed: seconds from 0 to 3600")
    return max(1, round(trace_flush * 1000)) if trace_flush and not isinstance(trace, bool) else 0
