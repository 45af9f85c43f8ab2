"""The paper's five figures, drawn from records with matplotlib (Agg backend, PNG files), and the check that
no error curve rises at the end."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import FuncFormatter, NullFormatter

from ..exploration import COLUMN_PREFIX

META = ("condition", "seed", "movements")
CURVE_TOLERANCE = 1.1   # a final error above 1.1 × the curve's earlier minimum counts as a rising curve


def error_columns(evaluations: pd.DataFrame) -> list[str]:
    """The per-type error columns of an evaluations table (everything but the keys, ``mean`` and the explored
    shares)."""
    return [c for c in evaluations.columns if c not in (*META, "mean") and not c.startswith(COLUMN_PREFIX)]


def curve_check(evaluations: pd.DataFrame, tolerance: float = CURVE_TOLERANCE) -> pd.DataFrame:
    """Does any error curve rise at the end? One row per condition and error column (each type, then ``mean``):
    the mean over seeds at the last evaluation (``final``) against its minimum over the earlier evaluations
    (``minimum``, reached at ``at`` movements); ``passes`` when final ≤ ``tolerance`` × minimum. Conditions in
    their order of appearance; empty when the runs have a single evaluation point."""
    columns = [*error_columns(evaluations), "mean"]
    curves = evaluations.groupby(["condition", "movements"], sort=False)[columns].mean()
    rows = []
    for condition in evaluations["condition"].unique():
        curve = curves.loc[condition].sort_index()
        if len(curve) < 2:
            continue
        for column in columns:
            earlier, final = curve[column].iloc[:-1], float(curve[column].iloc[-1])
            minimum = float(earlier.min())
            ratio = final / minimum if minimum > 0 else (1.0 if final == 0 else np.inf)
            rows.append({"condition": condition, "type": column, "minimum": minimum, "at": int(earlier.idxmin()),
                         "final": final, "ratio": ratio, "passes": bool(final <= tolerance * minimum)})
    return pd.DataFrame(rows, columns=["condition", "type", "minimum", "at", "final", "ratio", "passes"])


def _palette(conditions: list[str]) -> dict[str, tuple]:
    cmap = plt.get_cmap("tab10")
    return {c: cmap(i % 10) for i, c in enumerate(conditions)}


def _curves(ax, evaluations: pd.DataFrame, column: str, conditions: list[str], colors: dict) -> None:
    """Mean over seeds per condition, with the interquartile range as band (a ±std band leaves a log axis)."""
    for condition in conditions:
        runs = evaluations[evaluations["condition"] == condition].groupby("movements")[column]
        mean, final = runs.mean(), runs.var().fillna(0.0).iloc[-1]
        ax.plot(mean.index, mean.values, color=colors[condition], lw=1.6, label=f"{condition}  (Δ={final:.1e})")
        ax.fill_between(mean.index, runs.quantile(0.25).values, runs.quantile(0.75).values,
                        color=colors[condition], alpha=0.15, lw=0)
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))   # plain text: the report turns TeX off
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("movements")
    ax.grid(alpha=0.3, which="both")


def plot_error(evaluations: pd.DataFrame, conditions: list[str], path: Path) -> Path:
    """Fig. 'error': mean error over the outcome types, all conditions, with spread over seeds; Δ = final variance."""
    fig, ax = plt.subplots(figsize=(9, 5.5))
    _curves(ax, evaluations, "mean", conditions, _palette(conditions))
    ax.set_ylabel("mean error (average over outcome types)")
    ax.set_title(f"Mean error ({evaluations['seed'].nunique()} seeds; band: interquartile range; "
                 f"Δ = final variance)")
    ax.legend(fontsize=8, loc="upper right", ncol=1)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_error_per_type(evaluations: pd.DataFrame, conditions: list[str], path: Path) -> Path:
    """Fig. 'errorPerTask': the same, one panel per outcome type."""
    columns = error_columns(evaluations)
    fig, axes = plt.subplots(1, len(columns), figsize=(6.5 * len(columns) + 3, 5.5), squeeze=False)
    colors = _palette(conditions)
    for ax, column in zip(axes[0], columns, strict=True):
        _curves(ax, evaluations, column, conditions, colors)
        ax.set_ylabel(f"{column} error")
        ax.set_title(f"{column} outcomes (band: interquartile range)")
    axes[0][-1].legend(fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def shares_over_time(episodes: pd.DataFrame, column: str, bin_width: int) -> pd.DataFrame:
    """Per movement bin (rows) and value of ``column`` (columns): share of episodes, averaged over seeds."""
    frame = episodes.assign(bin=((episodes["movements"] - 1) // bin_width + 1) * bin_width)
    counts = frame.groupby(["seed", "bin", column]).size().unstack(column, fill_value=0)
    shares = counts.div(counts.sum(axis=1), axis=0)
    return shares.groupby(level="bin").mean().fillna(0.0)


def _stacked(shares: pd.DataFrame, title: str, ylabel: str, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 5))
    cmap = plt.get_cmap("tab10")
    ax.stackplot(shares.index, shares.T.values, labels=list(shares.columns),
                 colors=[cmap(i % 10) for i in range(shares.shape[1])], alpha=0.85)
    ax.set_xlim(shares.index.min(), shares.index.max())
    ax.set_ylim(0, 1)
    ax.set_xlabel("movements")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_strategies(episodes: pd.DataFrame, condition: str, bin_width: int, path: Path) -> Path:
    """Fig. 'strat': share of each strategy chosen over time (stacked)."""
    shares = shares_over_time(episodes, "strategy", bin_width)
    return _stacked(shares, f"{condition}: strategy chosen ({episodes['seed'].nunique()} seeds)",
                    "share of episodes", path)


def plot_outcomes(episodes: pd.DataFrame, condition: str, bin_width: int, path: Path) -> Path:
    """Fig. 'outcome': share of each outcome type chosen as goal over time (stacked)."""
    shares = shares_over_time(episodes, "selected_space", bin_width)
    return _stacked(shares, f"{condition}: outcome type chosen ({episodes['seed'].nunique()} seeds)",
                    "share of episodes", path)


def consistency(episodes: pd.DataFrame) -> pd.DataFrame:
    """Share of all episodes for each (outcome type chosen, strategy): rows types, columns strategies."""
    counts = episodes.groupby(["selected_space", "strategy"]).size().unstack("strategy", fill_value=0)
    return counts / counts.values.sum()


def plot_consistency(episodes: pd.DataFrame, condition: str, path: Path) -> Path:
    """Fig. 'concord': share of episodes for each outcome type × strategy × teacher, over the whole history."""
    table = consistency(episodes)
    fig, ax = plt.subplots(figsize=(9, 5))
    cmap = plt.get_cmap("tab10")
    width = 0.8 / table.shape[1]
    x = np.arange(table.shape[0])
    for i, strategy in enumerate(table.columns):
        ax.bar(x + (i - (table.shape[1] - 1) / 2) * width, table[strategy].values * 100, width,
               label=strategy, color=cmap(i % 10))
    ax.set_xticks(x, [f"{space} goals" for space in table.index])
    ax.set_ylabel("% of all episodes")
    ax.set_title(f"{condition}: outcome type × strategy × teacher ({episodes['seed'].nunique()} seeds)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
