"""The figures: each metric against the number of robots, as the paper's Figures 8-11.

One panel per layout (configuration), one colour per strategy (and parameter setting); every
finished run is a dot ("runs"), jittered slightly sideways so equal values stay visible, and the
mean over the finished runs is a line with the 95% confidence interval of the mean as error bars
("mean, 95% CI"). In the reproduce figures the paper's Table 3 values, where given, are hollow
diamonds beside ours ("paper (Table 3)"). Drawn with matplotlib's Agg backend (no display needed) at a fixed
size: ``PANEL_WIDTH * panels`` by ``HEIGHT`` inches at ``DPI``.
"""

from __future__ import annotations

import random
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from shelfrelay.experiments.grid import display_name, short_strategy
from shelfrelay.report.stats import mean_ci
from shelfrelay.report.table import METRICS, Metric, param_columns_of
from shelfrelay.simulation import require_extra

__all__ = ["DPI", "HEIGHT", "PANEL_WIDTH", "PAPER_FIGURES", "SWEEP_FIGURES", "draw", "figure_size", "metric_figure",
           "write_figures"]

PANEL_WIDTH = 5.5
HEIGHT = 4.5
DPI = 100

#: File names of the reproduce figures, numbered as in the paper.
PAPER_FIGURES = {
    "T_total": ("fig8_ttotal.png", "Figure 8"),
    "TR": ("fig9_tr.png", "Figure 9"),
    "TRtotal": ("fig10_trtotal.png", "Figure 10"),
    "EU": ("fig11_eu.png", "Figure 11"),
}
#: File names of the sweep figures.
SWEEP_FIGURES = {
    "T_total": ("ttotal.png", ""),
    "TR": ("tr.png", ""),
    "TRtotal": ("trtotal.png", ""),
    "EU": ("eu.png", ""),
}

_TITLES = {
    "T_total": "Total time T_total to complete the distribution task",
    "TR": "Average robot operation time TR",
    "TRtotal": "Total execution time TRtotal of all robots",
    "EU": "Empty runs %EU of all robots",
}


def figure_size(panels: int) -> tuple[int, int]:
    """Width and height in pixels of a figure with this many panels."""
    return round(PANEL_WIDTH * panels * DPI), round(HEIGHT * DPI)


PaperValues = Mapping[tuple[str, str, str, int], float]


#: Figure formats besides PNG (which the report embeds, so it is always written).
FIGURE_FORMATS = ("png", "svg")


def metric_figure(
    rows: Sequence[dict[str, Any]],
    metric: Metric,
    path: str | Path,
    suptitle: str = "",
    paper: PaperValues | None = None,
    params: Sequence[str] | None = None,
    formats: Sequence[str] = ("png",),
) -> Path:
    """Draws one metric against robots, one panel per layout, and writes it as a PNG to ``path``
    (and beside it in every other of ``formats``, e.g. ``fig8_ttotal.svg``).

    ``paper`` maps ``(metric column, strategy, layout, robots)`` to the paper's value
    (:func:`shelfrelay.report.paper.paper_values`); the values of this metric are marked.
    ``params``: the parameter columns that tell the series apart (default: every parameter column
    of the rows).
    """
    out = Path(path)
    fig = draw(rows, metric, suptitle, paper, params)
    fig.savefig(out, format="png", metadata={"Software": None})
    if "svg" in formats:
        fig.savefig(out.with_suffix(".svg"), format="svg", metadata={"Date": None, "Creator": None})
    return out


def require_plotting() -> None:
    """Checks that matplotlib, which the figures need, is installed (the ``shelfrelay[report]``
    extra); ``simulate`` and ``run`` do not need it.

    Raises:
        ShelfrelayError: naming the extra to install.
    """
    require_extra("matplotlib", "report", "the figures of reproduce and sweep need")


def draw(
    rows: Sequence[dict[str, Any]],
    metric: Metric,
    suptitle: str = "",
    paper: PaperValues | None = None,
    params: Sequence[str] | None = None,
) -> Any:
    """The matplotlib ``Figure`` of :func:`metric_figure` (not written anywhere)."""
    require_plotting()
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    pcols = param_columns_of(rows, params)
    layouts = list(dict.fromkeys(r["layout"] for r in rows))
    fig = Figure(figsize=(PANEL_WIDTH * len(layouts), HEIGHT), dpi=DPI, layout="constrained")
    axes = fig.subplots(1, len(layouts), squeeze=False)[0]
    rng = random.Random(0)  # fixed jitter: the same rows give the same picture
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
              "tab:gray", "tab:olive", "tab:cyan"]
    for ax, layout in zip(axes, layouts, strict=True):
        mine = [r for r in rows if r["layout"] == layout]
        series = list(dict.fromkeys((r["strategy"], *(r[p] for p in pcols)) for r in mine))
        k = len(series)
        unfinished = sum(1 for r in mine if not r["finished"])
        all_robots = sorted({r["robots"] for r in mine})
        handles: list[Any] = []
        marked = False
        for i, key in enumerate(series):
            runs = [r for r in mine if (r["strategy"], *(r[p] for p in pcols)) == key and r["finished"]]
            label = short_strategy(key[0]) + "".join(f", {p}={v}" for p, v in zip(pcols, key[1:], strict=True))
            color = colors[i % len(colors)]
            offset = (i - (k - 1) / 2) * 0.12
            xs = [r["robots"] + offset + rng.uniform(-0.04, 0.04) for r in runs]
            ax.scatter(xs, [r[metric.column] for r in runs], s=12, alpha=0.55, color=color, linewidths=0)
            robots = sorted({r["robots"] for r in runs})
            cis = [mean_ci([r[metric.column] for r in runs if r["robots"] == rn]) for rn in robots]
            means = [c.mean for c in cis]
            yerr = [[c.mean - c.low if c.low is not None else 0.0 for c in cis],
                    [c.high - c.mean if c.high is not None else 0.0 for c in cis]]
            ax.errorbar([rn + offset for rn in robots], means, yerr=yerr, fmt="-o", color=color,
                        markersize=4, capsize=3, elinewidth=1.2)
            handles.append(Line2D([], [], color=color, lw=2, label=label))
            given = [(rn, paper[(metric.column, key[0], layout, rn)]) for rn in all_robots
                     if paper is not None and (metric.column, key[0], layout, rn) in paper]
            if given:
                marked = True
                ax.scatter([rn + offset + 0.07 for rn, _ in given], [v for _, v in given], marker="D", s=30,
                           facecolors="white", edgecolors=color, linewidths=1.5, zorder=3)
        title = display_name(layout)
        if unfinished:
            title += f"\n{unfinished} unfinished run(s) not shown"
        ax.set_title(title)
        ax.set_xlabel("number of robots RN")
        ax.set_ylabel(f"{metric.label} [{metric.unit}]")
        ax.set_xticks(all_robots)
        ax.grid(True, alpha=0.3)
        handles.append(Line2D([], [], ls="", marker="o", markersize=4, color="gray", alpha=0.55, label="runs"))
        handles.append(Line2D([], [], ls="-", marker="o", markersize=4, color="gray", label="mean, 95% CI"))
        if marked:
            handles.append(Line2D([], [], ls="", marker="D", markersize=5, markerfacecolor="white",
                                  markeredgecolor="gray", markeredgewidth=1.5, label="paper (Table 3)"))
        ax.legend(handles=handles, fontsize="small")
    if suptitle:
        fig.suptitle(suptitle)
    return fig


def write_figures(
    rows: Sequence[dict[str, Any]],
    out_dir: str | Path,
    names: dict[str, tuple[str, str]] = PAPER_FIGURES,
    paper: PaperValues | None = None,
    params: Sequence[str] | None = None,
    formats: Sequence[str] = ("png",),
) -> list[Path]:
    """Writes one figure per metric into ``out_dir`` (with the paper's values marked when
    ``paper`` is given; SVG beside each PNG when ``formats`` has ``"svg"``); returns the PNGs'
    paths (in metric order)."""
    paths = []
    for m in METRICS:
        file, number = names[m.column]
        title = f"{number}: {_TITLES[m.column]}" if number else _TITLES[m.column]
        paths.append(metric_figure(rows, m, Path(out_dir) / file, title, paper, params, formats))
    return paths


#: The robot states of a time series, in the order they are stacked in :func:`series_figure`.
SERIES_STATES = ("moving", "handling", "waiting", "idle", "parked")


def series_figure(
    series: Sequence[tuple[str, str, int, int, Any]],
    path: str | Path,
    formats: Sequence[str] = ("png",),
) -> Path:
    """One representative run per (layout, strategy) over time: cargo delivered so far (a line,
    right axis) and the robots by state (stacked areas: moving, handling, waiting, idle, parked),
    from the run's :class:`~shelfrelay.world.TimeSeries` (each state's mean over 60 windows of the
    run: states change every few steps). ``series`` holds ``(layout, strategy,
    robots, seed, TimeSeries)``; one panel each, in that order. Writes a PNG to ``path`` (and an
    SVG beside it when ``formats`` has ``"svg"``)."""
    require_plotting()
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    n = len(series)
    cols = 2 if n > 1 else 1
    rows_ = (n + cols - 1) // cols
    fig = Figure(figsize=(PANEL_WIDTH * cols, HEIGHT * 0.8 * rows_), dpi=DPI, layout="constrained")
    axes = fig.subplots(rows_, cols, squeeze=False).ravel()
    colors = {"moving": "tab:blue", "handling": "tab:orange", "waiting": "tab:red", "idle": "tab:gray",
              "parked": "tab:green"}
    for ax, (layout, strategy, robots, seed, ts) in zip(axes, series, strict=False):
        t = ts["t"]
        # States flicker from step to step: draw each state's mean over 60 windows of the run.
        bins = max(1, min(60, len(t)))
        edges = [round(i * len(t) / bins) for i in range(bins + 1)]
        spans = [(a, b) for a, b in zip(edges, edges[1:], strict=False) if b > a]
        mid = [t[(a + b - 1) // 2] for a, b in spans]
        means = {k: [sum(ts[k][a:b]) / (b - a) for a, b in spans] for k in SERIES_STATES}
        ax.stackplot(mid, *[means[k] for k in SERIES_STATES], labels=SERIES_STATES,
                     colors=[colors[k] for k in SERIES_STATES], alpha=0.75)
        ax.set_xlabel("step")
        ax.set_ylabel("robots")
        ax.set_ylim(0, robots)
        ax.set_title(f"{display_name(layout)}, {short_strategy(strategy)}, {robots} robots, seed {seed}",
                     fontsize=9)
        right = ax.twinx()
        right.plot(t, ts["delivered"], color="black", lw=1.5, label="delivered")
        right.set_ylabel("cargo delivered")
        right.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    from matplotlib.lines import Line2D

    handles.append(Line2D([], [], color="black", lw=1.5))
    labels.append("delivered (right axis)")
    fig.legend(handles, labels, loc="outside lower center", ncols=6, fontsize=8)
    fig.suptitle("Robots by state and cargo delivered over time (one run each)")
    out = Path(path)
    fig.savefig(out, format="png", metadata={"Software": None})
    if "svg" in formats:
        fig.savefig(out.with_suffix(".svg"), format="svg", metadata={"Date": None, "Creator": None})
    return out
