"""The result of a run, whichever master ran it: arrays, statistics, ``summary.json``, ``run``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from co_sim import __version__
from co_sim.log import LOG_FORMAT_VERSION, STEP_FIELDS
from co_sim.run.provenance import LINEAR_ALGEBRA_KEY, linear_algebra_build
from co_sim.scenario.build import FaultSchedule
from co_sim.scenario.spec import Scenario
from ftc_component.angles import DEG_PER_RAD, wrap_angle

__all__ = [
    "RunResult",
    "run_record",
    "run_summary",
    "step_arrays",
    "summarize_errors",
    "actuator_summary",
    "has_curves",
    "STEADY_WINDOW_S",
]


def run_record(
    scenario: Scenario, plant: str, fmi_version: int | None, fmu_sha256: str | None
) -> dict[str, Any]:
    """The ``run`` metadata of a log: everything needed to reproduce the run."""
    return {
        "log_format_version": LOG_FORMAT_VERSION,
        "package_version": __version__,
        "scenario": scenario.to_dict(),
        "seed": scenario.seed,
        "plant": plant,
        "fmi_version": fmi_version,
        "fmu_sha256": fmu_sha256,
        LINEAR_ALGEBRA_KEY: linear_algebra_build(),
    }


@dataclass
class RunResult:
    """Outcome and statistics of one co-simulation run."""

    status: str
    steps: int
    wall_time_s: float
    arrays: dict[str, np.ndarray] = field(repr=False)
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def completed(self) -> bool:
        """True when every step ran."""
        return self.status == "completed"


def step_arrays(rec: np.ndarray) -> dict[str, np.ndarray]:
    """The run's arrays (contiguous copies) from its step records."""
    return {name: np.array(rec[name]) for name, _, _ in STEP_FIELDS}


STEADY_WINDOW_S = 5.0
"""The window (s) at the end of a run over which ``position_error_steady_m`` averages
the position error: what a steady disturbance such as a current leaves (SPEC sec. 9)."""


def has_curves(scenario: Scenario) -> bool:
    """Whether the scenario's vehicle runs on measured thruster curves (SPEC sec. 10)."""
    thrusters = scenario.vehicle.get("thrusters") or ()
    return any(isinstance(t, dict) and t.get("curve") is not None for t in thrusters)


def actuator_summary(
    arrays: dict[str, np.ndarray], n: int, command_delay_steps: int = 0
) -> dict[str, Any]:
    """A curve vehicle's commands and its actuator-side model error over ``n`` steps.

    ``command_min`` / ``command_max``: each thruster's smallest and largest logged
    command (the curve's unit, us for a T200). The model error compares, over the
    healthy thrusters' steps (``fault`` 0) whose believed thrust is not 0, the thrust
    the plant delivered with the thrust the controller believed its command gives
    (``thrust_cmd``, which the believed curve maps the command back to): the
    delivered thrust of the interval a command drove (``command_delay_steps`` later
    with a delayed coupling). ``actuator_thrust_ratio`` is the least-squares ratio
    ``sum(delivered * believed) / sum(believed**2)``: 1 when plant and belief
    agree, the plant's ``thrust_scale`` for a sagging battery on the same curve
    (0.85 for ``bluerov2_t200_sag``), a thruster's ``efficiency`` below 1 and a lag
    lower it too. ``actuator_thrust_error_rms_N`` is the RMS of ``delivered -
    believed`` (N). Both are left out when no step qualifies.
    """
    if n == 0 or "command" not in arrays:
        return {}
    command = arrays["command"][:n]
    stats: dict[str, Any] = {
        "command_min": [float(x) for x in np.min(command, axis=0)],
        "command_max": [float(x) for x in np.max(command, axis=0)],
    }
    delay = int(command_delay_steps)
    if n <= delay:
        return stats
    believed = arrays["thrust_cmd"][: n - delay]
    delivered = arrays["thrust"][delay:n]
    healthy = (arrays["fault"][delay:n] == 0) & (believed != 0.0)
    if not np.any(healthy):
        return stats
    b, d = believed[healthy], delivered[healthy]
    stats["actuator_thrust_ratio"] = float(np.dot(d, b) / np.dot(b, b))
    stats["actuator_thrust_error_rms_N"] = float(np.sqrt(np.mean((d - b) ** 2)))
    return stats


def summarize_errors(
    scenario: Scenario, arrays: dict[str, np.ndarray], n: int, command_delay_steps: int = 0
) -> dict[str, Any]:
    """Tracking errors and thrust peaks over the first ``n`` steps (empty when none ran).

    For a vehicle on measured curves also :func:`actuator_summary` (commands and
    the actuator-side model error; ``command_delay_steps`` aligns the delivered
    thrust with the command that drove it).
    """
    if n == 0:
        return {}
    eta = arrays["eta_true"][:n]
    x_d = arrays["x_d"][:n]
    pos_err = np.linalg.norm(eta[:, :3] - x_d[:, :3], axis=1)
    att_err = np.linalg.norm(wrap_angle(eta[:, 3:] - x_d[:, 3:]), axis=1) * DEG_PER_RAD
    thrust = arrays["thrust"][:n]
    t = arrays["t"][:n]
    end = t[-1] + scenario.control_period_s
    steady = t >= end - STEADY_WINDOW_S  # the last 5 s (all of a shorter run)
    return {
        "position_error_rms_m": float(np.sqrt(np.mean(pos_err**2))),
        "position_error_steady_m": float(np.mean(pos_err[steady])),
        "position_error_max_m": float(np.max(pos_err)),
        "attitude_error_rms_deg": float(np.sqrt(np.mean(att_err**2))),
        "attitude_error_max_deg": float(np.max(att_err)),
        "thrust_peak_N": [float(x) for x in np.max(np.abs(thrust), axis=0)],
        "thrust_cmd_peak_N": [float(x) for x in np.max(np.abs(arrays["thrust_cmd"][:n]), axis=0)],
        "saturated_steps": int(np.count_nonzero(arrays["saturated"][:n])),
    } | (actuator_summary(arrays, n, command_delay_steps) if has_curves(scenario) else {})


def run_summary(
    scenario: Scenario,
    *,
    done: int,
    plant: str,
    fmi_version: int | None,
    fmu_sha256: str | None,
    stats: dict[str, Any],
    schedule: FaultSchedule,
    detected_at: list[float | None],
    wall: float,
    status: str,
    command_delay_steps: int,
) -> dict[str, Any]:
    """The ``summary.json`` content of a run, whichever master ran it."""
    h = scenario.control_period_s
    return {
        "scenario": scenario.name,
        "seed": scenario.seed,
        "steps": done,
        "control_period_s": h,
        "simulated_time_s": done * h,
        "plant": plant,
        "fmi_version": fmi_version,
        "fmu_sha256": fmu_sha256,
        **stats,
        "fault_onsets_s": {str(k): v for k, v in sorted(schedule.onsets.items())},
        "current_ned_mean_mps": list(scenario.current.velocity_ned_mps),
        "fault_detected_at_s": detected_at,
        "wall_time_s": wall,
        "real_time_factor": (done * h / wall) if wall > 0 else None,
        "status": status,
        "package_version": __version__,
        "command_delay_steps": command_delay_steps,
    }
