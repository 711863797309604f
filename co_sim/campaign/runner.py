"""Running a campaign: its tasks on an executor, the rows file as they finish, the outputs.

Rows are appended to the rows file (:data:`co_sim.campaign.rows.ROWS_FILE`) in
the output directory as they finish; a campaign started again on the same
directory skips the rows already there, so an interrupted campaign resumes.
:func:`run_campaign` then writes :data:`SUMMARY_FILE` (configuration, totals,
rows), :data:`CSV_FILE` and the outcome grid :data:`FIGURE_FILE`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from co_sim.campaign.figure import plot_campaign
from co_sim.campaign.plan import CampaignPlan
from co_sim.campaign.rows import (
    CAMPAIGN_FORMAT_VERSION,
    ROWS_FILE,
    appending_rows,
    resume_rows,
    write_csv,
)
from co_sim.campaign.task import is_lost, lost_row, run_task
from co_sim.outputs import json_text, output_error, output_lock, prepare_output_dir, write_file

__all__ = [
    "SUMMARY_FILE",
    "CSV_FILE",
    "FIGURE_FILE",
    "OUTPUT_FILES",
    "CampaignResult",
    "run_campaign",
    "campaign_totals",
]

SUMMARY_FILE = "campaign.json"
"""Configuration, totals and rows; written last, its ``complete`` marks a finished campaign."""

CSV_FILE = "campaign.csv"
"""The rows as a table (:data:`co_sim.campaign.rows.CSV_COLUMNS`)."""

FIGURE_FILE = "campaign.png"
"""The outcome grid (:func:`co_sim.campaign.figure.plot_campaign`)."""

OUTPUT_FILES = (SUMMARY_FILE, CSV_FILE, FIGURE_FILE)
"""Files written when a campaign finishes (besides :data:`co_sim.campaign.rows.ROWS_FILE`)."""


@dataclass
class CampaignResult:
    """The outcome of :func:`run_campaign`.

    Attributes
    ----------
    rows : list of dict
        One per task of the plan, in row order; a lost task has a
        :func:`co_sim.campaign.task.lost_row` (``survived`` None).
    totals : dict
        :func:`campaign_totals` of ``rows`` (lost tasks counted apart).
    complete : bool
        Every task has a row in the rows file (no task lost).
    executed, resumed : int
        Rows run now, and rows taken from an earlier, interrupted run.
    lost : list of str
        Keys of tasks the executor lost or never reported (not written to the
        rows file: a rerun retries them), sorted.
    wall_time_s : float
        Time spent running the tasks (s), executor start-up included.
    paths : dict
        The files written, by name.
    """

    rows: list[dict[str, Any]]
    totals: dict[str, Any]
    complete: bool
    executed: int
    resumed: int
    lost: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    paths: dict[str, Path] = field(default_factory=dict)


def _finished(out_dir: Path) -> bool:
    """Whether ``out_dir`` holds a finished campaign (a summary that is complete or unreadable)."""
    summary = out_dir / SUMMARY_FILE
    if not summary.exists():
        return False
    try:
        return bool(json.loads(summary.read_text(encoding="utf-8")).get("complete"))
    except (json.JSONDecodeError, AttributeError):
        return True


def run_campaign(
    plan: CampaignPlan,
    out_dir: Path,
    *,
    executor=None,
    force: bool = False,
    figure: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> CampaignResult:
    """Run a campaign into ``out_dir``, resuming from the rows already there.

    Parameters
    ----------
    plan : CampaignPlan
        From :func:`co_sim.campaign.plan.plan_campaign`.
    out_dir : Path
        Output directory: :data:`ROWS_FILE` grows as runs finish; the
        :data:`OUTPUT_FILES` are written at the end.
    executor : optional
        One of :mod:`co_sim.campaign.executors` (``InlineExecutor``,
        ``LocalPoolExecutor``, ``DaskExecutor``); a local pool over all CPUs by default.
    force : bool
        Discard the directory's earlier rows and outputs first. Without it a
        finished campaign there is an error, and an unfinished one of the same
        identity is resumed.
    figure : bool
        Draw :data:`FIGURE_FILE`.
    progress : callable, optional
        ``progress(done, total)`` after each row (``total`` counts pending runs).

    Returns
    -------
    CampaignResult

    The campaign holds ``out_dir`` (:func:`co_sim.outputs.output_lock`) from
    start to end, so two campaigns never write into one directory; its outputs
    are each written whole (:func:`co_sim.outputs.write_file`).

    Raises
    ------
    UsageError
        For a finished campaign without ``force``, or rows of a different identity.
    OutputLockedError
        If another command is writing into ``out_dir``.
    OutputError
        If a file cannot be written; the rows already on disk stay for a rerun.
    KeyboardInterrupt
        Propagated after the finished rows are on disk (a rerun resumes).
    """
    out_dir = Path(out_dir)
    if executor is None:
        from co_sim.campaign.executors import LocalPoolExecutor

        executor = LocalPoolExecutor()
    with output_lock(out_dir, "campaign"):
        return _run_into(plan, out_dir, executor, force, figure, progress)


def _run_into(
    plan: CampaignPlan,
    out_dir: Path,
    executor,
    force: bool,
    figure: bool,
    progress: Callable[[int, int], None] | None,
) -> CampaignResult:
    """:func:`run_campaign` once ``out_dir`` is held."""
    prepare_output_dir(out_dir, (ROWS_FILE, *OUTPUT_FILES), force, "campaign", finished=_finished)
    done = resume_rows(out_dir / ROWS_FILE, plan.identity)
    wanted = set(plan.keys)
    resumed = len(wanted & set(done))
    pending = [task for task in plan.tasks if task["key"] not in done]
    reasons: dict[str, str] = {}
    executed = 0
    start = time.perf_counter()
    with appending_rows(out_dir / ROWS_FILE, plan.identity) as append_row:
        for count, (task, row, reason) in enumerate(executor.run(run_task, pending), start=1):
            if row is not None and row["status"] == "interrupted":
                raise KeyboardInterrupt  # Ctrl-C reached the run (inline executor)
            if row is None:
                reasons[task["key"]] = reason
            else:
                append_row(row)
                done[task["key"]] = row
                executed += 1
            if progress is not None:
                progress(count, len(pending))
    wall = time.perf_counter() - start
    by_key = {task["key"]: task for task in plan.tasks}
    # lost: reported lost, or never reported at all (an executor that stopped early)
    lost = [key for key in plan.keys if key not in done]
    rows = [
        done[key]
        if key in done
        else lost_row(by_key[key], reasons.get(key) or "lost: the executor returned no result")
        for key in plan.keys
    ]
    totals = campaign_totals(rows, plan.config["methods_run"])
    result = CampaignResult(
        rows=rows,
        totals=totals,
        complete=not lost,
        executed=executed,
        resumed=resumed,
        lost=sorted(lost),
        wall_time_s=wall,
    )
    result.paths = _write_outputs(out_dir, plan, result, executor.describe(), figure)
    return result


def campaign_totals(rows: Sequence[Mapping[str, Any]], methods: Sequence[str]) -> dict[str, Any]:
    """Per method: the runs with a result, their survivors and completed runs, and the
    lost runs apart, overall and per fault count; and of the sets the degradation rule
    declared holdable, the runs (``declared_holdable``), those that did not survive
    (``declared_holdable_failed``) and those lost (``declared_holdable_lost``, row keys).

    A lost run (:func:`co_sim.campaign.task.is_lost`: the executor lost the task)
    ran nowhere: it is in ``lost`` only, never in ``runs``, ``survived``,
    ``completed`` or ``declared_holdable_failed``. The planned runs are
    ``runs + lost``. The result is keyed by method in the order of ``methods``.
    With rows at several fault instants (``fault_time_s``), ``by_fault_time`` gives
    the same counts per instant (keyed ``"60"``, ``"62.5"``, s), each with its own
    ``by_fault_count``.
    """
    totals: dict[str, Any] = {}
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        ran = [r for r in mine if not is_lost(r)]
        by_count = _by_fault_count(mine)
        declared = [r for r in ran if r.get("declared_holdable")]
        totals[method] = {
            "runs": len(ran),
            "lost": len(mine) - len(ran),
            "survived": sum(bool(r["survived"]) for r in ran),
            "completed": sum(r["status"] == "completed" for r in ran),
            "by_fault_count": by_count,
            "declared_holdable": len(declared),
            "declared_holdable_failed": [r["key"] for r in declared if not r["survived"]],
            "declared_holdable_lost": [
                r["key"] for r in mine if is_lost(r) and r.get("declared_holdable")
            ],
        }
        instants = sorted({r.get("fault_time_s") for r in mine} - {None})
        if len(instants) > 1:
            totals[method]["by_fault_time"] = {
                f"{t:g}": _instant_totals([r for r in mine if r.get("fault_time_s") == t])
                for t in instants
            }
    return totals


def _by_fault_count(mine: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, int]]:
    """Runs with a result, survivors and lost runs of ``mine`` per fault count."""
    by_count: dict[str, dict[str, int]] = {}
    for n_faults in sorted({r["n_faults"] for r in mine}):
        group = [r for r in mine if r["n_faults"] == n_faults and not is_lost(r)]
        by_count[str(n_faults)] = {
            "runs": len(group),
            "survived": sum(bool(r["survived"]) for r in group),
            "lost": sum(r["n_faults"] == n_faults for r in mine) - len(group),
        }
    return by_count


def _instant_totals(mine: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The totals of one fault instant's rows of one method."""
    ran = [r for r in mine if not is_lost(r)]
    return {
        "runs": len(ran),
        "lost": len(mine) - len(ran),
        "survived": sum(bool(r["survived"]) for r in ran),
        "completed": sum(r["status"] == "completed" for r in ran),
        "by_fault_count": _by_fault_count(mine),
    }


def _write_outputs(
    out_dir: Path,
    plan: CampaignPlan,
    result: CampaignResult,
    executor: dict[str, Any],
    figure: bool,
) -> dict[str, Path]:
    """Write the CSV, the figure and (last) the summary; the paths by kind."""
    from co_sim import __version__

    paths = {"rows": out_dir / ROWS_FILE}
    summary = {
        "format_version": CAMPAIGN_FORMAT_VERSION,
        "package_version": __version__,
        "complete": result.complete,
        "config": plan.config,
        "executor": executor,
        "runs": len(result.rows),
        "executed": result.executed,
        "resumed": result.resumed,
        "lost": result.lost,
        "wall_time_s": result.wall_time_s,
        "totals": result.totals,
        "rows": result.rows,
    }
    paths["csv"] = write_csv(result.rows, out_dir / CSV_FILE)
    if figure:
        try:
            paths["figure"] = plot_campaign(result.rows, result.totals, out_dir / FIGURE_FILE)
        except OSError as exc:
            (out_dir / FIGURE_FILE).unlink(missing_ok=True)
            raise output_error(out_dir / FIGURE_FILE, exc) from None
    # the summary last: its presence with complete = true marks a finished campaign
    text = json_text(summary, indent=2, sort_keys=True) + "\n"
    paths["json"] = write_file(out_dir / SUMMARY_FILE, text)
    return paths
