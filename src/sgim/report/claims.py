"""The claims C1–C10 of SPEC §5, each tested on the records and reported as holds / does not hold.

Comparisons between conditions use a one-sided Mann–Whitney U test over seeds (final errors, areas under
the curve, falls in error); statements about one condition's choices ("seldom", "rises", "more than") use a
one-sided Wilcoxon signed-rank test over seeds on the per-seed shares; "the same proportion" (C9) a
two-sided one. A claim holds when every part holds at p < ``ALPHA`` (C9: when equality is not rejected).
"Seldom" means below the share a uniform choice among the strategies would give. Each claim carries the
paper's sentence and the statistic (``claim_text.TEXT``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.stats import mannwhitneyu, wilcoxon

from .claim_text import TEXT

ALPHA = 0.05
SGIM = "sgim-acts"
PLACERS = ("mimic:placer", "emulate:placer", "mimic:placer_miscorresponding", "emulate:placer_miscorresponding")
PLACING_GOOD = ("mimic:placer", "emulate:placer", "emulate:placer_miscorresponding")
PLACING_POOR = ("mimic:placer_miscorresponding", "mimic:thrower", "emulate:thrower")
MISC = "mimic:placer_miscorresponding"
THROWER = ("mimic:thrower", "emulate:thrower")
MIMICS = ("mimic:thrower", "mimic:placer", "mimic:placer_miscorresponding")
EMULATED_PLACERS = ("emulate:placer", "emulate:placer_miscorresponding")
NINE = {"random", "sagg-riac", *PLACERS, *THROWER, SGIM}


@dataclass
class Claim:
    """One claim's verdict: True (holds), False (does not hold) or None (not evaluated), with its evidence."""

    key: str
    text: str
    holds: bool | None = None
    summary: str = ""
    details: list[str] = field(default_factory=list)
    sentence: str = ""
    statistic: str = ""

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
    worst, not_below = 0.0, []
    for other in conditions:
        if other == target:
            continue
        p = _less(mine, final.loc[final["condition"] == other, column].to_numpy())
        ok &= p < ALPHA
        worst = max(worst, p)
        if p >= ALPHA:
            not_below.append(other)
        lines.append(f"{target} < {other} ({means[other]:.4f}): p = {p:.2g}")
    lower = [c for c in means.sort_values().index if means[c] < means[target]]
    verdict = [f"rank {len(lower) + 1}/{len(means)}, lower mean: {', '.join(lower)}"] if lower else []
    if not_below:
        verdict.append(f"not significantly below {', '.join(not_below)}")
    lines[0] += "; " + ("; ".join(verdict) if verdict else f"below every other condition, p ≤ {worst:.2g}")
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
                    sgim_strategies: list[str] | None = None,
                    evaluations: pd.DataFrame | None = None) -> list[Claim]:
    """C1–C10 on the final evaluations (one row per run), SGIM-ACTS's episodes and (C7, C8) every evaluation.

    ``sgim_strategies`` is SGIM-ACTS's strategy list (default: the strategies seen in its episodes); without
    ``evaluations``, C7 and C8 are not evaluated.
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
    claims += [
        Claim("C7", "For throwing, SGIM-ACTS has the lowest final error and the lowest area under the error curve."),
        Claim("C8", "Each mimic condition's error falls much less from 1000 movements to the end than SAGG-RIAC's."),
        Claim("C9", "SGIM-ACTS emulates the placer and the miscorresponding placer in the same proportion."),
        Claim("C10", "Among SGIM-ACTS's throwing episodes, autonomous is the most chosen strategy and the thrower's "
                     "strategies are little used."),
    ]
    for claim in claims:
        claim.sentence, claim.statistic = TEXT[claim.key]
    by_key = {c.key: c for c in claims}
    needs = {"C1": NINE, "C2": {"random", "sagg-riac", *PLACERS}, "C3": NINE, "C4": {SGIM}, "C5": {SGIM},
             "C6": {SGIM}, "C7": NINE, "C8": {"sagg-riac", *MIMICS}, "C9": {SGIM}, "C10": {SGIM}}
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
        if set(EMULATED_PLACERS) <= set(strategies) and not by_key["C9"].summary:
            _same_proportion(by_key["C9"], sgim_episodes)
        if set(THROWER) <= set(strategies) and "autonomous" in strategies and not by_key["C10"].summary:
            _throwing_strategies(by_key["C10"], sgim_episodes, strategies)
    if evaluations is not None and not by_key["C7"].summary:
        _best_at_throwing(by_key["C7"], final, evaluations, conditions)
    if evaluations is not None and not by_key["C8"].summary:
        _mimicry_flat(by_key["C8"], evaluations)
    return claims


def area_under_curve(evaluations: pd.DataFrame, column: str) -> pd.DataFrame:
    """Per run: the area under the ``column`` error curve over movements, divided by the budget."""
    def area(run: pd.DataFrame) -> float:
        run = run.sort_values("movements")
        x, y = run["movements"].to_numpy(float), run[column].to_numpy(float)
        return float(np.sum((x[1:] - x[:-1]) * (y[1:] + y[:-1]) / 2) / (x[-1] - x[0])) if len(x) > 1 else float(y[0])
    rows = [{"condition": c, "seed": s, column: area(run)}
            for (c, s), run in evaluations.groupby(["condition", "seed"])]
    return pd.DataFrame(rows)


def _best_at_throwing(claim: Claim, final: pd.DataFrame, evaluations: pd.DataFrame, conditions: list[str]) -> None:
    """C7: lowest final throwing error and lowest area under the throwing-error curve."""
    at_end, end_lines = _lowest(final, "throw", SGIM, conditions)
    speed, auc_lines = _lowest(area_under_curve(evaluations, "throw"), "throw", SGIM, conditions)
    auc_lines = [line.replace("final throw error", "throwing-error area") for line in auc_lines]
    claim.holds = at_end and speed
    claim.details = end_lines + [f"area under the curve: {line}" for line in auc_lines]
    claim.summary = f"final: {end_lines[0]}; area under the curve: {auc_lines[0]}"


def _mimicry_flat(claim: Claim, evaluations: pd.DataFrame) -> None:
    """C8: per type, each mimic condition's fall from 1000 movements to the end is below SAGG-RIAC's and at most
    half of it on average (not evaluated for runs of 1000 movements or fewer: no fall to measure)."""
    if evaluations["movements"].max() <= 1000:
        claim.summary = "not evaluated: the runs end at or before 1000 movements, where the fall is measured from"
        return
    first = evaluations.loc[evaluations["movements"] >= 1000, "movements"].min()    # 1000 when evaluated there
    start = evaluations[evaluations["movements"] == first]
    end = evaluations[evaluations["movements"] == evaluations.groupby(["condition", "seed"])["movements"]
                      .transform("max")]
    columns = [c for c in ("throw", "place") if c in evaluations]
    fall = (start.set_index(["condition", "seed"])[columns] - end.set_index(["condition", "seed"])[columns])
    ok, lines, summary = True, [], []
    for column in columns:
        sagg = fall.loc["sagg-riac", column].to_numpy()
        parts = []
        for mimic in MIMICS:
            mine = fall.loc[mimic, column].to_numpy()
            p = _less(mine, sagg)
            flat = mine.mean() <= 0.5 * sagg.mean()
            ok &= bool(p < ALPHA and flat)
            lines.append(f"{column}: {mimic} falls {mine.mean():.4f}, sagg-riac {sagg.mean():.4f} (p = {p:.2g}; "
                         f"{'at most' if flat else 'more than'} half)")
            parts.append(f"{mimic.split(':')[1]} {mine.mean():.4f}")
        summary.append(f"{column}: sagg-riac falls {sagg.mean():.4f}, mimic " + ", ".join(parts))
    claim.holds, claim.details = ok, lines
    claim.summary = "fall in error from 1000 movements to the end: " + "; ".join(summary)


def _same_proportion(claim: Claim, sgim_episodes: pd.DataFrame) -> None:
    """C9: equal shares of the two emulated placers (two-sided Wilcoxon), with the ratio and its interval."""
    a = _share(sgim_episodes, (EMULATED_PLACERS[0],))
    b = _share(sgim_episodes, (EMULATED_PLACERS[1],))
    diff = (a - b).to_numpy()
    p = 1.0 if np.all(diff == 0) else float(wilcoxon(diff, alternative="two-sided", zero_method="zsplit").pvalue)
    rng = np.random.default_rng(0)                          # the interval is part of the report: reproducible
    picks = rng.integers(0, len(a), size=(2000, len(a)))
    ratios = a.to_numpy()[picks].mean(axis=1) / np.maximum(b.to_numpy()[picks].mean(axis=1), 1e-12)
    low, high = np.percentile(ratios, [2.5, 97.5])
    claim.holds = p >= ALPHA
    claim.summary = (f"emulate:placer {a.mean():.1%}, emulate:placer_miscorresponding {b.mean():.1%} of episodes; "
                     f"ratio {a.mean() / max(b.mean(), 1e-12):.2f} (95 % interval {low:.2f}–{high:.2f}); "
                     f"two-sided p = {p:.2g}")


def _throwing_strategies(claim: Claim, sgim_episodes: pd.DataFrame, strategies: list[str]) -> None:
    """C10: among throwing episodes, autonomous above every other strategy; the thrower's two below 2/7."""
    throwing = sgim_episodes["selected_space"] == "throw"
    shares = {name: _share(sgim_episodes, (name,), throwing) for name in strategies}
    auto = shares["autonomous"]
    ok, lines = True, []
    for name in strategies:
        if name == "autonomous":
            continue
        p = _signed(auto - shares[name], "greater")
        ok &= p < ALPHA
        lines.append(f"autonomous {auto.mean():.1%} > {name} {shares[name].mean():.1%}: p = {p:.2g}")
    uniform = 1.0 / len(strategies)
    thrower = _share(sgim_episodes, THROWER, throwing)
    p_thrower = _signed(thrower - 2 * uniform, "less")
    ok &= p_thrower < ALPHA
    lines.append(f"the thrower's strategies {thrower.mean():.1%} < {2 * uniform:.1%}: p = {p_thrower:.2g}")
    order = sorted(shares, key=lambda n: -shares[n].mean())
    claim.holds, claim.details = ok, lines
    claim.summary = (f"among throwing episodes: {', '.join(f'{n} {shares[n].mean():.1%}' for n in order[:3])}, …; "
                     f"the thrower's strategies {thrower.mean():.1%} (uniform {2 * uniform:.1%}, p = {p_thrower:.2g})")
