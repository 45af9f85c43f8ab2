"""The tables of docs/mujoco.md from a MujocoArm sweep's records: final errors, rank tests on the rare outcome,
and whom SGIM-ACTS asks for what.

    nice -n 10 sgim run configs/mujoco_arm.toml --jobs 2 --no-progress
    python bench/mujoco_results.py results/mujoco_arm            # --rare place (the default)

Prints Markdown: the mean ± std over seeds of each condition's final error per outcome type, the error at
every evaluation (mean over seeds), one-sided Mann–Whitney p-values over seeds that SGIM-ACTS's final error
on the rare outcome is lower than random babbling's and SAGG-RIAC's (and than every other condition's), and
SGIM-ACTS's share of episodes per (outcome space, strategy). The sweep's CPU time is what
``/usr/bin/time -v`` reports for the ``sgim run`` command (user + system, all its worker processes).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd
from scipy.stats import mannwhitneyu

from sgim.experiment import load_runs


def markdown(frame: pd.DataFrame) -> str:
    """A small DataFrame as a Markdown table."""
    header = "| " + " | ".join([frame.index.name or "", *map(str, frame.columns)]) + " |"
    rows = ["| " + " | ".join([str(index), *map(str, row)]) + " |" for index, row in frame.iterrows()]
    return "\n".join([header, "|" + "---|" * (len(frame.columns) + 1), *rows])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory")
    parser.add_argument("--rare", default="place", help="the outcome type random babbling seldom produces")
    args = parser.parse_args()
    evaluations, episodes = load_runs(args.directory, "evaluations"), load_runs(args.directory, "episodes")
    types = [c for c in ("throw", "place", "reach", "mean") if c in evaluations]
    final = evaluations[evaluations["movements"] == evaluations["movements"].max()]
    listed = json.loads((Path(args.directory) / "manifest.json").read_text())["conditions"]
    order = [c if isinstance(c, str) else c["name"] for c in listed]
    order = [c for c in order if c in set(evaluations["condition"])]
    stats = final.groupby("condition")[types].agg(["mean", "std"]).loc[order]
    table = pd.DataFrame({t: [f"{m:.3f} ± {s:.3f}" for m, s in zip(stats[(t, "mean")], stats[(t, "std")],
                                                                     strict=True)] for t in types}, index=order)
    table.index.name = "condition"
    print(f"Final errors at {final['movements'].max()} movements ({final['seed'].nunique()} seeds):\n")
    print(markdown(table))
    curves = evaluations.groupby(["condition", "movements"])["mean"].mean().unstack().loc[order].round(3)
    curves.index.name = "condition (mean error)"
    print("\nMean error at every evaluation:\n")
    print(markdown(curves))
    rank_tests(final, order, args.rare)
    chosen = episodes[episodes["condition"] == "sgim-acts"]
    if len(chosen):
        shares = pd.crosstab(chosen["outcome_space"], chosen["strategy"], normalize="index").round(3)
        shares.index.name = "goal space"
        counts = chosen["outcome_space"].value_counts()
        print(f"\nSGIM-ACTS: share of each goal space's episodes per strategy ({len(chosen)} episodes; "
              + ", ".join(f"{k}: {v}" for k, v in counts.items()) + "):\n")
        print(markdown(shares))


def rank_tests(final: pd.DataFrame, order: list[str], rare: str, learner: str = "sgim-acts") -> None:
    """One-sided Mann–Whitney U over seeds: is ``learner``'s final error on ``rare`` lower than each condition's?"""
    if learner not in order or rare not in final:
        return
    mine = final.loc[final["condition"] == learner, rare].to_numpy()
    rows = []
    for other in [c for c in order if c != learner]:
        theirs = final.loc[final["condition"] == other, rare].to_numpy()
        p = mannwhitneyu(mine, theirs, alternative="less").pvalue
        rows.append((other, f"{theirs.mean():.3f}", f"{p:.2g}"))
    table = pd.DataFrame(rows, columns=["condition", f"its final {rare} error", "p"]).set_index("condition")
    print(f"\nIs {learner}'s final {rare} error ({mine.mean():.3f} over {len(mine)} seeds) lower? One-sided "
          f"Mann–Whitney U over seeds:\n")
    print(markdown(table))


if __name__ == "__main__":
    main()
