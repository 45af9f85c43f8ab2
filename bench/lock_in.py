"""How one (region, strategy) pair captures a run of SGIM-ACTS (issue 20, item 1): a before/after benchmark.

Run by hand (every environment, seeds 0-2, Markdown tables on stdout; MujocoArm needs the mujoco extra):

    nice -n 10 python bench/lock_in.py                              # all scenarios, paper's cosh progress
    nice -n 10 python bench/lock_in.py --env ballarm,mujoco_arm --progress tanh
    python bench/lock_in.py --env person --seeds 0 --movements 2000 --set p1=0.1 --json out.json
    python bench/lock_in.py --report before.json after.json                # saved runs side by side

Each run is SGIM-ACTS with all its strategies (autonomous, mimicry and emulation of every teacher), the default
``sgim.Config`` plus the learner settings of the environment's shipped experiment file, teachers built from seed 0
and the learner from the run's seed. Scenarios: ``ballarm`` (paper's teachers, 8000 movements), ``planar_arm``
(4000), ``mujoco_arm`` (1000), ``armtoolstoys`` (4000), and four BallArm runs with a scripted person ``human``
(κ = 4) answering only its first N requests with the nearest of the thrower's and placer's demonstrations and
declining (``demonstrate`` returns None) afterwards: ``person`` (paper's teachers + human, N = 20),
``person_alone`` (human only, N = 20), ``person_n0`` and ``person_alone_n0`` (N = 0: declines everything).

Measured per run, from the public records only (``learner.history``, ``sgim.snapshot.regions``,
``sgim.evaluate``):

- capture: in the first and last quarter of the episodes, the share of the most chosen (outcome space,
  strategy) pair, and of the most repeated goal (identical goal vector) with its longest run of consecutive
  repeats. A request recorded as autonomous with a teacher (a declined one) is labelled ``declined:<teacher>``;
- the person: requests to ``human``, answered, declined (the person counts them itself), the share of episodes
  that asked it, the requests to the other teachers, and mode 2's probability mass on the human's pairs at the
  end and on average after its last answer;
- mechanisms: max / median progress and the episodes above 1e3 and 1e10; at the end, live leaves, leaves
  narrower than 1e-6 of their space in some dimension ("degenerate"), the share of (leaf, strategy) pairs at the
  minimum interest (weight 0 in modes 2 and 3) and of those with interest exactly 0, the orders of magnitude
  between the largest and smallest positive interest, the share of mode 2's mass on the single top pair; the
  modes' shares, how the mode 2/3 episodes split among pairs, and the share of them drawn in degenerate leaves;
- the trace (skip with ``--no-trace``): after every episode the regions table gives mode 2's distribution
  for the next draw; averaged over the mode 2/3 episodes it gives the expected mass on degenerate leaves, on
  the top pair and on each strategy;
- the final ``sgim.evaluate`` errors and the CPU seconds (``time.process_time``) of each run, trace excluded.

Printed: a summary (mean over seeds per scenario and settings), then one table per aspect with a row per run.
``--progress`` and ``--set KEY=VALUE`` (any ``sgim.Config`` field) rerun the same scenarios with other settings,
e.g. ``--set alpha_p=10`` (bounded cosh) or ``--set p1=0.25 --set p2=0.5`` (more random-mode episodes).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import sgim
from sgim import snapshot
from sgim.experiment.spec import build_environment, build_teachers

NARROW = 1e-6          # a leaf narrower than this share of its space's width in some dimension is degenerate
PERSON = "human"       # the scripted person's name
PERSON_KAPPA = 4.0
PERSON_ANSWERS = 20

# The [environment], [teachers] and [learner] tables of the shipped experiment files (configs/*.toml), copied
# here so that the "after" run uses exactly the "before" settings whatever those files become.
BALLARM = ({"factory": "ballarm", "params": {}}, {"factory": "paper", "seed": 0, "params": {}}, {})
PLANAR_ARM = ({"factory": "planar_arm", "params": {"n_joints": 3, "max_angle": 2.0, "max_gain": 10.0,
                                                   "duration": 0.5}},
              {"factory": "planar_arm", "seed": 0, "params": {"expert_cell": 0.1, "novice_cell": 0.25,
                                                              "novice_noise": 0.1}},
              {"nb_actions": 10})
MUJOCO_ARM = ({"factory": "mujoco_arm", "params": {"threads": 1, "reach_step": 0.3, "benchmark_movements": 200}},
              {"factory": "mujoco_arm", "seed": 0, "params": {}},
              {"nb_actions": 10})
ARMTOOLSTOYS = ({"factory": "armtoolstoys", "params": {"seed": 0}},
                {"factory": "armtoolstoys", "seed": 0, "params": {"stick_cell": 0.15, "hand_cell": 0.1}},
                {"inverse_model": "nn", "simplex_step": 0.05, "local_tolerance": 1.0, "local_scale": 0.01})


class ScriptedPerson(sgim.Teacher):
    """A person who answers its first ``answers`` requests (nearest demonstration) and declines every later one."""

    def __init__(self, name: str, policies: np.ndarray, env: Any, answers: int, kappa: float):
        super().__init__(name, policies, env=env, kappa=kappa)
        self.answers = answers
        self.requests = 0
        self.answered = 0
        self.last_answer_request = 0

    def demonstrate(self, space: str, goal: np.ndarray, rng: np.random.Generator) -> sgim.Demonstration | None:
        """The nearest demonstration while answers remain, else None (declined)."""
        self.requests += 1
        if self.answered >= self.answers:
            return None
        self.answered += 1
        self.last_answer_request = self.requests
        return super().demonstrate(space, goal, rng)


@dataclass
class Scenario:
    """How to build one scenario's environment and teachers, and its learner table and default budget."""

    tables: tuple[dict, dict, dict]
    movements: int
    person: int | None = None          # the person's number of answers (None: no person)
    paper_teachers: bool = True        # with a person: keep the environment's own teachers
    built: dict = field(default_factory=dict)

    def build(self) -> tuple[Any, list]:
        """Environment and fixed teachers (built once), plus a fresh person when the scenario has one."""
        if not self.built:
            env = build_environment(self.tables[0])
            self.built = {"env": env, "teachers": build_teachers(self.tables[1], env)}
        env, teachers = self.built["env"], list(self.built["teachers"])
        if self.person is None:
            return env, teachers
        by_name = {t.name: t for t in teachers}
        policies = np.vstack([by_name["thrower"].policies, by_name["placer"].policies])
        human = ScriptedPerson(PERSON, policies, env, self.person, PERSON_KAPPA)
        return env, [*teachers, human] if self.paper_teachers else [human]


SCENARIOS: dict[str, Scenario] = {
    "ballarm": Scenario(BALLARM, 8000),
    "planar_arm": Scenario(PLANAR_ARM, 4000),
    "mujoco_arm": Scenario(MUJOCO_ARM, 1000),
    "armtoolstoys": Scenario(ARMTOOLSTOYS, 4000),
    "person": Scenario(BALLARM, 8000, person=PERSON_ANSWERS),
    "person_alone": Scenario(BALLARM, 8000, person=PERSON_ANSWERS, paper_teachers=False),
    "person_n0": Scenario(BALLARM, 8000, person=0),
    "person_alone_n0": Scenario(BALLARM, 8000, person=0, paper_teachers=False),
}


# -- the trace: mode 2's distribution before every draw -------------------------------------------------------

def pair_distribution(regions: pd.DataFrame, widths: dict[str, np.ndarray]) -> dict[str, Any]:
    """Mode 2's distribution over the live (leaf, strategy) pairs of a regions table, and what it favours."""
    interest = regions["interest"].to_numpy()
    weights = interest - interest.min()
    total = weights.sum()
    p = weights / total if total > 0 else np.full(len(weights), 1.0 / len(weights))
    narrow = degenerate_rows(regions, widths)
    top = int(np.argmax(p))
    strategies, which = np.unique(regions["strategy"].to_numpy().astype(str), return_inverse=True)
    by_strategy = np.bincount(which, weights=p, minlength=len(strategies))
    leaves = regions["leaf"].to_numpy()
    return {"p_narrow": float(p[narrow].sum()), "p_top": float(p[top]), "n_effective": float(1.0 / np.sum(p * p)),
            "top": f"{regions['space'].iat[top]}/{regions['strategy'].iat[top]}#{int(leaves[top])}",
            "p_undrawable": float(np.mean(weights == 0)) if total > 0 else 0.0,
            "by_strategy": dict(zip(strategies.tolist(), by_strategy.tolist(), strict=True)),
            "narrow_leaves": set(leaves[narrow].tolist())}


def degenerate_rows(regions: pd.DataFrame, widths: dict[str, np.ndarray]) -> np.ndarray:
    """Rows whose leaf is narrower than NARROW of its outcome space's width in some dimension."""
    dim = max(width.size for width in widths.values())
    low = regions[[f"low_{j}" for j in range(dim)]].to_numpy()
    high = regions[[f"high_{j}" for j in range(dim)]].to_numpy()
    space = regions["space"].to_numpy()
    scale = np.full((len(regions), dim), np.nan)
    for name, width in widths.items():
        scale[space == name, : width.size] = width
    with np.errstate(invalid="ignore"):
        return np.any(high - low < NARROW * scale, axis=1)     # NaN beyond a space's dimension: False


class Trace:
    """Callback recording mode 2's distribution before each episode, and the CPU time it costs."""

    def __init__(self, widths: dict[str, np.ndarray]):
        self.widths, self.states, self.cpu = widths, [], 0.0

    def __call__(self, learner: sgim.SGIMACTS) -> None:
        start = time.process_time()
        self.states.append(pair_distribution(snapshot.regions(learner), self.widths))
        self.cpu += time.process_time() - start


# -- measures ------------------------------------------------------------------------------------------------

def pair_labels(history: pd.DataFrame) -> pd.Series:
    """``space/strategy`` per episode (the space the strategy level chose); requests that brought no demonstration
    ``declined:<t>`` (records with a ``request`` column name the strategy asked; older ones record them as
    ``autonomous`` with the teacher asked)."""
    space = history["selected_space"] if "selected_space" in history else history["outcome_space"]
    if "request" in history:
        unanswered = (history["teacher"] != "") & (history["request"] != "answered")
    else:
        unanswered = (history["strategy"] == "autonomous") & (history["teacher"] != "")
    strategy = history["strategy"].where(~unanswered, "declined:" + history["teacher"])
    return space + "/" + strategy


def goal_keys(history: pd.DataFrame) -> list[str]:
    """One exact key per episode's goal (space and every goal value)."""
    goals = history[[c for c in history.columns if c.startswith("goal_")]].to_numpy()
    return [f"{space}:{row.tobytes().hex()}" for space, row in zip(history["outcome_space"], goals, strict=True)]


def longest_run(keys: list[str], key: str) -> int:
    """Longest run of consecutive ``key`` in ``keys``."""
    best = run = 0
    for k in keys:
        run = run + 1 if k == key else 0
        best = max(best, run)
    return best


def capture(history: pd.DataFrame) -> dict[str, Any]:
    """Top pair and top goal in the first and last quarter of the episodes."""
    n = len(history)
    quarter = max(n // 4, 1)
    out: dict[str, Any] = {}
    labels = pair_labels(history).to_numpy()
    change = np.flatnonzero(np.r_[True, labels[1:] != labels[:-1], True])
    longest = int(np.argmax(np.diff(change)))
    out["streak"] = {"pair": str(labels[change[longest]]), "episodes": int(np.diff(change)[longest]),
                     "start": int(change[longest])}
    for name, part in (("first", history.iloc[:quarter]), ("last", history.iloc[n - quarter:])):
        pairs = pair_labels(part).value_counts()
        keys = goal_keys(part)
        goal, repeats = Counter(keys).most_common(1)[0]
        out[name] = {"episodes": len(part), "pair": str(pairs.index[0]), "pair_share": float(pairs.iloc[0] / len(part)),
                     "goal_share": repeats / len(part), "goal_run": longest_run(keys, goal)}
    return out


def mechanisms(history: pd.DataFrame, regions: pd.DataFrame, widths: dict[str, np.ndarray],
               trace: Trace | None) -> dict[str, Any]:
    """Progress scale, degenerate leaves, zero interests, the spread of interests and where modes 2/3 went."""
    prog = history["progress"].to_numpy()
    gamma1 = history["gamma1"].to_numpy()
    interest = regions["interest"].to_numpy()
    positive = interest[interest > 0]
    final = pair_distribution(regions, widths)
    modes = history["mode"].value_counts(normalize=True)
    drawn = history[history["mode"].isin([2, 3])]
    labels = pair_labels(drawn)
    leaf_pairs = (labels + "#" + drawn["leaf"].astype(str)).value_counts()
    out = {
        "progress_max": float(prog.max()), "progress_median": float(np.median(prog)),
        "progress_zero": float(np.mean(prog == 0)),
        "progress_over_1e3": int(np.sum(prog > 1e3)), "progress_over_1e10": int(np.sum(prog > 1e10)),
        "progress_top_share": float(prog.max() / prog.sum()) if prog.sum() > 0 else 0.0,
        "progress_max_episode": int(np.argmax(prog)), "progress_max_gamma1": float(gamma1[np.argmax(prog)]),
        "progress_max_pair": str(pair_labels(history).iat[int(np.argmax(prog))]),
        # γ₁ = 1: no outcome of the goal's type in memory yet, so any outcome gives x ≈ α_p/nbA
        "first_contact": int(np.sum(gamma1 >= 1.0)),
        "first_contact_over_1e10": int(np.sum((gamma1 >= 1.0) & (prog > 1e10))),
        "leaves": int(regions["leaf"].nunique()),
        "degenerate_leaves": int(regions.loc[degenerate_rows(regions, widths), "leaf"].nunique()),
        "pairs": len(regions),
        "pairs_zero": float(np.mean(interest == 0)), "pairs_at_min": float(np.mean(interest == interest.min())),
        "pairs_untried": float(np.mean(regions["count"].to_numpy() == 0)),
        "interest_decades": float(np.log10(positive.max() / positive.min())) if positive.size else 0.0,
        "top_pair": final["top"], "top_pair_mass": final["p_top"], "effective_pairs": final["n_effective"],
        "mode_share": {str(m): float(modes.get(m, 0.0)) for m in (1, 2, 3)},       # str: JSON keys
        "drawn_top_pair": str(labels.value_counts().index[0]) if len(drawn) else "",
        "drawn_top_pair_share": float(labels.value_counts().iloc[0] / len(drawn)) if len(drawn) else 0.0,
        "drawn_top_leaf_pair": str(leaf_pairs.index[0]) if len(drawn) else "",
        "drawn_top_leaf_pair_share": float(leaf_pairs.iloc[0] / len(drawn)) if len(drawn) else 0.0,
        "drawn_split": {str(k): float(v) for k, v in labels.value_counts(normalize=True).head(6).items()},
    }
    if trace is not None and trace.states:
        states = trace.states[: len(history)]          # states[e]: the distribution episode e drew from
        rows = [i for i in drawn.index if i < len(states)]
        # the credited leaf is the drawn one except for emulation (credited where the demonstration landed)
        exact = [i for i in rows if not str(history.at[i, "strategy"]).startswith("emulate:")]
        out["drawn_narrow_exact"] = (float(np.mean([int(history.at[i, "leaf"]) in states[i]["narrow_leaves"]
                                                    for i in exact])) if exact else 0.0)
        out["drawn_narrow_expected"] = float(np.mean([states[i]["p_narrow"] for i in rows])) if rows else 0.0
        out["drawn_top_mass_mean"] = float(np.mean([states[i]["p_top"] for i in rows])) if rows else 0.0
        out["drawn_effective_mean"] = float(np.mean([states[i]["n_effective"] for i in rows])) if rows else 0.0
        out["undrawable_mean"] = float(np.mean([s["p_undrawable"] for s in states]))
        names = sorted({k for s in states for k in s["by_strategy"]})
        out["strategy_mass_mean"] = {k: float(np.mean([states[i]["by_strategy"].get(k, 0.0) for i in rows]))
                                     for k in names} if rows else {}
    return out


def person_measures(history: pd.DataFrame, teachers: list, regions: pd.DataFrame, widths: dict[str, np.ndarray],
                    trace: Trace | None) -> dict[str, Any] | None:
    """Requests to the person (answered, declined) and to the other teachers, and mode 2's mass on its pairs."""
    person = next((t for t in teachers if isinstance(t, ScriptedPerson)), None)
    if person is None:
        return None
    asked = history["teacher"] == person.name
    others = (history["teacher"] != "") & ~asked
    final = pair_distribution(regions, widths)["by_strategy"]
    out = {"requests": int(asked.sum()), "answered": person.answered, "declined": person.requests - person.answered,
           "asked_share": float(asked.mean()), "requests_scripted": int(others.sum()),
           "person_mass_final": sum(v for k, v in final.items() if k.endswith(f":{person.name}"))}
    answered = history["strategy"].str.endswith(f":{person.name}")
    out["person_progress_max"] = float(history.loc[answered, "progress"].max()) if answered.any() else 0.0
    person_pairs = regions[regions["strategy"].str.endswith(f":{person.name}")]
    out["person_interest_max"] = float(person_pairs["interest"].max()) if len(person_pairs) else 0.0
    if trace is not None and trace.states:
        asked_at = np.flatnonzero(asked.to_numpy())
        after = int(asked_at[person.last_answer_request - 1]) + 1 if person.last_answer_request else 0
        states = trace.states[after: len(history)]
        out["person_mass_after_last_answer"] = (float(np.mean([sum(v for k, v in s["by_strategy"].items()
                                                                 if k.endswith(f":{person.name}")) for s in states]))
                                                if states else 0.0)
        out["asked_share_after_last_answer"] = float(asked.iloc[after:].mean()) if after < len(history) else 0.0
    return out


# -- running -------------------------------------------------------------------------------------------------

def run_one(name: str, scenario: Scenario, seed: int, movements: int, overrides: dict[str, Any],
            trace_on: bool) -> dict[str, Any]:
    """One learner: run, measure, evaluate."""
    config = sgim.Config(**{**scenario.tables[2], **overrides})
    env, teachers = scenario.build()
    widths = {k: np.asarray(s.width, dtype=float) for k, s in env.outcome_spaces.items()}
    start = time.process_time()
    learner = sgim.SGIMACTS(env, teachers, config, seed=seed)
    trace = Trace(widths) if trace_on else None
    if trace is not None:
        trace(learner)
    learner.run(movements, callback=trace)
    history = learner.history
    evaluation = sgim.evaluate(learner, env)
    cpu = time.process_time() - start - (trace.cpu if trace is not None else 0.0)
    regions = snapshot.regions(learner)
    return {"scenario": name, "seed": seed, "movements": movements, "episodes": len(history),
            "overrides": overrides, "config": config.to_dict(),
            "capture": capture(history), "mechanisms": mechanisms(history, regions, widths, trace),
            "person": person_measures(history, teachers, regions, widths, trace),
            "evaluation": evaluation, "cpu_seconds": cpu}


def parse_seeds(text: str) -> list[int]:
    """``0-2`` or ``0,1,2``."""
    seeds: list[int] = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        seeds += list(range(int(low), int(high or low) + 1))
    return seeds


def parse_setting(text: str) -> tuple[str, Any]:
    """``key=value`` with a JSON value (a bare word is a string)."""
    key, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"--set needs key=value, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


# -- tables --------------------------------------------------------------------------------------------------

def pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def sci(x: float) -> str:
    return f"{x:.1e}" if x and (abs(x) >= 1e4 or abs(x) < 1e-2) else f"{x:.3g}"


def table(title: str, header: list[str], rows: list[list[str]]) -> str:
    lines = [f"### {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def label(run: dict[str, Any]) -> str:
    extra = ", ".join(f"{k}={v}" for k, v in run["overrides"].items())
    return run["scenario"] + (f" [{extra}]" if extra else "")


def summary(runs: list[dict[str, Any]]) -> str:
    """One row per scenario (and settings): the headline numbers, mean over its seeds."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in runs:
        groups.setdefault(label(r), []).append(r)

    def mean(group: list[dict[str, Any]], get: Callable[[dict[str, Any]], float]) -> float:
        values = [get(r) for r in group]
        values = [v for v in values if v is not None]
        return float(np.mean(values)) if values else float("nan")

    rows = []
    for name, group in groups.items():
        person = group[0]["person"] is not None
        rows.append([name, str(len(group)), pct(mean(group, lambda r: r["capture"]["first"]["pair_share"])),
                     pct(mean(group, lambda r: r["capture"]["last"]["pair_share"])),
                     f"{mean(group, lambda r: r['capture']['streak']['episodes']):.0f}",
                     pct(mean(group, lambda r: r["capture"]["last"]["goal_share"])),
                     f"{mean(group, lambda r: r['mechanisms'].get('drawn_effective_mean')):.1f}",
                     pct(mean(group, lambda r: r["mechanisms"].get("drawn_top_mass_mean"))),
                     pct(mean(group, lambda r: r["mechanisms"]["pairs_at_min"])),
                     pct(mean(group, lambda r: r["mechanisms"].get("drawn_narrow_expected"))),
                     f"{round(mean(group, lambda r: math.log10(max(r['mechanisms']['progress_max'], 1e-300)))):d}",
                     pct(mean(group, lambda r: r["person"].get("asked_share_after_last_answer"))) if person else "–",
                     f"{mean(group, lambda r: r['evaluation']['mean']):.4f}",
                     f"{mean(group, lambda r: r['cpu_seconds']):.1f}"])
    return table("Summary (mean over seeds)",
                 ["run", "seeds", "first ¼ top pair", "last ¼ top pair", "longest streak", "last ¼ top goal",
                  "mode 2/3 effective pairs", "mode 2/3 top-pair mass", "pairs at weight 0 (end)",
                  "mode 2/3 mass on degenerate leaves", "log10 max progress", "asking human after its last answer",
                  "evaluation mean", "CPU s"], rows)


def report(runs: list[dict[str, Any]]) -> str:
    """The Markdown tables of a list of runs."""
    out = [summary(runs)]
    rows = []
    for r in runs:
        c = r["capture"]
        rows.append([label(r), str(r["seed"]),
                     f"{c['first']['pair']} ({pct(c['first']['pair_share'])})",
                     f"{pct(c['first']['goal_share'])} / {c['first']['goal_run']}",
                     f"{c['last']['pair']} ({pct(c['last']['pair_share'])})",
                     f"{pct(c['last']['goal_share'])} / {c['last']['goal_run']}",
                     f"{c['streak']['pair']} ({c['streak']['episodes']} from {c['streak']['start']})"])
    out.append(table("Capture: first and last quarter of the episodes",
                     ["run", "seed", "first ¼: top pair (share)", "first ¼: top goal share / longest run",
                      "last ¼: top pair (share)", "last ¼: top goal share / longest run",
                      "longest streak of one pair (episodes from episode)"], rows))
    rows = []
    for r in runs:
        p = r["person"]
        if p is None:
            continue
        rows.append([label(r), str(r["seed"]), str(p["requests"]), str(p["answered"]), str(p["declined"]),
                     pct(p["asked_share"]), pct(p.get("asked_share_after_last_answer", float("nan"))),
                     str(p["requests_scripted"]), sci(p["person_progress_max"]),
                     sci(p["person_interest_max"]), pct(p["person_mass_final"]),
                     pct(p.get("person_mass_after_last_answer", float("nan")))])
    if rows:
        out.append(table("The scripted person", ["run", "seed", "requests to human", "answered", "declined",
                                                 "episodes asking human", "… after its last answer",
                                                 "requests to scripted teachers",
                                                 "max progress of an answer", "max interest of a human pair",
                                                 "mode-2 mass on human pairs (end)",
                                                 "… mean after its last answer"], rows))
    progress_rows, mapping_rows = [], []
    for r in runs:
        m = r["mechanisms"]
        modes = m["mode_share"]
        progress_rows.append([
            label(r), str(r["seed"]), sci(m["progress_max"]),
            f"{m['progress_max_episode']} (γ₁ {m['progress_max_gamma1']:.2f}, {m['progress_max_pair']})",
            f"{m['first_contact']} / {m['first_contact_over_1e10']}", sci(m["progress_median"]),
            pct(m["progress_zero"]), f"{m['progress_over_1e3']} / {m['progress_over_1e10']}",
            pct(m["progress_top_share"])])
        traced = "drawn_narrow_exact" in m
        mapping_rows.append([
            label(r), str(r["seed"]), f"{m['leaves']} / {m['degenerate_leaves']}", pct(m["pairs_zero"]),
            pct(m["pairs_at_min"]), f"{m['interest_decades']:.0f}", f"{m['top_pair']} ({pct(m['top_pair_mass'])})",
            f"{m['effective_pairs']:.1f} of {m['pairs']}", "/".join(f"{100 * modes[k]:.0f}" for k in "123"),
            f"{m['drawn_top_pair']} ({pct(m['drawn_top_pair_share'])})",
            f"{m['drawn_top_leaf_pair']} ({pct(m['drawn_top_leaf_pair_share'])})",
            f"{pct(m['drawn_narrow_exact'])} / {pct(m['drawn_narrow_expected'])}" if traced else "–",
            pct(m["drawn_top_mass_mean"]) if traced else "–",
            f"{m['drawn_effective_mean']:.1f}" if traced else "–"])
    out.append(table("Progress scale", ["run", "seed", "max progress", "… at episode (γ₁, pair)",
                                        "episodes with γ₁ = 1 / of them > 1e10", "median progress", "progress = 0",
                                        "episodes > 1e3 / > 1e10", "largest progress / sum"], progress_rows))
    out.append(table("Interest mapping and draws",
                     ["run", "seed", "live leaves / degenerate", "pairs interest = 0", "pairs at min (weight 0)",
                      "decades max/min positive interest", "top pair at end (mode-2 mass)",
                      "effective pairs at end (1/Σp²)", "mode 1/2/3 %", "mode 2/3: top pair", "mode 2/3: top leaf pair",
                      "mode 2/3 in degenerate leaves (exact / expected)", "mode 2/3: mean mass of top pair",
                      "mode 2/3: mean effective pairs"], mapping_rows))
    rows = []
    for r in runs:
        ev = ", ".join(f"{k} {v:.3f}" for k, v in r["evaluation"].items())
        rows.append([label(r), str(r["seed"]), str(r["movements"]), ev, f"{r['cpu_seconds']:.1f}"])
    out.append(table("Final evaluation and cost", ["run", "seed", "movements", "sgim.evaluate", "CPU s"], rows))
    return "\n".join(out)


def jsonable(value: Any) -> Any:
    """Plain JSON values (sets become sorted lists, numpy scalars Python numbers)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set):
        return [jsonable(v) for v in (sorted(value) if isinstance(value, set) else value)]
    if isinstance(value, float | np.floating):
        return float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def main(argv: list[str] | None = None, out: Callable[[str], Any] = print) -> list[dict[str, Any]]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default=",".join(SCENARIOS),
                        help=f"comma-separated scenarios among {', '.join(SCENARIOS)} (default: all)")
    parser.add_argument("--seeds", default="0-2", help="learner seeds: '0-2' or '0,1,2' (default 0-2)")
    parser.add_argument("--movements", type=int, help="movements per run (default: each scenario's own)")
    parser.add_argument("--progress", choices=["cosh", "tanh"], help="Config.progress (default: Config's)")
    parser.add_argument("--set", dest="settings", action="append", type=parse_setting, default=[],
                        metavar="KEY=VALUE", help="any other Config field (JSON value), repeatable")
    parser.add_argument("--answers", type=int, help=f"the person's answers in 'person' and 'person_alone' "
                                                     f"(default {PERSON_ANSWERS})")
    parser.add_argument("--no-trace", action="store_true", help="skip the per-episode trace of mode 2's draws")
    parser.add_argument("--json", help="write the raw numbers of every run to this file")
    parser.add_argument("--report", nargs="+", metavar="JSON", help="run nothing: print the tables of runs saved "
                        "with --json (several files, e.g. before and after: labels get the file's name)")
    args = parser.parse_args(argv)
    if args.report:
        runs = []
        for path in args.report:
            with open(path) as f:
                saved = json.load(f)
            for run in saved:
                if len(args.report) > 1:
                    run["scenario"] = f"{Path(path).stem}: {run['scenario']}"
            runs += saved
        out(report(runs))
        return runs
    names = [n.strip() for n in args.env.split(",") if n.strip()]
    unknown = sorted(set(names) - set(SCENARIOS))
    if unknown:
        parser.error(f"unknown scenarios {unknown}; known: {', '.join(SCENARIOS)}")
    overrides = dict(args.settings)
    if args.progress:
        overrides["progress"] = args.progress
    runs = []
    for name in names:
        scenario = SCENARIOS[name]
        if args.answers is not None and scenario.person:
            scenario.person = args.answers
        for seed in parse_seeds(args.seeds):
            run = run_one(name, scenario, seed, args.movements or scenario.movements, overrides, not args.no_trace)
            runs.append(run)
            m, c = run["mechanisms"], run["capture"]
            out(f"<!-- {name} seed {seed}: last quarter {c['last']['pair']} {pct(c['last']['pair_share'])}, "
                f"max progress {sci(m['progress_max'])}, {run['cpu_seconds']:.1f} CPU s -->")
    out(report(runs))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(jsonable(runs), f, indent=1)
    return runs


if __name__ == "__main__":
    main()
