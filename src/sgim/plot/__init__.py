"""Figures of what a learner did, for a notebook on a live learner or for a run's records on disk::

    import sgim, sgim.plot
    learner = sgim.SGIMACTS(env, teachers, seed=0).run(8000)
    sgim.plot.interest_map(learner)                     # a matplotlib Figure
    run = sgim.plot.load_run("results/paper/runs/sgim-acts/seed-0000")
    sgim.plot.outcomes_reached(run).savefig("outcomes.png")

``interest_map`` (the partition's leaves coloured by interest, per strategy), ``outcomes_reached`` (every
outcome, coloured by when), ``demonstrations`` (the goals each teacher was asked for, per strategy) and
``exploration`` (the share of a grid of cells reached over time, per condition); for a learner of sequences and
procedures, ``task_hierarchy`` (the procedures used per goal space), ``sequence_lengths`` and
``strategies_per_space``. ``sgim show`` and ``sgim report`` draw the same figures from records. This module sits
above the learner, which never imports it.
"""

from .figures import demonstrations, exploration, interest_map, outcomes_reached
from .files import procedure_figures, report_figures, run_figures
from .procedures import hierarchy_table, sequence_lengths, strategies_per_space, task_hierarchy
from .sources import Run, explored_over_time, from_learner, load_run

__all__ = ["Run", "demonstrations", "exploration", "explored_over_time", "from_learner", "hierarchy_table",
           "interest_map", "load_run", "outcomes_reached", "procedure_figures", "report_figures", "run_figures",
           "sequence_lengths", "strategies_per_space", "task_hierarchy"]
