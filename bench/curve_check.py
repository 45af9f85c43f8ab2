"""Does any error curve rise at the end? For every condition and outcome type of a sweep's records, the mean
(over seeds) error at the last evaluation against 1.1 × its minimum over the earlier evaluation points
(``sgim.report.curves.curve_check``; ``bench/results.py`` puts the same table in docs/results.md).

Run by hand:  .venv/bin/python bench/curve_check.py results/paper [more directories]

Prints one Markdown row per condition: for each type the minimum over the earlier points (and where), the
final mean, their ratio and ✓ when final ≤ 1.1 × minimum; exits 1 when any row fails.
"""

from __future__ import annotations

import sys

import pandas as pd

from sgim.experiment.records import load_runs
from sgim.report.curves import curve_check


def markdown(check: pd.DataFrame) -> str:
    """The check as a Markdown table: one row per condition, one column per outcome type."""
    types = list(dict.fromkeys(check["type"]))
    lines = ["| condition | " + " | ".join(f"{t}: min earlier → final" for t in types) + " |",
             "|---|" + "---|" * len(types)]
    for condition, rows in check.groupby("condition", sort=False):
        cells = [f"{r.minimum:.4f} (at {r.at}) → {r.final:.4f} (×{r.ratio:.2f}) {'✓' if r.passes else '✗'}"
                 for r in rows.itertuples()]
        lines.append(f"| {condition} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def check(directory: str) -> bool:
    """Print the table for one directory; True when every curve passes."""
    evaluations = load_runs(directory, "evaluations")
    table = curve_check(evaluations)
    print(f"\n{directory} ({evaluations['seed'].nunique()} seeds)\n")
    print(markdown(table))
    return bool(table["passes"].all())


def main() -> None:
    results = [check(directory) for directory in sys.argv[1:]]
    sys.exit(0 if all(results) else 1)


if __name__ == "__main__":
    main()
