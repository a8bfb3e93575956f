"""The grid of runs of an experiment, and the sweep file that describes one.

A :class:`Grid` is the cartesian product layouts x parameter values x strategies x robot counts x
seeds. :meth:`Grid.runs` lists its :class:`Run` objects in a fixed order (the *grid order*), which
is the order of the rows of ``results.csv`` whatever backend ran them. Everything is validated when
the grid is built (layouts resolved, strategies and parameters checked by the core, robot counts
against the layouts' parking places), so a bad input fails before the first run starts.

The sweep file (TOML, see ``docs/sweeps.md``)::

    layouts = ["paper-1", "my.txt"]      # names or files (relative to this file's folder)
    flows = ["two-way", "one-way"]       # optional: each family layout in each flow
    strategies = ["individual", "cooperative"]
    robots = "1-5"                       # or [1, 2, 5] or 3
    seeds = 10                           # seeds 1..10, or a list [1, 5, 9], or "1-10"
    title = "my sweep"                   # optional, shown in the report
    [params]
    gt = [11, 22, 44]                    # a list per parameter -> cartesian product
    max_steps = 200000                   # or one value
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import os
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shelfrelay import _core
from shelfrelay._core import Layout
from shelfrelay.checks import (
    FLOAT_PARAMS,
    FLOWS,
    MAX_SEED,
    check_strategy_object,
    param_pairs,
    shown,
)
from shelfrelay.exceptions import (
    InternalError,
    LayoutError,
    ParameterError,
    ShelfrelayError,
    UnknownNameError,
)
from shelfrelay.plugins import SPEC_FORMS, check_allowed, is_spec, load_strategy, rebase

__all__ = [
    "DEFAULT_LAYOUTS",
    "DEFAULT_ROBOTS",
    "DEFAULT_SEEDS",
    "DEFAULT_STRATEGIES",
    "Grid",
    "LayoutSpec",
    "Run",
    "display_name",
    "load_sweep_file",
    "make_grid",
    "parse_robots",
    "parse_seeds",
    "short_strategy",
]

#: The paper's experiment: both configurations, both strategies, RN = 1..5, 10 seeds.
DEFAULT_LAYOUTS = ["paper-1", "paper-2"]
DEFAULT_STRATEGIES = ["individual", "cooperative"]
DEFAULT_ROBOTS = [1, 2, 3, 4, 5]
DEFAULT_SEEDS = list(range(1, 11))

SWEEP_KEYS = {"layouts", "flows", "strategies", "robots", "seeds", "params", "title"}

_PAPER_NAMES = {"paper-1": "Configuration 1", "paper-2": "Configuration 2"}
_SHORT = {"individual": "Ind", "cooperative": "Coop"}


def display_name(layout: str) -> str:
    """The name a table or figure gives a layout: ``"Configuration 1 (paper-1)"`` for the paper's."""
    return f"{_PAPER_NAMES[layout]} ({layout})" if layout in _PAPER_NAMES else layout


def short_strategy(strategy: str) -> str:
    """The paper's abbreviation of a strategy (``Ind``, ``Coop``)."""
    return _SHORT.get(strategy, strategy)


@functools.cache
def _defaults() -> tuple[tuple[str, str], ...]:
    return tuple((name, default) for name, default, _ in _core.param_info())


def param_defaults() -> dict[str, str]:
    """Every model parameter's default value, as the core writes it."""
    return dict(_defaults())


@dataclass(frozen=True)
class LayoutSpec:
    """A resolved layout that can travel to another process: a shipped name, or a file's text.

    ``label`` is what the results call it (the name, or the path as the user wrote it, followed by
    `` (one-way)`` or `` (two-way)`` when the grid sets the flow); ``load()`` rebuilds the
    :class:`Layout` (on a Dask worker too, which may not see the file). ``flow`` is the family
    layout's flow set over its file (``None``: as the file says).
    """

    label: str
    name: str | None = None
    text: str | None = None
    fmt: str = "map"
    layout_name: str = "custom"
    parking: int = 0
    flow: str | None = None

    def load(self) -> Layout:
        """The :class:`Layout` this spec describes."""
        if self.name is not None:
            return Layout.named(self.name, flow=self.flow)
        if self.text is None:
            raise InternalError(f"layout spec {self.label!r} has neither a name nor a text")
        return Layout.from_text(self.text, fmt=self.fmt, name=self.layout_name, flow=self.flow)

    def with_flow(self, flow: str) -> LayoutSpec:
        """This layout in ``flow``, labelled ``LABEL (FLOW)``; a :class:`LayoutError` for a drawn
        map (its file draws the flow)."""
        spec = dataclasses.replace(self, label=f"{self.label} ({flow})", flow=flow)
        try:
            spec.load()
        except ShelfrelayError as e:
            raise LayoutError(f"{self.label}: {e}") from None
        return spec


def resolve_layout_spec(layout: str | os.PathLike[str], base_dir: Path | None = None) -> LayoutSpec:
    """Resolves a layout argument (shipped name or file path) into a :class:`LayoutSpec`.

    A relative file path is taken relative to ``base_dir`` (the sweep file's folder) when given.
    Raises :class:`UnknownNameError` for an unknown name and :class:`LayoutError` for a missing or
    invalid file.
    """
    label = os.fspath(layout)
    if not isinstance(label, str) or not label.strip():
        raise ParameterError(f"invalid layout {layout!r}; allowed: a shipped layout name or a file path")
    names = _core.layout_names()
    path = Path(label)
    if base_dir is not None and not path.is_absolute():
        path = base_dir / path
    looks_like_path = (
        isinstance(layout, os.PathLike)
        or os.sep in label
        or "/" in label
        or label.lower().endswith((".toml", ".txt", ".map"))
    )
    if label in names and not looks_like_path:
        lay = Layout.named(label)
        return LayoutSpec(label=label, name=label, parking=len(lay.parking))
    if path.is_dir():
        raise LayoutError(f"layout file {path} is a directory; allowed: a map or TOML file")
    if not looks_like_path and not path.exists():
        raise UnknownNameError(
            f'unknown layout "{label}"; valid layouts are: {", ".join(names)} (or a map/TOML file)'
        )
    if not path.exists():
        raise LayoutError(f"layout file {path} does not exist")
    # The core reads the file first: it caps the bytes read (a layout file is at most 16 MiB), so
    # `/dev/zero` or a huge file is refused before this process holds its text.
    try:
        lay = Layout.from_file(path)
    except LayoutError:
        raise
    except ShelfrelayError as e:
        raise LayoutError(str(e)) from None
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise LayoutError(f"cannot read layout file {path}: {e}") from None
    fmt = "toml" if path.suffix.lower() == ".toml" else "map"
    return LayoutSpec(label=label, text=text, fmt=fmt, layout_name=lay.name, parking=len(lay.parking))


def _check_whole(value: Any, what: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{what}: {shown(value)} is not a whole number")
    if not low <= value <= high:
        raise ParameterError(f"{what}: {shown(value)} is out of range; allowed: {low} to {high}")
    return value


def _first_repeat(values: Iterable[Any]) -> Any | None:
    """The first value met a second time (in one pass), or ``None``."""
    seen: set[Any] = set()
    for v in values:
        if v in seen:
            return v
        seen.add(v)
    return None


def _int_text(text: str, what: str, spec: str) -> int:
    """A whole number written in ``spec``; more than 30 digits is refused before converting."""
    if len(text.strip().lstrip("+-")) > 30:
        raise ParameterError(f"{what}: {shown(text)} is too large")
    try:
        return int(text)
    except ValueError:
        raise ParameterError(
            f"{what}: {shown(spec)} is not a number, a range like 1-5 or a list like 1,2,5"
        ) from None


#: Most values one list of a grid may hold (robots, seeds), and most runs one grid may have.
MAX_VALUES = 1_000_000
MAX_RUNS = 1_000_000


def _parse_int_list(spec: Any, what: str, low: int, high: int) -> list[int]:
    """``3`` | ``"1-5"`` | ``"1,2,5"`` | ``[1, 2, 5]`` -> a list of distinct whole numbers
    (at most :data:`MAX_VALUES`)."""
    values: list[int]
    if isinstance(spec, str):
        values = []
        for part in spec.split(","):
            part = part.strip()
            if not part:
                raise ParameterError(f"{what}: {shown(spec)} has an empty item; write e.g. 1-5 or 1,2,5")
            lo, sep, hi = part.partition("-")
            if sep and lo.strip():
                a, b = _int_text(lo, what, spec), _int_text(hi, what, spec)
                if a > b:
                    raise ParameterError(f"{what}: range {shown(part)} is empty (start after end)")
                if b - a + 1 + len(values) > MAX_VALUES:
                    raise ParameterError(
                        f"{what}: range {shown(part)} has {b - a + 1} values; the limit is {MAX_VALUES}"
                    )
                values.extend(range(a, b + 1))
            else:
                values.append(_int_text(part, what, spec))
            if len(values) > MAX_VALUES:
                raise ParameterError(f"{what}: more than {MAX_VALUES} values; the limit is {MAX_VALUES}")
    elif isinstance(spec, int) and not isinstance(spec, bool):
        values = [spec]
    elif isinstance(spec, Sequence):
        try:
            many = f"{len(spec)}" if len(spec) > MAX_VALUES else ""
        except OverflowError:  # a range(10**20)
            many = f"more than {MAX_VALUES}"
        if many:
            raise ParameterError(f"{what}: {many} values; the limit is {MAX_VALUES}")
        values = list(spec)
    else:
        raise ParameterError(
            f"{what}: {shown(spec)} is a {type(spec).__name__}; allowed: a number, a range or a list"
        )
    if not values:
        raise ParameterError(f"{what}: the list is empty")
    for v in values:
        _check_whole(v, what, low, high)
    dup = _first_repeat(values)
    if dup is not None:
        raise ParameterError(f"{what}: {dup} is given twice")
    return values


def parse_robots(spec: Any, what: str = "invalid robots") -> list[int]:
    """Robot counts: ``3``, ``"1-5"``, ``"1,2,5"`` or a list; each at least 1.

    ``what`` starts every error message.
    """
    return _parse_int_list(spec, what, 1, 10_000)


def parse_seeds(spec: Any, what: str = "invalid seeds") -> list[int]:
    """Seeds: a count ``N`` (seeds 1..N), a range ``"3-7"``, ``"1,5,9"`` or a list of seeds.

    ``what`` starts every error message.
    """
    if isinstance(spec, int) and not isinstance(spec, bool):
        if spec < 1:
            raise ParameterError(f"{what}: {shown(spec)}; give at least 1 seed")
        if spec > MAX_VALUES:  # checked before the list is built
            raise ParameterError(
                f"{what}: {shown(spec)} seeds; the limit is {MAX_VALUES} (split the sweep into several)"
            )
        return list(range(1, spec + 1))
    if isinstance(spec, str) and spec.strip().isdigit():
        return parse_seeds(_int_text(spec, what, spec), what)
    return _parse_int_list(spec, what, 0, MAX_SEED)


@dataclass(frozen=True)
class Run:
    """One run of a grid: where it sits in the grid order, and its inputs.

    ``params`` holds only the parameters the grid sets, as ``(name, value)`` text pairs in the
    order of ``shelfrelay.params()``.
    """

    index: int
    layout: str
    strategy: str
    robots: int
    seed: int
    params: tuple[tuple[str, str], ...] = ()

    def key(self, columns: Sequence[str]) -> tuple[str, ...]:
        """The identity of the run as text (to find it again in a results file)."""
        p = dict(self.params)
        defaults = param_defaults()
        return (
            self.layout,
            self.strategy,
            str(self.robots),
            str(self.seed),
            *(p.get(c, defaults[c]) for c in columns),
        )


@dataclass
class Grid:
    """A validated grid of runs; build it with :func:`make_grid` or :func:`load_sweep_file`."""

    layouts: list[LayoutSpec]
    strategies: list[str]
    robots: list[int]
    seeds: list[int]
    params: dict[str, list[str]] = field(default_factory=dict)
    title: str = ""
    #: Write every model parameter as a column of ``results.csv`` (``--all-params``), not only the
    #: varied ones, so that files of different sweeps have the same columns.
    all_params: bool = False

    @property
    def varied_columns(self) -> list[str]:
        """The parameters that take a value other than the default somewhere in the grid."""
        defaults = param_defaults()
        return [n for n, vals in self.params.items() if any(v != defaults[n] for v in vals)]

    @property
    def param_columns(self) -> list[str]:
        """The parameter columns of ``results.csv``: :attr:`varied_columns`, or with
        :attr:`all_params` every model parameter (in the core's order)."""
        return list(param_defaults()) if self.all_params else self.varied_columns

    @property
    def lifelong(self) -> bool:
        """Whether some run of the grid has arriving orders (``orders`` other than ``batch``):
        its ``results.csv`` has the order columns too."""
        return any(v != "batch" for v in self.params.get("orders", []))

    def param_combos(self) -> list[tuple[tuple[str, str], ...]]:
        """Every combination of the grid's parameter values (one empty combination if none)."""
        names = list(self.params)
        return [tuple(zip(names, vals, strict=True)) for vals in itertools.product(*self.params.values())]

    def layout(self, label: str) -> LayoutSpec:
        """The layout of the grid with this label."""
        for spec in self.layouts:
            if spec.label == label:
                return spec
        raise UnknownNameError(f'layout "{label}" is not part of this grid')

    def runs(self) -> list[Run]:
        """Every run, in the grid order: layout, parameter values, strategy, robots, seed."""
        out: list[Run] = []
        for spec in self.layouts:
            for combo in self.param_combos():
                for strategy in self.strategies:
                    for robots in self.robots:
                        for seed in self.seeds:
                            out.append(Run(len(out) + 1, spec.label, strategy, robots, seed, combo))
        return out

    def __len__(self) -> int:
        n = len(self.layouts) * len(self.strategies) * len(self.robots) * len(self.seeds)
        for vals in self.params.values():
            n *= len(vals)
        return n


def _as_list(value: Any, what: str) -> list[Any]:
    if isinstance(value, str):
        items = [v.strip() for v in value.split(",")]
    elif isinstance(value, Sequence):
        items = list(value)
    else:
        raise ParameterError(f"{what}: {value!r} is a {type(value).__name__}; allowed: a list of names")
    if not items:
        raise ParameterError(f"{what}: the list is empty")
    for v in items:
        if not isinstance(v, str) or not v:
            raise ParameterError(f"{what}: {shown(v)} is not a name")
    dup = _first_repeat(items)
    if dup is not None:
        raise ParameterError(f"{what}: {shown(dup)} is given twice")
    return items


def _normalize_params(params: Mapping[str, Any], what: str) -> dict[str, list[str]]:
    """Checks every parameter name and value with the core and returns the values as its text."""
    if not isinstance(params, Mapping):
        raise ParameterError(f"{what}: expected a table of NAME = value or NAME = [values]")
    order = [n for n, _, _ in _core.param_info()]
    out: dict[str, list[str]] = {}
    for name, spec in params.items():
        values = list(spec) if isinstance(spec, (list, tuple)) else [spec]
        if not values:
            raise ParameterError(f"{what}: parameter {name}: the list of values is empty")
        normalized: list[str] = []
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, str, float)) or (
                    isinstance(v, float) and name not in FLOAT_PARAMS):
                raise ParameterError(
                    f"{what}: parameter {name}: {shown(v)} is a {type(v).__name__}; "
                    "allowed: a whole number (a number for order_rate/initial_fill), or a word "
                    "for after_wait/coop_pick/orders"
                )
            try:
                checked = dict(_core.check_params(param_pairs({name: v})))
            except ShelfrelayError as e:
                raise type(e)(f"{what}: {e}") from None
            normalized.append(checked[name])
        dup = _first_repeat(normalized)
        if dup is not None:
            raise ParameterError(f"{what}: parameter {name}: value {dup} is given twice")
        out[name] = normalized
    return {n: out[n] for n in sorted(out, key=order.index)}


def _check_param_combos(params: Mapping[str, list[str]], what: str) -> None:
    """Checks every combination of parameter values: some parameters constrain each other
    (min <= max). One core call per combination, so the caller checks the grid's size first."""
    names = list(params)
    for vals in itertools.product(*params.values()):
        try:
            _core.check_params(list(zip(names, vals, strict=True)))
        except ShelfrelayError as e:
            raise type(e)(f"{what}: {e}") from None


def make_grid(
    layouts: Iterable[str | os.PathLike[str]] | str = DEFAULT_LAYOUTS,
    strategies: Iterable[str] | str = DEFAULT_STRATEGIES,
    robots: Any = DEFAULT_ROBOTS,
    seeds: Any = DEFAULT_SEEDS,
    params: Mapping[str, Any] | None = None,
    *,
    base_dir: Path | None = None,
    title: str = "",
    where: str = "",
    python_strategies: bool = True,
    flows: Iterable[str] | str | None = None,
) -> Grid:
    """Builds and validates a :class:`Grid`.

    Args:
        layouts: shipped layout names or map/TOML files (``"paper-1,my.txt"`` or a list).
        strategies: strategy tags (``"individual,cooperative"`` or a list); a Python strategy by
            name, ``FILE.py:NAME`` or ``MODULE:NAME`` (:mod:`shelfrelay.plugins`).
        robots: robot counts (``3``, ``"1-5"``, ``"1,2,5"`` or a list).
        seeds: ``N`` for seeds 1..N, or a list/range of seeds.
        params: model parameters, each a value or a list of values (cartesian product).
        base_dir: folder that relative layout paths (and ``FILE.py`` of Python strategies) are
            resolved against.
        title: a title for the report.
        where: prefix of every error message (e.g. the sweep file's name).
        python_strategies: False refuses Python strategies named by file or module (loading one
            runs its code: a grid naming one is trusted like a script).
        flows: ``"one-way"``, ``"two-way"`` or both (a list, or separated by commas): every
            layout in each flow, labelled ``LAYOUT (FLOW)``; family layouts only (every shipped
            preset, a TOML file of tables/places/destinations). ``None``: as each file says.

    Raises:
        UnknownNameError, ParameterError, LayoutError: naming the bad key and value.
    """
    pre = f"{where}: " if where else ""
    if isinstance(layouts, (str, os.PathLike)):
        layouts = [os.fspath(layouts)] if isinstance(layouts, os.PathLike) else [
            s.strip() for s in layouts.split(",")
        ]
    if not isinstance(layouts, Iterable):
        raise ParameterError(f"{pre}invalid layouts: {layouts!r} is not a list of layout names or paths")
    layout_items = list(layouts)
    if not layout_items:
        raise ParameterError(f"{pre}invalid layouts: the list is empty")
    flow_list: list[str | None] = [None] if flows is None else _as_list(flows, f"{pre}invalid flows")
    for f in set(flow_list) - {None, *FLOWS}:
        raise ParameterError(f'{pre}invalid flows: {shown(f)} is not a flow; allowed: "two-way", "one-way"')
    specs: list[LayoutSpec] = []
    for item in layout_items:
        if not isinstance(item, (str, os.PathLike)):
            raise ParameterError(f"{pre}invalid layouts: {item!r} is not a layout name or a path")
        try:
            base = resolve_layout_spec(item, base_dir)
        except ShelfrelayError as e:
            raise type(e)(f"{pre}layouts: {e}") from None
        for flow in flow_list:
            try:
                spec = base if flow is None else base.with_flow(flow)
            except ShelfrelayError as e:
                raise type(e)(f"{pre}flows: {e}") from None
            if any(s.label == spec.label for s in specs):
                raise ParameterError(f"{pre}invalid layouts: {spec.label!r} is given twice")
            specs.append(spec)
    tags = _as_list(strategies, f"{pre}invalid strategies")
    try:
        for t in tags:
            check_allowed(t, python_strategies)
        if base_dir is not None:
            tags = [rebase(t, base_dir) if isinstance(t, str) else t for t in tags]
    except ShelfrelayError as e:
        raise type(e)(f"{pre}strategies: {e}") from None
    valid = _core.strategy_names()
    for t in tags:
        if is_spec(t):
            # A Python strategy by name: loaded here, so a bad name fails before any run.
            try:
                check_strategy_object(load_strategy(t, python_strategies))
            except ShelfrelayError as e:
                raise type(e)(f"{pre}strategies: {e}") from None
        elif t not in valid:
            raise UnknownNameError(
                f'{pre}strategies: unknown strategy "{t}"; valid strategies are: {", ".join(valid)}, '
                f"or a Python strategy as {SPEC_FORMS}"
            )
    robot_counts = parse_robots(robots, f"{pre}invalid robots")
    for spec in specs:
        too_many = [r for r in robot_counts if r > spec.parking]
        if too_many:
            raise ParameterError(
                f"{pre}invalid robots: {max(too_many)} robots but layout {spec.label!r} has only "
                f"{spec.parking} parking places"
            )
    seed_list = parse_seeds(seeds, f"{pre}invalid seeds")
    norm = _normalize_params(params or {}, f"{pre}params")
    grid = Grid(specs, tags, robot_counts, seed_list, norm, title=title)
    if len(grid) > MAX_RUNS:  # arithmetic: nothing of the grid's size is built before this
        raise ParameterError(
            f"{pre}the grid has {len(grid)} runs; the limit is {MAX_RUNS} (split it into several sweeps)"
        )
    _check_param_combos(norm, f"{pre}params")
    return grid


def _order_files_beside(params: Any, folder: Path) -> Any:
    """``params`` with relative order file paths (``orders = "my_orders.csv"``) resolved against
    the sweep file's folder, as layout paths are."""
    if not isinstance(params, Mapping) or "orders" not in params:
        return params
    spec = params["orders"]
    values = spec if isinstance(spec, list) else [spec]
    fixed = [str(folder / v) if isinstance(v, str) and v not in ("batch", "poisson")
             and not Path(v).is_absolute() else v for v in values]
    return {**params, "orders": fixed if isinstance(spec, list) else fixed[0]}


def load_sweep_file(path: str | os.PathLike[str], python_strategies: bool = True) -> Grid:
    """Reads and validates a sweep file (TOML; format in ``docs/sweeps.md``).

    Relative layout and order file paths are resolved against the file's folder. Every error names the file and
    the key. A sweep file that names a Python strategy (``FILE.py:NAME``, ``MODULE:NAME``) runs
    that code: ``python_strategies=False`` refuses it. An empty file is refused.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as e:
        raise ParameterError(f"cannot read sweep file {p}: {e.strerror}") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ParameterError(f"{p}: not a valid TOML file: {e}") from None
    unknown = sorted(set(data) - SWEEP_KEYS)
    if unknown:
        raise ParameterError(
            f"{p}: unknown key {unknown[0]!r}; allowed keys: {', '.join(sorted(SWEEP_KEYS))}"
        )
    if not set(data) - {"title"}:
        raise ParameterError(
            f"{p}: the sweep file sets nothing to run; give at least one of layouts, strategies, robots, "
            'seeds or [params], e.g. layouts = ["paper-1"] and robots = "1-5" (docs/sweeps.md)'
        )
    title = data.get("title", "")
    if not isinstance(title, str):
        raise ParameterError(f"{p}: invalid title: {title!r} is not a string")
    return make_grid(
        layouts=data.get("layouts", DEFAULT_LAYOUTS),
        strategies=data.get("strategies", DEFAULT_STRATEGIES),
        robots=data.get("robots", DEFAULT_ROBOTS),
        seeds=data.get("seeds", DEFAULT_SEEDS),
        params=_order_files_beside(data.get("params", {}), p.parent),
        base_dir=p.parent,
        title=title,
        where=str(p),
        python_strategies=python_strategies,
        flows=data.get("flows"),
    )
