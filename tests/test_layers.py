"""The house stays as built: no module imports one in a higher layer, and no two modules import each other in a
circle — counting every import, those inside functions and under ``TYPE_CHECKING`` included.

The layers, lowest first (a module may import its own layer and those below):
the learner's foundations, the learner's three levels (procedures above the policy level) and the learner, then
what sits above it — environments,
teachers, the experiment layer, figures, the report, the web room and the command line.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import sgim

ROOT = Path(sgim.__file__).parent
LAYERS = [
    ["sgim._growable", "sgim.version", "sgim.checks", "sgim.storage"],
    ["sgim.spaces"],
    ["sgim.environment", "sgim.exploration"],
    ["sgim.teacher", "sgim.config"],
    ["sgim.outcome", "sgim.policy", "sgim.flat", "sgim.history", "sgim.requests"],
    ["sgim.procedures"],
    ["sgim.strategy", "sgim.space_choice", "sgim.imgep"],
    ["sgim.learner"],
    ["sgim.evaluation", "sgim.snapshot"],
    ["sgim.envs"],
    ["sgim.teachers"],
    ["sgim.experiment"],
    ["sgim.plot"],
    ["sgim.report"],
    ["sgim.web"],
    ["sgim.cli", "sgim.__main__", "sgim"],
]
LEARNER = ["sgim.strategy", "sgim.outcome", "sgim.policy", "sgim.procedures", "sgim.imgep", "sgim.learner"]
ABOVE_THE_LEARNER = ["sgim.envs", "sgim.teachers", "sgim.experiment", "sgim.plot", "sgim.report", "sgim.web",
                     "sgim.cli"]


def module_name(path: Path) -> str:
    parts = ("sgim", *path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(path): path for path in ROOT.rglob("*.py")}


def imports(name: str) -> set[str]:
    """The sgim modules ``name`` imports anywhere in its source (relative imports resolved)."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package
            for _ in range(node.level - 1):
                base = base.rpartition(".")[0]
            module = ".".join(p for p in (base if node.level else "", node.module or "") if p)
            # ``from pkg import sub`` imports the submodule; ``from pkg import name`` the package (its __init__)
            targets = [f"{module}.{alias.name}" if f"{module}.{alias.name}" in MODULES else module
                       for alias in node.names]
        else:
            continue
        found |= {t for t in targets if t in MODULES}
    return found - {name}


GRAPH = {name: imports(name) for name in MODULES}


def room(name: str) -> str:
    """The layer entry a module belongs to: the longest prefix listed in ``LAYERS``."""
    entries = [entry for layer in LAYERS for entry in layer if name == entry or name.startswith(entry + ".")]
    assert entries, f"{name} is in no layer: add it to LAYERS in {__file__}"
    return max(entries, key=len)


def layer(name: str) -> int:
    return next(i for i, entries in enumerate(LAYERS) if room(name) in entries)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_imports_a_higher_layer(name):
    upward = sorted(target for target in GRAPH[name] if layer(target) > layer(name))
    assert not upward, f"{name} (layer {layer(name)}) imports {upward} from higher layers"


def test_the_learner_imports_nothing_that_sits_above_it():
    for name in MODULES:
        if room(name) in LEARNER:
            above = sorted(t for t in GRAPH[name] if room(t) in ABOVE_THE_LEARNER)
            assert not above, f"the learner's {name} imports {above}"


def cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One circle of ``graph``, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                return [*stack[stack.index(target):], target]
            if target not in state and (found := visit(target)):
                return found
        state[node] = 2
        stack.pop()
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_no_circle_of_modules():
    assert cycle(GRAPH) is None, " → ".join(cycle(GRAPH))


def test_no_circle_of_rooms():
    rooms: dict[str, set[str]] = {}
    for name, targets in GRAPH.items():
        rooms.setdefault(room(name), set()).update(room(t) for t in targets if room(t) != room(name))
    assert cycle(rooms) is None, " → ".join(cycle(rooms))


def test_the_checker_sees_an_upward_import_and_a_circle():
    """The test itself can fail: an import inside a function counts, and a two-module circle is found."""
    source = "def f():\n    from ..experiment import runner\n"
    tree = ast.parse(source)
    assert any(isinstance(node, ast.ImportFrom) and node.level == 2 for node in ast.walk(tree))
    assert cycle({"a": {"b"}, "b": {"a"}}) == ["a", "b", "a"]
    assert layer("sgim.experiment.runner") > layer("sgim.learner")
