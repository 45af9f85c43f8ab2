"""What a learner did, seen: interest maps, outcomes, demonstrations, exploration; the HTML report; sgim show."""

import base64
import re
import shutil

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import sgim
import sgim.plot
from sgim import snapshot
from sgim.cli import app
from sgim.experiment import Experiment, sweep
from sgim.experiment.records import RecordError, RunKey, complete, load_runs, write_record
from sgim.experiment.spec import environment_and_teachers
from sgim.exploration import Grid
from sgim.plot.figures import LEAVES_GID
from sgim.plot.sources import manifest_grids
from sgim.report.html import markdown_to_html

runner = CliRunner()


@pytest.fixture(scope="module")
def learner(env, teachers):
    learner = sgim.SGIMACTS(env, teachers, seed=3).run(600)   # a seed that asks for both types
    assert all(len(index) for index in learner.memory.index.values())   # both types reached: every panel drawn
    return learner


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("swept")
    experiment = Experiment(conditions=("random", "sgim-acts"), seeds=(0, 1), movements=300, eval_every=100)
    sweep(experiment, out, jobs=1, show_progress=False)
    return out, experiment


def panels(fig) -> dict[str, object]:
    """'<strategy> · <space>' → axes."""
    return {ax.get_title(): ax for ax in fig.axes if " · " in ax.get_title()}


def drawn_boxes(ax) -> list[tuple]:
    """The (low, high) corners of every rectangle of a panel, rounded."""
    (shapes,) = [c for c in ax.collections if c.get_gid() == LEAVES_GID]
    boxes = []
    for path in shapes.get_paths():
        v = path.vertices
        boxes.append((*np.round(v.min(axis=0), 9), *np.round(v.max(axis=0), 9)))
    return sorted(boxes)


def leaf_boxes(mapping, space: str, strategy: int | None = None) -> list[tuple]:
    out = []
    for leaf in mapping.regions:
        tree = mapping.tree_of_region[leaf.id]
        if leaf.children is None and leaf.space == space and (strategy is None or strategy in tree.local):
            low1, high1 = (leaf.low[1], leaf.high[1]) if leaf.low.size > 1 else (0.0, 1.0)
            out.append(tuple(np.round([leaf.low[0], low1, leaf.high[0], high1], 9)))
    return sorted(out)


def test_the_interest_map_draws_exactly_the_learners_leaves(learner):
    fig = sgim.plot.interest_map(learner)
    drawn = panels(fig)
    assert learner.mapping.n_leaves() > 2                                   # the partition did split
    names = [s.name for s in learner.strategies]
    assert set(drawn) == {f"{p} · {space}" for p in [*names, "best strategy"] for space in ("throw", "place")}
    for space in ("throw", "place"):
        for name in [*names, "best strategy"]:
            assert drawn_boxes(drawn[f"{name} · {space}"]) == leaf_boxes(learner.mapping, space)


def test_the_interest_map_colours_each_leaf_by_its_interest(learner):
    fig = sgim.plot.interest_map(learner)
    ax = panels(fig)["mimic:thrower · throw"]
    (shapes,) = [c for c in ax.collections if c.get_gid() == LEAVES_GID]
    s = [x.name for x in learner.strategies].index("mimic:thrower")
    live = sorted((leaf for leaf in learner.mapping.regions if leaf.children is None and leaf.space == "throw"),
                  key=lambda leaf: leaf.id)
    np.testing.assert_array_equal(shapes.get_array(), [learner.mapping.interest[leaf.id, s] for leaf in live])


def test_the_interest_scale_spans_at_most_six_decades_and_its_labels_are_plain_text(learner):
    import matplotlib
    import matplotlib.colors as mcolors

    from sgim.plot.figures import _interest_norm

    norm, _ = _interest_norm(np.array([0.0, 1e-17, 1e-16, 2e-3, 0.1]))     # rounding-level interests
    assert isinstance(norm, mcolors.LogNorm) and norm.vmax == 0.1 and norm.vmin == pytest.approx(1e-7)
    with matplotlib.rc_context({"text.parse_math": False}):                 # as the report draws it
        fig = sgim.plot.interest_map(learner)
        fig.canvas.draw()
        (bar,) = [ax for ax in fig.axes if ax.get_ylabel() == "interest"]
        labels = [t.get_text() for t in bar.get_yticklabels() if t.get_text()]
    assert labels and all("$" not in t and "mathdefault" not in t for t in labels), labels


def test_with_one_tree_per_strategy_each_panel_shows_that_strategys_tree(env, teachers):
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(partition="per-strategy"), seed=1).run(500)
    drawn = panels(sgim.plot.interest_map(learner))
    assert not any(title.startswith("best strategy") for title in drawn)   # leaves differ between strategies
    for s, strategy in enumerate(learner.strategies):
        assert drawn_boxes(drawn[f"{strategy.name} · throw"]) == leaf_boxes(learner.mapping, "throw", s)


def test_outcomes_reached_draws_every_outcome_coloured_by_its_movement(learner):
    fig = sgim.plot.outcomes_reached(learner)
    for ax, space in zip(fig.axes[:2], ("throw", "place"), strict=True):
        (points,) = ax.collections
        index = learner.memory.index[space]
        assert len(points.get_offsets()) == len(index) > 0
        np.testing.assert_array_equal(points.get_array(), index.ids.view() + 1)
        if space == "throw":
            np.testing.assert_allclose(points.get_offsets(), index.points.view())


def test_demonstrations_show_each_strategys_asked_goals(learner):
    fig = sgim.plot.demonstrations(learner)
    history = learner.history
    social = history[history["teacher"] != ""]
    assert len(social) > 0
    for space in ("throw", "place"):
        (ax,) = [ax for ax in fig.axes if ax.get_title().startswith(f"{space}: ")]
        shown = {text.get_text(): handle for text, handle in zip(ax.get_legend().get_texts(),
                                                                  ax.get_legend().legend_handles, strict=True)}
        expected = social[social["outcome_space"] == space].groupby("strategy").size()
        assert {re.sub(r" \(\d+\)$", "", label) for label in shown} == set(expected.index)
        for strategy, count in expected.items():
            assert f"{strategy} ({count})" in shown
        assert sum(len(c.get_offsets()) for c in ax.collections) == expected.sum()


def test_the_random_learner_asked_no_demonstration(env):
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=("random",)), seed=0).run(100)
    texts = [t.get_text() for ax in sgim.plot.demonstrations(learner).axes for t in ax.texts]
    assert "no demonstration asked" in texts


def constructed_run(points: np.ndarray, grid: Grid) -> sgim.plot.Run:
    outcomes = pd.DataFrame({"space": "s", "movement": np.arange(1, len(points) + 1), "value_0": points[:, 0],
                             "value_1": points[:, 1]})
    return sgim.plot.Run("c", 0, pd.DataFrame(), None, pd.DataFrame(), outcomes, {"s": grid},
                         {"s": (grid.low, grid.high)})


def test_exploration_is_one_for_every_cell_covered_and_one_over_n_for_one_cell():
    grid = Grid((0, 1), [0, 0], [1, 1], (4, 5))
    centres = np.array([[(i + 0.5) / 4, (j + 0.5) / 5] for i in range(4) for j in range(5)])
    everywhere = sgim.plot.explored_over_time(constructed_run(centres, grid), points=20)
    assert everywhere["explored_s"].iloc[-1] == 1.0 and everywhere["explored_s"].iloc[0] == 0.0
    assert everywhere["explored_s"].is_monotonic_increasing
    one_cell = sgim.plot.explored_over_time(constructed_run(np.full((30, 2), 0.3), grid))
    assert one_cell["explored_s"].iloc[-1] == pytest.approx(1 / 20)
    line = sgim.plot.exploration(constructed_run(centres, grid)).axes[0].lines[0]
    assert line.get_ydata()[-1] == 1.0


def test_exploration_over_time_from_outcomes_matches_the_evaluation_records(swept):
    out, _ = swept
    run = sgim.plot.load_run(out / "runs" / "sgim-acts" / "seed-0001")
    from_outcomes = sgim.plot.explored_over_time(run, points=3)               # at 0, 100, 200, 300 movements
    columns = ["movements", "explored_throw", "explored_place"]
    pd.testing.assert_frame_equal(from_outcomes[columns], run.evaluations[columns])


def test_exploration_draws_each_condition_with_its_spread_over_seeds(swept):
    out, _ = swept
    evaluations = load_runs(out, "evaluations")
    fig = sgim.plot.exploration(evaluations, grids=manifest_grids(out))     # the grids the manifest records
    for ax, column in zip(fig.axes, ("explored_throw", "explored_place"), strict=True):
        assert [line.get_label() for line in ax.lines] == ["random", "sgim-acts"]
        mean = evaluations[evaluations["condition"] == "sgim-acts"].groupby("movements")[column].mean()
        np.testing.assert_allclose(ax.lines[1].get_ydata(), mean.values)
        assert len(ax.collections) == 2                                       # one interquartile band each
    assert "throw: 30×30 cells" in fig._suptitle.get_text() and "place: 100 cells" in fig._suptitle.get_text()


def test_a_sweep_writes_the_final_partition_and_outcomes_of_each_run(swept):
    out, experiment = swept
    run = sgim.plot.load_run(out, "sgim-acts", 0)
    env, teachers = environment_and_teachers(experiment)
    config = experiment.config(experiment.strategies("sgim-acts", [t.name for t in teachers]))
    again = sgim.SGIMACTS(env, teachers, config, seed=experiment.seed_sequence("sgim-acts", 0)).run(300)
    pd.testing.assert_frame_equal(run.regions, snapshot.regions(again))
    pd.testing.assert_frame_equal(run.outcomes, snapshot.outcomes(again))
    assert run.condition == "sgim-acts" and run.seed == 0 and len(run.episodes) == again.episodes


def test_a_run_missing_its_regions_record_is_not_complete(swept, tmp_path):
    out, experiment = swept
    key = RunKey("random", 1)
    assert complete(out, key, experiment.run_hash("random"), experiment.evaluation_points())
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    key.path(copy, "regions").unlink()
    assert not complete(copy, key, experiment.run_hash("random"), experiment.evaluation_points())
    assert sweep(experiment, copy, jobs=1, show_progress=False).ran == [key]


def test_the_html_report_holds_every_figure_and_needs_no_network(swept):
    out, _ = swept
    result = runner.invoke(app, ["report", str(out)])
    assert result.exit_code == 0, result.output
    assert f"html report: {out / 'report.html'}" in result.output
    page = (out / "report.html").read_text()
    markdown = (out / "report.md").read_text()
    figures = re.findall(r"^!\[[^\]]*\]\(figures/([^)]+)\)$", markdown, flags=re.M)
    assert len(figures) == 9
    assert page.count('src="data:image/png;base64,') == len(figures)
    for name in figures:
        assert base64.b64encode((out / "figures" / name).read_bytes()).decode() in page
    assert not re.search(r"https?://", page)
    assert page.count("<table>") == len(re.findall(r"^\|---", markdown, flags=re.M)) and "C1: " in page


def test_the_html_escapes_the_text_of_the_markdown(tmp_path):
    text = ("# a < b\n\n| x | p |\n|---|---|\n| <script> | **p < 0.05** |\n\n<details><summary>C4 details</summary>\n\n"
            "- p < 1\n\n</details>\n")
    page = markdown_to_html(text, tmp_path)
    assert "<script>" not in page and "&lt;script&gt;" in page and "<strong>p &lt; 0.05</strong>" in page
    assert "<h1>a &lt; b</h1>" in page and "<details><summary>C4 details</summary>" in page
    assert "<ul><li>p &lt; 1</li></ul>" in page and "</details>" in page


def test_sgim_show_draws_a_runs_figures_without_rerunning_it(swept, tmp_path):
    out, _ = swept
    before = {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("*.parquet")}
    for target in (out / "runs" / "random" / "seed-0001", out / "runs" / "random" / "seed-0001.regions.parquet"):
        result = runner.invoke(app, ["show", str(target), "--out", str(tmp_path / target.name)])
        assert result.exit_code == 0, result.output
        shown = result.output.split()
        assert [p.rsplit("/", 1)[1] for p in shown] == ["interest_map.png", "outcomes_reached.png",
                                                         "demonstrations.png", "exploration_run.png"]
    result = runner.invoke(app, ["show", str(out), "--seed", "1"])
    assert result.exit_code == 0, result.output
    assert str(out / "figures" / "sgim-acts-seed-0001" / "interest_map.png") in result.output
    assert before == {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("*.parquet")}


@pytest.mark.parametrize("args, message", [
    (["nowhere"], "neither a sweep directory nor a run's record"),
    ([".", "--condition", "nope"], "no episodes records under"),
])
def test_sgim_show_on_bad_input_says_what_is_wrong(tmp_path, args, message):
    result = runner.invoke(app, ["show", *[str(tmp_path / a) if i == 0 else a for i, a in enumerate(args)]])
    assert result.exit_code == 2 and message in result.output


def test_records_whose_columns_disagree_are_named(tmp_path):
    from sgim.experiment.records import KINDS, write_seal

    for seed, value in ((0, [1]), (1, ["text"])):            # two sealed runs, as a sweep writes them
        key, identity = RunKey("x", seed), {"condition": "x", "seed": seed, "run_hash": "h"}
        digests = {kind: write_record(key.path(tmp_path, kind), pd.DataFrame({"seed": [seed], "v": value}),
                                      {**identity, "kind": kind}) for kind in KINDS}
        write_seal(key, tmp_path, identity, digests)
    with pytest.raises(RecordError, match="the evaluations records have columns of incompatible types"):
        load_runs(tmp_path, "evaluations")


def test_the_error_curves_log_axis_is_labelled_in_plain_text(tmp_path, monkeypatch):
    import matplotlib
    import matplotlib.pyplot as plt

    from sgim.report import curves

    evaluations = pd.DataFrame({"condition": "random", "seed": [0, 0, 0, 1, 1, 1], "movements": [0, 500, 1000] * 2,
                                "mean": [1.0, 0.05, 0.002, 1.0, 0.04, 0.003]})
    drawn = []
    monkeypatch.setattr(plt.Figure, "savefig", lambda fig, *a, **k: drawn.append(fig))
    with matplotlib.rc_context({"text.parse_math": False}):                 # as the report draws it
        curves.plot_error(evaluations, ["random"], tmp_path / "error.png")
        (fig,) = drawn
        fig.canvas.draw()
        labels = [t.get_text() for t in fig.axes[0].get_yticklabels() if t.get_text()]
    assert labels and all("$" not in t and "mathdefault" not in t for t in labels), labels
