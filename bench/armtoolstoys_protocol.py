"""The published ArmToolsToys protocol: run it (``configs/armtoolstoys-protocol.toml``), then its tables and figure.

Run by hand:

    nice -n 10 .venv/bin/python bench/armtoolstoys_protocol.py --jobs 2      # sweep (resumable), then the tables
    .venv/bin/python bench/armtoolstoys_protocol.py --no-run                  # the tables of existing records
    .venv/bin/python bench/armtoolstoys_protocol.py --no-run --cells-out CSV  # ... and the cells reached, as CSV
    .venv/bin/python bench/armtoolstoys_protocol.py --no-run --config configs/armtoolstoys-protocol-sgim.toml \
        --also CSV                                # SGIM-ACTS's records beside the baselines' cells from CSV

``--also`` joins the cells reached by another sweep (written by ``--cells-out``, e.g. by another version of sgim
whose records this one does not read) to this sweep's before the tables; with SGIM-ACTS and active model
babbling both present it prints what the teachers add at every evaluation both have.

Prints, from the evaluation records (cells of the 100 × 100 grid reached by each object's last position):
the cells reached per condition at 10 000 and at the last evaluation (mean ± std over seeds), next to the
reference re-implementation's single-seed values at 100 000 movements; the hand's published measure (a 20³
grid over its last (x, y, gripper), from the outcomes records); per object, whether the published direction
holds (active model babbling above random motor babbling and flat random goal babbling, one-sided
Mann–Whitney over seeds); what SGIM-ACTS's teachers add over the same budget; and which teacher it asked for
which module. Draws the exploration over time per condition. With a sweep, prints its CPU-hours (this process
and its workers, ``resource.getrusage``).
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
from scipy.stats import mannwhitneyu

from armtoolstoys_exploration import MODULES, cells, plot_exploration, teacher_use
from sgim.experiment import sweep
from sgim.experiment.records import load_runs, slug
from sgim.experiment.spec import load_toml

CONFIG = Path("configs/armtoolstoys-protocol.toml")
FIGURE = Path("docs/figures/armtoolstoys_protocol.png")
AMB, MOTOR, FRGB, RANDMB = ("active-model-babbling", "random-motor-babbling", "flat-random-goal-babbling",
                          "random-model-babbling")
#: the issue's reference re-implementation, one seed, 100 000 movements (cells of 10 000)
REFERENCE = {
    "random-model-babbling-noise-on-all": (3577, 391, 365, 1, 1),
    "random-model-babbling": (3584, 3608, 3882, 576, 349),
    "active-model-babbling-noise-on-all": (3568, 756, 1127, 1, 3),
    "active-model-babbling": (3571, 5604, 5921, 382, 2944),
}
HAND_CELLS = 20          # the published hand measure: 20 cells per dimension over [-1.5, 1.5]³ of (x, y, gripper)


def cpu_seconds() -> float:
    """CPU-seconds (user + system) of this process and of its finished children."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def at(reached: pd.DataFrame, movements: int) -> pd.DataFrame:
    """Cells reached per (condition, seed) at the evaluation nearest ``movements``."""
    point = reached["movements"].unique()[np.argmin(np.abs(reached["movements"].unique() - movements))]
    return reached[reached["movements"] == point]


def table(reached: pd.DataFrame, conditions: list[str], movements: int, reference: bool) -> str:
    """Markdown: cells per module at ``movements``, mean ± std over seeds (and the reference's, when given)."""
    part = at(reached, movements)
    header = "| condition | seeds | " + " | ".join(MODULES) + " |"
    rows = [header, "|---" * (len(MODULES) + 2) + "|"]
    for condition in conditions:
        values = part[part.condition == condition]
        if values.empty:
            continue
        cells_text = []
        for j, module in enumerate(MODULES):
            text = f"{values[module].mean():.0f} ± {values[module].std():.0f}"
            if reference and condition in REFERENCE:
                text += f" (ref. {REFERENCE[condition][j]})"
            cells_text.append(text)
        rows.append(f"| {condition} | {len(values)} | " + " | ".join(cells_text) + " |")
    return "\n".join(rows)


def hand_cells(path: Path, movements: int) -> int:
    """Cells of the published hand measure (a 20³ grid over [-1.5, 1.5]³ of the hand's last (x, y, gripper))
    reached by the first ``movements`` movements of one run's outcomes record (read one column set at a time:
    a sweep's outcomes hold tens of millions of rows)."""
    hand = pq.read_table(path, columns=["movement", "value_12", "value_13", "value_14"],
                         filters=[("space", "==", "hand"), ("movement", "<=", movements)]).to_pandas()
    last = hand[["value_12", "value_13", "value_14"]].to_numpy()
    index = np.clip(np.floor((last + 1.5) / (3.0 / HAND_CELLS)).astype(int), 0, HAND_CELLS - 1)
    return len(np.unique(np.ravel_multi_index(index.T, (HAND_CELLS,) * 3)))


def hand_grid(results: Path, conditions: list[str], movements: int) -> str:
    """Markdown: the hand's published measure at ``movements`` (mean ± std over seeds)."""
    rows = [f"| condition | hand: cells of {HAND_CELLS ** 3:,} ({HAND_CELLS}³ grid of (x, y, gripper)) |", "|---|---|"]
    for condition in conditions:
        counts = [hand_cells(path, movements)
                  for path in sorted((results / "runs" / slug(condition)).glob("seed-*.outcomes.parquet"))]
        if counts:
            spread = np.std(counts, ddof=1) if len(counts) > 1 else 0.0
            rows.append(f"| {condition} | {np.mean(counts):.0f} ± {spread:.0f} |")
    return "\n".join(rows)


def direction(reached: pd.DataFrame, movements: int) -> str:
    """Markdown: per object, active model babbling against each of the other baselines (one-sided Mann–Whitney
    over seeds: AMB reaches more cells), and the verdict."""
    part = at(reached, movements)
    rows = ["| object | active model babbling | random motor babbling | flat random goals | random model babbling | "
            "p vs motor babbling | p vs flat | p vs random model babbling | published direction |", "|---" * 9 + "|"]
    for module in MODULES:
        value = {c: part.loc[part.condition == c, module].to_numpy() for c in (AMB, MOTOR, FRGB, RANDMB)}
        tests = [mannwhitneyu(value[AMB], value[c], alternative="greater").pvalue for c in (MOTOR, FRGB, RANDMB)]
        above = tests[0] < 0.05 and tests[1] < 0.05
        verdict = "reproduced" if above else "not reproduced"
        rows.append(f"| {module} | {value[AMB].mean():.0f} | {value[MOTOR].mean():.0f} | {value[FRGB].mean():.0f} | "
                    f"{value[RANDMB].mean():.0f} | " + " | ".join(f"{p:.3f}" for p in tests) + f" | {verdict} |")
    return "\n".join(rows)


def teachers_add(reached: pd.DataFrame) -> str:
    """Markdown: SGIM-ACTS against active model babbling per object at every evaluation both have (mean ± std over
    seeds, one-sided Mann–Whitney: SGIM-ACTS reaches more cells)."""
    points = sorted(set(reached.loc[reached.condition == "sgim-acts", "movements"])
                    & set(reached.loc[reached.condition == AMB, "movements"]) - {0})
    rows = ["| movements | object | SGIM-ACTS | active model babbling | random model babbling | p (SGIM-ACTS above) |",
            "|---" * 6 + "|"]
    for movements in points:
        part = reached[reached.movements == movements]
        for module in MODULES:
            value = {c: part.loc[part.condition == c, module].to_numpy() for c in ("sgim-acts", AMB, RANDMB)}
            p = mannwhitneyu(value["sgim-acts"], value[AMB], alternative="greater").pvalue
            texts = [f"{v.mean():.0f} ± {v.std(ddof=1) if len(v) > 1 else 0.0:.0f}" if len(v) else "–"
                     for v in value.values()]
            rows.append(f"| {movements:,} | {module} | " + " | ".join(texts) + f" | {p:.3f} |")
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=CONFIG)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--no-run", action="store_true", help="only the tables and figure of existing records")
    parser.add_argument("--figure", type=Path, default=FIGURE)
    parser.add_argument("--cells-out", type=Path, help="write the cells reached per evaluation to this CSV")
    parser.add_argument("--also", type=Path, help="cells reached by another sweep (a --cells-out CSV), joined")
    args = parser.parse_args()
    experiment, out = load_toml(args.config)
    if not args.no_run:
        cpu, wall = cpu_seconds(), time.perf_counter()
        result = sweep(experiment, out, jobs=args.jobs, show_progress=False)
        cpu, wall = cpu_seconds() - cpu, time.perf_counter() - wall
        print(f"sweep: {len(result.ran)} runs, {len(result.reused)} reused; {wall / 3600:.2f} h of wall clock, "
              f"{cpu / 3600:.2f} CPU-hours (this process and its workers)\n")
    evaluations = load_runs(out, "evaluations")
    conditions = [c for c in experiment.condition_names if c in set(evaluations["condition"])]
    reached = cells(evaluations)
    own = list(conditions), int(reached["movements"].max())
    if args.cells_out:
        reached.to_csv(args.cells_out, index=False)
    if args.also:
        other = pd.read_csv(args.also)
        joined = [c for c in dict.fromkeys(other.condition) if c not in conditions]
        order = [MOTOR, FRGB, RANDMB, AMB]                          # the published order, then any other
        joined.sort(key=lambda c: order.index(c) if c in order else len(order))
        conditions = joined + conditions
        reached = pd.concat([other, reached], ignore_index=True)
    last = int(reached["movements"].max())
    print(f"figure: {plot_exploration(reached, conditions, args.figure)}\n")
    print("Cells reached (of 10 000) at 10 000 movements, mean ± std over seeds:\n\n"
          f"{table(reached, conditions, 10_000, False)}\n")
    print(f"At {last:,} movements (the reference: one seed of the issue's re-implementation):\n\n"
          f"{table(reached, conditions, last, True)}\n")
    print(f"The hand's published measure at {own[1]:,} movements:\n\n{hand_grid(out, *own)}\n")
    if all((reached.condition == c).any() for c in (AMB, MOTOR, FRGB, RANDMB)):
        print(f"Published direction at {last:,} movements:\n\n{direction(reached, last)}\n")
    if (reached.condition == "sgim-acts").any() and (reached.condition == AMB).any():
        print(f"What the teachers add:\n\n{teachers_add(reached)}\n")
    episodes = load_runs(out, "episodes")
    if (episodes.condition == "sgim-acts").any():
        print(f"SGIM-ACTS, share of each module's episodes per strategy (%):\n\n{teacher_use(episodes)}")


if __name__ == "__main__":
    main()
