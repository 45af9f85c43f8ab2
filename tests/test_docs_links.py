"""The documentation points at things that exist: every relative link (and its #anchor), every backticked
repository path (`src/...`, `docs/...`, `tests/...`, `bench/...`, `configs/...`) and every backticked
`sgim.<name>` in README.md and docs/**/*.md."""

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
PATH = re.compile(r"`((?:src|docs|tests|bench|configs)/[^`\s]*)[^`]*`")
NAME = re.compile(r"`(sgim(?:\.[A-Za-z_]\w*)+)")
FENCE = re.compile(r"^```.*?^```$", flags=re.M | re.S)


def prose(path: Path) -> str:
    """The file's text without its fenced code blocks (a link in a code block is not a link)."""
    return FENCE.sub("", path.read_text())


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped (letters of any script, digits, '_' and '-'
    kept), each space a hyphen."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())    # a link's text only
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    """The anchors of a Markdown file's headings (a repeated heading gets -1, -2, ... as on GitHub)."""
    seen: dict[str, int] = {}
    result = set()
    for heading in re.findall(r"^#{1,6} (.+)$", prose(path), flags=re.M):
        base = slug(heading)
        count = seen.get(base, 0)
        seen[base] = count + 1
        result.add(base if count == 0 else f"{base}-{count}")
    return result


def relative(path: Path) -> str:
    return str(path.relative_to(ROOT))


def test_the_documentation_is_found():
    names = {relative(p) for p in DOCS}
    assert {"README.md", "docs/decisions.md", "docs/results.md", "docs/your-own-environment.md",
            "docs/your-own-teacher.md", "docs/your-own-experiment.md"} <= names


@pytest.mark.parametrize("doc", DOCS, ids=relative)
def test_relative_links_and_their_anchors_resolve(doc):
    broken = []
    for target in LINK.findall(prose(doc)):
        if re.match(r"^[a-z]+:", target):                     # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        linked = (doc.parent / file).resolve() if file else doc
        if not linked.exists():
            broken.append(f"{target}: no such file")
        elif anchor and linked.suffix == ".md" and anchor not in anchors(linked):
            broken.append(f"{target}: no heading #{anchor} in {relative(linked)}")
    assert not broken, f"{relative(doc)}: " + "; ".join(broken)


@pytest.mark.parametrize("doc", DOCS, ids=relative)
def test_backticked_repository_paths_exist(doc):
    missing = [path for path in PATH.findall(doc.read_text())
               if not any(ROOT.glob(path.rstrip("/").split(":")[0]))]
    assert not missing, f"{relative(doc)} names paths that do not exist: {missing}"


def resolves(name: str) -> bool:
    """Whether ``sgim.a.b.c`` is a module or an attribute chain reachable from one."""
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError as exc:
            if exc.name and not exc.name.startswith("sgim"):  # an optional dependency is missing: cannot tell
                return True
            continue
        for attribute in parts[cut:]:
            if not hasattr(obj, attribute):
                return False
            obj = getattr(obj, attribute)
        return True
    return False


@pytest.mark.parametrize("doc", DOCS, ids=relative)
def test_backticked_sgim_names_exist(doc):
    missing = sorted({name for name in NAME.findall(doc.read_text()) if not resolves(name)})
    assert not missing, f"{relative(doc)} names what sgim does not have: {missing}"


def test_a_link_to_a_missing_heading_is_caught(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# A title, with `code` and δ\n\n## Twice\n\n## Twice\n")
    assert anchors(page) == {"a-title-with-code-and-δ", "twice", "twice-1"}
    assert not resolves("sgim.Teacher.from_demonstrations") and resolves("sgim.teachers.ReplayTeacher")
