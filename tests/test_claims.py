"""Claims C7–C10 and the curve check on constructed records: each verdict follows the numbers it is given."""

import numpy as np
import pandas as pd
import pytest

from sgim.report.claims import NINE, SGIM, area_under_curve, evaluate_claims
from sgim.report.curves import curve_check

STRATEGIES = ["autonomous", "emulate:placer", "emulate:placer_miscorresponding", "emulate:thrower", "mimic:placer",
              "mimic:placer_miscorresponding", "mimic:thrower"]
SEEDS = range(8)


def curves(throw_end: dict[str, float], flat: float = 0.0) -> pd.DataFrame:
    """Evaluations at 0, 1000, …, 8000: every error falls linearly from 1 to its end value (plus seed noise);
    mimic conditions fall only by ``flat`` after 1000 movements when ``flat`` is given."""
    rng = np.random.default_rng(0)
    rows = []
    for condition in sorted(NINE):
        for seed in SEEDS:
            end = throw_end.get(condition, 0.1) + 0.001 * rng.random()
            for m in range(0, 9000, 1000):
                value = 1 - (1 - end) * m / 8000
                if flat and condition.startswith("mimic:") and m >= 1000:
                    value = 1 - (1 - end) / 8 - flat * (m - 1000) / 7000
                rows.append({"condition": condition, "seed": seed, "movements": m, "throw": value, "place": value,
                             "mean": value})
    return pd.DataFrame(rows)


def episodes(shares: dict[str, float], space: str = "throw") -> pd.DataFrame:
    """SGIM-ACTS episodes whose strategies come in the given proportions (per seed, jittered)."""
    rng = np.random.default_rng(1)
    rows = []
    for seed in SEEDS:
        weights = np.array([shares.get(s, 0.0) for s in STRATEGIES]) * (1 + 0.1 * rng.random(len(STRATEGIES)))
        for i, strategy in enumerate(rng.choice(STRATEGIES, size=400, p=weights / weights.sum())):
            rows.append({"condition": SGIM, "seed": seed, "movements": 10 * (i + 1), "strategy": strategy,
                         "selected_space": space})
    return pd.DataFrame(rows)


def claims(evaluations: pd.DataFrame, eps: pd.DataFrame) -> dict:
    final = evaluations[evaluations["movements"] == 8000].reset_index(drop=True)
    return {c.key: c for c in evaluate_claims(final, eps, 8000, STRATEGIES, evaluations)}


def test_area_under_a_linear_curve_is_its_mean():
    frame = pd.DataFrame({"condition": "a", "seed": 0, "movements": [0, 1000, 2000], "throw": [1.0, 0.5, 0.0]})
    assert area_under_curve(frame, "throw")["throw"].tolist() == [0.5]


def test_c7_needs_the_lowest_final_throwing_error_and_the_lowest_area():
    uniform = episodes(dict.fromkeys(STRATEGIES, 1.0))
    assert claims(curves({SGIM: 0.01}), uniform)["C7"].holds
    lost = claims(curves({SGIM: 0.01, "sagg-riac": 0.005}), uniform)["C7"]
    assert not lost.holds
    assert "rank 2/9, lower mean: sagg-riac; not significantly below sagg-riac" in lost.summary   # not "p ≤ 1"
    assert "below every other condition" in claims(curves({SGIM: 0.01}), uniform)["C7"].summary


def test_c8_holds_when_mimic_curves_are_flat_after_1000_movements():
    uniform = episodes(dict.fromkeys(STRATEGIES, 1.0))
    assert claims(curves({}, flat=0.01), uniform)["C8"].holds
    assert not claims(curves({}), uniform)["C8"].holds                     # mimicry learns like SAGG-RIAC


def test_c9_holds_for_equal_emulation_shares_and_not_for_a_threefold_difference():
    evaluations = curves({})
    equal = claims(evaluations, episodes(dict.fromkeys(STRATEGIES, 1.0)))["C9"]
    assert equal.holds and "ratio" in equal.summary
    skewed = {**dict.fromkeys(STRATEGIES, 1.0), "emulate:placer": 3.0}
    assert not claims(evaluations, episodes(skewed))["C9"].holds


def test_c10_wants_autonomous_first_and_the_thrower_little_used_for_throwing():
    evaluations = curves({})
    paper = {**dict.fromkeys(STRATEGIES, 1.0), "autonomous": 2.0, "mimic:thrower": 0.5, "emulate:thrower": 0.5}
    assert claims(evaluations, episodes(paper))["C10"].holds
    ours = {**paper, "emulate:thrower": 3.0}
    assert not claims(evaluations, episodes(ours))["C10"].holds


def test_c8_is_not_evaluated_for_runs_that_end_at_1000_movements():
    from sgim.report.claims import Claim, _mimicry_flat

    frame = pd.DataFrame({"condition": "sagg-riac", "seed": 0, "movements": [0, 500, 1000],
                          "throw": [1.0, 0.5, 0.2], "place": [1.0, 0.6, 0.3]})
    claim = Claim("C8", "flat mimicry")
    _mimicry_flat(claim, frame)
    assert claim.holds is None and claim.summary.startswith("not evaluated")


def test_the_curve_check_flags_a_curve_that_rises_at_the_end_by_more_than_a_tenth():
    evaluations = curves({})
    rising = (evaluations["condition"] == "random") & (evaluations["movements"] == 8000)
    evaluations.loc[rising, "place"] = 1.2 * evaluations.loc[
        (evaluations["condition"] == "random") & (evaluations["movements"] == 7000), "place"].to_numpy()
    check = curve_check(evaluations)
    assert len(check) == len(NINE) * 3 and set(check["type"]) == {"throw", "place", "mean"}
    failing = check[~check["passes"]]
    assert list(zip(failing["condition"], failing["type"], strict=True)) == [("random", "place")]
    row = failing.iloc[0]
    assert row["at"] == 7000 and row["ratio"] == pytest.approx(1.2)
    assert curve_check(evaluations, tolerance=1.25)["passes"].all()
    assert curve_check(evaluations[evaluations["movements"] == 0]).empty     # one evaluation: nothing to check
