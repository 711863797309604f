"""Replay: drive the control block from a logged measurement stream."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from co_sim import __version__
from co_sim.errors import LogError
from co_sim.log import RunLog, read_run_log
from co_sim.log.dive_import import is_imported_dive
from co_sim.log.tools import first_message_difference, same_bytes
from co_sim.run.directory import LOG_FILE, OSP_DIR
from co_sim.run.names import FMU_PLANT, LIBCOSIM_MASTER, NATIVE_MASTER
from co_sim.run.provenance import LINEAR_ALGEBRA_KEY, linear_algebra_note
from co_sim.run.result import summarize_errors
from co_sim.scenario.build import build_controller, build_detector
from co_sim.scenario.spec import Scenario, scenario_from_dict
from ftc_component.axes import N_DOF
from ftc_component.errors import FtcError

__all__ = [
    "Mismatch",
    "ReplayResult",
    "replay_commands",
    "log_scenario",
    "rerun_closed_loop",
    "thrust_statistics",
    "provenance_notes",
]

_COMPARED_FIELDS = ("eta_true", "nu_true", "thrust_cmd", "command", "thrust", "current")
"""The step fields a closed-loop re-run reports the largest difference of (``command``
where both logs hold it: the ESC command of a vehicle on measured curves, SPEC sec. 10)."""


@dataclass
class Mismatch:
    """The first step where a replayed value differs from the logged one."""

    step: int
    t: float
    field: str
    index: int
    logged: float
    replayed: float

    def describe(self) -> str:
        """One line naming step, field, element and difference."""
        diff = self.replayed - self.logged
        return (
            f"step {self.step} (t = {self.t:.6f} s): {self.field}[{self.index + 1}] "
            f"logged {self.logged!r}, replayed {self.replayed!r} (difference {diff:.3e})"
        )


@dataclass
class ReplayResult:
    """Commands the control block produced on the logged stream."""

    scenario: Scenario
    thrust_cmd: np.ndarray
    unallocated: np.ndarray
    saturated: np.ndarray
    held_dofs: np.ndarray
    psi: np.ndarray
    mismatch: Mismatch | None = None
    error: str | None = None
    steps: int = 0
    notes: list[str] = field(default_factory=list)
    command: np.ndarray | None = None
    """The commands the plant's inputs would take (``ControlOutput.command``): the
    curves' ESC commands for a vehicle on measured curves, ``thrust_cmd`` (N) for
    an ideal one."""


def provenance_notes(log: RunLog, fmu_sha256: str | None = None) -> list[str]:
    """Differences between the log's origin and this installation, said up front."""
    notes = []
    version = log.run.get("package_version")
    if version != __version__:
        notes.append(
            f"log written by package version {version}, replaying with {__version__}: "
            "results may differ"
        )
    logged_sha = log.run.get("fmu_sha256")
    if fmu_sha256 is not None and logged_sha is not None and logged_sha != fmu_sha256:
        notes.append(
            f"log written with FMU sha256 {logged_sha[:12]}..., this FMU is "
            f"{fmu_sha256[:12]}...: a closed-loop re-run may differ"
        )
    linear_algebra = linear_algebra_note(log.run.get(LINEAR_ALGEBRA_KEY))
    if linear_algebra is not None:
        notes.append(linear_algebra)
    return notes


def _first_difference(logged: np.ndarray, replayed: np.ndarray) -> int | None:
    """Index of the first element that differs bit for bit (NaN-safe), or None."""
    a = np.ascontiguousarray(logged, dtype=np.float64).view(np.uint64)
    b = np.ascontiguousarray(replayed, dtype=np.float64).view(np.uint64)
    diff = np.flatnonzero(a != b)
    return int(diff[0]) if diff.size else None


def replay_commands(
    log: RunLog,
    scenario: Scenario | None = None,
    *,
    verify: bool = False,
    use_logged_psi: bool = True,
) -> ReplayResult:
    """Feed the logged measurements, references and beliefs through the control block.

    Parameters
    ----------
    log : RunLog
        The log read back by :func:`co_sim.log.read_run_log`.
    scenario : Scenario, optional
        The controller configuration; by default the log's own scenario. A what-if
        passes a modified copy (another allocator, other gains).
    verify : bool
        Stop at the first command that is not reproduced bit for bit: the belief
        ``psi``, the thrust ``thrust_cmd`` and, for a vehicle on measured curves
        whose log holds it, the ESC ``command`` (SPEC sec. 10).
    use_logged_psi : bool
        Use the logged fault belief; otherwise re-run the scenario's detector on the
        logged currents (with the oracle, the logged belief is always used), each
        paired with the command that drove the plant while it was drawn: the log's
        ``command_delay_steps`` (0 when the ``run`` record does not give it) is
        honoured.
    """
    if scenario is None:
        scenario = log_scenario(log)
    steps = log.steps
    n = log.n_steps
    controller = build_controller(scenario)
    detector = None if use_logged_psi else build_detector(scenario)
    n_thrusters = scenario.n_thrusters
    thrust_cmd = np.zeros((n, n_thrusters))
    unallocated = np.zeros((n, N_DOF))
    saturated = np.zeros(n, dtype=bool)
    held = np.zeros((n, N_DOF), dtype=np.int64)
    psi_used = np.zeros((n, n_thrusters))
    curves = controller.curves  # None for an ideal vehicle
    command = thrust_cmd if curves is None else np.zeros((n, n_thrusters))
    result = ReplayResult(scenario, thrust_cmd, unallocated, saturated, held, psi_used)
    result.command = command
    # verified where the log holds the curve vehicle's command (a version-3 log)
    logged_command = steps.get("command") if curves is not None else None
    # the detector pairs the current drawn over [t_{k-1}, t_k) with the command that
    # drove the plant then: the one computed command_delay_steps + 1 steps before (zero
    # thrust before the run: 0 N, or each curve's neutral command)
    delay = log.command_delay_steps
    idle = np.zeros(n_thrusters) if curves is None else np.array([c.neutral for c in curves])
    applied = deque([idle] * (delay + 1), maxlen=delay + 1)
    for k in range(n):
        t = float(steps["t"][k])
        if detector is not None:
            psi = detector.update(t, applied[0], steps["current_meas"][k]).psi
        else:
            psi = steps["psi"][k]
        try:
            out = controller.step(
                t,
                steps["eta_meas"][k],
                steps["nu_meas"][k],
                steps["x_d"][k],
                steps["x_d_dot"][k],
                steps["x_d_ddot"][k],
                psi,
            )
        except FtcError as exc:
            result.error = f"step {k} (t = {t:.6f} s): controller error: {exc}"
            break
        thrust_cmd[k] = out.thrust_cmd
        if curves is not None:
            command[k] = out.command
        unallocated[k] = out.unallocated
        saturated[k] = out.saturated
        held[k, list(out.held_dofs)] = 1
        psi_used[k] = psi
        applied.append(command[k])
        result.steps = k + 1
        if verify:
            compared = [
                ("psi", steps["psi"][k], psi_used[k]),
                ("thrust_cmd", steps["thrust_cmd"][k], thrust_cmd[k]),
            ]
            if logged_command is not None:
                compared.append(("command", logged_command[k], command[k]))
            for name, logged, replayed in compared:
                i = _first_difference(logged, replayed)
                if i is not None:
                    result.mismatch = Mismatch(k, t, name, i, float(logged[i]), float(replayed[i]))
                    return result
    return result


def log_scenario(log: RunLog) -> Scenario:
    """The scenario a log's ``run`` record holds, validated again.

    Raises
    ------
    LogError
        For an imported dive (``ftc-cosim log import``): it holds no scenario to
        replay, only what the vehicle did.
    """
    if is_imported_dive(log.run):
        dive = log.run.get("dive") or {}
        msg = (
            f"the log is an imported ArduSub dive ({dive.get('file')}), not a simulation: "
            "it has no controller, reference or plant to replay or re-run "
            "(replay --fault-what-if reads its thrusts)"
        )
        raise LogError(msg)
    return scenario_from_dict(log.run["scenario"], origin="in the log's run record")


def rerun_closed_loop(
    log_path: Path,
    log: RunLog,
    out_dir: Path,
    fmu_path: Path | None,
    scenario: Scenario | None = None,
) -> dict[str, Any]:
    """Re-simulate a logged run from its ``run`` record and compare the two logs.

    The run is repeated by the master that wrote the log, with the log's
    coupling: the native master with the log's ``command_delay_steps`` (0 when
    the record does not give it), libcosim on the scenario's OSP system
    exported again into ``out_dir/osp`` (its Jacobi coupling is the one-step
    delay the record states).

    Parameters
    ----------
    log_path : Path
        The original log.
    log : RunLog
        It, read back.
    out_dir : Path
        Where the re-run's ``log.mcap`` (and OSP system) go.
    fmu_path : Path, optional
        The plant FMU when the log's plant is ``"fmu"``.
    scenario : Scenario, optional
        A what-if (the log's scenario with other gains, say); the log's own by
        default. The report then compares the two runs instead of expecting
        the same bytes.

    Returns
    -------
    dict
        ``master``, ``command_delay_steps``, ``steps_old``, ``steps_new``,
        ``max_abs_difference`` per field, ``first_message_difference`` (None
        when every message is equal), ``messages_identical``,
        ``bytes_identical`` (the whole files, whose ``run`` records hold the
        FMUs' hashes), ``identical`` (equal step counts, fields and messages),
        ``what_if`` and ``position_error`` (RMS, max and steady, old and new).

    Raises
    ------
    MissingExtraError
        For a libcosim log when libcosimpy is not available.
    """
    what_if = scenario is not None
    original = log_scenario(log)
    scenario = original if scenario is None else scenario
    new_path = Path(out_dir) / LOG_FILE
    master = log.run.get("master", NATIVE_MASTER)
    if master == LIBCOSIM_MASTER:
        from co_sim.osp.system import export_system
        from co_sim.run.libcosim import load_libcosim, simulate_libcosim

        load_libcosim()  # a missing extra fails before the export
        system = export_system(scenario, Path(out_dir) / OSP_DIR, plant_fmu=fmu_path)
        simulate_libcosim(scenario, system.directory, log_path=new_path)
    else:
        from co_sim.run.master import simulate

        simulate(
            scenario,
            plant=log.run.get("plant", FMU_PLANT),
            fmu_path=fmu_path,
            log_path=new_path,
            command_delay_steps=log.command_delay_steps,
        )
    new = read_run_log(new_path)
    n = min(log.n_steps, new.n_steps)
    differences = {
        name: float(np.max(np.abs(log.steps[name][:n] - new.steps[name][:n]))) if n else 0.0
        for name in _COMPARED_FIELDS
        if name in log.steps and name in new.steps
    }
    message_difference = first_message_difference(log_path, new_path)
    identical = (
        log.n_steps == new.n_steps
        and all(d == 0.0 for d in differences.values())
        and message_difference is None
    )
    return {
        "master": master,
        "command_delay_steps": log.command_delay_steps,
        "steps_old": log.n_steps,
        "steps_new": new.n_steps,
        "max_abs_difference": differences,
        "first_message_difference": message_difference,
        "messages_identical": message_difference is None,
        "bytes_identical": same_bytes(log_path, new_path),
        "identical": identical,
        "what_if": what_if,
        "position_error": {
            "old": _position_errors(original, log.steps, log.n_steps),
            "new": _position_errors(scenario, new.steps, new.n_steps),
        },
    }


def _position_errors(scenario: Scenario, steps: dict[str, np.ndarray], n: int) -> dict:
    """RMS, max and steady (last 5 s) position error (m) of ``n`` logged steps."""
    stats = summarize_errors(scenario, steps, n)
    keys = ("position_error_rms_m", "position_error_max_m", "position_error_steady_m")
    return {key: stats.get(key) for key in keys}


def thrust_statistics(
    t: np.ndarray,
    thrust_cmd: np.ndarray,
    limit: float | np.ndarray,
    unallocated: np.ndarray | None = None,
) -> dict[str, Any]:
    """Peak and RMS command per thruster, time at the limit, unallocated wrench.

    Parameters
    ----------
    t : ndarray (n,)
        Step times (s), uniformly spaced.
    thrust_cmd : ndarray (n, n_thrusters)
        Commanded forces (N).
    limit : float or ndarray (n_thrusters,)
        Thruster limit (N), one for all or one each (the allocators' box,
        :meth:`Scenario.allocation_limit`); a step "saturates" when any
        ``|command_i| >= limit_i``.
    unallocated : ndarray (n, 6), optional
        Wrench the allocator could not produce (task-space acceleration units).
    """
    n = len(t)
    if n == 0:  # a log that ended before its first step
        empty: dict[str, Any] = {
            "thrust_peak_N": None,
            "thrust_rms_N": None,
            "saturation_time_s": 0.0,
        }
        if unallocated is not None:
            empty.update(unallocated_rms=None, unallocated_max=None)
        return empty
    period = float(t[1] - t[0]) if n > 1 else 0.0
    at_limit = np.any(np.abs(thrust_cmd) >= limit * (1.0 - 1e-12), axis=1)
    stats: dict[str, Any] = {
        "thrust_peak_N": [float(x) for x in np.max(np.abs(thrust_cmd), axis=0)],
        "thrust_rms_N": [float(x) for x in _rms(thrust_cmd)],
        "saturation_time_s": float(np.count_nonzero(at_limit) * period),
    }
    if unallocated is not None:
        norm = np.hypot.reduce(unallocated, axis=1)  # no overflow in the squares
        stats["unallocated_rms"] = float(_rms(norm))
        stats["unallocated_max"] = float(np.max(norm))
    return stats


def _rms(values: np.ndarray) -> np.ndarray:
    """Root mean square down the first axis, scaled by the peak: a what-if's commands
    of 1e306 N have a finite RMS, though their squares would overflow (an infinite or
    NaN command gives an infinite or NaN RMS, written as null)."""
    peak = np.max(np.abs(values), axis=0)
    scale = np.where(np.isfinite(peak) & (peak > 0), peak, 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        return scale * np.sqrt(np.mean((values / scale) ** 2, axis=0))
