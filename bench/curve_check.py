"""Does any error curve rise at the end? For every condition and outcome type of a sweep's records, the mean
(over seeds) error at the last evaluation against 1.1 × its minimum over the earlier evaluation points.

Run by hand:  .venv/bin/python bench/curve_check.py results/paper [more directories]

Prints one Markdown row per condition: for each type the minimum over the earlier points (and where), the
final mean, their ratio and ✓ when final ≤ 1.1 × minimum; exits 1 when any row fails.
"""

from __future__ import annotations

import sys

from sgim.experiment.records import load_runs

TOLERANCE = 1.1


def check(directory: str) -> bool:
    """Print the table for one directory; True when every curve passes."""
    evaluations = load_runs(directory, "evaluations")
    curves = evaluations.groupby(["condition", "movements"]).mean(numeric_only=True)
    types = [c for c in ("throw", "place", "mean") if c in evaluations]
    print(f"\n{directory} ({evaluations['seed'].nunique()} seeds)\n")
    print("| condition | " + " | ".join(f"{t}: min earlier → final" for t in types) + " |")
    print("|---|" + "---|" * len(types))
    ok = True
    for condition in evaluations["condition"].unique():
        curve = curves.loc[condition].sort_index()
        cells = []
        for column in types:
            earlier, final = curve[column].iloc[:-1], curve[column].iloc[-1]
            passes = final <= TOLERANCE * earlier.min()
            ok &= bool(passes)
            cells.append(f"{earlier.min():.4f} (at {earlier.idxmin()}) → {final:.4f} (×{final / earlier.min():.2f}) "
                         f"{'✓' if passes else '✗'}")
        print(f"| {condition} | " + " | ".join(cells) + " |")
    return ok


def main() -> None:
    results = [check(directory) for directory in sys.argv[1:]]
    sys.exit(0 if all(results) else 1)


if __name__ == "__main__":
    main()
