"""ArmToolsToys: exploration per condition over time (mean ± std over seeds), the final table, teacher use.

Run by hand after ``sgim run configs/armtoolstoys.toml``:

    .venv/bin/python bench/armtoolstoys_exploration.py results/armtoolstoys [--figure docs/figures/x.png]

Reads the evaluation records' ``explored_<module>`` columns (share of the 100 × 100 grid reached by the
object's last position) and prints, per condition, the cells reached at the end (mean ± std over seeds) for
the hand, both sticks and the two toys that can move; then, for SGIM-ACTS, the share of each module's
episodes spent with each strategy (which teacher it asked for which module).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from sgim.experiment.records import load_runs
from sgim.exploration import COLUMN_PREFIX

MODULES = ("hand", "stick1", "stick2", "magnet1", "scratch1")
CELLS = 100 * 100


def cells(evaluations: pd.DataFrame) -> pd.DataFrame:
    """Cells reached per module (the explored share times the grid's 10 000 cells)."""
    out = evaluations[["condition", "seed", "movements"]].copy()
    for module in MODULES:
        out[module] = (evaluations[COLUMN_PREFIX + module] * CELLS).round().astype(int)
    return out


def plot_exploration(reached: pd.DataFrame, conditions: list[str], path: Path) -> Path:
    """One panel per module: cells reached against movements, mean over seeds with a ±1 std band (cut at 0)."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    for ax, module in zip(axes.flat, MODULES, strict=False):
        for i, condition in enumerate(conditions):
            stats = reached[reached.condition == condition].groupby("movements")[module].agg(["mean", "std"])
            spread = stats["std"].fillna(0)
            color = plt.cm.tab10(i % 10)
            ax.plot(stats.index, stats["mean"], color=color, label=condition)
            ax.fill_between(stats.index, (stats["mean"] - spread).clip(lower=0), stats["mean"] + spread,
                            color=color, alpha=0.15, linewidth=0)
        ax.set_title(module)
        ax.set_xlabel("movements")
        ax.set_ylabel("cells reached (of 10 000)")
        ax.set_yscale("symlog", linthresh=10)
        ax.set_ylim(bottom=0, top=max(10.0, ax.get_ylim()[1]))
    handles, labels = axes.flat[0].get_legend_handles_labels()
    axes.flat[-1].axis("off")
    axes.flat[-1].legend(handles, labels, loc="center", title="mean ± 1 std over seeds")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def final_table(reached: pd.DataFrame, conditions: list[str]) -> str:
    """Markdown: per condition, cells reached at the last evaluation, mean ± std over seeds."""
    last = reached[reached.movements == reached.movements.max()]
    rows = ["| condition | seeds | " + " | ".join(MODULES) + " |", "|---" * (len(MODULES) + 2) + "|"]
    for condition in conditions:
        part = last[last.condition == condition]
        values = [f"{part[m].mean():.1f} ± {part[m].std():.1f}" for m in MODULES]
        rows.append(f"| {condition} | {len(part)} | " + " | ".join(values) + " |")
    return "\n".join(rows)


def teacher_use(episodes: pd.DataFrame, condition: str = "sgim-acts") -> str:
    """Markdown: for ``condition``, the share (%) of each module's episodes per strategy, over all seeds."""
    part = episodes[episodes.condition == condition]
    table = pd.crosstab(part["outcome_space"], part["strategy"], normalize="index") * 100
    table = table.loc[[m for m in (*MODULES, *sorted(set(table.index) - set(MODULES))) if m in table.index]]
    counts = part["outcome_space"].value_counts()
    header = "| module | episodes | " + " | ".join(table.columns) + " |"
    rows = [header, "|---" * (len(table.columns) + 2) + "|"]
    for module, shares in table.iterrows():
        rows.append(f"| {module} | {counts[module]} | " + " | ".join(f"{v:.0f}" for v in shares) + " |")
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--figure", type=Path, default=Path("docs/figures/armtoolstoys_exploration.png"))
    args = parser.parse_args()
    evaluations = load_runs(args.results, "evaluations")
    conditions = list(dict.fromkeys(evaluations["condition"]))
    reached = cells(evaluations)
    print(f"figure: {plot_exploration(reached, conditions, args.figure)}\n")
    print(final_table(reached, conditions))
    episodes = load_runs(args.results, "episodes")
    if (episodes.condition == "sgim-acts").any():
        print("\nSGIM-ACTS, share of each module's episodes per strategy (%):\n")
        print(teacher_use(episodes))


if __name__ == "__main__":
    main()
