"""The experiment layer: specifications, sweeps over conditions × seeds, records, figures and the report."""

from .records import load_runs
from .report import build_report
from .runner import sweep
from .spec import Experiment, SpecError, load_toml, paper_conditions

__all__ = ["Experiment", "SpecError", "build_report", "load_runs", "load_toml", "paper_conditions", "sweep"]
