"""The ablations of docs/ablations.md: run every configs/ablations/*.toml and tabulate them against the defaults.

Run by hand:  .venv/bin/python bench/ablations.py [--jobs 2] [--write docs/ablations.md]

Each ablation is a ``sgim run`` file that changes one learner value (or the teachers' seed); all use the same
20 seeds as ``make reproduce`` (whose records in results/paper are the reference row; run that first, or this
script runs it). Finished runs are reused, so an interrupted run of this script resumes. For every ablation the table
gives SGIM-ACTS's final errors (mean ± std over seeds), the best other condition's final mean error, and
which claims hold.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sgim.experiment import Experiment, load_toml, paper_conditions, sweep
from sgim.report import build_report

ROOT = Path(__file__).resolve().parents[1]


def summarise(name: str, change: str, out: Path) -> str:
    """One Markdown row: the change, SGIM-ACTS's errors, the best baseline and the verdict of each claim."""
    report = build_report(out)
    table = report.table
    others = table.drop(index="sgim-acts")
    best = min(others.index, key=lambda c: float(others.loc[c, "mean"].split(" ± ")[0]))
    verdicts = " ".join(f"{c.key}{'✓' if c.holds else '✗' if c.holds is False else '?'}" for c in report.claims)
    row = table.loc["sgim-acts"]
    return (f"| {name} | {change} | {row['throw']} | {row['place']} | {row['mean']} | "
            f"{best} {others.loc[best, 'mean']} | {verdicts} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--write", type=Path, default=None, help="Also write the table into this Markdown file "
                                                                  "(between the ablation-table markers).")
    args = parser.parse_args()
    reference = ROOT / "results" / "paper"
    sweep(Experiment(conditions=tuple(paper_conditions())), reference, jobs=args.jobs, show_progress=False)
    rows = [summarise("defaults", "(none: `make reproduce`)", reference)]
    for path in sorted((ROOT / "configs" / "ablations").glob("*.toml")):
        experiment, out = load_toml(path)
        sweep(experiment, ROOT / out, jobs=args.jobs, show_progress=False)
        changes = [f"`{k} = {v}`" for k, v in experiment.learner.items()]
        if experiment.teachers.get("seed", 0) != 0:
            changes.append(f"`teachers.seed = {experiment.teachers['seed']}`")
        change = ", ".join(changes)
        rows.append(summarise(path.stem, change, ROOT / out))
        print(rows[-1], file=sys.stderr)
    header = ["| ablation | change | SGIM-ACTS throw | SGIM-ACTS place | SGIM-ACTS mean | best other condition (mean) "
              "| claims |", "|---|---|---|---|---|---|---|"]
    text = "\n".join(header + rows)
    print(text)
    if args.write:
        doc = args.write.read_text()
        start, end = "<!-- ablation-table -->", "<!-- /ablation-table -->"
        before, _, rest = doc.partition(start)
        _, _, after = rest.partition(end)
        args.write.write_text(f"{before}{start}\n{text}\n{end}{after}")


if __name__ == "__main__":
    main()
