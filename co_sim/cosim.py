"""The co-simulation master: plant and control block in one fixed-step loop."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ftc_component.allocation import FULL_TASK
from ftc_component.dynamics import thruster_config_matrix
from ftc_component.errors import FtcError
from ftc_component.parameters import N_THRUSTERS

from . import __version__
from .errors import PlantError, UsageError
from .mcap_log import (
    LOG_FORMAT_VERSION,
    STEP_FIELDS,
    RunLogWriter,
    new_step_records,
    thruster_positions,
)
from .plants import CURRENT, ETA_NU, THRUST_CURRENT, FmuPlant, PythonPlant, file_sha256
from .scenario import FAULT_MODES, Scenario
from .sensors import SensorModel

__all__ = [
    "RunResult",
    "FaultSchedule",
    "build_controller",
    "build_trajectory",
    "build_detector",
    "run_record",
    "run_summary",
    "simulate",
    "file_sha256",
]

_DEG = 180.0 / math.pi


class FaultSchedule:
    """The scenario's plant fault events, resolved to control steps.

    ``apply(k)`` returns True when the plant's fault modes or efficiencies change at
    step ``k``; :attr:`fault` and :attr:`efficiency` then hold the new values,
    which act over ``[k h, (k+1) h)`` and after.
    """

    def __init__(self, scenario: Scenario):
        self.fault = np.zeros(N_THRUSTERS, dtype=np.int64)
        self.efficiency = np.ones(N_THRUSTERS)
        self._events: dict[int, list] = {}
        for event in scenario.faults:
            self._events.setdefault(scenario.fault_step(event), []).append(event)
        self.event_steps = frozenset(self._events)
        """The steps at which :meth:`apply` changes something."""
        self.onsets: dict[int, float] = {
            e.thruster: scenario.fault_step(e) * scenario.control_period_s
            for e in scenario.faults
            if e.mode != "healthy"
        }

    def apply(self, k: int) -> bool:
        """Update the fault state for step ``k``; True if anything changed."""
        events = self._events.get(k)
        if not events:
            return False
        for event in events:
            i = event.thruster - 1
            self.fault[i] = FAULT_MODES[event.mode]
            if event.efficiency is not None:
                self.efficiency[i] = event.efficiency
        return True

    def oracle_psi(self) -> np.ndarray:
        """The paper's fault belief: 1 for a working thruster, 0 for a failed one."""
        return np.where(self.fault == 0, 1.0, 0.0)


def build_controller(scenario: Scenario):
    """The :class:`ftc_component.controller.TaskSpaceController` the scenario configures.

    The controller's model is the plant's parameters with ``M_A``, ``C_A`` and
    ``D`` scaled by ``controller.hydro_scale`` (Case 2: 1.25).
    """
    from ftc_component.controller import Gains, TaskSpaceController

    spec = scenario.controller
    gains = Gains.from_natural_frequency(np.array(spec.wn), np.array(spec.zeta))
    return TaskSpaceController(
        scenario.plant_parameters(),
        gains=gains,
        hydro_scale=spec.hydro_scale,
        allocator=spec.allocator,
        degrade=spec.degrade,
        thrust_limit=spec.thrust_limit_N,
    )


def build_trajectory(scenario: Scenario):
    """The reference trajectory object of the scenario."""
    from ftc_component.trajectory import CircleTrajectory, HoldTrajectory

    spec = scenario.trajectory
    attitude = np.radians(spec.attitude_deg)
    if spec.kind == "circle":
        return CircleTrajectory(
            diameter=spec.diameter_m, period=spec.period_s, depth=spec.depth_m, attitude=attitude
        )
    return HoldTrajectory(pose=(0.0, 0.0, spec.depth_m, *attitude))


def build_detector(scenario: Scenario):
    """The current-based fault detector, or None for the oracle belief."""
    if scenario.controller.fault_belief != "detector":
        return None
    from ftc_component.fault_detection import CurrentFaultDetector

    return CurrentFaultDetector(
        scenario.plant_parameters(),
        current_noise_sigma=max(scenario.noise.current_std_A, 1e-3),
        period=scenario.control_period_s,
    )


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


def _wrap(angle: np.ndarray) -> np.ndarray:
    return np.mod(np.asarray(angle) + np.pi, 2.0 * np.pi) - np.pi


def _float_slices() -> dict[str, slice]:
    """Offsets of the float64 fields within a step record's float block."""
    slices, offset = {}, 0
    for name, ros_type, count in STEP_FIELDS:
        if ros_type == "float64":
            slices[name] = slice(offset, offset + count)
            offset += count
    return slices


_SLICES = _float_slices()
_N_FLOATS = sum(count for _, ros_type, count in STEP_FIELDS if ros_type == "float64")
_ETA_TRUE = _SLICES["eta_true"]
_ETA_NU_TRUE = slice(_SLICES["eta_true"].start, _SLICES["nu_true"].stop)
_ETA_NU_MEAS = slice(_SLICES["eta_meas"].start, _SLICES["nu_meas"].stop)
_THRUST_CMD = _SLICES["thrust_cmd"]
_THRUST_CURRENT = slice(_SLICES["thrust"].start, _SLICES["current"].stop)
_CURRENT = _SLICES["current"]
_CURRENT_MEAS = _SLICES["current_meas"]
_UNALLOCATED = _SLICES["unallocated"]
# eta_meas, nu_meas, x_d, x_d_dot, x_d_ddot are contiguous: the controller's inputs
_CONTROLLER_INPUTS = slice(_SLICES["eta_meas"].start, _SLICES["x_d_ddot"].stop)
assert (
    _SLICES["nu_true"].start == _ETA_TRUE.stop
    and _SLICES["current"].start == _SLICES["thrust"].stop
)


def _measure_currents(f64: np.ndarray, start: int, stop: int, current0: np.ndarray) -> int:
    """Add the drawn current to the current noise of steps ``start .. stop - 1``.

    Step ``k`` measures the current drawn over ``[t_{k-1}, t_k)``, which is step
    ``k - 1``'s ``current`` field (``current0`` for step 0): the same sums the
    loop forms one step at a time when a detector needs them. Returns ``stop``.
    """
    if start < stop:
        first = max(start, 1)
        f64[first:stop, _CURRENT_MEAS] += f64[first - 1 : stop - 1, _CURRENT]
        if start == 0:
            f64[0, _CURRENT_MEAS] += current0
    return stop


def _arrays(rec: np.ndarray) -> dict[str, np.ndarray]:
    """The run's arrays (contiguous copies) from its step records."""
    return {name: np.array(rec[name]) for name, _, _ in STEP_FIELDS}


def _summarize(scenario: Scenario, arrays: dict[str, np.ndarray], n: int) -> dict[str, Any]:
    if n == 0:
        return {}
    eta = arrays["eta_true"][:n]
    x_d = arrays["x_d"][:n]
    pos_err = np.linalg.norm(eta[:, :3] - x_d[:, :3], axis=1)
    att_err = np.linalg.norm(_wrap(eta[:, 3:] - x_d[:, 3:]), axis=1) * _DEG
    thrust = arrays["thrust"][:n]
    return {
        "position_error_rms_m": float(np.sqrt(np.mean(pos_err**2))),
        "position_error_max_m": float(np.max(pos_err)),
        "attitude_error_rms_deg": float(np.sqrt(np.mean(att_err**2))),
        "attitude_error_max_deg": float(np.max(att_err)),
        "thrust_peak_N": [float(x) for x in np.max(np.abs(thrust), axis=0)],
        "thrust_cmd_peak_N": [float(x) for x in np.max(np.abs(arrays["thrust_cmd"][:n]), axis=0)],
        "saturated_steps": int(np.count_nonzero(arrays["saturated"][:n])),
    }


def _initial_state(scenario: Scenario, trajectory) -> tuple[np.ndarray, np.ndarray]:
    """On the reference with its velocity, plus the scenario's offsets (deg -> rad)."""
    eta0, nu0 = trajectory.initial_state()
    eta_offset = np.array(scenario.initial.eta_offset, dtype=float)
    nu_offset = np.array(scenario.initial.nu_offset, dtype=float)
    eta_offset[3:] = np.radians(eta_offset[3:])
    nu_offset[3:] = np.radians(nu_offset[3:])
    return eta0 + eta_offset, nu0 + nu_offset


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
        "fault_detected_at_s": detected_at,
        "wall_time_s": wall,
        "real_time_factor": (done * h / wall) if wall > 0 else None,
        "status": status,
        "package_version": __version__,
        "command_delay_steps": command_delay_steps,
    }


def _open_plant(scenario: Scenario, plant: str, fmu_path: Path | None, eta0, nu0):
    params = scenario.plant_parameters()
    if plant == "python":
        return PythonPlant(params, eta0, nu0, scenario.plant.internal_step_s)
    return FmuPlant(fmu_path, params, eta0, nu0, scenario.plant.internal_step_s)


def simulate(
    scenario: Scenario,
    *,
    plant: str = "fmu",
    fmu_path: Path | None = None,
    log_path: Path | None = None,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[int, float], bool] | None = None,
    command_delay_steps: int = 0,
) -> RunResult:
    """Run one scenario: ``sample -> sense -> control -> set inputs -> doStep``.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario.
    plant : {"fmu", "python"}
        The ODIN FMU (``fmu_path`` required) or the Python reference plant.
    fmu_path : Path, optional
        The plant FMU (FMI 2.0 or 3.0 Co-Simulation).
    log_path : Path, optional
        Where to write the MCAP log (must not exist); no log when None.
    progress : callable, optional
        Called with the number of steps done, about every 1 % of the run.
    stop : callable, optional
        ``stop(k, t) -> bool``, checked before each step; True ends the run with
        status ``stopped``.
    command_delay_steps : {0, 1}
        0: the command computed from the sample at ``t_k`` drives the plant over
        ``[t_k, t_{k+1})`` (the control block runs between the plant's steps).
        1: over ``[t_{k+1}, t_{k+2})``, zero thrust over the first interval, and
        the detector pairs each current with the command that drove it: the
        coupling of a Jacobi master such as libcosim
        (:mod:`co_sim.libcosim_master`), reproduced here to compare with it.

    Returns
    -------
    RunResult
        Status ``completed``, ``stopped``, or ``plant_error: ...`` /
        ``controller_error: ...`` with the reason; the arrays of every completed
        step; ``wall_time_s`` of the loop (sensing, control, FMU exchange and
        logging, SPEC sec. 7).
    """
    if command_delay_steps not in (0, 1):
        msg = f"command_delay_steps must be 0 or 1, got {command_delay_steps!r}"
        raise UsageError(msg)
    h = scenario.control_period_s
    n_steps = scenario.steps
    trajectory = build_trajectory(scenario)
    eta0, nu0 = _initial_state(scenario, trajectory)
    controller = build_controller(scenario)
    detector = build_detector(scenario)
    schedule = FaultSchedule(scenario)
    sensors = SensorModel(scenario.noise, scenario.seed)
    params = scenario.plant_parameters()
    thruster_xyz = thruster_positions(thruster_config_matrix(params))
    fmu_sha = file_sha256(fmu_path) if plant == "fmu" and fmu_path is not None else None
    the_plant = _open_plant(scenario, plant, fmu_path, eta0, nu0)
    record = run_record(scenario, plant, getattr(the_plant, "fmi_version", None), fmu_sha)
    if command_delay_steps:
        record["command_delay_steps"] = command_delay_steps
    log = RunLogWriter(log_path, record, scenario.period_ns).open() if log_path else None

    # Every step is written into one row of a packed record array whose bytes are
    # the logged CDR message; the run's arrays are views of its fields.
    rec = new_step_records(n_steps)
    status = "completed"
    done = 0
    detected_at: list[float | None] = [None] * N_THRUSTERS
    last_cmd = np.zeros(N_THRUSTERS)
    pending = np.zeros(N_THRUSTERS)  # command_delay_steps = 1: the next interval's command
    progress_every = max(1, n_steps // 100)
    # the log takes the finished rows a simulated second at a time (n_steps + 1: never)
    log_every = log.flush_every if log is not None else n_steps + 1
    held_dofs: tuple[int, ...] | None = None
    wall_start = time.perf_counter()
    try:
        rec["step"] = np.arange(n_steps)
        times = rec["step"] * h
        rec["t"] = times
        x_d_all, x_d_dot_all, x_d_ddot_all = trajectory.sample(times)
        rec["x_d"], rec["x_d_dot"], rec["x_d_ddot"] = x_d_all, x_d_dot_all, x_d_ddot_all
        # float views of each row: [t, eta_true, nu_true, eta_meas, nu_meas, ...]
        flat = rec.view(np.uint8).reshape(n_steps, rec.dtype.itemsize)
        first_float = rec.dtype.fields["t"][1]
        f64 = flat[:, first_float : first_float + 8 * _N_FLOATS].view("<f8")
        fault_col, psi_col, held_col = rec["fault"], rec["psi"], rec["held_dofs"]
        psi = schedule.oracle_psi()
        fault_col[:] = schedule.fault
        psi_col[:] = psi
        the_plant.set_faults(schedule.fault, schedule.efficiency, 0.0)
        out = the_plant.sample()
        # a plant's sample() fills the same buffer every call: views taken once
        out_eta_nu, out_current, out_thrust_current = (
            out[ETA_NU],
            out[CURRENT],
            out[THRUST_CURRENT],
        )
        current0 = out_current.copy()  # drawn before the run: step 0's measured current
        currents_measured = 0
        # the sensor noise of every step, written into the measurement fields at once
        # (the same draws in the same order); each step then adds the truth in place
        sensors.noise_into(f64[:, _ETA_NU_MEAS], f64[:, _CURRENT_MEAS])
        exchange, controller_step = the_plant.exchange, controller.step_packed
        event_steps = schedule.event_steps
        for k in range(n_steps):
            t = k * h
            if stop is not None and stop(k, t):
                status = "stopped"
                break
            row = f64[k]
            changed = k in event_steps and schedule.apply(k)
            if changed:
                the_plant.set_faults(schedule.fault, schedule.efficiency, t)
                fault_col[k:] = schedule.fault
                if detector is None:
                    psi = schedule.oracle_psi()
                    psi_col[k:] = psi
            if log is not None and (changed or k == 0):
                log.write_scene(k, schedule.fault, schedule.efficiency, thruster_xyz, params.r)
            row[_ETA_NU_TRUE] = out_eta_nu
            meas = row[_ETA_NU_MEAS]
            meas += out_eta_nu
            if detector is not None:
                # the detector reads the measured current now; without one it is
                # filled in for whole blocks of steps (_measure_currents)
                current_meas = row[_CURRENT_MEAS]
                current_meas += out_current
                fdi = detector.update(t, last_cmd, current_meas)
                if fdi.changed:
                    psi = np.array(fdi.psi, dtype=float)
                    psi_col[k:] = psi
                    for i in range(N_THRUSTERS):
                        if detected_at[i] is None and fdi.detected_at[i] is not None:
                            detected_at[i] = float(fdi.detected_at[i])
                            if log is not None:
                                log.write_fdi_event(k, i + 1, int(fdi.mode[i]), "fault_declared")
            try:
                ctrl = controller_step(t, row[_CONTROLLER_INPUTS], psi)
            except FtcError as exc:
                status = f"controller_error: {exc}"
                break
            thrust_cmd = applied = ctrl.thrust_cmd
            if command_delay_steps:
                applied, pending = pending, np.array(thrust_cmd)
            try:
                exchange(applied, t, h)  # refills ``out`` (and so the views above)
            except PlantError as exc:
                status = f"plant_error: {exc}"
                break
            last_cmd = applied
            row[_THRUST_CMD] = thrust_cmd
            row[_THRUST_CURRENT] = out_thrust_current
            if ctrl.saturated or ctrl.held_dofs != FULL_TASK:
                # zero otherwise: Eq. 15 solved exactly on the full task
                row[_UNALLOCATED] = ctrl.unallocated
            if ctrl.saturated:
                rec["saturated"][k] = True
            if ctrl.held_dofs != held_dofs:
                held_dofs = ctrl.held_dofs
                held_col[k:] = 0
                held_col[k:, list(held_dofs)] = 1
            done = k + 1
            if done % log_every == 0:
                if detector is None:
                    currents_measured = _measure_currents(f64, currents_measured, done, current0)
                log.write_steps(rec, done)
            if progress is not None and done % progress_every == 0:
                progress(done)
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        if detector is None and done:
            _measure_currents(f64, currents_measured, done, current0)
        # SPEC sec. 7: the loop's time, plus finishing the log (its summary and
        # index); shutting the plant down and the run statistics are not loop work
        wall = time.perf_counter() - wall_start
        the_plant.close()
        arrays = _arrays(rec[:done])
        stats = _summarize(scenario, arrays, done)
        if log is not None:
            close_start = time.perf_counter()
            log.close(
                {"status": status, "steps": done, **stats, "fault_detected_at_s": detected_at},
                records=rec,
                stop=done,
            )
            wall += time.perf_counter() - close_start
    summary = run_summary(
        scenario,
        done=done,
        plant=plant,
        fmi_version=record["fmi_version"],
        fmu_sha256=fmu_sha,
        stats=stats,
        schedule=schedule,
        detected_at=detected_at,
        wall=wall,
        status=status,
        command_delay_steps=command_delay_steps,
    )
    return RunResult(status=status, steps=done, wall_time_s=wall, arrays=arrays, summary=summary)
