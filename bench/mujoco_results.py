"""The tables of docs/mujoco.md from a MujocoArm sweep's records: final errors, and whom SGIM-ACTS asks for what.

    python bench/mujoco_results.py results/mujoco_arm

Prints Markdown: the mean ± std over seeds of each condition's final error per outcome type, the error at
every evaluation (mean over seeds), and SGIM-ACTS's share of episodes per (outcome space, strategy).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from sgim.experiment import load_runs


def markdown(frame: pd.DataFrame) -> str:
    """A small DataFrame as a Markdown table."""
    header = "| " + " | ".join([frame.index.name or "", *map(str, frame.columns)]) + " |"
    rows = ["| " + " | ".join([str(index), *map(str, row)]) + " |" for index, row in frame.iterrows()]
    return "\n".join([header, "|" + "---|" * (len(frame.columns) + 1), *rows])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory")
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
    chosen = episodes[episodes["condition"] == "sgim-acts"]
    if len(chosen):
        shares = pd.crosstab(chosen["outcome_space"], chosen["strategy"], normalize="index").round(3)
        shares.index.name = "goal space"
        counts = chosen["outcome_space"].value_counts()
        print(f"\nSGIM-ACTS: share of each goal space's episodes per strategy ({len(chosen)} episodes; "
              + ", ".join(f"{k}: {v}" for k, v in counts.items()) + "):\n")
        print(markdown(shares))


if __name__ == "__main__":
    main()
