"""The command line as a new user meets it: every help text whole, and a start-up that loads no heavy library."""

import re
import subprocess
import sys

import click
import pytest
import typer
from typer.testing import CliRunner

from sgim.cli import app

runner = CliRunner()
BRACKETED = re.compile(r"\S*\[[^\]]+\]\S*")      # "[paper: 8000]", "'sgim[dask]'", "[learner]"


def commands() -> dict[str, click.Command]:
    group = typer.main.get_command(app)
    return {"": group, **group.commands}


def bracketed_words(command: click.Command) -> set[str]:
    """The bracketed words of every help text the source gives a command (its docstring, its parameters)."""
    text = " ".join([command.help or "", *(getattr(p, "help", None) or "" for p in command.params)])
    return {word.strip(".,;)") for word in BRACKETED.findall(text)}


@pytest.mark.parametrize("name", sorted(commands()))
def test_the_rendered_help_of_every_command_keeps_its_bracketed_words(name):
    result = runner.invoke(app, [*([name] if name else []), "--help"], terminal_width=100)
    assert result.exit_code == 0, result.output
    shown = " ".join(result.output.split())
    for word in bracketed_words(commands()[name]):
        assert word in shown, f"{word!r} is missing from `sgim {name} --help`"


def test_the_help_texts_do_hold_bracketed_words():
    """The test above is not vacuous: the words a user once lost are in the sources."""
    words = set().union(*map(bracketed_words, commands().values()))
    assert {"[paper: 8000]", "'sgim[dask]'", "[learner]", "[experiment]"} <= words


@pytest.mark.parametrize("code", ["import sgim", "import sgim.cli"])
def test_importing_sgim_loads_no_heavy_library(code):
    probe = (f"{code}; import sys; print(sorted(m for m in ('matplotlib', 'pandas', 'scipy.stats', "
             f"'scipy.spatial', 'pyarrow', 'rich') if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert loaded.strip() == "[]"
