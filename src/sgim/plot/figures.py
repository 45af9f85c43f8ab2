"""The four figures of what a learner did; each takes a learner or a ``Run`` and returns a matplotlib Figure."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors
import numpy as np
import pandas as pd
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from ..exploration import COLUMN_PREFIX
from ..history import request_counts, requests_text
from .sources import Run, as_run, explored_over_time, grids_text

MAX_POINTS = 200_000        # outcomes drawn per panel; above, every k-th one (a 10⁶-movement run stays legible)
EDGE_LEAVES = 100           # leaves per panel up to which the rectangles get a thin white edge
PANELS_PER_ROW = 4
ZERO = "#e6e6e6"            # the colour of a zero interest (most leaves: no recent progress)
LEAVES_GID = "leaves"       # gid of the PolyCollection holding a panel's rectangles


def _cmap(n: int):
    return matplotlib.colormaps["tab10" if n <= 10 else "tab20"]


def _rectangles(part: pd.DataFrame, dim: int) -> np.ndarray:
    """(n, 4, 2) corners of each row's leaf: dims 0–1 of a 2-D (or wider) space; [low, high] × [0, 1] in 1-D."""
    low0, high0 = part["low_0"].to_numpy(), part["high_0"].to_numpy()
    if dim == 1:
        low1, high1 = np.zeros(len(part)), np.ones(len(part))
    else:
        low1, high1 = part["low_1"].to_numpy(), part["high_1"].to_numpy()
    return np.stack([np.stack([low0, low1], 1), np.stack([high0, low1], 1), np.stack([high0, high1], 1),
                     np.stack([low0, high1], 1)], axis=1)


def _interest_norm(values: np.ndarray) -> tuple[mcolors.Normalize, Any]:
    """Interests are mostly exactly 0 and the others span many decades: a log scale from the 2nd percentile of
    the positive ones (below it: the darkest colour), 0 in grey; with negative progresses (``progress="tanh"``)
    a symmetric log scale."""
    finite = values[np.isfinite(values)]
    top = float(np.abs(finite).max()) if finite.size else 0.0
    if not top > 0:
        return mcolors.Normalize(0.0, 1.0), matplotlib.colormaps["viridis"].with_extremes(under=ZERO)
    if finite.min() < 0:
        return mcolors.SymLogNorm(top * 1e-3, vmin=-top, vmax=top), matplotlib.colormaps["coolwarm"]
    low = float(np.quantile(finite[finite > 0], 0.02))
    return mcolors.LogNorm(low if low < top else top / 10, top), matplotlib.colormaps["viridis"].with_extremes(bad=ZERO)


def _space_axes(ax, run: Run, space: str, dim: int) -> None:
    low, high = run.boxes[space]
    ax.set_xlim(low[0], high[0])
    ax.tick_params(labelsize=7)
    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.yaxis.set_major_locator(MaxNLocator(5))
    if dim == 1:
        ax.set_ylim(0, 1)
        ax.set_yticks([])
    else:
        ax.set_ylim(low[1], high[1])


def _layout(fig: Figure, spaces: list[str], dims: dict[str, int], n_panels: int):
    """Axes[space][panel]: bands of ``PANELS_PER_ROW`` panels, one row per space in each band (1-D rows low)."""
    cols = min(n_panels, PANELS_PER_ROW)
    bands = -(-n_panels // cols)
    ratios = [1.0 if dims[s] > 1 else 0.28 for s in spaces] * bands
    inch = fig.get_size_inches()
    grid = fig.add_gridspec(len(ratios), cols, height_ratios=ratios, left=0.5 / inch[0], right=1 - 1.5 / inch[0],
                            bottom=0.95 / inch[1], top=1 - 0.75 / inch[1], hspace=0.55, wspace=0.12)
    return {s: [fig.add_subplot(grid[(p // cols) * len(spaces) + i, p % cols]) for p in range(n_panels)]
            for i, s in enumerate(spaces)}


def interest_map(source: Any, strategies: list[str] | None = None, best: bool = True) -> Figure:
    """The final partition of each outcome space: one panel per strategy, each leaf a rectangle (1-D spaces: an
    interval of a strip) coloured by that strategy's interest there; with ``best``, a last panel colours each
    leaf by its most interesting strategy (grey: every interest 0). A 3-D or wider space shows dims 0–1."""
    run = as_run(source)
    regions = run.regions
    names = list(dict.fromkeys(regions["strategy"])) if strategies is None else list(strategies)
    spaces = list(dict.fromkeys(regions["space"]))
    dims = {s: run.boxes[s][0].size for s in spaces}
    shared = bool((regions.groupby("leaf")["strategy"].nunique() == regions["strategy"].nunique()).all())
    best = best and shared and len(names) > 1
    panels = names + (["best strategy"] if best else [])
    per_row = min(len(panels), PANELS_PER_ROW)
    height = sum(2.9 if dims[s] > 1 else 0.9 for s in spaces) * -(-len(panels) // per_row) + 0.8
    fig = Figure(figsize=(max(3.2 * per_row, 6.4) + 1.6, height))     # a fixed layout: constrained takes seconds here
    axes = _layout(fig, spaces, dims, len(panels))
    colors = _cmap(len(names))
    norm, cmap = _interest_norm(regions["interest"].to_numpy())    # one scale: mode 2 compares every pair
    mappable = None
    for space in spaces:
        part = regions[regions["space"] == space]
        leaves = part.drop_duplicates("leaf")
        edge = ({"edgecolor": "white", "linewidth": 0.4} if len(leaves) <= EDGE_LEAVES
                else {"edgecolor": "face", "linewidth": 0.3})      # edges in the face colour close the seams
        for ax, panel in zip(axes[space], panels, strict=True):
            if panel == "best strategy":
                table = part.pivot(index="leaf", columns="strategy", values="interest").reindex(leaves["leaf"])
                top = table[names].to_numpy()
                winner = np.where(np.nanmax(top, axis=1) > 0, np.nanargmax(np.nan_to_num(top, nan=-np.inf), axis=1),
                                  -1)
                faces = [colors(w) if w >= 0 else ZERO for w in winner]
                shapes = PolyCollection(_rectangles(leaves, dims[space]), facecolors=faces, **edge)
            else:
                mine = part[part["strategy"] == panel]
                shapes = PolyCollection(_rectangles(mine, dims[space]), array=mine["interest"].to_numpy(),
                                        cmap=cmap, norm=norm, **edge)
                mappable = shapes
            shapes.set_gid(LEAVES_GID)
            ax.add_collection(shapes)
            _space_axes(ax, run, space, dims[space])
            ax.set_title(f"{panel} · {space}", fontsize=8)
    if mappable is not None:
        inch = fig.get_size_inches()
        bar = fig.add_axes((1 - 1.1 / inch[0], 0.25, 0.15 / inch[0], 0.5))
        fig.colorbar(mappable, cax=bar, label="interest", extend="min" if isinstance(norm, mcolors.LogNorm)
                     else "neither")
    if best:
        fig.legend(handles=[Patch(color=colors(i), label=n) for i, n in enumerate(names)]
                   + [Patch(color=ZERO, label="all 0")], loc="lower center", ncols=min(len(names) + 1, 5),
                   fontsize=7, title="best strategy", title_fontsize=7, frameon=False)
    n_leaves = ", ".join(f"{s} {regions.loc[regions['space'] == s, 'leaf'].nunique()}" for s in spaces)
    movements = int(run.episodes["movements"].max()) if len(run.episodes) else 0
    fig.suptitle(f"Interest map: {run.label}, {movements} movements\nleaves: {n_leaves}; grey: interest 0",
                 fontsize=10)
    return fig


def _every_kth(part: pd.DataFrame) -> pd.DataFrame:
    return part.iloc[:: -(-len(part) // MAX_POINTS)] if len(part) > MAX_POINTS else part


def outcomes_reached(source: Any) -> Figure:
    """Every outcome produced, coloured by the movement that produced it; a 1-D space plots its value against
    time (movement) instead. At most ``MAX_POINTS`` points per panel (every k-th above)."""
    run = as_run(source)
    spaces = list(run.boxes)
    fig = Figure(figsize=(5.2 * len(spaces) + 1.2, 4.6), layout="constrained")
    axes = fig.subplots(1, len(spaces), squeeze=False)[0]
    last = max(int(run.outcomes["movement"].max()) if len(run.outcomes) else 1, 1)
    norm = mcolors.Normalize(1, last)
    mappable = None
    for ax, space in zip(axes, spaces, strict=True):
        part = _every_kth(run.outcomes[run.outcomes["space"] == space])
        low, high = run.boxes[space]
        size = 4.0 if len(part) < 20_000 else 0.6
        if low.size == 1:
            mappable = ax.scatter(part["value_0"], part["movement"], c=part["movement"], s=size, norm=norm,
                                  cmap="viridis", rasterized=True, linewidths=0)
            ax.set_xlim(low[0], high[0])
            ax.set_ylabel("movement")
        else:
            mappable = ax.scatter(part["value_0"], part["value_1"], c=part["movement"], s=size, norm=norm,
                                  cmap="viridis", rasterized=True, linewidths=0)
            ax.add_patch(matplotlib.patches.Rectangle(low[:2], *(high[:2] - low[:2]), fill=False, lw=0.8,
                                                      ls="--", color="0.4"))
            ax.set_ylabel(f"{space}[1]")
        ax.set_title(f"{space}: {int((run.outcomes['space'] == space).sum())} outcomes", fontsize=9)
        ax.set_xlabel(f"{space}[0]")
    fig.colorbar(mappable, ax=list(axes), label="movement")
    fig.suptitle(f"Outcomes reached ({run.label}); dashed: the space's box", fontsize=10)
    return fig


def demonstrations(source: Any, spaces: list[str] | None = None) -> Figure:
    """The goals for which a teacher was asked, per strategy: one panel per outcome space; a 1-D space plots the
    goal against time. Mimicry records the goal asked; emulation records the demonstrated outcome τd (the
    episode works on it), the teacher's nearest outcome to the goal asked. ``source`` may also be an episodes
    DataFrame (several runs: their goals are pooled); ``spaces`` orders the panels."""
    run = None if isinstance(source, pd.DataFrame) else as_run(source)
    episodes = source if run is None else run.episodes
    label = (f"{', '.join(map(str, episodes['condition'].unique()))}, {episodes['seed'].nunique()} seed(s)"
             if len(episodes) else "no episodes")
    social = episodes[episodes["teacher"].fillna("") != ""]          # a strategy without teacher records ""
    counts = request_counts(episodes)
    answered = social["request"] == "answered" if "request" in social else pd.Series(True, index=social.index)
    spaces = spaces or (list(run.boxes) if run is not None else sorted(set(episodes["outcome_space"]))) or ["(none)"]
    strategies = sorted(social["strategy"].unique(), key=lambda s: (s.split(":", 1)[-1], s))
    teachers = list(dict.fromkeys(social["teacher"].sort_values()))
    colors = _cmap(len(teachers))
    size = 9.0 if len(social) < 2000 else 3.0
    fig = Figure(figsize=(5.2 * len(spaces) + 1.0, 5.6), layout="constrained")
    axes = fig.subplots(1, len(spaces), squeeze=False)[0]
    for ax, space in zip(axes, spaces, strict=True):
        asked = social[social["outcome_space"] == space]
        one_d = "goal_1" not in asked or asked["goal_1"].isna().all()
        for strategy in strategies:
            rows = asked[asked["strategy"] == strategy]
            if rows.empty:
                continue
            teacher = rows["teacher"].iloc[0]
            given = answered[rows.index]
            ax.scatter(rows.loc[given, "goal_0"], (rows["movements"] if one_d else rows["goal_1"])[given], s=size,
                       linewidths=0.8, marker="o" if strategy.startswith("mimic") else "x",
                       color=colors(teachers.index(teacher)), alpha=0.7, label=f"{strategy} ({int(given.sum())})")
            if not given.all():            # requests without a demonstration: the goal asked, in grey
                ax.scatter(rows.loc[~given, "goal_0"], (rows["movements"] if one_d else rows["goal_1"])[~given],
                           s=size, linewidths=0.8, marker="o" if strategy.startswith("mimic") else "x",
                           color="0.6", alpha=0.5, label=f"{strategy}, none given ({int((~given).sum())})")
        ax.set_xlabel(f"{space} goal[0]")
        ax.set_ylabel("movement" if one_d else f"{space} goal[1]")
        ax.set_title(f"{space}: {len(asked)} demonstrations asked", fontsize=9)
        if not len(asked):
            ax.text(0.5, 0.5, "no demonstration asked", ha="center", va="center", transform=ax.transAxes)
        else:
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=2, markerscale=2,
                      frameon=False)
    lines = [f"Demonstrations asked ({label}): o mimic (goal asked), x emulate (outcome shown); colour: teacher, "
             f"grey: no demonstration given"]
    lines += [f"{teacher}: {requests_text(row)}" for teacher, row in counts.iterrows()]
    fig.suptitle("\n".join(lines), fontsize=9)
    return fig


def exploration(source: Any, conditions: list[str] | None = None, grids: Any = None) -> Figure:
    """The share of each outcome space's grid reached over time, per condition: the mean over seeds with the
    interquartile range as band. ``source``: an evaluations DataFrame (``explored_<space>`` columns, several
    conditions and seeds), a ``Run`` or a learner (computed from its outcomes at 20 points in time);
    ``grids`` only labels the figure (a ``Run``/learner brings its own)."""
    if isinstance(source, pd.DataFrame):
        evaluations = source
    else:
        run = as_run(source)
        evaluations = run.evaluations if run.evaluations is not None else explored_over_time(run)
        grids = grids or run.grids
    columns = [c for c in evaluations.columns if c.startswith(COLUMN_PREFIX)]
    if not columns:
        raise ValueError("these evaluations have no explored_<space> columns (records made before exploration "
                         "was measured)")
    order = conditions or list(dict.fromkeys(evaluations["condition"]))
    colors = _cmap(len(order))
    fig = Figure(figsize=(5.5 * len(columns) + 2.6, 4.6), layout="constrained")
    axes = fig.subplots(1, len(columns), squeeze=False)[0]
    for ax, column in zip(axes, columns, strict=True):
        for i, condition in enumerate(order):
            runs = evaluations[evaluations["condition"] == condition].groupby("movements")[column]
            mean = runs.mean()
            ax.plot(mean.index, mean.values, color=colors(i), lw=1.5, label=condition)
            ax.fill_between(mean.index, runs.quantile(0.25).values, runs.quantile(0.75).values, color=colors(i),
                            alpha=0.15, lw=0)
        ax.set_ylim(0, 1)
        ax.set_xlabel("movements")
        ax.set_ylabel("share of cells reached")
        ax.set_title(column.removeprefix(COLUMN_PREFIX), fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    names = [c.removeprefix(COLUMN_PREFIX) for c in columns]
    fig.suptitle(f"Exploration ({evaluations['seed'].nunique()} seed(s); band: interquartile range; "
                 f"{grids_text(grids, names)})", fontsize=10)
    return fig
