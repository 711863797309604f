"""The run context: what a master sets up before its step loop and tears down after it."""

from __future__ import annotations

import json
import math
from pathlib import Path
from time import perf_counter
from typing import Any

import numpy as np

from co_sim.errors import UsageError
from co_sim.fmu.plant import FmuPlant, PythonPlant
from co_sim.hashing import file_sha256
from co_sim.log import COMMAND_DELAY_KEY, RunLogWriter, hull_radius
from co_sim.log.scene import MAX_PATH_POINTS
from co_sim.log.step_layout import layout_for
from co_sim.outputs import json_text
from co_sim.run.mission_report import MISSION_KEY, mission_report
from co_sim.run.names import FMU_PLANT, PLANT_KINDS, PYTHON_PLANT
from co_sim.run.result import RunResult, run_record, run_summary, step_arrays, summarize_errors
from co_sim.scenario.build import (
    FaultSchedule,
    build_controller,
    build_detector,
    build_trajectory,
    initial_state,
)
from co_sim.scenario.current import current_series
from co_sim.scenario.sensors import SensorModel
from co_sim.scenario.spec import Scenario

__all__ = [
    "MAX_RECORD_BYTES",
    "RunContext",
    "NativeRun",
    "check_record_budget",
    "open_plant",
    "refuse_non_finite",
]

MAX_RECORD_BYTES = 4 * 2**30
"""Most bytes of step records one run holds in memory (4 GiB).

A run keeps one record per step, whose size grows with the thruster count (832 bytes
for ODIN's 8, about 49 kB for 1000): ``co_sim.scenario.spec.MAX_STEPS`` records of 8
thrusters fit (3.9 GiB), and a run of many thrusters is refused before anything is
allocated instead of running the machine out of memory.
"""


def check_record_budget(scenario: Scenario) -> None:
    """Refuse a scenario whose step records would exceed :data:`MAX_RECORD_BYTES`.

    Raises
    ------
    UsageError
        Naming the steps, the thruster count and the bytes they need.
    """
    itemsize = layout_for(scenario.n_thrusters).new_records(0).dtype.itemsize
    need = scenario.steps * itemsize
    if need > MAX_RECORD_BYTES:
        msg = (
            f"scenario {scenario.name!r}: {scenario.steps:,} steps of {scenario.n_thrusters} "
            f"thrusters' records ({itemsize:,} bytes each) need {need / 2**30:.3g} GiB, more "
            f"than the {MAX_RECORD_BYTES / 2**30:g} GiB one run holds in memory: shorten "
            "duration_s or lengthen control_period_s"
        )
        raise UsageError(msg)


def refuse_non_finite(status: str, stats: dict[str, Any]) -> str:
    """A run's status once its statistics are checked: NaN and infinity are not results.

    Each statistic that is not finite (a state so large that its square
    overflows, say) is replaced in ``stats`` by None, and a run that would
    otherwise count as completed gets the status ``plant_error: ...`` naming
    them; any other status is kept.

    Parameters
    ----------
    status : str
        The master's status for the run.
    stats : dict
        :func:`co_sim.run.result.summarize_errors`, changed in place.
    """
    bad = [
        name
        for name, value in stats.items()
        if not all(math.isfinite(v) for v in np.ravel(np.asarray(value, dtype=float)))
    ]
    for name in bad:
        stats[name] = None
    if bad and status == "completed":
        status = (
            f"plant_error: non-finite result ({', '.join(bad)}): the vehicle's state or the "
            "thrust commands left the range of floating-point numbers"
        )
    return status


def open_plant(scenario: Scenario, plant: str, fmu_path: Path | None, eta0, nu0):
    """The scenario's plant, started in state ``eta0`` (m, rad; NED), ``nu0`` (body frame).

    Parameters
    ----------
    scenario : Scenario
        Gives the plant's parameters and internal step.
    plant : {"fmu", "python"}
        The plant FMU at ``fmu_path`` or the Python reference plant.
    fmu_path : Path, optional
        The plant FMU (FMI 2.0 or 3.0 Co-Simulation) when ``plant == "fmu"``.
    eta0, nu0 : array, shape (6,)
        Initial pose and velocity.
    """
    if plant not in PLANT_KINDS:
        msg = f"plant must be one of {PLANT_KINDS}, got {plant!r}"
        raise UsageError(msg)
    vehicle = scenario.vehicle_description()
    step, scale = scenario.plant.internal_step_s, scenario.plant.thrust_scale
    if plant == PYTHON_PLANT:
        return PythonPlant(vehicle, eta0, nu0, step, thrust_scale=scale)
    return FmuPlant(fmu_path, vehicle, eta0, nu0, step, thrust_scale=scale)


class RunContext:
    """One run's set-up and tear-down, shared by every master; the step loop is the master's.

    Built before the loop: the fault schedule, the Foxglove scene's thruster
    positions, the step records (one row per step, the bytes of the logged
    message) and the log writer, opened with the ``run`` record; a mission's path
    and waypoints are drawn into the log's scene for its first step. After the
    loop, :meth:`finish` (call it in a ``finally``) takes the arrays and statistics
    of the completed steps and closes the log with the ``result`` record (with a
    mission's block, as ``summary.json`` has it), and
    :meth:`result` gives the :class:`~co_sim.run.result.RunResult` with the
    ``summary.json`` content.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario.
    record : dict
        The log's ``run`` record (:func:`co_sim.run.result.run_record`, plus
        what the master adds).
    log_path : Path, optional
        Where to write the MCAP log (must not exist); no log when None.
    plant : str
        The ``plant`` of the summary (``"fmu"`` or ``"python"``).
    fmi_version : int, optional
        The plant FMU's FMI version (None for the Python plant).
    fmu_sha256 : str, optional
        SHA-256 of the plant FMU.
    command_delay_steps : int
        Control periods between a command's sample and the interval it drives.
    """

    def __init__(
        self,
        scenario: Scenario,
        record: dict[str, Any],
        log_path: Path | None,
        *,
        plant: str,
        fmi_version: int | None,
        fmu_sha256: str | None,
        command_delay_steps: int,
    ):
        self.scenario = scenario
        self.plant_kind = plant
        self.fmi_version = fmi_version
        self.fmu_sha256 = fmu_sha256
        self.command_delay_steps = command_delay_steps
        self.record = record
        check_record_budget(scenario)
        self.schedule = FaultSchedule(scenario)
        vehicle = scenario.vehicle_description()
        self.layout = layout_for(scenario.n_thrusters)
        self.thruster_xyz = np.array(vehicle.positions)
        self.hull_radius = hull_radius(vehicle)
        self.records = self.layout.new_records(scenario.steps)
        self.detected_at: list[float | None] = [None] * scenario.n_thrusters
        self.progress_every = max(1, scenario.steps // 100)
        self.summary_extra: dict[str, Any] = {}
        self.arrays: dict[str, np.ndarray] = {}
        self.stats: dict[str, Any] = {}
        self.status: str | None = None  # the final status, set by finish()
        self.log = (
            RunLogWriter(log_path, record, scenario.period_ns, layout=self.layout).open()
            if log_path
            else None
        )
        self.mission = None  # the built trajectory of a mission, else None
        if scenario.trajectory.is_mission:
            self.mission = getattr(self, "trajectory", None) or build_trajectory(scenario)
            if self.log is not None:
                self._draw_mission()

    def _draw_mission(self) -> None:
        """The mission's path (the reference position ``x_d[:3]`` sampled at up to
        :data:`~co_sim.log.scene.MAX_PATH_POINTS` of the run's steps, the last
        included) and its waypoints, drawn once, with the first step."""
        steps = self.scenario.steps
        picked = np.unique(np.linspace(0, steps - 1, min(steps, MAX_PATH_POINTS)).round())
        x_d = self.mission.sample(picked * self.scenario.control_period_s)[0]
        self.log.write_mission(0, x_d[:, :3], np.asarray(self.mission.waypoints, dtype=float))

    def finish(self, status: str, done: int) -> float:
        """Take the arrays and statistics of steps ``0 .. done - 1`` and close the log.

        Steps the master has not logged yet are logged first; the ``result``
        record holds the status, ``done``, the statistics and the detection
        times. The status is ``status`` unless the statistics are not finite
        (:func:`refuse_non_finite`); :attr:`status` holds it.

        Returns
        -------
        float
            Wall time spent finishing the log (s): loop work (SPEC sec. 7).
        """
        self.arrays = step_arrays(self.records[:done])
        with np.errstate(over="ignore", invalid="ignore"):  # refused just below
            self.stats = summarize_errors(
                self.scenario, self.arrays, done, command_delay_steps=self.command_delay_steps
            )
        self.status = status = refuse_non_finite(status, self.stats)
        if self.log is None:
            return 0.0
        result = {
            "status": status,
            "steps": done,
            **self.stats,
            "fault_detected_at_s": self.detected_at,
        }
        if self.mission is not None:  # judged before the log's clock: not loop work
            result[MISSION_KEY] = self._mission_block(done)
        start = perf_counter()
        self.log.close(result, records=self.records, stop=done)
        return perf_counter() - start

    def _mission_block(self, done: int) -> dict[str, Any] | None:
        """The mission block of ``summary.json`` for the first ``done`` steps, as it
        reads back from JSON (a number that is not finite as None); also kept in
        :attr:`summary_extra`."""
        block = mission_report(self.scenario, self.arrays, done, self.mission)
        block = json.loads(json_text(block))
        self.summary_extra[MISSION_KEY] = block
        return block

    def result(self, status: str, done: int, wall: float) -> RunResult:
        """The run's outcome after :meth:`finish`: arrays, statistics and summary.

        ``status`` is the master's; the one :meth:`finish` settled on wins.
        """
        status = self.status if self.status is not None else status
        summary = run_summary(
            self.scenario,
            done=done,
            plant=self.plant_kind,
            fmi_version=self.fmi_version,
            fmu_sha256=self.fmu_sha256,
            stats=self.stats,
            schedule=self.schedule,
            detected_at=self.detected_at,
            wall=wall,
            status=status,
            command_delay_steps=self.command_delay_steps,
        )
        summary.update(self.summary_extra)
        return RunResult(
            status=status, steps=done, wall_time_s=wall, arrays=self.arrays, summary=summary
        )


class NativeRun(RunContext):
    """The native master's run: the plant and the control block in this process.

    Besides :class:`RunContext`, it builds the reference trajectory, the initial
    state on it, the controller, the fault detector (None with the oracle), the
    seeded sensor model, and opens the plant; :meth:`finish` closes the plant.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario.
    plant : {"fmu", "python"}
        The ODIN FMU (``fmu_path`` required) or the Python reference plant.
    fmu_path : Path, optional
        The plant FMU.
    log_path : Path, optional
        Where to write the MCAP log.
    command_delay_steps : {0, 1}
        As for :func:`co_sim.run.master.simulate`.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        plant: str,
        fmu_path: Path | None,
        log_path: Path | None,
        command_delay_steps: int,
    ):
        self.trajectory = build_trajectory(scenario)
        eta0, nu0 = initial_state(scenario, self.trajectory)
        self.controller = build_controller(scenario)
        self.detector = build_detector(scenario)
        self.sensors = SensorModel(scenario.noise, scenario.seed, scenario.n_thrusters)
        fmu_sha = file_sha256(fmu_path) if plant == FMU_PLANT and fmu_path is not None else None
        self.plant = open_plant(scenario, plant, fmu_path, eta0, nu0)
        fmi_version = getattr(self.plant, "fmi_version", None)
        record = run_record(scenario, plant, fmi_version, fmu_sha)
        if command_delay_steps:
            record[COMMAND_DELAY_KEY] = command_delay_steps
        try:
            super().__init__(
                scenario,
                record,
                log_path,
                plant=plant,
                fmi_version=fmi_version,
                fmu_sha256=fmu_sha,
                command_delay_steps=command_delay_steps,
            )
        except BaseException:
            self.plant.close()
            raise

    def fill_ahead(self) -> np.ndarray:
        """Write what is known before the loop into every step record; return the float block.

        Step numbers and times, the reference (``x_d``, ``x_d_dot``,
        ``x_d_ddot``) sampled at every step, the initial fault state and belief,
        and the sensor noise of every step in the measurement fields (the same
        draws in the same order as one step at a time; each step then adds the
        truth in place). This is loop work moved ahead of the loop: call it
        inside the timed region.

        Returns
        -------
        numpy.ndarray, shape (steps, N_FLOATS)
            A float64 view of each record's float block (``t``, ``eta_true``,
            ``nu_true``, ...; see :mod:`co_sim.log.step_layout` for the slices).
        """
        rec, n_steps = self.records, self.scenario.steps
        rec["step"] = np.arange(n_steps)
        times = rec["step"] * self.scenario.control_period_s
        rec["t"] = times
        rec["x_d"], rec["x_d_dot"], rec["x_d_ddot"] = self.trajectory.sample(times)
        flat = rec.view(np.uint8).reshape(n_steps, rec.dtype.itemsize)
        layout = self.layout
        start = layout.float_block_offset
        f64 = flat[:, start : start + 8 * layout.n_floats].view("<f8")
        rec["fault"][:] = self.schedule.fault
        rec["psi"][:] = self.schedule.oracle_psi()
        spec = self.scenario.current
        if not spec.is_zero:
            rec["current_ned"] = current_series(
                spec, self.scenario.seed, self.scenario.control_period_s, n_steps
            )
        self.sensors.noise_into(f64[:, layout.eta_nu_meas], f64[:, layout.current_meas])
        return f64

    def finish(self, status: str, done: int) -> float:
        """Close the plant (not loop work), then as :meth:`RunContext.finish`.

        The log is finished even when closing the plant fails.
        """
        try:
            self.plant.close()
        finally:
            log_seconds = super().finish(status, done)
        return log_seconds
