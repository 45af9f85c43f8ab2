"""The documentation runs as written. docs/your-own-environment.md: its Python blocks in order in one namespace,
its module file and TOML through the `sgim run` command it shows. README.md and the other guides: their
Python blocks in order in one namespace, and every TOML block of the docs is a valid `sgim run` file."""

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sgim
from sgim.experiment import load_toml, sweep
from sgim.experiment.records import KINDS

ROOT = Path(__file__).parents[1]
GUIDE = ROOT / "docs" / "your-own-environment.md"
#: documents whose Python blocks run in order in one namespace, each from an empty directory
RUNNABLE = ["README.md", "docs/your-own-teacher.md", "docs/your-own-experiment.md", "docs/seeing-the-learner.md"]
EXPERIMENT = ROOT / "docs" / "your-own-experiment.md"
MODULE = "# mypkg/envs.py"                      # blocks opening with this line make up the guide's module file
MUJOCO = "# needs the mujoco extra"              # this block and those after it need sgim[mujoco]
SMALL = {"seeds": 1, "movements": 200, "eval_every": 100}


def blocks(kind: str, path: Path = GUIDE) -> list[tuple[int, str]]:
    """(line of the block's first code line, code) of every ```kind block of ``path``, in order."""
    text = path.read_text()
    return [(text.count("\n", 0, m.start(2)) + 1, m.group(2))
            for m in re.finditer(r"^```(\w+)\n(.*?)^```$", text, flags=re.M | re.S) if m.group(1) == kind]


def module_source() -> str:
    """The guide's module file mypkg/envs.py: its blocks, joined."""
    return "\n".join(code for _, code in blocks("python") if code.startswith(MODULE))


def code_lines(source: str) -> int:
    """Lines of code: not blank, not a comment, not part of a docstring."""
    docstrings = set()
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        first = body[0] if isinstance(body, list) and body else None
        if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
            docstrings.update(range(first.lineno, first.end_lineno + 1))
    return sum(1 for number, line in enumerate(source.splitlines(), 1)
               if line.strip() and not line.strip().startswith("#") and number not in docstrings)


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    """The reader's project: mypkg/envs.py and puck.toml (at small size), after the guide's console commands."""
    root = tmp_path_factory.mktemp("project")
    (root / "mypkg").mkdir()
    (root / "mypkg" / "__init__.py").write_text("")
    (root / "mypkg" / "envs.py").write_text(module_source())
    toml = blocks("toml")[0][1]
    for key, value in SMALL.items():
        toml, found = re.subn(rf"^{key} = .*$", f"{key} = {value}", toml, count=1, flags=re.M)
        assert found == 1
    (root / "puck.toml").write_text(toml)
    path = f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"
    outputs = []
    for command in [line[2:] for line in blocks("console")[0][1].splitlines() if line.startswith("$ ")]:
        done = subprocess.run(f"{command} --jobs 2 --no-progress", shell=True, cwd=root, capture_output=True,
                              text=True, env={**os.environ, "PATH": path}, timeout=120)
        assert done.returncode == 0, done.stderr
        outputs.append(done.stdout)
    return root, outputs


def run_blocks(selected: list[tuple[int, str]], names: dict, where: Path, path: Path = GUIDE) -> dict:
    """Run the blocks of ``path`` in order in ``names``, from directory ``where``."""
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(where)
        for line, code in selected:
            # padding with newlines makes tracebacks point at the document's own line numbers
            exec(compile("\n" * (line - 1) + code, str(path), "exec"), names)
    return names


def split_blocks() -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """The guide's Python blocks before its MuJoCo section, and those of the MuJoCo section on."""
    python = blocks("python")
    first = next(i for i, (_, code) in enumerate(python) if code.startswith(MUJOCO))
    return python[:first], python[first:]


@pytest.fixture(scope="module")
def namespace(project):
    """The guide's Python blocks (up to its MuJoCo section), run in order in one namespace, from the reader's
    project directory."""
    return run_blocks(split_blocks()[0], {"__name__": "guide"}, project[0])


@pytest.fixture(scope="module")
def mujoco_namespace(namespace, project):
    """The guide's MuJoCo blocks, run after the others in a copy of their namespace."""
    if os.environ.get("CI") != "true":                 # under CI the extra is installed: never skip there
        pytest.importorskip("sgim.envs.mujoco", reason="MuJoCo is not installed (pip install 'sgim[mujoco]')")
    return run_blocks(split_blocks()[1], dict(namespace), project[0])


def test_the_guide_has_only_python_toml_and_console_blocks():
    kinds = re.findall(r"^```(\w*)$", GUIDE.read_text(), flags=re.M)
    assert set(kinds) - {""} == {"python", "toml", "console"}
    assert len(blocks("toml")) == 1 and len(blocks("console")) == 1


def test_python_blocks_run_in_order_and_the_learner_learns(namespace):
    env, learner = namespace["env"], namespace["learner"]
    assert learner.movements == 2000
    errors = sgim.evaluate(learner)
    assert set(errors) == {"rest", "turn", "mean"} and errors["mean"] < 0.05
    assert set(learner.history["strategy"]) <= {"autonomous", "mimic:coach", "emulate:coach", "mimic:replay",
                                                "emulate:replay"}
    assert "rest" in env.execute(learner.infer("rest", [0.5, -0.2]))


def test_the_replayed_teacher_misleads_mimicry_but_not_emulation(namespace):
    env = namespace["env"]
    coach, replay = namespace["puck_teachers"](env, seed=0)
    assert sum("rest" in out for out in namespace["seen"]) < len(replay) / 2    # most perceived pushes fall off
    results = {}
    for strategies in (["mimic:coach"], ["mimic:replay"], ["emulate:replay"]):
        learner = sgim.SGIMACTS(env, [coach, replay], config=sgim.Config(strategies=strategies), seed=0).run(1000)
        results[strategies[0]] = sgim.evaluate(learner)["rest"]
    assert results["mimic:replay"] > 2 * max(results["mimic:coach"], results["emulate:replay"])


def test_the_module_file_is_as_long_as_the_guide_says():
    source = module_source()
    claim = re.search(r"It takes (\d+) lines of\s+code \((\d+) with its two teachers\)", GUIDE.read_text())
    assert claim is not None
    environment = source.split("\n# mypkg/envs.py (continued)")[0]
    assert (code_lines(environment), code_lines(source)) == (int(claim.group(1)), int(claim.group(2)))


def test_the_toml_block_runs_with_the_console_command_and_its_records_read_back(project, namespace):
    root, outputs = project
    assert len(outputs) == 1 and "6 runs done, 0 reused" in outputs[0]
    out = root / "results" / "puck"
    assert (out / "report.md").is_file() and (out / "manifest.json").is_file()
    assert len(list((out / "runs").rglob("*.parquet"))) == len(KINDS) * 6         # episodes, evaluations, ...
    evaluations, episodes = namespace["evaluations"], namespace["episodes"]
    assert len(evaluations) == 6 * 3 and set(evaluations["movements"]) == {0, 100, 200}
    assert episodes.groupby("condition")["movements"].max().eq(200).all()


def test_the_mujoco_section_builds_a_robot_from_mjcf_and_the_learner_learns_it(mujoco_namespace):
    robot, learner = mujoco_namespace["robot"], mujoco_namespace["robot_learner"]
    assert robot.policy_space.dim == 6 and learner.movements == 300
    np.testing.assert_allclose(robot.execute(np.zeros(6))["hand"], [0.9, 1.0], atol=1e-6)
    errors = sgim.evaluate(learner)
    assert set(errors) == {"hand", "top", "mean"} and errors["hand"] < 0.05


@pytest.mark.parametrize("name", RUNNABLE)
def test_the_python_blocks_of_the_readme_and_the_guides_run(name, tmp_path):
    import matplotlib.pyplot as plt

    path = ROOT / name
    python = blocks("python", path)
    assert python, f"{name} has no Python block"
    try:
        names = run_blocks(python, {"__name__": "guide"}, tmp_path, path)
    finally:
        plt.close("all")
    if name == "docs/your-own-teacher.md":                       # the replay repeated the person's run exactly
        assert names["again"].history.equals(names["taught"].history) and len(names["me"]) > 0
        assert names["errors"]["mimic:mirrored"] > 2 * names["errors"]["mimic:placer8"]
    if name == "docs/your-own-experiment.md":
        assert set(names["evaluations"]["movements"]) == {0, 200, 400, 600}


def test_every_toml_block_of_the_docs_is_a_valid_sgim_run_file(tmp_path):
    docs = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    found = 0
    for path in docs:
        for line, toml in blocks("toml", path):
            file = tmp_path / f"{path.stem}-{line}.toml"
            file.write_text(toml)
            load_toml(file)                                      # raises SpecError naming the bad key or value
            found += 1
    assert found >= 3


def test_the_experiment_guide_file_runs_at_a_small_size(tmp_path):
    (_, toml), = blocks("toml", EXPERIMENT)
    file = tmp_path / "my-arm.toml"
    file.write_text(toml.replace("seeds = 10", "seeds = 1").replace("movements = 4000", "movements = 100")
                    .replace("eval_every = 500", "eval_every = 50"))
    experiment, _ = load_toml(file)
    assert experiment.movements == 100 and len(experiment.condition_names) == 5
    result = sweep(experiment, tmp_path / "out", jobs=1, show_progress=False)
    assert len(result.ran) == 5
