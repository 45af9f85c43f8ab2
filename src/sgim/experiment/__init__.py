"""The experiment layer: specifications, sweeps over conditions × seeds, their records and checkpoints (the report
that reads them is ``sgim.report``).

The names below are imported on first use (PEP 562), so importing one submodule, say ``records`` for its
error class, does not load the whole layer: ``sgim --help`` stays fast.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOME = {"Experiment": "spec", "SpecError": "spec", "load_toml": "spec", "paper_conditions": "spec",
         "load_runs": "records", "sweep": "runner"}

__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_HOME[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_HOME})
