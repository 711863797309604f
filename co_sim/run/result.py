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


def summarize_errors(scenario: Scenario, arrays: dict[str, np.ndarray], n: int) -> dict[str, Any]:
    """Tracking errors and thrust peaks over the first ``n`` steps (empty when none ran)."""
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
    }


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
