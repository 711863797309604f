"""A second, independent master: the exported OSP system stepped by libcosim (libcosimpy)."""

from __future__ import annotations

import functools
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.fmu.variables import indexed_names
from co_sim.hashing import file_sha256
from co_sim.log import COMMAND_DELAY_KEY
from co_sim.osp.controller_fmu import COMMAND_DELAY, recent_messages
from co_sim.osp.errors import MissingExtraError, OspError, require_extra
from co_sim.osp.pythonfmu_exit import guard_pythonfmu_exit
from co_sim.osp.system import (
    COMMAND_DELAY_STEPS,
    CONTROLLER_NAME,
    FAULTS_FILE,
    PLANT_FMI_VERSION,
    PLANT_NAME,
    SYSTEM_FILE,
    check_system,
    read_system,
)
from co_sim.run.context import RunContext
from co_sim.run.failures import failed_step_status
from co_sim.run.names import FMU_PLANT, LIBCOSIM_MASTER
from co_sim.run.result import RunResult, run_record
from co_sim.scenario.spec import Scenario
from ftc_component.axes import N_DOF

__all__ = [
    "ReadBlocks",
    "read_blocks",
    "load_libcosim",
    "last_error",
    "variable_references",
    "split_blocks",
    "record_step",
    "restore_sys_path",
    "system_run_record",
    "system_run_context",
    "simulate_libcosim",
]

_LOG_LEVEL_SET = False


@dataclass(frozen=True)
class ReadBlocks:
    """What a master reads after each step, ``(base, count)`` blocks in this order.

    Attributes
    ----------
    controller_reals, controller_integers : tuple of (str, int)
        The controller FMU's inputs (the sampled true state) and outputs.
    plant_reals, plant_integers : tuple of (str, int)
        The plant FMU's delivered thrust and current, and its fault inputs.
    """

    controller_reals: tuple[tuple[str, int], ...]
    controller_integers: tuple[tuple[str, int], ...]
    plant_reals: tuple[tuple[str, int], ...]
    plant_integers: tuple[tuple[str, int], ...]


@functools.cache
def read_blocks(n_thrusters: int) -> ReadBlocks:
    """The :class:`ReadBlocks` of a vehicle with ``n_thrusters`` (ODIN: 8)."""
    n = int(n_thrusters)
    return ReadBlocks(
        controller_reals=(
            ("eta", N_DOF),
            ("nu", N_DOF),
            ("thrust_cmd", n),
            ("psi", n),
            ("unallocated", N_DOF),
            ("eta_meas", N_DOF),
            ("nu_meas", N_DOF),
            ("current_meas", n),
            ("x_d", N_DOF),
            ("x_d_dot", N_DOF),
            ("x_d_ddot", N_DOF),
            ("fdi_detected_at", n),
            ("sample_time", 1),
        ),
        controller_integers=(("held_dofs", N_DOF), ("fdi_mode", n)),
        plant_reals=(("thrust", n), ("current", n)),
        plant_integers=(("fault", n),),
    )


def load_libcosim():
    """Import libcosimpy and load its ``libcosimc``; return the modules used here.

    Raises
    ------
    MissingExtraError
        When libcosimpy is not installed, or its native library does not load on
        this platform.
    """
    require_extra("libcosimpy", "run the system in libcosim")
    try:
        from libcosimpy import CosimExecution, CosimLogging, CosimManipulator, CosimObserver
        from libcosimpy._internal import libcosimc

        libcosimc()
    except OSError as exc:
        msg = (
            f"libcosimpy is installed but its libcosimc library does not load on this "
            f"platform: {exc}"
        )
        raise MissingExtraError(msg) from None
    global _LOG_LEVEL_SET
    if not _LOG_LEVEL_SET:
        # libcosim logs at info level by default, one line per FMI call at debug
        CosimLogging.log_output_level(CosimLogging.CosimLogLevel.WARNING)
        _LOG_LEVEL_SET = True
    return CosimExecution, CosimManipulator, CosimObserver


def last_error() -> str:
    """libcosim's message for the call that just failed."""
    from libcosimpy._internal import get_last_error_message

    return get_last_error_message() or "(libcosim gave no message)"


def variable_references(execution, index: int, blocks) -> list[int]:
    """Value references of simulator ``index``'s variables ``(base, count)`` in order.

    A block of count 1 may name a scalar ``base``; otherwise ``base[1..count]``.

    Raises
    ------
    OspError
        Naming the first missing variables.
    """
    by_name = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    refs = []
    for base, count in blocks:
        names = [base] if count == 1 and base in by_name else indexed_names(base, count)
        missing = [n for n in names if n not in by_name]
        if missing:
            msg = f"simulator {index} lacks variables {missing[:3]}"
            raise OspError(msg)
        refs += [by_name[n] for n in names]
    return refs


def split_blocks(values, blocks) -> dict[str, np.ndarray]:
    """``values`` read for ``blocks`` cut back into one array per ``base``."""
    array = np.asarray(values)
    out, i = {}, 0
    for base, count in blocks:
        out[base] = array[i : i + count]
        i += count
    return out


def restore_sys_path(saved: list[str]) -> None:
    """Drop the ``sys.path`` entries pythonfmu added (one per controller instance)."""
    before = set(saved)
    sys.path[:] = [p for p in sys.path if p in before]


def _open_execution(system_file: Path, faults_file: Path):
    CosimExecution, CosimManipulator, CosimObserver = load_libcosim()
    try:
        execution = CosimExecution.CosimExecution.from_osp_config_file(str(system_file))
    except AssertionError as exc:  # libcosimpy 0.0.6 reports a failed load this way
        msg = f"libcosim rejected {str(system_file)!r}: {str(exc) or last_error()}"
        raise OspError(msg) from None
    observer = CosimObserver.CosimObserver.create_last_value()
    manager = CosimManipulator.CosimManipulator.create_scenario_manager()
    if not (execution.add_observer(observer) and execution.add_manipulator(manager)):
        msg = f"libcosim refused an observer or manipulator: {last_error()}"
        raise OspError(msg)
    if faults_file.is_file() and not execution.load_scenario(manager, str(faults_file)):
        msg = f"libcosim rejected the fault scenario {str(faults_file)!r}: {last_error()}"
        raise OspError(msg)
    return execution, observer, manager


def record_step(
    rec, k, t, c, ci_vals, p, fault, saturated, schedule, detected_at, log, master
) -> str | None:
    """Step ``k``'s record from what a Jacobi master read back; a status if out of step.

    ``c``/``ci_vals`` are the controller's real/integer outputs and ``p`` the
    plant's, split by block (:func:`split_blocks`); ``fault`` the plant's fault
    inputs; ``rec`` the run's step records (the run context's layout for the
    vehicle's ``n`` thrusters). A declared fault goes to ``detected_at`` (one
    entry per thruster) and the log's FDI events.
    Returns ``"plant_error: ..."`` when the sample time or the plant's faults do
    not match the scenario (nothing is recorded then), else None.
    """
    if c["sample_time"][0] != t or not np.array_equal(fault, schedule.fault):
        return (
            f"plant_error: {master} step {k} out of step with the scenario: sample "
            f"time {c['sample_time'][0]!r} s (expected {t!r}), plant faults "
            f"{fault.tolist()} (expected {schedule.fault.tolist()})"
        )
    for i in range(len(detected_at)):
        declared = c["fdi_detected_at"][i]
        if detected_at[i] is None and declared >= 0.0:
            detected_at[i] = float(declared)
            if log is not None:
                log.write_fdi_event(k, i + 1, int(ci_vals["fdi_mode"][i]), "fault_declared")
    row = rec[k]
    row["step"] = k
    row["t"] = t
    row["eta_true"] = c["eta"]
    row["nu_true"] = c["nu"]
    for name in ("eta_meas", "nu_meas", "x_d", "x_d_dot", "x_d_ddot", "thrust_cmd"):
        row[name] = c[name]
    # the command the plant FMU's thrust_cmd inputs receive: the thrust itself, for the
    # ideal vehicles the controller FMU and the OSP and SSP systems drive
    row["command"] = c["thrust_cmd"]
    row["thrust"] = p["thrust"]
    row["current"] = p["current"]
    for name in ("current_meas", "psi", "unallocated"):
        row[name] = c[name]
    row["fault"] = fault
    row["held_dofs"] = ci_vals["held_dofs"]
    row["saturated"] = saturated
    return None


def system_run_record(scenario: Scenario, plant_sha: str, **extra: Any) -> dict[str, Any]:
    """The ``run`` record of a run whose plant is the plant FMU in a Jacobi master.

    :func:`co_sim.run.result.run_record` for the FMI 2.0 plant FMU with SHA-256
    ``plant_sha``, its command delay (:data:`COMMAND_DELAY_STEPS`), then ``extra``
    (the master's name, the controller FMU's SHA-256, the SSP package's).
    """
    record = run_record(scenario, FMU_PLANT, PLANT_FMI_VERSION, plant_sha)
    record[COMMAND_DELAY_KEY] = COMMAND_DELAY_STEPS
    record.update(extra)
    return record


def system_run_context(
    scenario: Scenario, record: dict[str, Any], log_path: Path | None, plant_sha: str
) -> RunContext:
    """The context of a run whose plant is the plant FMU in a Jacobi master.

    The OSP system's and an SSP package's plant is the FMI 2.0 plant FMU, and
    every master that runs them (libcosim, ecos, fmpy's SSP master) steps Jacobi:
    a command drives the plant one control period after its sample
    (:data:`COMMAND_DELAY_STEPS`).

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario.
    record : dict
        The log's ``run`` record (:func:`co_sim.run.result.run_record`, plus
        what the master adds).
    log_path : Path, optional
        Where to write the MCAP log (must not exist); no log when None.
    plant_sha : str
        SHA-256 of the plant FMU.
    """
    return RunContext(
        scenario,
        record,
        log_path,
        plant=FMU_PLANT,
        fmi_version=PLANT_FMI_VERSION,
        fmu_sha256=plant_sha,
        command_delay_steps=COMMAND_DELAY_STEPS,
    )


def simulate_libcosim(
    scenario: Scenario,
    system_dir: Path,
    *,
    log_path: Path | None = None,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[int, float], bool] | None = None,
) -> RunResult:
    """Run ``scenario``'s exported OSP system in libcosim, one control period per step.

    libcosim loads ``OspSystemStructure.xml`` as it is and applies ``faults.json``
    with its scenario manager; this function only steps the execution and reads
    every variable it logs through a last-value observer: the controller's inputs
    (the true state it sampled at ``t_k``) and diagnostics, the plant's delivered
    thrust, current and fault inputs. The arrays, log and summary have the layout
    of :func:`co_sim.run.master.simulate` for the scenario's vehicle (its ``n``
    thrusters: the run context's step layout, ``n`` detection times, the
    Foxglove scene from its file); the coupling is libcosim's (see
    :data:`COMMAND_DELAY_STEPS`), which :func:`co_sim.run.master.simulate` reproduces with
    ``command_delay_steps=1``.

    Parameters
    ----------
    scenario : Scenario
        The scenario the system was exported for (checked against the system).
    system_dir : Path
        Directory written by :func:`co_sim.osp.system.export_system`.
    log_path, progress, stop
        As for :func:`co_sim.run.master.simulate`.

    Returns
    -------
    RunResult
        As :func:`co_sim.run.master.simulate`; a failed step gives status
        ``controller_error: ...`` (the controller FMU's message) or
        ``plant_error: ...`` (libcosim's message).

    Raises
    ------
    MissingExtraError
        When libcosimpy is not available.
    OspError
        When the system is incomplete, not the scenario's, or rejected by libcosim.
    """
    guard_pythonfmu_exit()  # the controller FMU's binary outlives its unload
    system_dir = Path(system_dir)
    system_file = system_dir / SYSTEM_FILE
    desc = read_system(system_file)
    controller_values = check_system(desc, scenario)
    if int(controller_values[COMMAND_DELAY]) != COMMAND_DELAY_STEPS:
        msg = (
            f"{system_file}: the controller's {COMMAND_DELAY} must be {COMMAND_DELAY_STEPS} "
            "under libcosim's Jacobi stepping"
        )
        raise OspError(msg)
    h = scenario.control_period_s
    n_steps = scenario.steps
    plant_sha = file_sha256(desc.sources[PLANT_NAME])
    controller_sha = file_sha256(desc.sources[CONTROLLER_NAME])
    record = system_run_record(
        scenario, plant_sha, master=LIBCOSIM_MASTER, controller_fmu_sha256=controller_sha
    )
    saved_path = list(sys.path)
    try:
        execution, observer, _manager = _open_execution(system_file, system_dir / FAULTS_FILE)
        ci = execution.slave_index_from_instance_name(CONTROLLER_NAME)
        pi = execution.slave_index_from_instance_name(PLANT_NAME)
        blocks = read_blocks(scenario.n_thrusters)
        c_real = variable_references(execution, ci, blocks.controller_reals)
        c_int = variable_references(execution, ci, blocks.controller_integers)
        c_bool = variable_references(execution, ci, (("saturated", 1),))
        p_real = variable_references(execution, pi, blocks.plant_reals)
        p_int = variable_references(execution, pi, blocks.plant_integers)
        run = system_run_context(scenario, record, log_path, plant_sha)
    except BaseException:
        execution = None
        restore_sys_path(saved_path)
        raise
    run.summary_extra.update(master=LIBCOSIM_MASTER, controller_fmu_sha256=controller_sha)
    schedule, log, rec, detected_at = run.schedule, run.log, run.records, run.detected_at
    thruster_xyz, hull_radius = run.thruster_xyz, run.hull_radius
    status = "completed"
    done = 0
    progress_every = run.progress_every
    recent_messages(CONTROLLER_NAME)  # forget messages of an earlier instance
    wall_start = time.perf_counter()
    try:
        for k in range(n_steps):
            t = k * h
            if stop is not None and stop(k, t):
                status = "stopped"
                break
            changed = schedule.apply(k)
            if log is not None and (changed or k == 0):
                log.write_scene(k, schedule.fault, schedule.efficiency, thruster_xyz, hull_radius)
            try:
                if not execution.step():
                    status = failed_step_status(f"libcosim: {last_error()}")
                    break
                c = split_blocks(observer.last_real_values(ci, c_real), blocks.controller_reals)
                ci_vals = split_blocks(
                    observer.last_integer_values(ci, c_int), blocks.controller_integers
                )
                saturated = bool(observer.last_boolean_values(ci, c_bool)[0])
                p = split_blocks(observer.last_real_values(pi, p_real), blocks.plant_reals)
                fault = np.asarray(observer.last_integer_values(pi, p_int), dtype=np.int64)
            except Exception as exc:  # any failure of the master ends the run, logged
                status = failed_step_status(exc)
                break
            problem = record_step(
                rec, k, t, c, ci_vals, p, fault, saturated, schedule, detected_at, log,
                LIBCOSIM_MASTER,
            )
            if problem is not None:
                status = problem
                break
            if log is not None:
                log.write_steps(rec, k + 1)
            done = k + 1
            if progress is not None and done % progress_every == 0:
                progress(done)
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        del execution  # unloads both FMUs
        restore_sys_path(saved_path)
        wall = time.perf_counter() - wall_start
        wall += run.finish(status, done)
    return run.result(status, done, wall)
