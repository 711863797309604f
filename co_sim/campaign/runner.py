"""Fault campaigns: every thruster fault set under several methods, on a local pool or Dask.

A campaign injects every set of ``1..max_faults`` faulty thrusters at one time
into a base scenario (Case 2 by default) and runs it under each *method* (a
fault belief, an allocator and a degradation switch, :data:`METHODS`) and each
noise seed. One run is one *task*: a plain dict holding the fully resolved
scenario and the FMU path, and :func:`run_task` maps it to one result *row*,
a pure function of the task. The same function runs in this process, in a
local process pool (the default) or on a ``dask.distributed`` cluster
(:mod:`co_sim.campaign.executors`), so the rows do not depend on which executor
ran them.

Survival (issue 7): the run completes and, from the fault onset to the end,
the position error ``|p - p_d|`` (3-D, m) stays below
:data:`SURVIVAL_POSITION_M` and the yaw error ``|wrap(psi - psi_d)|`` below
:data:`SURVIVAL_YAW_DEG`. A run that fails in any way (controller or plant
error, an exception, a NaN) is a row that did not survive, with its reason.

Rows are appended to ``campaign.jsonl`` in the output directory as they finish;
a campaign started again on the same directory skips the rows already there,
so an interrupted campaign resumes. :func:`run_campaign` then writes
``campaign.json`` (configuration, totals, rows), ``campaign.csv`` and the
outcome grid ``campaign.png``.
"""

from __future__ import annotations

import csv
import itertools
import json
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.errors import UsageError
from co_sim.plotting import pyplot
from co_sim.scenario.spec import Scenario, scenario_from_dict
from ftc_component.angles import DEG_PER_RAD, wrap_angle
from ftc_component.parameters import AXIS_NAMES, FAILURE_MODE_NAMES, N_THRUSTERS

__all__ = [
    "CAMPAIGN_FORMAT_VERSION",
    "SURVIVAL_POSITION_M",
    "SURVIVAL_YAW_DEG",
    "DEFAULT_FAULT_TIME_S",
    "MethodSpec",
    "METHODS",
    "DEFAULT_METHODS",
    "ROWS_FILE",
    "OUTPUT_FILES",
    "CSV_COLUMNS",
    "fault_sets",
    "row_key",
    "CampaignPlan",
    "plan_campaign",
    "run_task",
    "CampaignResult",
    "run_campaign",
    "read_rows",
    "campaign_totals",
    "write_csv",
    "plot_campaign",
]

CAMPAIGN_FORMAT_VERSION = 1
"""Version of the row and file layout (stored in the rows file and ``campaign.json``)."""

SURVIVAL_POSITION_M = 0.05
"""Survival bound on the 3-D position error after the fault (m)."""

SURVIVAL_YAW_DEG = 5.0
"""Survival bound on the yaw error after the fault (deg)."""

DEFAULT_FAULT_TIME_S = 12.0
"""Fault onset of the campaign (Case 2's, s)."""



@dataclass(frozen=True)
class MethodSpec:
    """How the control block meets a fault: the controller settings a method sets.

    Attributes
    ----------
    allocator : str
        ``ControllerSpec.allocator`` (see :mod:`ftc_component.controller`).
    degrade : bool
        ``ControllerSpec.degrade``: drop task axes an infeasible fault set cannot hold.
    fault_belief : {"oracle", "detector"}
        Where ``Psi`` comes from: the true faults, or the motor-current detector.
    description : str
        One line for reports.
    """

    allocator: str
    degrade: bool
    fault_belief: str
    description: str

    def controller_changes(self) -> dict[str, Any]:
        """The ``controller`` fields this method overrides in a scenario."""
        return {
            "allocator": self.allocator,
            "degrade": self.degrade,
            "fault_belief": self.fault_belief,
        }


METHODS: dict[str, MethodSpec] = {
    "paper": MethodSpec(
        "pinv_fast", False, "oracle",
        "the paper: Eq. 16, full 6-DOF task, oracle faults, no saturation handling",
    ),
    "best": MethodSpec(
        "box_qp", True, "detector",
        "the project's: current-based detector, box-constrained QP allocation, degradation",
    ),
    "redistributed": MethodSpec(
        "redistributed", True, "detector",
        "as 'best' with the redistributed pseudoinverse instead of the box QP",
    ),
}
"""The campaign's methods by name.

``best`` uses the box-constrained QP. Measured on the 92-set Case 2 campaign
(``ftc-cosim campaign --methods paper best redistributed``): it and the
redistributed pseudoinverse survive the same 58 sets with identical rows, since
no step of any run saturates (the largest command is 32.1 N of 40 N) and both
return Eq. 15 unchanged within the limits; a run costs the same with either
(median 0.29 s). The QP is kept as ``best`` because it is the exact solution
when a limit does bind; ``redistributed`` stays so the comparison can be rerun.
"""

DEFAULT_METHODS = ("paper", "best")
"""Methods a campaign runs unless told otherwise."""

ROWS_FILE = "campaign.jsonl"
"""The append-only rows file: a header line, then one JSON row per finished run."""

OUTPUT_FILES = ("campaign.json", "campaign.csv", "campaign.png")
"""Files written when a campaign finishes (besides :data:`ROWS_FILE`)."""

CSV_COLUMNS = (
    "faults",
    "method",
    "seed",
    "survived",
    "status",
    "reason",
    "position_error_max_m",
    "attitude_error_max_deg",
    "yaw_error_max_deg",
    "thrust_cmd_peak_N",
    "saturated_steps",
    "held_dofs",
    "detected_at_s",
    "false_alarms",
)
"""Columns of ``campaign.csv``; the error maxima are over ``t >= fault onset``."""


# --- the plan -------------------------------------------------------------------------


def fault_sets(max_faults: int, min_faults: int = 1) -> list[tuple[int, ...]]:
    """Every set of ``min_faults..max_faults`` thrusters (1-based), by size then lexically.

    ``fault_sets(3)`` has ``8 + 28 + 56 = 92`` sets.
    """
    if not (1 <= min_faults <= max_faults <= N_THRUSTERS):
        msg = (
            f"fault set sizes must satisfy 1 <= min_faults <= max_faults <= {N_THRUSTERS}, "
            f"got {min_faults}..{max_faults}"
        )
        raise UsageError(msg)
    thrusters = range(1, N_THRUSTERS + 1)
    return [
        combo
        for k in range(min_faults, max_faults + 1)
        for combo in itertools.combinations(thrusters, k)
    ]


def row_key(faults: Sequence[int], method: str, seed: int) -> str:
    """The key of a row: ``"1-8|paper|2"`` (fault set, method, seed)."""
    return f"{'-'.join(str(int(i)) for i in faults)}|{method}|{int(seed)}"


@dataclass
class CampaignPlan:
    """Every task of a campaign, and what identifies the campaign's rows.

    Attributes
    ----------
    identity : dict
        What makes rows of two campaigns comparable: base scenario, fault time
        and mode, plant, FMU hash, survival bounds, method definitions. Rows
        are only resumed from a rows file with the same identity.
    config : dict
        ``identity`` plus the extent (fault sets, methods, seeds).
    tasks : list of dict
        One per (fault set, method, seed), in row order; the input of :func:`run_task`.
    """

    identity: dict[str, Any]
    config: dict[str, Any]
    tasks: list[dict[str, Any]]

    @property
    def keys(self) -> list[str]:
        """The row keys, in row order."""
        return [task["key"] for task in self.tasks]


def _run_scenario(
    base: Scenario, faults: tuple[int, ...], method: str, seed: int, onset: float, mode: str
) -> Scenario:
    """The base scenario with the fault set, the method's controller and the seed."""
    controller = base.controller.model_dump(mode="json")
    controller.update(METHODS[method].controller_changes())
    events = [
        {"thruster": i, "time_s": onset, "mode": mode, "efficiency": None} for i in faults
    ]
    name = f"{base.name}-{method}-faults-{'-'.join(map(str, faults))}-seed-{seed}"
    return base.with_overrides(name=name, seed=seed, faults=events, controller=controller)


def plan_campaign(
    base: Scenario,
    *,
    max_faults: int = 3,
    seeds: int = 1,
    methods: Sequence[str] = DEFAULT_METHODS,
    fault_time_s: float = DEFAULT_FAULT_TIME_S,
    fault_mode: str = "lost_propeller",
    plant: str = "fmu",
    fmu_path: Path | None = None,
    fmi_version: int | None = None,
    fmu_sha256: str | None = None,
) -> CampaignPlan:
    """Every task of a campaign over ``base``.

    Parameters
    ----------
    base : Scenario
        The scenario the faults are injected into; its own faults are replaced.
    max_faults : int
        Largest fault set (1..8); every set of 1..``max_faults`` thrusters is run.
    seeds : int
        Noise seeds per fault set and method: ``base.seed + 0 .. seeds - 1``.
    methods : sequence of str
        Names in :data:`METHODS`.
    fault_time_s : float
        Fault onset (s), before the end of the run.
    fault_mode : {"lost_propeller", "jammed"}
        Plant fault mode of every faulty thruster.
    plant : {"fmu", "python"}
        The plant; ``fmu_path`` is then required for ``"fmu"``. The path must be
        readable by every worker (on a cluster: a shared file system).
    fmi_version, fmu_sha256 : optional
        Recorded in the identity (rows of another FMU are not resumed).

    Raises
    ------
    UsageError
        For an unknown method, an out-of-range size or seed count, a fault time
        outside the run, or a missing FMU path.
    """
    names = list(dict.fromkeys(methods))
    unknown = [m for m in names if m not in METHODS]
    if not names or unknown:
        msg = f"unknown or no method(s) {unknown or names}; known: {list(METHODS)}"
        raise UsageError(msg)
    if not (isinstance(seeds, int) and seeds >= 1):
        msg = f"seeds must be an integer >= 1, got {seeds!r}"
        raise UsageError(msg)
    if not (0.0 <= fault_time_s < base.duration_s):
        msg = (
            f"fault time {fault_time_s} s must lie in [0, {base.duration_s}) s, "
            "the duration of the run"
        )
        raise UsageError(msg)
    if fault_mode not in FAILURE_MODE_NAMES:
        msg = f"fault mode must be one of {FAILURE_MODE_NAMES}, got {fault_mode!r}"
        raise UsageError(msg)
    if plant not in ("fmu", "python"):
        msg = f"plant must be 'fmu' or 'python', got {plant!r}"
        raise UsageError(msg)
    if plant == "fmu" and fmu_path is None:
        msg = "a campaign on the FMU plant needs the FMU's path (build it first)"
        raise UsageError(msg)
    sets = fault_sets(max_faults)
    seed_list = [base.seed + i for i in range(seeds)]
    identity = {
        "format_version": CAMPAIGN_FORMAT_VERSION,
        "scenario": base.to_dict(),
        "fault_time_s": float(fault_time_s),
        "fault_mode": fault_mode,
        "plant": plant,
        "fmi_version": fmi_version,
        "fmu_sha256": fmu_sha256,
        "survival": {
            "position_error_max_m": SURVIVAL_POSITION_M,
            "yaw_error_max_deg": SURVIVAL_YAW_DEG,
        },
        "methods": {
            name: {**spec.controller_changes(), "description": spec.description}
            for name, spec in METHODS.items()
        },
    }
    config = {
        **identity,
        "max_faults": max_faults,
        "fault_sets": len(sets),
        "methods_run": names,
        "seeds": seed_list,
    }
    tasks = []
    for faults in sets:
        for method in names:
            for seed in seed_list:
                scenario = _run_scenario(base, faults, method, seed, fault_time_s, fault_mode)
                tasks.append(
                    {
                        "key": row_key(faults, method, seed),
                        "faults": list(faults),
                        "method": method,
                        "seed": seed,
                        "fault_time_s": float(fault_time_s),
                        "scenario": scenario.to_dict(),
                        "plant": plant,
                        "fmu_path": None if fmu_path is None else str(fmu_path),
                    }
                )
    return CampaignPlan(identity=identity, config=config, tasks=tasks)


# --- one task -------------------------------------------------------------------------


def _rounded_time(t: float | None) -> float | None:
    """A detection time to the nanosecond (``k * h`` carries rounding noise)."""
    return None if t is None else round(float(t), 9)


def _empty_outcome() -> dict[str, Any]:
    return {
        "position_error_max_m": None,
        "attitude_error_max_deg": None,
        "yaw_error_max_deg": None,
        "thrust_cmd_peak_N": None,
        "saturated_steps": None,
        "held_dofs": [],
        "detected_at_s": None,
        "false_alarms": [],
        "steps": 0,
    }


def _outcome(result, scenario: Scenario, faults: tuple[int, ...], onset: float) -> dict:
    """Survival and its evidence from one finished :func:`co_sim.run.master.simulate` call."""
    n = result.steps
    arr = {key: value[:n] for key, value in result.arrays.items()}
    out = _empty_outcome()
    out["steps"] = n
    status = result.status
    if scenario.controller.fault_belief == "detector":
        detected = result.summary.get("fault_detected_at_s") or [None] * N_THRUSTERS
        out["detected_at_s"] = [_rounded_time(detected[i - 1]) for i in faults]
        out["false_alarms"] = [
            i + 1 for i, t in enumerate(detected) if t is not None and i + 1 not in faults
        ]
    if n == 0:
        reason = status if status != "completed" else "no step ran"
        return {**out, "survived": False, "status": status, "reason": reason}
    finite = np.isfinite(arr["eta_true"]).all(axis=1) & np.isfinite(arr["thrust_cmd"]).all(axis=1)
    if not finite.all():
        first = float(arr["t"][np.argmin(finite)])
        status = f"non_finite: the state or a thrust command is not finite at t = {first:g} s"
    else:
        out["thrust_cmd_peak_N"] = float(np.max(np.abs(arr["thrust_cmd"])))
        out["saturated_steps"] = int(np.count_nonzero(arr["saturated"]))
        out["held_dofs"] = [AXIS_NAMES[i] for i in np.flatnonzero(arr["held_dofs"][-1])]
    after = arr["t"] >= onset - 1e-9
    if finite.all() and after.any():
        eta, x_d = arr["eta_true"][after], arr["x_d"][after]
        angle_err = wrap_angle(eta[:, 3:] - x_d[:, 3:]) * DEG_PER_RAD
        out["position_error_max_m"] = float(np.max(np.linalg.norm(eta[:, :3] - x_d[:, :3], axis=1)))
        out["attitude_error_max_deg"] = float(np.max(np.linalg.norm(angle_err, axis=1)))
        out["yaw_error_max_deg"] = float(np.max(np.abs(angle_err[:, 2])))
    reasons = []
    if status != "completed":
        reasons.append(status)
    elif out["position_error_max_m"] is None:
        reasons.append("the run ended before the fault")
    else:
        if not out["position_error_max_m"] < SURVIVAL_POSITION_M:
            reasons.append(
                f"position error {out['position_error_max_m']:.4g} m >= {SURVIVAL_POSITION_M} m"
            )
        if not out["yaw_error_max_deg"] < SURVIVAL_YAW_DEG:
            reasons.append(
                f"yaw error {out['yaw_error_max_deg']:.4g} deg >= {SURVIVAL_YAW_DEG} deg"
            )
    return {**out, "survived": not reasons, "status": status, "reason": "; ".join(reasons)}


def _simulate(scenario: Scenario, plant: str, fmu_path: Path | None):
    from co_sim.run.master import simulate

    return simulate(scenario, plant=plant, fmu_path=fmu_path)


def run_task(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run one campaign task and return its row; never raises for a failed run.

    Parameters
    ----------
    task : mapping
        One of :attr:`CampaignPlan.tasks`: ``key``, ``faults``, ``method``,
        ``seed``, ``fault_time_s``, ``scenario`` (resolved dict), ``plant``,
        ``fmu_path``.

    Returns
    -------
    dict
        The row: ``key``, ``faults``, ``n_faults``, ``method``, ``seed``,
        ``survived``, ``status`` (the run's, or ``error: <type>: <message>`` for an
        exception, ``non_finite: ...`` for a NaN), ``reason`` (empty when it
        survived), the error maxima after the fault (``position_error_max_m``,
        ``attitude_error_max_deg`` (norm of the roll, pitch, yaw errors),
        ``yaw_error_max_deg``), ``thrust_cmd_peak_N`` and ``saturated_steps``
        over the run, ``held_dofs`` at the last step (axis names),
        ``detected_at_s`` (per faulty thruster, detector methods only; None when
        not detected) and ``false_alarms`` (healthy thrusters declared faulty).
        It depends on the task only: no timing, host or worker in it.
    """
    faults = tuple(int(i) for i in task["faults"])
    row: dict[str, Any] = {
        "key": task["key"],
        "faults": list(faults),
        "n_faults": len(faults),
        "method": task["method"],
        "seed": int(task["seed"]),
    }
    try:
        scenario = scenario_from_dict(task["scenario"])
        fmu_path = Path(task["fmu_path"]) if task.get("fmu_path") else None
        result = _simulate(scenario, task["plant"], fmu_path)
        row.update(_outcome(result, scenario, faults, float(task["fault_time_s"])))
    except Exception as exc:  # a failed run is a failed row (issue 7)
        status = f"error: {type(exc).__name__}: {exc}"
        row.update(_empty_outcome())
        row.update(survived=False, status=status, reason=status)
    return row


# --- the rows file and the campaign ---------------------------------------------------


def read_rows(path: Path) -> tuple[dict[str, Any] | None, dict[str, dict[str, Any]]]:
    """The header and the rows (by key) of a rows file; ``(None, {})`` if there is none.

    A last line cut short (the campaign was killed while writing it) is ignored;
    any other malformed line raises ``UsageError``.
    """
    path = Path(path)
    if not path.exists():
        return None, {}
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    header: dict[str, Any] | None = None
    rows: dict[str, dict[str, Any]] = {}
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            if number == len(lines):  # the unterminated last line: a killed write
                break
            msg = f"{str(path)!r} line {number} is not JSON; the rows file is damaged"
            raise UsageError(msg) from None
        if number == 1:
            header = record.get("header") if isinstance(record, dict) else None
            if header is None:
                msg = f"{str(path)!r} does not start with a campaign header"
                raise UsageError(msg)
            continue
        row = record.get("row") if isinstance(record, dict) else None
        if not isinstance(row, dict) or "key" not in row:
            msg = f"{str(path)!r} line {number} is not a campaign row"
            raise UsageError(msg)
        rows[row["key"]] = row
    return header, rows


def _identity_differences(old: Mapping, new: Mapping) -> list[str]:
    return sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))


def _open_rows_file(path: Path, identity: dict[str, Any]):
    """Open the rows file for appending, after cutting off a partial last line."""
    if path.exists():
        with open(path, "rb+") as f:
            data = f.read()
            end = data.rfind(b"\n") + 1
            if end < len(data):
                f.truncate(end)
        return open(path, "a", encoding="utf-8")
    with open(path, "w", encoding="utf-8") as f:
        f.write(json.dumps({"header": identity}, sort_keys=True) + "\n")
    return open(path, "a", encoding="utf-8")


@dataclass
class CampaignResult:
    """The outcome of :func:`run_campaign`.

    Attributes
    ----------
    rows : list of dict
        One per task of the plan, in row order (lost tasks as failed rows).
    totals : dict
        :func:`campaign_totals` of ``rows``.
    complete : bool
        Every task has a row in the rows file (no task lost).
    executed, resumed : int
        Rows run now, and rows taken from an earlier, interrupted run.
    lost : list of str
        Keys of tasks the executor lost (not written to the rows file: a
        rerun retries them).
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


def _prepare_out_dir(out_dir: Path, identity: dict[str, Any], force: bool) -> dict[str, dict]:
    """Check or reset the output directory; the rows to resume from."""
    if out_dir.exists() and not out_dir.is_dir():
        msg = f"output path {str(out_dir)!r} exists and is not a directory"
        raise UsageError(msg)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = (ROWS_FILE, *OUTPUT_FILES)
    if force:
        for name in names:
            (out_dir / name).unlink(missing_ok=True)
        return {}
    summary = out_dir / OUTPUT_FILES[0]
    if summary.exists():
        try:
            finished = bool(json.loads(summary.read_text(encoding="utf-8")).get("complete"))
        except (json.JSONDecodeError, AttributeError):
            finished = True
        if finished:
            msg = (
                f"{str(out_dir)!r} holds a finished campaign; choose another --out, "
                "or pass --force to discard it and run afresh"
            )
            raise UsageError(msg)
    header, rows = read_rows(out_dir / ROWS_FILE)
    if header is not None and header != identity:
        differs = _identity_differences(header, identity)
        msg = (
            f"{str(out_dir / ROWS_FILE)!r} holds rows of a different campaign (it differs in "
            f"{', '.join(differs)}); choose another --out, or pass --force to discard them"
        )
        raise UsageError(msg)
    return rows


def _lost_row(task: Mapping[str, Any], reason: str) -> dict[str, Any]:
    row = {
        "key": task["key"],
        "faults": list(task["faults"]),
        "n_faults": len(task["faults"]),
        "method": task["method"],
        "seed": task["seed"],
        **_empty_outcome(),
    }
    row.update(survived=False, status=reason, reason=reason)
    return row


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
        From :func:`plan_campaign`.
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
        Draw ``campaign.png``.
    progress : callable, optional
        ``progress(done, total)`` after each row (``total`` counts pending runs).

    Returns
    -------
    CampaignResult

    Raises
    ------
    UsageError
        For a finished campaign without ``force``, or rows of a different identity.
    KeyboardInterrupt
        Propagated after the finished rows are on disk (a rerun resumes).
    """
    out_dir = Path(out_dir)
    if executor is None:
        from co_sim.campaign.executors import LocalPoolExecutor

        executor = LocalPoolExecutor()
    done = _prepare_out_dir(out_dir, plan.identity, force)
    wanted = set(plan.keys)
    resumed = len(wanted & set(done))
    pending = [task for task in plan.tasks if task["key"] not in done]
    lost: dict[str, str] = {}
    start = time.perf_counter()
    with _open_rows_file(out_dir / ROWS_FILE, plan.identity) as rows_file:
        for count, (task, row, reason) in enumerate(executor.run(run_task, pending), start=1):
            if row is not None and row["status"] == "interrupted":
                raise KeyboardInterrupt  # Ctrl-C reached the run (inline executor)
            if row is None:
                lost[task["key"]] = reason
            else:
                rows_file.write(json.dumps({"row": row}, sort_keys=True) + "\n")
                rows_file.flush()
                done[task["key"]] = row
            if progress is not None:
                progress(count, len(pending))
    wall = time.perf_counter() - start
    by_key = {task["key"]: task for task in plan.tasks}
    rows = [
        done[key] if key in done else _lost_row(by_key[key], lost.get(key, "lost"))
        for key in plan.keys
    ]
    totals = campaign_totals(rows, plan.config["methods_run"])
    result = CampaignResult(
        rows=rows,
        totals=totals,
        complete=not lost,
        executed=len(pending) - len(lost),
        resumed=resumed,
        lost=sorted(lost),
        wall_time_s=wall,
    )
    result.paths = _write_outputs(out_dir, plan, result, executor.describe(), figure)
    return result


# --- outputs --------------------------------------------------------------------------


def campaign_totals(rows: Iterable[Mapping[str, Any]], methods: Sequence[str]) -> dict[str, Any]:
    """Runs, survivors and completed runs per method, overall and per fault count."""
    totals: dict[str, Any] = {}
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        by_count: dict[str, dict[str, int]] = {}
        for n_faults in sorted({r["n_faults"] for r in mine}):
            group = [r for r in mine if r["n_faults"] == n_faults]
            by_count[str(n_faults)] = {
                "runs": len(group),
                "survived": sum(bool(r["survived"]) for r in group),
            }
        totals[method] = {
            "runs": len(mine),
            "survived": sum(bool(r["survived"]) for r in mine),
            "completed": sum(r["status"] == "completed" for r in mine),
            "by_fault_count": by_count,
        }
    return totals


def _csv_value(column: str, row: Mapping[str, Any]) -> str:
    value = row.get(column)
    if column == "faults":
        return " ".join(str(i) for i in value)
    if column in ("held_dofs", "false_alarms"):
        return " ".join(str(x) for x in value)
    if column == "detected_at_s":
        if value is None:
            return ""
        pairs = zip(row["faults"], value, strict=True)
        return " ".join(f"{i}:{'-' if t is None else repr(t)}" for i, t in pairs)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def write_csv(rows: Iterable[Mapping[str, Any]], path: Path) -> Path:
    """``campaign.csv``: :data:`CSV_COLUMNS`, one line per row.

    Lists are space-separated (``faults`` ``"1 8"``, ``held_dofs`` ``"x y z psi"``);
    ``detected_at_s`` pairs each faulty thruster with its detection time
    (``"1:12.03 8:12.15"``, ``-`` if undetected, empty for oracle methods).
    """
    with open(path, "w", encoding="utf-8", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for row in rows:
            writer.writerow([_csv_value(column, row) for column in CSV_COLUMNS])
    return Path(path)


def plot_campaign(
    rows: Sequence[Mapping[str, Any]], methods: Sequence[str], path: Path
) -> Path:
    """The outcome grid: fault sets (columns) by method (rows).

    A cell's colour is the fraction of its seeds that survived (green all, red
    none); a black cross marks a cell where some run did not complete.
    """
    plt = pyplot()
    sets = list(dict.fromkeys(tuple(r["faults"]) for r in rows))
    col = {s: j for j, s in enumerate(sets)}
    row_of = {m: i for i, m in enumerate(methods)}
    survived = np.zeros((len(methods), len(sets)))
    runs = np.zeros((len(methods), len(sets)))
    failed = np.zeros((len(methods), len(sets)), dtype=bool)
    for r in rows:
        i, j = row_of[r["method"]], col[tuple(r["faults"])]
        runs[i, j] += 1
        survived[i, j] += bool(r["survived"])
        failed[i, j] |= r["status"] != "completed"
    fraction = np.divide(survived, runs, out=np.zeros_like(survived), where=runs > 0)
    width = max(8.0, 0.17 * len(sets) + 2.5)
    fig, ax = plt.subplots(figsize=(width, 1.6 + 0.55 * len(methods) + 0.9))
    ax.pcolormesh(
        np.arange(len(sets) + 1) - 0.5,
        np.arange(len(methods) + 1) - 0.5,
        fraction,
        cmap="RdYlGn",
        vmin=0.0,
        vmax=1.0,
        edgecolors="white",
        linewidth=0.4,
    )
    ax.invert_yaxis()
    fy, fx = np.nonzero(failed)
    ax.plot(fx, fy, "kx", ms=4, mew=0.8, linestyle="none", label="run did not complete")
    sizes = [len(s) for s in sets]
    for j in range(1, len(sets)):
        if sizes[j] != sizes[j - 1]:
            ax.axvline(j - 0.5, color="k", lw=1.2)
    ax.set_xticks(range(len(sets)))
    ax.set_xticklabels(["+".join(map(str, s)) for s in sets], rotation=90, fontsize=6)
    totals = campaign_totals(rows, methods)
    ax.set_yticks(range(len(methods)))
    ax.set_yticklabels(
        [f"{m} ({totals[m]['survived']}/{totals[m]['runs']})" for m in methods], fontsize=9
    )
    ax.set_xlabel("faulty thrusters")
    ax.set_title(
        "Fault campaign: survival per fault set (green survived, red not; "
        f"x = run did not complete); < {SURVIVAL_POSITION_M * 100:g} cm, "
        f"< {SURVIVAL_YAW_DEG:g} deg yaw after the fault",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)


def _write_outputs(
    out_dir: Path,
    plan: CampaignPlan,
    result: CampaignResult,
    executor: dict[str, Any],
    figure: bool,
) -> dict[str, Path]:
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
    paths["csv"] = write_csv(result.rows, out_dir / "campaign.csv")
    if figure:
        paths["figure"] = plot_campaign(
            result.rows, plan.config["methods_run"], out_dir / "campaign.png"
        )
    # campaign.json last: its presence with complete = true marks a finished campaign
    with open(out_dir / "campaign.json", "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=2, sort_keys=True)
        f.write("\n")
    paths["json"] = out_dir / "campaign.json"
    return paths
