"""Figures of what a learner did, for a notebook on a live learner or for a run's records on disk::

    import sgim, sgim.plot
    learner = sgim.SGIMACTS(env, teachers, seed=0).run(8000)
    sgim.plot.interest_map(learner)                     # a matplotlib Figure
    run = sgim.plot.load_run("results/paper/runs/sgim-acts/seed-0000")
    sgim.plot.outcomes_reached(run).savefig("outcomes.png")

``interest_map`` (the partition's leaves coloured by interest, per strategy), ``outcomes_reached`` (every
outcome, coloured by when), ``demonstrations`` (the goals each teacher was asked for, per strategy) and
``exploration`` (the share of a grid of cells reached over time, per condition). ``sgim show`` and
``sgim report`` draw the same figures from records. This module sits above the learner, which never imports it.
"""

from .figures import demonstrations, exploration, interest_map, outcomes_reached
from .files import report_figures, run_figures
from .sources import Run, explored_over_time, from_learner, load_run

__all__ = ["Run", "demonstrations", "exploration", "explored_over_time", "from_learner", "interest_map",
           "load_run", "outcomes_reached", "report_figures", "run_figures"]
