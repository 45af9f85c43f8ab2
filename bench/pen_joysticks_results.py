"""The tables of docs/procedures.md from a PenJoysticks sweep's records: final errors per outcome type, rank tests,
who reaches the game and how fast, whom SGIM-PB asks for what, and the task hierarchy discovered.

    nice -n 10 sgim run configs/pen_joysticks.toml --jobs 2 --no-progress
    python bench/pen_joysticks_results.py results/pen_joysticks

Prints Markdown: the mean ± std over seeds of each condition's final error per type; one-sided Mann–Whitney U
p-values over seeds that SGIM-PB's final error is lower than each other condition's, type by type, and the same
for IM-PB against the three learners without procedures; per condition, how many runs produce the game at all (a
final game error below 1), the area under the game error curve (mean over evaluations: lower is faster) and the
first evaluation at which the mean game error is below 0.1; SGIM-PB's share of each goal space's episodes per
strategy; and the procedure pairs IM-PB and SGIM-PB used most per goal space (``sgim.plot.hierarchy_table``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd
from scipy.stats import mannwhitneyu

from sgim.experiment import load_runs
from sgim.plot import hierarchy_table

TYPES = ("tip", "pen", "draw", "j1", "j2", "game", "mean")
WITHOUT_PROCEDURES = ("random", "sagg-riac", "sgim-acts")


def markdown(frame: pd.DataFrame) -> str:
    """A small DataFrame as a Markdown table."""
    header = "| " + " | ".join([frame.index.name or "", *map(str, frame.columns)]) + " |"
    rows = ["| " + " | ".join([str(index), *map(str, row)]) + " |" for index, row in frame.iterrows()]
    return "\n".join([header, "|" + "---|" * (len(frame.columns) + 1), *rows])


def rank_tests(final: pd.DataFrame, learner: str, others: list[str]) -> pd.DataFrame:
    """p of the one-sided Mann–Whitney U over seeds that ``learner``'s final error is lower, per type and other
    condition (rows: the other conditions)."""
    rows = {}
    for other in others:
        row = {}
        for kind in TYPES:
            mine = final.loc[final["condition"] == learner, kind].to_numpy()
            theirs = final.loc[final["condition"] == other, kind].to_numpy()
            row[kind] = f"{mannwhitneyu(mine, theirs, alternative='less').pvalue:.2g}"
        rows[other] = row
    table = pd.DataFrame(rows).T
    table.index.name = f"{learner} lower than"
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory")
    args = parser.parse_args()
    evaluations, episodes = load_runs(args.directory, "evaluations"), load_runs(args.directory, "episodes")
    last = evaluations["movements"].max()
    final = evaluations[evaluations["movements"] == last]
    listed = json.loads((Path(args.directory) / "manifest.json").read_text())["conditions"]
    order = [c if isinstance(c, str) else c["name"] for c in listed]
    order = [c for c in order if c in set(evaluations["condition"])]
    stats = final.groupby("condition")[list(TYPES)].agg(["mean", "std"]).loc[order]
    table = pd.DataFrame({t: [f"{m:.4f} ± {s:.4f}" for m, s in zip(stats[(t, "mean")], stats[(t, "std")],
                                                                     strict=True)] for t in TYPES}, index=order)
    table.index.name = "condition"
    print(f"Final errors at {last} movements ({final['seed'].nunique()} seeds; mean ± std over seeds):\n")
    print(markdown(table))
    for learner, others in (("sgim-pb", [c for c in order if c != "sgim-pb"]),
                            ("im-pb", [c for c in WITHOUT_PROCEDURES if c in order])):
        if learner in order:
            print(f"\nOne-sided Mann–Whitney U over seeds: is {learner}'s final error lower? (p per type)\n")
            print(markdown(rank_tests(final, learner, others)))
    game = evaluations.pivot_table(index=["condition", "seed"], columns="movements", values="game")
    curve = game.groupby("condition").mean().loc[order]
    below = {c: next((int(m) for m, v in curve.loc[c].items() if v < 0.1), None) for c in order}
    reach = pd.DataFrame({
        "runs producing the game": final.groupby("condition")["game"].apply(lambda e: f"{int((e < 1).sum())} of "
                                                                                    f"{len(e)}").loc[order],
        "game error, area under the curve": game.mean(axis=1).groupby("condition").agg(
            lambda a: f"{a.mean():.3f} ± {a.std():.3f}").loc[order],
        "first evaluation with mean game error < 0.1": [below[c] if below[c] is not None else "never" for c in order],
    })
    reach.index.name = "condition"
    print("\nThe game: who produces it, and how fast the error falls:\n")
    print(markdown(reach))
    aucs = game.mean(axis=1)
    if {"sgim-pb", "im-pb"} <= set(order):
        p = mannwhitneyu(aucs.loc["sgim-pb"], aucs.loc["im-pb"], alternative="less").pvalue
        print(f"\nsgim-pb's area under the game error curve lower than im-pb's: one-sided Mann–Whitney p = {p:.2g}")
    curves = evaluations.groupby(["condition", "movements"])["game"].mean().unstack().loc[order]
    curves = curves[[m for m in curves.columns if m % 5000 == 0 or m in (1000, 2000, 3000)]].round(3)
    curves.index.name = "condition (mean game error)"
    print("\nMean game error over time:\n")
    print(markdown(curves))
    chosen = episodes[episodes["condition"] == "sgim-pb"]
    if len(chosen):
        shares = pd.crosstab(chosen["selected_space"], chosen["strategy"], normalize="index").round(3)
        shares.index.name = "goal space"
        counts = chosen["selected_space"].value_counts()
        print(f"\nSGIM-PB: share of each goal space's episodes per strategy ({len(chosen)} episodes; "
              + ", ".join(f"{k}: {v}" for k, v in counts.items()) + "):\n")
        print(markdown(shares.T))
    for condition in ("im-pb", "sgim-pb"):
        mine = episodes[episodes["condition"] == condition]
        if not len(mine):
            continue
        pairs = hierarchy_table(mine)
        top = pairs.groupby("outcome_space", sort=False).head(3)
        rows = {space: ", ".join(f"({a}, {b}) {s:.0%}" for a, b, s in
                                 part[["procedure_a", "procedure_b", "share"]].itertuples(index=False))
                for space, part in top.groupby("outcome_space", sort=False)}
        totals = pairs.groupby("outcome_space")["episodes"].sum()
        frame = pd.DataFrame({"episodes": totals, "most used procedures (share)": pd.Series(rows)})
        frame.index.name = f"{condition}: goal space"
        print(f"\n{condition}: the procedures whose execution produced the goal's type (all seeds):\n")
        print(markdown(frame))


if __name__ == "__main__":
    main()
