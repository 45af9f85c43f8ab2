"""The explored share of a grid of cells (sgim.exploration)."""

import numpy as np
import pytest

import sgim
from sgim.exploration import COLUMN_PREFIX, Grid, default_grid, explored, grids


def test_every_cell_reached_gives_share_one():
    grid = Grid(dims=(0, 1), low=[0, 0], high=[3, 2], cells=(3, 2))
    centres = np.array([[x + 0.5, y + 0.5] for x in range(3) for y in range(2)])
    assert grid.share(centres) == 1.0


def test_one_cell_reached_gives_one_over_the_cell_count():
    grid = Grid(dims=(0, 1), low=[-1.5, -1.5], high=[1.5, 1.5], cells=(100, 100))
    assert grid.share(np.zeros((50, 2)) + 0.001) == 1 / 10_000


def test_outcomes_outside_the_grid_reach_no_cell_and_high_is_the_last_cell():
    grid = Grid(dims=(0,), low=[0], high=[1], cells=(10,))
    assert grid.share(np.array([[-0.01], [1.01], [np.nan]])) == 0.0
    assert grid.cell_ids(np.array([[1.0], [0.0]])).tolist() == [9, 0]


def test_grid_reads_only_its_dimensions():
    grid = Grid(dims=(2,), low=[0], high=[1], cells=(2,))
    assert grid.share(np.array([[99, 99, 0.1], [-99, 5, 0.2]])) == 0.5


def test_default_grids_follow_the_dimension():
    assert default_grid(sgim.OutcomeSpace([0], [1])).cells == (100,)
    assert default_grid(sgim.OutcomeSpace([0, 0], [1, 1])).cells == (30, 30)
    assert default_grid(sgim.OutcomeSpace([0, 0, 0], [1, 1, 1])).cells == (10, 10, 10)


@pytest.mark.parametrize("bad", [dict(dims=(), low=[], high=[], cells=()),
                                 dict(dims=(0,), low=[1], high=[0], cells=(3,)),
                                 dict(dims=(0,), low=[0], high=[1], cells=(0,))])
def test_bad_grids_are_refused(bad):
    with pytest.raises(ValueError, match="Grid"):
        Grid(**bad)


def test_environment_grid_naming_an_unknown_space_is_refused():
    class Env(sgim.envs.BallArm):
        def exploration_grids(self):
            return {"juggle": Grid((0,), [0], [1], (5,))}

    with pytest.raises(ValueError, match="juggle"):
        grids(Env())


def test_learner_exploration_grows_and_goes_into_evaluation_records(tmp_path):
    env = sgim.envs.BallArm()
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["random"]), seed=0)
    assert explored(learner) == {"throw": 0.0, "place": 0.0}
    learner.run(300)
    shares = explored(learner)
    assert 0 < shares["throw"] < 1 and 0 < shares["place"] <= 1
    from sgim.experiment.runner import evaluation_row
    row = evaluation_row(learner, env)
    assert row[COLUMN_PREFIX + "throw"] == shares["throw"]
