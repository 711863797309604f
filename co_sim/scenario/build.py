"""What a scenario builds: controller, trajectory, detector, fault schedule, initial state."""

from __future__ import annotations

import math

import numpy as np

from co_sim.errors import ScenarioError
from co_sim.scenario.spec import DETECTOR_BELIEF, Scenario
from ftc_component.errors import ConfigurationError
from ftc_component.faults import FAULT_HEALTHY, FAULT_MODES

__all__ = [
    "FaultSchedule",
    "build_controller",
    "build_trajectory",
    "build_detector",
    "initial_state",
]


class FaultSchedule:
    """The scenario's plant fault events, resolved to control steps.

    ``apply(k)`` returns True when the plant's fault modes or efficiencies change at
    step ``k``; :attr:`fault` and :attr:`efficiency` then hold the new values,
    which act over ``[k h, (k+1) h)`` and after.
    """

    def __init__(self, scenario: Scenario):
        self.fault = np.zeros(scenario.n_thrusters, dtype=np.int64)
        self.efficiency = np.ones(scenario.n_thrusters)
        self._events: dict[int, list] = {}
        for event in scenario.faults:
            self._events.setdefault(scenario.fault_step(event), []).append(event)
        self.event_steps = frozenset(self._events)
        """The steps at which :meth:`apply` changes something."""
        self.onsets: dict[int, float] = {
            e.thruster: scenario.fault_step(e) * scenario.control_period_s
            for e in scenario.faults
            if FAULT_MODES[e.mode] != FAULT_HEALTHY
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

    The controller's model is the scenario's vehicle with ``M_A``, ``C_A`` and
    ``D`` scaled by ``controller.hydro_scale`` (Case 2: 1.25).
    """
    from ftc_component.controller import Gains, TaskSpaceController

    spec = scenario.controller
    gains = Gains.from_natural_frequency(np.array(spec.wn), np.array(spec.zeta), np.array(spec.ki))
    return TaskSpaceController(
        scenario.vehicle_description(),
        gains=gains,
        hydro_scale=spec.hydro_scale,
        allocator=spec.allocator,
        degrade=spec.degrade,
        thrust_limit=spec.thrust_limit_N,
        anti_windup=spec.anti_windup,
        period=scenario.control_period_s,
    )


def build_trajectory(scenario: Scenario):
    """The reference trajectory object of the scenario.

    A mission (:data:`~co_sim.scenario.spec.MISSION_KINDS`) is filtered on the
    control period's grid (:mod:`ftc_component.mission`).

    Raises
    ------
    ScenarioError
        Naming ``trajectory`` and what is wrong, for a mission its block refuses
        (a leg faster than the velocity limit, ``omega_ref`` too fast for the
        control period, ...).
    """
    from ftc_component.trajectory import CircleTrajectory, HoldTrajectory

    spec = scenario.trajectory
    attitude = np.radians(spec.attitude_deg)
    if spec.kind == "circle":
        return CircleTrajectory(
            diameter=spec.diameter_m, period=spec.period_s, depth=spec.depth_m, attitude=attitude
        )
    if spec.kind == "hold":
        return HoldTrajectory(pose=(0.0, 0.0, spec.depth_m, *attitude))
    try:
        return _mission(spec, scenario.control_period_s, attitude)
    except ConfigurationError as exc:
        if isinstance(exc, ScenarioError):
            raise
        msg = f"scenario {scenario.name!r}: trajectory ({spec.kind}): {exc}"
        raise ScenarioError(msg) from None


def _filter_options(spec) -> dict:
    """The reference filter's keyword arguments a mission spec sets."""
    options = {}
    if spec.omega_ref is not None:
        options["omega"] = spec.omega_ref
    if spec.velocity_limit is not None:
        options["velocity_limit"] = spec.velocity_limit
    if spec.acceleration_limit is not None:
        options["acceleration_limit"] = spec.acceleration_limit
    return options


def _mission(spec, period: float, attitude: np.ndarray):
    """A ``waypoints``, ``lawnmower`` or ``file`` mission of ``spec``."""
    from ftc_component.mission import (
        ALONG_TRACK_HEADING,
        FIXED_HEADING,
        STARBOARD,
        LawnmowerTrajectory,
        PathTrajectory,
        WaypointTrajectory,
    )

    options = _filter_options(spec)
    if spec.kind == "file":
        rows = np.array(spec.poses, dtype=float)
        return PathTrajectory(rows[:, 0], rows[:, 1:], period=period, **options)
    default_heading = FIXED_HEADING if spec.kind == "waypoints" else ALONG_TRACK_HEADING
    heading = spec.heading or default_heading
    yaw = None
    if heading == FIXED_HEADING:
        yaw = attitude[2] if spec.yaw_deg is None else np.radians(spec.yaw_deg)
    common = {
        "period": period,
        "yaw": yaw,
        "dwell": spec.dwell_s,
        **options,
    }
    roll, pitch = float(attitude[0]), float(attitude[1])
    if spec.kind == "waypoints":
        return WaypointTrajectory(
            spec.waypoints, spec.speed_mps, heading=heading, roll=roll, pitch=pitch, **common
        )
    origin = spec.origin_m if spec.origin_m is not None else (0.0, 0.0)
    return LawnmowerTrajectory(
        origin,
        math.radians(spec.heading_deg or 0.0),
        spec.leg_length_m,
        spec.legs,
        spec.spacing_m,
        spec.depth_m,
        spec.speed_mps,
        turn=spec.turn or STARBOARD,
        heading_mode=heading,
        roll=roll,
        pitch=pitch,
        **common,
    )


def build_detector(scenario: Scenario):
    """The current-based fault detector, or None for the oracle belief."""
    if scenario.controller.fault_belief != DETECTOR_BELIEF:
        return None
    from ftc_component.fault_detection import CurrentFaultDetector

    return CurrentFaultDetector(
        scenario.vehicle_description(),
        current_noise_sigma=max(scenario.noise.current_std_A, 1e-3),
        period=scenario.control_period_s,
    )


def initial_state(scenario: Scenario, trajectory) -> tuple[np.ndarray, np.ndarray]:
    """On the reference with its velocity, plus the scenario's offsets (deg -> rad)."""
    eta0, nu0 = trajectory.initial_state()
    eta_offset = np.array(scenario.initial.eta_offset, dtype=float)
    nu_offset = np.array(scenario.initial.nu_offset, dtype=float)
    eta_offset[3:] = np.radians(eta_offset[3:])
    nu_offset[3:] = np.radians(nu_offset[3:])
    return eta0 + eta_offset, nu0 + nu_offset
