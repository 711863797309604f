"""The co-simulation master: plant and control block in one fixed-step loop."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from co_sim.errors import UsageError
from co_sim.run.context import NativeRun
from co_sim.run.failures import failure_status
from co_sim.run.names import FMU_PLANT
from co_sim.run.result import RunResult, run_record, run_summary
from co_sim.scenario.spec import Scenario
from ftc_component.axes import FULL_TASK

if TYPE_CHECKING:
    from co_sim.run.live import LiveView

__all__ = [
    "RunResult",
    "run_record",
    "run_summary",
    "simulate",
]


def _measure_currents(f64: np.ndarray, layout, start: int, stop: int, current0: np.ndarray) -> int:
    """Add the drawn current to the current noise of steps ``start .. stop - 1``.

    Step ``k`` measures the current drawn over ``[t_{k-1}, t_k)``, which is step
    ``k - 1``'s ``current`` field (``current0`` for step 0): the same sums the
    loop forms one step at a time when a detector needs them. Returns ``stop``.
    """
    if start < stop:
        first = max(start, 1)
        f64[first:stop, layout.current_meas] += f64[first - 1 : stop - 1, layout.current]
        if start == 0:
            f64[0, layout.current_meas] += current0
    return stop


def _idle_commands(controller, n_thrusters: int) -> np.ndarray:
    """The command of zero thrust for each thruster: its curve's neutral command for a
    vehicle on measured curves (SPEC sec. 10), 0 N for an ideal one.

    What a master holds before the first command (``command_delay_steps = 1``'s first
    interval) and what the detector pairs with the current drawn before the run.
    """
    curves = getattr(controller, "curves", None)
    if curves is None:
        return np.zeros(n_thrusters)
    return np.array([curve.neutral for curve in curves], dtype=float)


def simulate(
    scenario: Scenario,
    *,
    plant: str = FMU_PLANT,
    fmu_path: Path | None = None,
    log_path: Path | None = None,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[int, float], bool] | None = None,
    command_delay_steps: int = 0,
    live: LiveView | None = None,
) -> RunResult:
    """Run one scenario: ``sample -> sense -> control -> set inputs -> doStep``.

    The plant's thruster inputs take the controller's ``ControlOutput.command``:
    the allocated thrust (N) itself for an ideal vehicle (the FMU's
    ``thrust_cmd[k]``), the believed curves' ESC commands for a vehicle on
    measured curves (the FMU's ``command[k]``, SPEC sec. 10; the plant object
    resolves which inputs its FMU has). The step log holds both, ``thrust_cmd``
    (N) and ``command``; the detector pairs each current with the command the
    plant held.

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
    live : LiveView, optional
        Serve the run to Foxglove as it goes, paced (:mod:`co_sim.run.live`;
        ``log_path`` required). The log is the same; the view wraps the log
        writer once before the loop, so the loop has no step of its own for it.

    Returns
    -------
    RunResult
        Status ``completed``, ``stopped``, ``interrupted``, or ``plant_error: ...``
        / ``controller_error: ...`` with the reason (any exception the plant or the
        control block raises while stepping ends the run so, the log closed); the
        arrays of every completed step; ``wall_time_s`` of the loop (sensing,
        control, FMU exchange and logging, SPEC sec. 7).
    """
    if command_delay_steps not in (0, 1):
        msg = f"command_delay_steps must be 0 or 1, got {command_delay_steps!r}"
        raise UsageError(msg)
    if live is not None and log_path is None:
        msg = "a live view serves the run's log messages: give log_path"
        raise UsageError(msg)
    run = NativeRun(
        scenario,
        plant=plant,
        fmu_path=fmu_path,
        log_path=log_path,
        command_delay_steps=command_delay_steps,
    )
    if live is not None:  # the live view's one hook: it logs as the log does, and serves
        run.log = live.attach(run.log)
    h = scenario.control_period_s
    n_steps = scenario.steps
    # the loop's objects as locals
    the_plant, controller, detector = run.plant, run.controller, run.detector
    schedule = run.schedule
    log, rec, detected_at = run.log, run.records, run.detected_at
    thruster_xyz, hull_radius = run.thruster_xyz, run.hull_radius
    n_thrusters = scenario.n_thrusters
    # the step record's float-block slices (co_sim.log.step_layout) as locals
    layout = run.layout
    eta_nu_true_at, eta_nu_meas_at = layout.eta_nu_true, layout.eta_nu_meas
    controller_inputs_at, thrust_cmd_at = layout.controller_inputs, layout.thrust_cmd
    thrust_current_at, current_meas_at = layout.thrust_current, layout.current_meas
    unallocated_at = layout.unallocated
    command_at = getattr(layout, "command", None)  # the ESC command (SPEC sec. 10)
    # the ocean current (filled ahead into the records): set when it changes, so a run
    # without one never touches the plant's current inputs
    current_ned_at = layout.current_ned
    current_varies = any(scenario.current.std_mps)
    current_once = not scenario.current.is_zero and not current_varies
    status = "completed"
    done = 0
    # zero thrust: 0 N, or each curve's neutral command
    last_cmd = _idle_commands(controller, n_thrusters)
    pending = last_cmd.copy()  # command_delay_steps = 1: the next interval's command
    progress_every = run.progress_every
    # the log takes the finished rows a simulated second at a time (n_steps + 1: never)
    log_every = log.flush_every if log is not None else n_steps + 1
    held_dofs: tuple[int, ...] | None = None
    wall_start = time.perf_counter()
    try:
        # every step is written into one row of a packed record array whose bytes are
        # the logged CDR message; f64 views each row's floats [t, eta_true, nu_true, ...]
        f64 = run.fill_ahead()
        fault_col, psi_col, held_col = rec["fault"], rec["psi"], rec["held_dofs"]
        psi = schedule.oracle_psi()
        the_plant.set_faults(schedule.fault, schedule.efficiency, 0.0)
        out = the_plant.sample()
        # a plant's sample() fills the same buffer every call: views taken once
        out_eta_nu, out_current, out_thrust_current = (
            out[the_plant.eta_nu],
            out[the_plant.current],
            out[the_plant.thrust_current],
        )
        current0 = out_current.copy()  # drawn before the run: step 0's measured current
        currents_measured = 0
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
                try:
                    the_plant.set_faults(schedule.fault, schedule.efficiency, t)
                except Exception as exc:  # any failure ends the run, logged
                    status = failure_status("plant_error", exc)
                    break
                fault_col[k:] = schedule.fault
                if detector is None:
                    psi = schedule.oracle_psi()
                    psi_col[k:] = psi
            if log is not None and (changed or k == 0):
                log.write_scene(k, schedule.fault, schedule.efficiency, thruster_xyz, hull_radius)
            if current_varies or (current_once and k == 0):
                try:
                    the_plant.set_current(row[current_ned_at], t)
                except Exception as exc:  # any failure ends the run, logged
                    status = failure_status("plant_error", exc)
                    break
            row[eta_nu_true_at] = out_eta_nu
            meas = row[eta_nu_meas_at]
            meas += out_eta_nu
            if detector is not None:
                # the detector reads the measured current now; without one it is
                # filled in for whole blocks of steps (_measure_currents)
                current_meas = row[current_meas_at]
                current_meas += out_current
                try:
                    fdi = detector.update(t, last_cmd, current_meas)
                except Exception as exc:  # any failure ends the run, logged
                    status = failure_status("controller_error", exc)
                    break
                if fdi.changed:
                    psi = np.array(fdi.psi, dtype=float)
                    psi_col[k:] = psi
                    for i in range(n_thrusters):
                        if detected_at[i] is None and fdi.detected_at[i] is not None:
                            detected_at[i] = float(fdi.detected_at[i])
                            if log is not None:
                                log.write_fdi_event(k, i + 1, int(fdi.mode[i]), "fault_declared")
            try:
                ctrl = controller_step(t, row[controller_inputs_at], psi)
            except Exception as exc:  # any failure ends the run, logged
                status = failure_status("controller_error", exc)
                break
            thrust_cmd = ctrl.thrust_cmd
            command = applied = ctrl.command  # thrust_cmd itself for an ideal vehicle
            if command_delay_steps:
                applied, pending = pending, np.array(command)
            try:
                exchange(applied, t, h)  # refills ``out`` (and so the views above)
            except Exception as exc:  # any failure ends the run, logged
                status = failure_status("plant_error", exc)
                break
            last_cmd = applied
            row[thrust_cmd_at] = thrust_cmd
            if command_at is not None:
                row[command_at] = command
            row[thrust_current_at] = out_thrust_current
            if ctrl.saturated or ctrl.held_dofs != FULL_TASK:
                # zero otherwise: Eq. 15 solved exactly on the full task
                row[unallocated_at] = ctrl.unallocated
            if ctrl.saturated:
                rec["saturated"][k] = True
            if ctrl.held_dofs != held_dofs:
                held_dofs = ctrl.held_dofs
                held_col[k:] = 0
                held_col[k:, list(held_dofs)] = 1
            done = k + 1
            if done % log_every == 0:
                if detector is None:
                    currents_measured = _measure_currents(
                        f64, layout, currents_measured, done, current0
                    )
                log.write_steps(rec, done)
            if progress is not None and done % progress_every == 0:
                progress(done)
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        if detector is None and done:
            _measure_currents(f64, layout, currents_measured, done, current0)
        # SPEC sec. 7: the loop's time, plus finishing the log (its summary and
        # index); shutting the plant down and the run statistics are not loop work
        wall = time.perf_counter() - wall_start
        wall += run.finish(status, done)
    return run.result(status, done, wall)
