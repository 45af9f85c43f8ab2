"""Benchmark, run by hand: explauto's tree goal babbling against sgim's SAGG-RIAC, on BallArm's throwing space.

What it measures. Both libraries learn BallArm's throwing outcome (x, h) only (sgim's BallArm physics on
both sides, θ ∈ [-1, 1]^14, goals in the box [-10, 10] × [0, 10]) for ``--movements`` movements and
``--seeds`` seeds each, and report:

- time per 1000 movements: wall clock of the learning loop only (no imports, set-up or evaluation),
  averaged over the run, and the time of the last 1000 (both libraries get slower as memory grows);
- final throwing error: on sgim's throwing benchmark (``BallArm().benchmark()["throw"]``, 231 goals), each
  goal's inverse-model policy is executed once and scored with sgim's normalised distance (Euclidean /
  box diagonal, clipped at 1); mean over goals, then mean ± std over seeds.

Conditions:

- explauto goal babbling: ``InterestModel.from_configuration(conf, conf.s_dims, 'tree')`` with the
  ``nearest_neighbor`` sensorimotor model (its ``default`` configuration) in a plain ``explauto.Agent``;
  one iteration = one goal, one inverse prediction (nearest neighbour plus Gaussian exploration noise),
  one movement. Evaluated with ``sensorimotor_model.inverse_prediction`` in ``'exploit'`` mode (no noise).
- the same with the sensory effect stored unclipped: explauto's ``Agent.sensory_primitive`` bounds every
  observed s to [s_mins, s_maxs] before storing it, so a ball landing at x = -40 is remembered as landing
  at x = -10; sgim stores the real outcome. This row overrides that hook (explauto documents it as the
  place to override) to show how much of the difference is due to it.
- sgim SAGG-RIAC: ``SGIMACTS(OutcomeSubset(BallArm(), ["throw"]), [], Config(strategies=["autonomous"]))``,
  evaluated with ``sgim.evaluate``.
- references (skip with ``--skip-random``): explauto random motor babbling (``'random'`` interest model on
  the motor dimensions, same sensorimotor model), with and without the clipping, and sgim
  ``strategies=["random"]``.

How it runs. The explauto side needs numpy 1.23 and lives in its own venv, ``.explauto-venv`` at the
repository root (git-ignored), which this script creates with the recipe of shared/peers/explauto.md when
it is missing. The explauto runs happen in one subprocess of that venv, running the code in ``WORKER``
below; it imports sgim's BallArm (``sgim.envs.ballarm``, which needs only numpy and scipy) from ``src/``
without running the packages' ``__init__.py`` (``sgim/__init__.py`` needs pandas, absent there). The sgim
runs happen afterwards in this interpreter: one process computes at a time. Both sides import sgim from
the working tree, so the numbers are those of the code as it is checked out.

    .venv/bin/python bench/explauto_compare.py                       # 5 seeds, 8000 movements
    .venv/bin/python bench/explauto_compare.py --seeds 2 --movements 2000 --skip-random
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import sgim
from sgim.environment import OutcomeSubset

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
DEFAULT_VENV = REPO / ".explauto-venv"
BLOCK = 1000  # movements per timing block

# shared/peers/explauto.md's recipe, step by step (pip runs as ``<venv>/bin/python -m pip``).
INSTALL_STEPS = [
    ["setuptools<58", "wheel"],
    ["--no-build-isolation", "explauto==1.4.0"],
    ["numpy==1.23.5", "scipy==1.11.4", "scikit-learn==1.3.2", "matplotlib==3.8.4", "contourpy==1.2.1"],
]
ALIAS = "import collections, collections.abc; collections.MutableMapping = collections.abc.MutableMapping"
CHECK = ALIAS + "; import explauto, numpy; assert numpy.__version__ == '1.23.5', numpy.__version__"

# Runs inside the explauto venv: python -c WORKER '<json request>'. One JSON line per run on stdout.
WORKER = r'''
import collections, collections.abc
collections.MutableMapping = collections.abc.MutableMapping   # explauto's bundled cma.py needs it
import json, logging, random, sys, time, types, warnings
warnings.simplefilter("ignore", DeprecationWarning)
logging.disable(logging.WARNING)            # "not bootstrapped yet" on the first iterations
request = json.loads(sys.argv[1])
for package in ("sgim", "sgim.envs"):        # import sgim.envs.ballarm without running the packages'
    stub = types.ModuleType(package)         # __init__.py: sgim's needs pandas, absent from this venv
    stub.__path__ = [request["src"] + "/" + package.replace(".", "/")]
    sys.modules[package] = stub
import numpy as np
import scipy
import explauto
from explauto import Agent, Environment, InterestModel, SensorimotorModel
from sgim.envs.ballarm import BallArm


class BallArmThrow(Environment):
    """sgim's BallArm as an explauto Environment: m = θ in [-1, 1]^14, s = the throw (x, h)."""

    def __init__(self):
        self.arm = BallArm()
        box = self.arm.outcome_spaces["throw"]
        Environment.__init__(self, self.arm.policy_space.low, self.arm.policy_space.high, box.low, box.high)

    def compute_motor_command(self, m):
        return np.clip(m, self.conf.m_mins, self.conf.m_maxs)

    def compute_sensori_effect(self, m):
        return self.arm.execute(m)["throw"]


class UnclippedAgent(Agent):
    """explauto's Agent, storing the observed s as it is instead of bounding it to [s_mins, s_maxs]."""

    def sensory_primitive(self, s):
        return s


def run(run_spec, seed, movements, block):
    np.random.seed(seed)
    random.seed(seed)
    env = BallArmThrow()
    conf = env.conf
    expl_dims = conf.s_dims if run_spec["interest"] == "tree" else conf.m_dims
    sm = SensorimotorModel.from_configuration(conf, "nearest_neighbor", "default")
    im = InterestModel.from_configuration(conf, expl_dims, run_spec["interest"])
    agent = (Agent if run_spec["clip"] else UnclippedAgent)(conf, sm, im)
    blocks, cpu, done = [], 0.0, 0
    while done < movements:
        n = min(block, movements - done)
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(n):
            m = agent.produce()
            s = env.update(m, log=False)
            agent.perceive(s)
        blocks.append(time.perf_counter() - t0)
        cpu += time.process_time() - c0
        done += n
    sm.mode = "exploit"                      # what explauto's own Evaluation does: no exploration noise
    space = env.arm.outcome_spaces["throw"]
    goals = env.arm.benchmark()["throw"]
    errors = [float(space.distance(goal, env.update(sm.inverse_prediction(goal), log=False)))
              for goal in goals]
    return {"blocks": blocks, "cpu": cpu, "error": float(np.mean(errors)), "n_goals": len(goals)}


versions = {"explauto": explauto.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "python": sys.version.split()[0]}
print("RESULT " + json.dumps({"versions": versions}), flush=True)
for run_spec in request["runs"]:
    for seed in request["seeds"]:
        result = run(run_spec, seed, request["movements"], request["block"])
        result.update(name=run_spec["name"], seed=seed)
        print("RESULT " + json.dumps(result), flush=True)
'''

EXPLAUTO_RUNS = {
    "goal": [{"name": "explauto tree + NN", "interest": "tree", "clip": True},
             {"name": "explauto tree + NN, s unclipped", "interest": "tree", "clip": False}],
    "random": [{"name": "explauto random motor babbling", "interest": "random", "clip": True},
               {"name": "explauto random, s unclipped", "interest": "random", "clip": False}],
}
SGIM_RUNS = {"goal": [("sgim SAGG-RIAC", "autonomous")], "random": [("sgim random", "random")]}


NOTES = [
    "Not like for like:",
    "- explauto draws a goal and updates its interest tree at every movement; sgim's SAGG-RIAC draws one goal",
    "  per episode of nbA = 10 movements (L⁻¹(goal), then Nelder-Mead mixed with random movements) and updates",
    "  its interest once per episode.",
    "- explauto explores around the nearest neighbour's θ with Gaussian noise (sigma 0.2 in [-1, 1] units);",
    "  its motor babbling also makes a forward prediction (a 14-D nearest-neighbour query) per movement.",
    "- explauto runs every movement through BallArm.execute; sgim's random strategy uses execute_batch",
    "  (10 movements vectorised).",
    "- explauto's Agent stores s clipped to the throwing box (first rows); the 's unclipped' rows store it as",
    "  observed, as sgim does.",
]


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def venv_python(venv: Path) -> Path:
    return venv / "bin" / "python"


def ensure_explauto_venv(venv: Path) -> Path:
    """The venv's python, after creating the venv and installing explauto there if needed."""
    python = venv_python(venv)
    if python.exists() and subprocess.run([python, "-c", CHECK], capture_output=True).returncode == 0:
        return python
    log(f"setting up explauto in {venv} (shared/peers/explauto.md's recipe) ...")
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    for packages in INSTALL_STEPS:
        log(f"  pip install {' '.join(packages)}")
        pip = subprocess.run([python, "-m", "pip", "install", *packages], capture_output=True, text=True)
        if pip.returncode != 0:
            raise SystemExit(f"pip install {' '.join(packages)} failed in {venv}:\n{pip.stdout}\n{pip.stderr}")
    check = subprocess.run([python, "-c", CHECK], capture_output=True, text=True)
    if check.returncode != 0:
        raise SystemExit(f"explauto does not import in {venv} after installing it:\n{check.stderr}")
    return python


def run_explauto(python: Path, runs: list[dict], seeds: list[int], movements: int) -> tuple[dict, list[dict]]:
    """All explauto runs, sequentially, in one subprocess of its venv: (versions, one result per run)."""
    request = {"src": str(SRC), "runs": runs, "seeds": seeds, "movements": movements, "block": BLOCK}
    env = dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
               PYTHONWARNINGS="ignore::DeprecationWarning")
    env.pop("PYTHONPATH", None)
    proc = subprocess.Popen([python, "-c", WORKER, json.dumps(request)], stdout=subprocess.PIPE, text=True, env=env)
    versions, results = {}, []
    assert proc.stdout is not None
    for line in proc.stdout:
        if not line.startswith("RESULT "):
            continue
        record = json.loads(line[len("RESULT "):])
        if "versions" in record:
            versions = record["versions"]
            continue
        results.append(record)
        log(f"  {record['name']:<34} seed {record['seed']}: {sum(record['blocks']):6.2f} s, "
            f"throw error {record['error']:.4f}")
    if proc.wait() != 0:
        raise SystemExit(f"the explauto worker failed (exit code {proc.returncode})")
    return versions, results


def run_sgim(name: str, strategy: str, seed: int, movements: int) -> dict:
    """One sgim run in this interpreter, timed by blocks of ``BLOCK`` movements."""
    env = OutcomeSubset(sgim.envs.BallArm(), ["throw"])
    goals = env.benchmark()["throw"]             # built (and cached) before the clock starts
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=[strategy]), seed=seed)
    blocks, cpu, done = [], 0.0, 0
    while done < movements:
        n = min(BLOCK, movements - done)
        t0, c0 = time.perf_counter(), time.process_time()
        learner.run(n)
        blocks.append(time.perf_counter() - t0)
        cpu += time.process_time() - c0
        done += n
    error = sgim.evaluate(learner, OutcomeSubset(sgim.envs.BallArm(), ["throw"]))["throw"]
    return {"name": name, "seed": seed, "blocks": blocks, "cpu": cpu, "error": error, "n_goals": len(goals)}


def summarise(results: list[dict], movements: int) -> dict[str, dict]:
    """Per condition: mean ± std over seeds of the time per 1000 movements, last block's time and error."""
    table: dict[str, dict] = {}
    for name in dict.fromkeys(r["name"] for r in results):
        rows = [r for r in results if r["name"] == name]
        per_1000 = np.array([sum(r["blocks"]) / movements * 1000 for r in rows])
        cpu_1000 = np.array([r["cpu"] / movements * 1000 for r in rows])
        last = np.array([r["blocks"][-1] for r in rows])
        errors = np.array([r["error"] for r in rows])
        table[name] = {"time": (per_1000.mean(), per_1000.std()), "cpu": cpu_1000.mean(),
                       "last": (last.mean(), last.std()), "error": (errors.mean(), errors.std()),
                       "seeds": len(rows), "n_goals": sorted({r["n_goals"] for r in rows})}
    return table


def print_report(table: dict[str, dict], versions: dict, args: argparse.Namespace) -> None:
    goals = sorted({n for row in table.values() for n in row["n_goals"]})
    last_size = args.movements - (args.movements - 1) // BLOCK * BLOCK
    print(f"\nBallArm throwing space (x, h): {args.movements} movements, {args.seeds} seeds (0..{args.seeds - 1}), "
          f"benchmark of {'/'.join(map(str, goals))} goals")
    print(f"explauto {versions.get('explauto')} (numpy {versions.get('numpy')}, scipy {versions.get('scipy')}, "
          f"Python {versions.get('python')}) vs sgim {sgim.__version__} (numpy {np.__version__})\n")
    header = (f"{'condition':<34} {'s / 1000 movements':>19} {'cpu s / 1000':>12} "
              f"{f's, last {last_size}':>16}  {'throw error':>17}")
    print(header)
    print("-" * len(header))
    for name, row in table.items():
        (t, ts), (la, las), (e, es) = row["time"], row["last"], row["error"]
        print(f"{name:<34} {t:>11.3f} ± {ts:<5.3f} {row['cpu']:>12.3f} {la:>8.3f} ± {las:<5.3f}  "
              f"{e:>8.4f} ± {es:.4f}")
    print("(mean ± std over seeds; wall clock of the learning loop only; error = mean normalised distance)\n")
    for kind, explauto_name, sgim_name in (("goal babbling", "explauto tree + NN", "sgim SAGG-RIAC"),
                                           ("random motor babbling", "explauto random motor babbling",
                                            "sgim random")):
        if explauto_name in table and sgim_name in table:
            ratio = table[explauto_name]["time"][0] / table[sgim_name]["time"][0]
            print(f"time ratio explauto / sgim, {kind}: {ratio:.1f}x")
    print()
    print("\n".join(NOTES))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 per condition (default 5)")
    parser.add_argument("--movements", type=int, default=8000, help="movements per run (default 8000)")
    parser.add_argument("--skip-random", action="store_true", help="skip the random motor babbling references")
    parser.add_argument("--venv", type=Path, default=DEFAULT_VENV, help=f"explauto's venv (default {DEFAULT_VENV})")
    args = parser.parse_args()
    if args.seeds < 1 or args.movements < 1:
        parser.error("--seeds and --movements must be >= 1")
    kinds = ["goal"] if args.skip_random else ["goal", "random"]
    seeds = list(range(args.seeds))

    python = ensure_explauto_venv(args.venv.resolve())
    log(f"explauto runs ({python}):")
    versions, results = run_explauto(python, [r for k in kinds for r in EXPLAUTO_RUNS[k]], seeds, args.movements)
    log("sgim runs (this interpreter):")
    for kind in kinds:
        for name, strategy in SGIM_RUNS[kind]:
            for seed in seeds:
                record = run_sgim(name, strategy, seed, args.movements)
                results.append(record)
                log(f"  {name:<34} seed {seed}: {sum(record['blocks']):6.2f} s, throw error {record['error']:.4f}")
    order = [name for k in kinds for name in [r["name"] for r in EXPLAUTO_RUNS[k]] + [n for n, _ in SGIM_RUNS[k]]]
    table = summarise(sorted(results, key=lambda r: order.index(r["name"])), args.movements)
    print_report(table, versions, args)


if __name__ == "__main__":
    main()
