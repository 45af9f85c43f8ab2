"""The claims C1–C6 of SPEC §5, each tested on the records and reported as holds / does not hold.

Comparisons between conditions use a one-sided Mann–Whitney U test over seeds (final errors);
statements about one condition's choices ("seldom", "rises", "more than") use a one-sided Wilcoxon
signed-rank test over seeds on the per-seed shares. A claim holds when every part holds at p < ``ALPHA``.
"Seldom" means below the share a uniform choice among the strategies would give.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.stats import mannwhitneyu, wilcoxon

ALPHA = 0.05
SGIM = "sgim-acts"
PLACERS = ("mimic:placer", "emulate:placer", "mimic:placer_miscorresponding", "emulate:placer_miscorresponding")
PLACING_GOOD = ("mimic:placer", "emulate:placer", "emulate:placer_miscorresponding")
PLACING_POOR = ("mimic:placer_miscorresponding", "mimic:thrower", "emulate:thrower")
MISC = "mimic:placer_miscorresponding"
THROWER = ("mimic:thrower", "emulate:thrower")


@dataclass
class Claim:
    """One claim's verdict: True (holds), False (does not hold) or None (not evaluated), with its evidence."""

    key: str
    text: str
    holds: bool | None = None
    summary: str = ""
    details: list[str] = field(default_factory=list)

    def __setattr__(self, name: str, value) -> None:
        if name == "holds" and value is not None:
            value = bool(value)                     # numpy comparisons give np.bool_
        super().__setattr__(name, value)

    @property
    def verdict(self) -> str:
        """'holds', 'does not hold' or 'not evaluated'."""
        return {True: "holds", False: "does not hold", None: "not evaluated"}[self.holds]


def _less(a: np.ndarray, b: np.ndarray) -> float:
    """One-sided Mann–Whitney p-value for 'a tends to be smaller than b'."""
    return float(mannwhitneyu(a, b, alternative="less").pvalue)


def _signed(values: np.ndarray, alternative: str) -> float:
    """One-sided Wilcoxon signed-rank p-value of per-seed differences (1 when all are zero)."""
    values = np.asarray(values, dtype=float)
    if np.all(values == 0):
        return 1.0
    return float(wilcoxon(values, alternative=alternative, zero_method="zsplit").pvalue)


def _lowest(final: pd.DataFrame, column: str, target: str, conditions: list[str]) -> tuple[bool, list[str]]:
    means = final.groupby("condition")[column].mean()
    mine = final.loc[final["condition"] == target, column].to_numpy()
    ok = bool(means.idxmin() == target)
    lines = [f"{target}: final {column} error {means[target]:.4f}; lowest is {means.idxmin()} ({means.min():.4f})"]
    worst = 0.0
    for other in conditions:
        if other == target:
            continue
        p = _less(mine, final.loc[final["condition"] == other, column].to_numpy())
        ok &= p < ALPHA
        worst = max(worst, p)
        lines.append(f"{target} < {other} ({means[other]:.4f}): p = {p:.2g}")
    lines[0] += f"; against every other condition p ≤ {worst:.2g}"
    return ok, lines


def _pairs(final: pd.DataFrame, column: str, better: tuple, worse: tuple) -> tuple[int, list[str]]:
    """How many (good, bad) pairs have good < bad at p < ALPHA, and one line per pair."""
    means = final.groupby("condition")[column].mean()
    significant, lines = 0, []
    for good in better:
        for bad in worse:
            p = _less(final.loc[final["condition"] == good, column].to_numpy(),
                      final.loc[final["condition"] == bad, column].to_numpy())
            significant += p < ALPHA
            lines.append(f"{good} ({means[good]:.4f}) < {bad} ({means[bad]:.4f}): p = {p:.2g}")
    return significant, lines


def _share(episodes: pd.DataFrame, strategies: tuple[str, ...], where: pd.Series | None = None) -> pd.Series:
    """Per seed: share of the (selected) episodes using one of ``strategies``."""
    frame = episodes if where is None else episodes[where]
    hit = frame["strategy"].isin(strategies)
    return hit.groupby(frame["seed"]).mean().reindex(episodes["seed"].unique(), fill_value=0.0)


def evaluate_claims(final: pd.DataFrame, episodes: pd.DataFrame, movements: int,
                    sgim_strategies: list[str] | None = None) -> list[Claim]:
    """C1–C6 on the final evaluations (one row per run) and SGIM-ACTS's episodes.

    ``sgim_strategies`` is SGIM-ACTS's strategy list (default: the strategies seen in its episodes).
    """
    present = set(final["condition"])
    conditions = sorted(present)
    claims = [
        Claim("C1", "SGIM-ACTS has the lowest final mean error of all conditions."),
        Claim("C2", "Throwing: random and SAGG-RIAC do well; mimicking or emulating the placers leaves the "
                    "throwing error high."),
        Claim("C3", "Placing: SGIM-ACTS lowest; mimic:placer, emulate:placer and emulate:placer_miscorresponding "
                    "low; mimic:placer_miscorresponding and the thrower's strategies poor."),
        Claim("C4", "SGIM-ACTS seldom chooses mimic:placer_miscorresponding; its share of autonomous episodes "
                    "rises over time."),
        Claim("C5", "SGIM-ACTS chooses placing goals more than throwing goals by the end."),
        Claim("C6", "For placing goals, SGIM-ACTS seldom asks the thrower and seldom mimics the miscorresponding "
                    "placer."),
    ]
    by_key = {c.key: c for c in claims}
    nine = {"random", "sagg-riac", *PLACERS, *THROWER, SGIM}
    needs = {"C1": nine, "C2": {"random", "sagg-riac", *PLACERS}, "C3": nine, "C4": {SGIM}, "C5": {SGIM},
             "C6": {SGIM}}
    for key, required in needs.items():
        missing = sorted(required - present)
        if missing:
            by_key[key].summary = f"needs conditions {', '.join(missing)}"
    if not by_key["C1"].summary:
        c = by_key["C1"]
        c.holds, c.details = _lowest(final, "mean", SGIM, conditions)
        c.summary = c.details[0]
    if not by_key["C2"].summary:
        c = by_key["C2"]
        significant, c.details = _pairs(final, "throw", ("random", "sagg-riac"), PLACERS)
        c.holds = significant == len(c.details)
        means = final.groupby("condition")["throw"].mean()
        c.summary = (f"throw error: random {means['random']:.4f}, sagg-riac {means['sagg-riac']:.4f}; placers' "
                     f"{min(means[p] for p in PLACERS):.4f}–{max(means[p] for p in PLACERS):.4f}; "
                     f"{significant}/{len(c.details)} comparisons significant")
    if not by_key["C3"].summary:
        c = by_key["C3"]
        lowest, lines = _lowest(final, "place", SGIM, conditions)
        significant, pair_lines = _pairs(final, "place", PLACING_GOOD, PLACING_POOR)
        c.holds, c.details = lowest and significant == len(pair_lines), lines + pair_lines
        c.summary = f"{lines[0]}; good < poor in {significant}/{len(pair_lines)} comparisons"
    sgim_episodes = episodes[episodes["condition"] == SGIM]
    if SGIM in present and not sgim_episodes.empty:
        strategies = sorted(sgim_strategies or sgim_episodes["strategy"].unique())
        uniform = 1.0 / len(strategies)
        quarter = movements / 4
        early = sgim_episodes["movements"] <= quarter
        late = sgim_episodes["movements"] > movements - quarter
        if MISC in strategies:
            c = by_key["C4"]
            misc = _share(sgim_episodes, (MISC,))
            p_misc = _signed(misc - uniform, "less")
            rise = (_share(sgim_episodes, ("autonomous",), late) - _share(sgim_episodes, ("autonomous",), early))
            p_rise = _signed(rise, "greater")
            c.holds = p_misc < ALPHA and p_rise < ALPHA
            c.summary = (f"mimic:placer_miscorresponding share {misc.mean():.1%} (uniform {uniform:.1%}, p = "
                         f"{p_misc:.2g}); autonomous share {_share(sgim_episodes, ('autonomous',), early).mean():.1%} "
                         f"in the first quarter → {_share(sgim_episodes, ('autonomous',), late).mean():.1%} in the "
                         f"last (p = {p_rise:.2g})")
        if "place" in set(sgim_episodes["selected_space"]):
            c = by_key["C5"]
            placing = (sgim_episodes.loc[late, "selected_space"] == "place").groupby(sgim_episodes.loc[late, "seed"])
            share = placing.mean()
            p = _signed(share - 0.5, "greater")
            c.holds = share.mean() > 0.5 and p < ALPHA
            c.summary = f"placing goals in the last quarter: {share.mean():.1%} of episodes (> 50%: p = {p:.2g})"
            if set(THROWER) <= set(strategies) and MISC in strategies:
                c6 = by_key["C6"]
                place = sgim_episodes["selected_space"] == "place"
                thrower = _share(sgim_episodes, THROWER, place)
                misc_place = _share(sgim_episodes, (MISC,), place)
                p_thrower = _signed(thrower - 2 * uniform, "less")
                p_misc = _signed(misc_place - uniform, "less")
                c6.holds = p_thrower < ALPHA and p_misc < ALPHA
                c6.summary = (f"among placing episodes: the thrower's strategies {thrower.mean():.1%} (uniform "
                              f"{2 * uniform:.1%}, p = {p_thrower:.2g}); mimic:placer_miscorresponding "
                              f"{misc_place.mean():.1%} (uniform {uniform:.1%}, p = {p_misc:.2g})")
    return claims
