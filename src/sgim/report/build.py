"""``sgim report DIR``: the figures, ``report.md`` (final errors, claims C1–C10) and the same as one
self-contained ``report.html``, from a sweep's records."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import pandas as pd

from ..experiment.records import KINDS, RecordError, RunKey, load_runs, read_manifest, sealed_runs, verify
from ..history import request_counts
from ..plot import report_figures
from . import curves
from .claims import SGIM, Claim, evaluate_claims
from .html import write_html


@dataclass
class Report:
    """What was written, and the table and claims in it."""

    path: Path
    figures: list[Path]
    table: pd.DataFrame
    claims: list[Claim]
    html: Path | None = None


SPECIAL = re.compile(r"([\\`*_\[\]()!<>#|$~])")


def markdown_text(text: str) -> str:
    """``text`` (a condition name, a path) as Markdown that shows exactly it: a control character (a newline)
    as its escape (``\\u000a``), Markdown's punctuation backslash-escaped; so no name can start a line, a
    table cell, an image or a link."""
    shown = "".join(c if c.isprintable() else f"\\u{ord(c):04x}" for c in text)
    return SPECIAL.sub(r"\\\1", shown)


def final_rows(evaluations: pd.DataFrame) -> pd.DataFrame:
    """The last evaluation of every run."""
    last = evaluations.groupby(["condition", "seed"])["movements"].transform("max")
    return evaluations[evaluations["movements"] == last].reset_index(drop=True)


def error_table(final: pd.DataFrame, order: list[str]) -> pd.DataFrame:
    """Final error per condition and type: 'mean ± std' strings, conditions in ``order``."""
    columns = [*curves.error_columns(final), "mean"]
    grouped = final.groupby("condition")[columns]
    means, stds = grouped.mean(), grouped.std(ddof=1).fillna(0.0)
    table = means.map(lambda v: f"{v:.4f}") + " ± " + stds.map(lambda v: f"{v:.4f}")
    table.insert(0, "seeds", final.groupby("condition").size())
    return table.loc[[c for c in order if c in table.index]]


def _markdown(table: pd.DataFrame, index_name: str = "condition") -> str:
    header = f"| {index_name} | " + " | ".join(markdown_text(str(c)) for c in table.columns) + " |"
    rule = "|---" * (len(table.columns) + 1) + "|"
    rows = [f"| {markdown_text(str(index))} | " + " | ".join(markdown_text(str(v)) for v in row) + " |"
            for index, row in table.iterrows()]
    return "\n".join([header, rule, *rows])


def claims_markdown(claims: list[Claim]) -> str:
    """The claims table (one line each) as Markdown."""
    lines = ["| claim | the paper says | statistic | verdict | evidence |", "|---|---|---|---|---|"]
    lines += [f"| {c.key}: {c.text} | \"{c.sentence}\" | {c.statistic} | **{c.verdict}** | {c.summary} |"
              for c in claims]
    return "\n".join(lines)


def runs_to_report(out: Path, manifest: dict, conditions: list[str] | None = None,
                   seeds: list[int] | None = None) -> list[RunKey] | None:
    """The runs a report covers: ``conditions`` × ``seeds`` (default: the manifest's); None without a manifest
    (then every record found). ``RecordError`` naming the missing files when any of them lacks a record."""
    names = [c if isinstance(c, str) else c["name"] for c in manifest.get("conditions", [])]
    conditions = list(conditions) if conditions is not None else names
    seeds = list(seeds) if seeds is not None else manifest.get("seeds", [])
    if not conditions or not seeds:
        return None
    keys = [RunKey(c, s) for c in conditions for s in seeds]
    missing = [key.path(out, kind) for key in keys for kind in KINDS if not key.path(out, kind).exists()]
    if missing:
        shown = ", ".join(str(path.relative_to(out)) for path in missing[:3]) + (" ..." if len(missing) > 3 else "")
        raise RecordError(f"{out}: incomplete records: {len(missing)} of the {len(keys) * len(KINDS)} record "
                          f"files of its {len(conditions)} conditions × {len(seeds)} seeds are missing ({shown}); "
                          f"run the sweep's command again to complete them")
    return keys


def seeds_text(seeds: list[int]) -> str:
    """'0…19' for a contiguous range, else the seeds themselves."""
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}…{seeds[-1]}"
    return ", ".join(map(str, seeds))


def build_report(out: str | Path, conditions: list[str] | None = None, seeds: list[int] | None = None) -> Report:
    """Write ``out/report.md`` and ``out/figures/*.png`` from the records of ``conditions`` × ``seeds``
    (default: every run the manifest lists); ``RecordError`` naming what is missing if any record is. Names
    are shown as they are, in the figures too (a '$' in a condition name is not TeX)."""
    with matplotlib.rc_context({"text.parse_math": False}):
        return _build_report(Path(out), conditions, seeds)


def _build_report(out: Path, conditions: list[str] | None, seeds: list[int] | None) -> Report:
    if not out.is_dir():
        raise RecordError(f"{out}: no such directory")
    manifest = read_manifest(out) or {}
    keys = runs_to_report(out, manifest, conditions, seeds)
    verify(out, keys if keys is not None else sealed_runs(out))     # all four files of every run, figures' too
    evaluations = load_runs(out, "evaluations", keys)
    episodes = load_runs(out, "episodes", keys)
    needs = (("evaluations", evaluations, {"condition", "seed", "movements", "mean"}),
             ("episodes", episodes, {"condition", "seed", "movements", "strategy", "selected_space"}))
    for name, frame, needed in needs:
        missing = needed - set(frame.columns)
        if missing:
            raise RecordError(f"{out}: {name} records lack columns {sorted(missing)}")
    order = [c if isinstance(c, str) else c["name"] for c in manifest.get("conditions", [])]
    order = [c for c in order if c in set(evaluations["condition"])] or sorted(evaluations["condition"].unique())
    final = final_rows(evaluations)
    movements = int(final["movements"].max())
    table = error_table(final, order)
    fig_dir = out / "figures"
    fig_dir.mkdir(exist_ok=True)
    made = [curves.plot_error(evaluations, order, fig_dir / "error.png"),
            curves.plot_error_per_type(evaluations, order, fig_dir / "error_per_type.png")]
    focus = SGIM if SGIM in order else max(order, key=lambda c: episodes.loc[episodes["condition"] == c,
                                                                              "strategy"].nunique())
    chosen = episodes[episodes["condition"] == focus]
    bin_width = max(1, movements // 16)
    made += [curves.plot_strategies(chosen, focus, bin_width, fig_dir / "strategies.png"),
             curves.plot_outcomes(chosen, focus, bin_width, fig_dir / "outcomes.png"),
             curves.plot_consistency(chosen, focus, fig_dir / "consistency.png")]
    made += report_figures(out, evaluations, episodes, order, focus, fig_dir)
    settings = manifest.get("settings", {})
    # the paper's claims need its outcome types and teachers: BallArm's, or MujocoArm's (the same task in MuJoCo)
    paper = (settings.get("environment", {}).get("factory"), settings.get("teachers", {}).get("factory")) in {
        ("ballarm", "paper"), ("mujoco_arm", "mujoco_arm")}
    claims = evaluate_claims(final, episodes, movements, manifest.get("strategies", {}).get(SGIM),
                             evaluations) if paper else []
    shares = curves.consistency(chosen).map(lambda v: f"{v:.1%}")
    seeds = sorted(int(s) for s in final["seed"].unique())
    others = len(list((out / "runs").glob("*/seed-*.evaluations.parquet"))) - len(final)
    lines = [
        "# sgim report", "",
        f"Records in {markdown_text(str(out))}: {len(final)} runs, {len(order)} conditions × {len(seeds)} seeds "
        f"({seeds_text(seeds)}), {movements} movements each, evaluated every "
        f"{int(evaluations['movements'].drop_duplicates().sort_values().diff().min() or movements)} movements.",
        markdown_text(f"sgim {manifest.get('sgim_version', '?')}; sweep started {manifest.get('started', '?')}, "
                      f"finished {manifest.get('finished', '?')}.")
        + (f" The directory holds records of {others} more runs, not used here (sgim report "
           f"{markdown_text(str(out))} reports every run its manifest lists)." if others > 0 else ""), "",
        f"## Final error (at {movements} movements; mean ± std over seeds)", "", _markdown(table), "",
    ]
    if claims:
        lines += ["## Claims (SPEC §5)", "",
                  "Between conditions: one-sided Mann–Whitney U over seeds; within SGIM-ACTS: one-sided Wilcoxon "
                  "signed-rank over seeds (C9: two-sided); a claim holds when every part holds at p < 0.05 (C9: "
                  "when equality is not rejected). \"Seldom\" = below a uniform choice's share.", "",
                  claims_markdown(claims), ""]
    for claim in claims:
        if claim.details:
            lines += [f"<details><summary>{claim.key} details</summary>", "", *[f"- {d}" for d in claim.details],
                      "", "</details>", ""]
    lines += [f"## {markdown_text(focus)}: outcome type × strategy (share of all episodes)", "",
              _markdown(shares, "goals"), ""]
    requests = request_counts(chosen)
    if len(requests):
        lines += [f"## {markdown_text(focus)}: requests to each teacher (all seeds)", "",
                  _markdown(requests.rename_axis(None), "teacher"), ""]
    lines += ["## Figures", ""]
    lines += [f"![{path.stem}](figures/{path.name})" for path in made]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return Report(path, made, table, claims, write_html(path))
