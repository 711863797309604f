"""One campaign task: run it, and judge the run's survival from its arrays.

:func:`run_task` maps a task (:attr:`co_sim.campaign.plan.CampaignPlan.tasks`)
to one row, a pure function of the task: no timing, host or worker in it. The
same function runs in this process, in a local process pool or on a Dask
cluster (:mod:`co_sim.campaign.executors`), so the rows do not depend on which
executor ran them. A run that fails in any way (controller or plant error, an
exception, a NaN) is a row that did not survive, with its reason. A task the
executor lost (:func:`lost_row`) ran nowhere: its row's ``survived`` is None, and
totals count it apart (:func:`is_lost`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.campaign.plan import SURVIVAL_CROSS_TRACK_M, SURVIVAL_POSITION_M, SURVIVAL_YAW_DEG
from co_sim.scenario.spec import DETECTOR_BELIEF, Scenario, scenario_from_dict
from ftc_component.angles import DEG_PER_RAD, wrap_angle
from ftc_component.axes import AXIS_NAMES

__all__ = ["LOST_STATUS", "run_task", "failed_row", "lost_row", "is_lost"]

LOST_STATUS = "lost"
"""Status (or status prefix, ``"lost: <why>"``) of a task the executor lost: no run result."""


def _rounded_time(t: float | None) -> float | None:
    """A detection time to the nanosecond (``k * h`` carries rounding noise)."""
    return None if t is None else round(float(t), 9)


def _empty_outcome() -> dict[str, Any]:
    """The outcome fields of a row whose run produced no evidence."""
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


_MISSION_FIELDS = (
    "cross_track_rms_m",
    "cross_track_max_m",
    "waypoints_reached",
    "waypoints",
    "all_waypoints_reached",
)
"""The mission metrics a row of a mission campaign carries (None before any evidence):
cross-track RMS and maximum after the fault (m), waypoints reached within the reach
radius (in order) of the mission's waypoints, and whether all were."""


def _empty_mission() -> dict[str, Any]:
    return dict.fromkeys(_MISSION_FIELDS)


def _task_mission_fields(task: Mapping[str, Any]) -> dict[str, Any]:
    """The mission fields (all None) of a row without evidence, when the task flies a mission."""
    from co_sim.scenario.spec import MISSION_KINDS

    scenario = task.get("scenario") or {}
    kind = (scenario.get("trajectory") or {}).get("kind")
    return _empty_mission() if kind in MISSION_KINDS else {}


def _mission_outcome(result, scenario: Scenario, onset: float, finite: bool) -> dict[str, Any]:
    """The mission metrics of a run (:func:`co_sim.run.mission_report.mission_report`)."""
    from co_sim.run.mission_report import mission_report

    out = _empty_mission()
    if result.steps == 0 or not finite:
        return out
    report = mission_report(scenario, result.arrays, result.steps)
    if report is None or "waypoint_times_s" not in report:
        return out
    times = report["waypoint_times_s"]
    out["waypoints"] = len(times)
    out["waypoints_reached"] = sum(t is not None for t in times)
    out["all_waypoints_reached"] = bool(report["all_waypoints_reached"])
    after = report.get("after_fault")
    if after is not None and after.get("cross_track_max_m") is not None:
        out["cross_track_rms_m"] = after["cross_track_rms_m"]
        out["cross_track_max_m"] = after["cross_track_max_m"]
    return out


def _outcome(result, scenario: Scenario, faults: tuple[int, ...], onset: float) -> dict:
    """Survival and its evidence from one finished :func:`co_sim.run.master.simulate` call."""
    n = result.steps
    arr = {key: value[:n] for key, value in result.arrays.items()}
    out = _empty_outcome()
    if scenario.trajectory.is_mission:
        out.update(_empty_mission())
    out["steps"] = n
    status = result.status
    if scenario.controller.fault_belief == DETECTOR_BELIEF:
        detected = result.summary.get("fault_detected_at_s") or [None] * scenario.n_thrusters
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
    mission = scenario.trajectory.is_mission
    if mission:
        out.update(_mission_outcome(result, scenario, onset, bool(finite.all())))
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
    elif mission:
        reasons += _mission_reasons(out)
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


def _mission_reasons(out: Mapping[str, Any]) -> list[str]:
    """Why a mission run did not survive: off its track, off its heading, or short of a waypoint."""
    reasons = []
    cross = out["cross_track_max_m"]
    if cross is None or not cross < SURVIVAL_CROSS_TRACK_M:
        shown = "not measured" if cross is None else f"{cross:.4g} m"
        reasons.append(f"cross-track error {shown} >= {SURVIVAL_CROSS_TRACK_M} m")
    if not out["yaw_error_max_deg"] < SURVIVAL_YAW_DEG:
        reasons.append(f"yaw error {out['yaw_error_max_deg']:.4g} deg >= {SURVIVAL_YAW_DEG} deg")
    if not out["all_waypoints_reached"]:
        reasons.append(f"{out['waypoints_reached']} of {out['waypoints']} waypoints reached")
    return reasons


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
        not detected) and ``false_alarms`` (healthy thrusters declared faulty),
        ``fault_time_s`` (the instant the faults start, s); on a mission also
        ``cross_track_rms_m`` and ``cross_track_max_m`` after the fault,
        ``waypoints_reached`` of ``waypoints`` and ``all_waypoints_reached``,
        and survival is judged by the cross-track error
        (:data:`~co_sim.campaign.plan.SURVIVAL_CROSS_TRACK_M`), the yaw error and
        the waypoints.
        It depends on the task only: no timing, host or worker in it.
    """
    faults = tuple(int(i) for i in task["faults"])
    try:
        scenario = scenario_from_dict(task["scenario"])
        fmu_path = Path(task["fmu_path"]) if task.get("fmu_path") else None
        result = _simulate(scenario, task["plant"], fmu_path)
        outcome = _outcome(result, scenario, faults, float(task["fault_time_s"]))
    except Exception as exc:  # a failed run is a failed row (issue 7)
        return failed_row(task, f"error: {type(exc).__name__}: {exc}")
    return {**_task_fields(task), **outcome}


def _task_fields(task: Mapping[str, Any]) -> dict[str, Any]:
    """The fields of a row that name its task: key, fault set, method, seed."""
    faults = [int(i) for i in task["faults"]]
    return {
        "key": task["key"],
        "faults": faults,
        "n_faults": len(faults),
        "method": task["method"],
        "seed": int(task["seed"]),
        "fault_time_s": None if task.get("fault_time_s") is None else float(task["fault_time_s"]),
        "declared_held": task.get("declared_held"),
        "declared_holdable": task.get("declared_holdable"),  # None: the method does not degrade
    }


def failed_row(task: Mapping[str, Any], status: str) -> dict[str, Any]:
    """The row of a task whose run gave no evidence: not survived, ``status`` as the reason.

    Used for a run that raised (``status`` ``"error: <type>: <message>"``); a task
    the executor lost has :func:`lost_row` instead.
    """
    return {
        **_task_fields(task),
        **_empty_outcome(),
        **_task_mission_fields(task),
        "survived": False,
        "status": status,
        "reason": status,
    }


def lost_row(task: Mapping[str, Any], reason: str) -> dict[str, Any]:
    """The row of a task the executor lost (a worker died, the cluster went away).

    The task ran nowhere, so nothing is known of its survival: ``survived`` is
    None (neither survived nor failed), ``status`` and ``reason`` say why it is
    missing. Such a row is never written to the rows file, so a rerun retries it.

    Parameters
    ----------
    task : mapping
        The lost task.
    reason : str
        The executor's ``"lost: <why>"``; a reason not starting with
        :data:`LOST_STATUS` is prefixed with it.
    """
    status = reason if reason.startswith(LOST_STATUS) else f"{LOST_STATUS}: {reason}"
    return {
        **_task_fields(task),
        **_empty_outcome(),
        **_task_mission_fields(task),
        "survived": None,
        "status": status,
        "reason": status,
    }


def is_lost(row: Mapping[str, Any]) -> bool:
    """Whether ``row`` is a :func:`lost_row`: no result, counted apart from the runs that failed."""
    status = row.get("status")
    return isinstance(status, str) and (
        status == LOST_STATUS or status.startswith(f"{LOST_STATUS}:")
    )
