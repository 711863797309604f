"""A scenario's authority check before its run: its reference's thrust, healthy and after faults."""

from __future__ import annotations

import numpy as np

from co_sim.scenario.build import FaultSchedule, build_trajectory
from co_sim.scenario.spec import Scenario
from ftc_component.mission.authority import AuthorityReport, FaultPhase, check_authority

__all__ = ["HEALTHY_LABEL", "fault_phases", "scenario_authority", "authority_messages"]

HEALTHY_LABEL = "healthy"
"""The label of the phase with every thruster working (checked over the whole reference)."""


def _lost_text(fault: np.ndarray, efficiency: np.ndarray) -> str:
    lost = [str(i + 1) for i in np.flatnonzero(fault != 0)]
    weak = [f"{i + 1} at {efficiency[i]:g}" for i in np.flatnonzero(efficiency < 1.0)]
    parts = []
    if lost:
        parts.append(f"thruster{'s' if len(lost) > 1 else ''} {', '.join(lost)} lost")
    if weak:
        parts.append(f"efficiency {', '.join(weak)}")
    return "; ".join(parts) or "no thruster lost"


def fault_phases(scenario: Scenario) -> list[FaultPhase]:
    """The allocation configurations of a scenario's run, as the authority check takes them.

    The healthy vehicle from ``t = 0`` over the whole reference (can the reference
    be flown at all), then, at each instant the scenario's faults change the plant
    (:class:`~co_sim.scenario.build.FaultSchedule`), the fault set from then on:
    ``psi`` the true faults (the oracle belief; a detector's belief should find the
    same), each thruster's box the controller's ``allocation_limit`` times its
    efficiency (a thruster at half efficiency needs twice the command for a
    thrust); a thruster at efficiency 0 delivers nothing and is checked as lost.
    """
    limit = scenario.allocation_limit()
    n = scenario.n_thrusters
    phases = [FaultPhase(HEALTHY_LABEL, 0.0, np.ones(n), limit.copy())]
    schedule = FaultSchedule(scenario)
    h = scenario.control_period_s
    for k in sorted(schedule.event_steps):
        schedule.apply(k)
        efficiency = schedule.efficiency.copy()
        psi = schedule.oracle_psi()
        psi[efficiency <= 0.0] = 0.0
        box = limit * np.where(efficiency > 0.0, efficiency, 1.0)
        label = f"from {k * h:g} s ({_lost_text(schedule.fault, efficiency)})"
        phases.append(FaultPhase(label, k * h, psi, box))
    return phases


def scenario_authority(scenario: Scenario, trajectory=None) -> AuthorityReport:
    """:func:`ftc_component.mission.authority.check_authority` of a scenario's reference.

    Sampled at every control step of the run (``k h``, ``k < steps``), on the
    controller's model (its ``hydro_scale``), its allocator and degradation
    switch, in the scenario's mean current (``current.velocity_ned_mps``: the
    vehicle must push through the water it flies in), for every phase of
    :func:`fault_phases`.

    Parameters
    ----------
    scenario : Scenario
    trajectory : Trajectory, optional
        The scenario's built reference (built when None).
    """
    if trajectory is None:
        trajectory = build_trajectory(scenario)
    times = np.arange(scenario.steps) * scenario.control_period_s
    x_d, x_d_dot, x_d_ddot = trajectory.sample(times)
    spec = scenario.controller
    return check_authority(
        scenario.vehicle_description(),
        times,
        x_d,
        x_d_dot,
        x_d_ddot,
        fault_phases(scenario),
        hydro_scale=spec.hydro_scale,
        allocator=spec.allocator,
        degrade=spec.degrade,
        current_ned=np.asarray(scenario.current.velocity_ned_mps, dtype=float),
    )


def authority_messages(report: AuthorityReport) -> list[str]:
    """One line per phase the reference exceeds: where, and by how much."""
    lines = []
    for phase in report.phases:
        if phase.within:
            continue
        if not phase.feasible:
            lines.append(f"{phase.label}: {phase.reason}")
            continue
        x, y, z = phase.worst_position_m
        lines.append(
            f"{phase.label}: the reference exceeds the thrusters' authority at "
            f"{phase.over_samples} of {phase.samples} samples "
            f"({phase.first_over_s:.2f}-{phase.last_over_s:.2f} s); worst at "
            f"t = {phase.worst_time_s:.2f} s, x_d = ({x:.2f}, {y:.2f}, {z:.2f}) m: "
            f"{phase.reason}"
        )
    return lines
