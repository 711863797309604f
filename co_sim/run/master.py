"""The co-simulation master: plant and control block in one fixed-step loop."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from co_sim.errors import PlantError, UsageError
from co_sim.fmu.plant import CURRENT, ETA_NU, THRUST_CURRENT, FmuPlant, PythonPlant
from co_sim.hashing import file_sha256
from co_sim.log import RunLogWriter, new_step_records, step_layout, thruster_positions
from co_sim.run.result import (
    RunResult,
    run_record,
    run_summary,
    step_arrays,
    summarize_errors,
)
from co_sim.scenario.build import (
    FaultSchedule,
    build_controller,
    build_detector,
    build_trajectory,
    initial_state,
)
from co_sim.scenario.sensors import SensorModel
from co_sim.scenario.spec import Scenario
from ftc_component.allocation import FULL_TASK
from ftc_component.dynamics import thruster_config_matrix
from ftc_component.errors import FtcError
from ftc_component.parameters import N_THRUSTERS

__all__ = [
    "RunResult",
    "run_record",
    "run_summary",
    "simulate",
]

# The step record's float-block slices (defined and checked in co_sim.log.step_layout),
# bound as module globals for the loop.
_ETA_NU_TRUE = step_layout.ETA_NU_TRUE
_ETA_NU_MEAS = step_layout.ETA_NU_MEAS
_CONTROLLER_INPUTS = step_layout.CONTROLLER_INPUTS
_THRUST_CMD = step_layout.THRUST_CMD
_THRUST_CURRENT = step_layout.THRUST_CURRENT
_CURRENT = step_layout.CURRENT
_CURRENT_MEAS = step_layout.CURRENT_MEAS
_UNALLOCATED = step_layout.UNALLOCATED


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
        (:mod:`co_sim.run.libcosim`), reproduced here to compare with it.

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
    eta0, nu0 = initial_state(scenario, trajectory)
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
        first_float = step_layout.FLOAT_BLOCK_OFFSET
        f64 = flat[:, first_float : first_float + 8 * step_layout.N_FLOATS].view("<f8")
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
        arrays = step_arrays(rec[:done])
        stats = summarize_errors(scenario, arrays, done)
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
