"""A scenario's whole analysis: linear bounds, the linearised plant's loop, co-simulation checks."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from co_sim import __version__
from co_sim.analysis.bounds import GroupBounds, find_bounds
from co_sim.analysis.confirmations import BOUND_KINDS, METHOD, confirm
from co_sim.analysis.figures import ANALYSIS_FIGURES, write_analysis_figures
from co_sim.analysis.motion import motion_model_error, tracking_prediction
from co_sim.analysis.plant_loop import (
    ScenarioLoop,
    controller_gain,
    linearize_scenario_plant,
    operating_point,
    scenario_gains,
    scenario_integral_gains,
    scenario_plant,
)
from co_sim.analysis.records import jsonable, plant_loop_record, plant_record
from co_sim.analysis.report import REPORT_FILE, write_report
from co_sim.analysis.sweeps import factor_sweep, period_sweep
from co_sim.analysis.tracking_check import confirm_tracking, tracking_dynamics_prediction
from co_sim.errors import UsageError
from co_sim.outputs import json_text, write_file
from co_sim.scenario.spec import Scenario
from ftc_component import analysis as la
from ftc_component.errors import ConfigurationError
from ftc_component.kinematics import check_pitch

__all__ = [
    "ANALYSIS_FILE",
    "OUTPUT_FILES",
    "analysis_scenario",
    "scenario_gains",
    "analyze_scenario",
    "disagreements",
    "write_analysis",
]

ANALYSIS_FILE = "analysis.json"
"""The analysis's every number, in its output directory."""

OUTPUT_FILES = (ANALYSIS_FILE, REPORT_FILE, *ANALYSIS_FIGURES.values())
"""Files ``ftc-cosim analyze`` writes; an existing one is never overwritten silently."""


def _finite(values: Sequence[float] | None, name: str) -> np.ndarray | None:
    if values is None:
        return None
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        msg = f"{name} must be finite, got {values}"
        raise UsageError(msg)
    return arr


def _check_gains(kp: np.ndarray, kv: np.ndarray, ki: np.ndarray) -> None:
    for name, gains, unit in (("Kp", kp, "1/s^2"), ("Kv", kv, "1/s")):
        if np.any(gains <= 0.0):
            msg = f"{name} must be > 0 ({unit}) on every axis, got {gains.tolist()}"
            raise UsageError(msg)
    try:
        la.check_integral_gains(kp, kv, ki)
    except ConfigurationError as exc:
        raise UsageError(str(exc)) from None


def _check_positive(value: float, message: str) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise UsageError(message)
    return value


def analysis_scenario(
    scenario: Scenario,
    *,
    kp: Sequence[float] | None = None,
    kv: Sequence[float] | None = None,
    period: float | None = None,
    hydro_scale: float | None = None,
    pose_deg: Sequence[float] | None = None,
    ki: Sequence[float] | None = None,
) -> tuple[Scenario, np.ndarray]:
    """The scenario to analyse, with overrides, and its operating point.

    ``kp``/``kv`` become ``wn = sqrt(Kp)``, ``zeta = Kv / (2 sqrt(Kp))``;
    ``ki`` becomes ``controller.ki`` (the integral gains, SPEC sec. 9);
    ``period`` also sets the duration to a whole number of periods; the
    operating point's depth and attitude become the trajectory's (its x and y
    do not matter: the dynamics are invariant under horizontal translation).

    Parameters
    ----------
    scenario : Scenario
        The scenario as loaded.
    kp, kv : sequence of 6 float, optional
        Gains (1/s^2, 1/s); the scenario's by default.
    period : float, optional
        Control period h (s).
    hydro_scale : float, optional
        Model-error factor k on ``M_A``, ``C_A``, ``D`` (the controller's).
    pose_deg : sequence of 6 float, optional
        Linearisation pose ``x, y, z`` (NED m), ``roll, pitch, yaw`` (deg);
        by default the scenario's hold pose (:func:`operating_point`).
    ki : sequence of 6 float, optional
        Integral gains (1/s^3, >= 0); the scenario's ``controller.ki`` by default.

    Returns
    -------
    scenario : Scenario
        Resolved and validated.
    eta0 : ndarray, shape (6,)
        Operating point (NED m, rad).

    Raises
    ------
    UsageError
        Gains <= 0 (``Ki < 0``), ``Ki >= Kp Kv`` on an axis (Routh: unstable),
        a period <= 0, a factor <= 0, or a value not finite.
    KinematicSingularityError
        An operating point with ``|pitch|`` at 90 deg.
    """
    spec = scenario.controller
    kp_new = _finite(kp, "Kp")
    kv_new = _finite(kv, "Kv")
    wn, zeta = np.array(spec.wn), np.array(spec.zeta)
    kp_new = wn**2 if kp_new is None else kp_new
    kv_new = 2.0 * zeta * wn if kv_new is None else kv_new
    ki_new = _finite(ki, "Ki")
    ki_new = np.array(spec.ki, dtype=float) if ki_new is None else ki_new
    _check_gains(kp_new, kv_new, ki_new)
    h = scenario.control_period_s if period is None else period
    h = _check_positive(h, f"control period must be a finite number > 0 s, got {period!r}")
    k = spec.hydro_scale if hydro_scale is None else hydro_scale
    k = _check_positive(
        k, f"hydro_scale (model-error factor k) must be a finite number > 0, got {k!r}"
    )
    pose = _finite(pose_deg, "operating point")
    if pose is None:
        eta0 = operating_point(scenario)
    else:
        eta0 = np.concatenate([pose[:3], np.radians(pose[3:])])
    check_pitch(float(eta0[4]))
    controller = spec.model_dump(mode="json")
    wn_new = np.sqrt(kp_new)
    controller.update(wn=wn_new.tolist(), zeta=(kv_new / (2.0 * wn_new)).tolist(), hydro_scale=k)
    if ki is not None:
        controller.update(ki=ki_new.tolist())
    steps = max(1, round(scenario.duration_s / h))
    trajectory = scenario.trajectory.model_dump(mode="json")
    trajectory.update(depth_m=float(eta0[2]), attitude_deg=np.degrees(eta0[3:]).tolist())
    resolved = scenario.with_overrides(
        controller=controller,
        control_period_s=h,
        duration_s=steps * h,
        trajectory=trajectory,
    )
    return resolved, eta0


def _hold_thrust_and_gain(scenario: Scenario, eta0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`controller_gain`, refused where the plant has no derivative.

    That is a hold thrust at a thruster's limit or, for a vehicle with a
    deadband, within one linearisation step of the deadband's edge.
    """
    thrust0, gain = controller_gain(scenario, eta0)
    lower, upper = scenario.plant_thrust_bounds()
    at_limit = np.flatnonzero((thrust0 <= lower) | (thrust0 >= upper))
    if at_limit.size:
        msg = (
            f"the hold thrust {np.round(thrust0, 3).tolist()} N reaches the limits of "
            f"{scenario.vehicle_name}'s thrusters {(at_limit + 1).tolist()}: the plant cannot "
            "be linearised there"
        )
        raise UsageError(msg)
    vehicle = scenario.vehicle_description()
    step = la.DEFAULT_LINEARIZATION_STEP * np.maximum(1.0, np.abs(thrust0))
    edge = np.flatnonzero(
        (vehicle.deadband > 0.0) & (np.abs(np.abs(thrust0) - vehicle.deadband) <= step)
    )
    if edge.size:
        msg = (
            f"the hold thrust {np.round(thrust0, 6).tolist()} N of {vehicle.name}'s thrusters "
            f"{(edge + 1).tolist()} is at their deadband's edge: the plant cannot be "
            "linearised there"
        )
        raise UsageError(msg)
    return thrust0, gain


def _sweeps(
    kp: np.ndarray,
    kv: np.ndarray,
    ki: np.ndarray,
    eta0: np.ndarray,
    loop: ScenarioLoop,
    bounds: GroupBounds,
) -> dict[str, Any]:
    period_kind, factor_kind = BOUND_KINDS
    return {
        "period": period_sweep(
            kp, kv, loop, bounds.variants[period_kind], bounds.values(period_kind), ki=ki
        ),
        "factor": factor_sweep(
            kp, kv, eta0, loop, bounds.variants[factor_kind], bounds.values(factor_kind), ki=ki
        ),
    }


def analyze_scenario(
    scenario: Scenario,
    eta0: Any = None,
    *,
    plant: str = "fmu",
    fmi_version: int = 2,
    fmu_path: Path | None = None,
    confirm_bounds: bool = True,
    simulate_run: Callable[..., Any] | None = None,
    delay_bounds: bool = False,
) -> dict[str, Any]:
    """The whole analysis of a scenario's loop, as a JSON-ready dict.

    1. :func:`ftc_component.analysis.analyze` of the scenario's gains
       (``controller.ki`` too: with ``Ki > 0`` each axis is third order, SPEC
       sec. 9), control period and ``hydro_scale``: Eq. 13 poles, the
       double-integrator sampled bounds (SPEC sec. 6), loop margins, critical
       model factors.
    2. The plant linearised at the operating point (the FMU's Model Exchange
       interface, or the Python model) and the control block linearised
       there (:mod:`co_sim.analysis.plant_loop`); their zero-order-hold sampled loop
       gives the largest stable period per axis group (exact model) and the
       critical factor per group at the scenario's period
       (:func:`co_sim.analysis.bounds.find_bounds`).
    3. For every finite bound, a co-simulation just inside and just outside
       (:func:`co_sim.analysis.confirmations.confirm`), on the scenario's
       vehicle: the FMU of the confirmation runs' vehicle
       (its thrust limits raised, :func:`~co_sim.analysis.confirmations.confirmation_scenario`).
    4. What the model error does along the scenario's reference
       (:mod:`co_sim.analysis.motion`): the quasi-static tracking error it
       leaves (``tracking_prediction``) and, on a circle, the critical factor
       with the quadratic damping and ``C_A`` of the motion
       (``model_error_in_motion``).
    5. The tracking error of the reference, whatever its kind (circle, hold, a
       mission): Eq. 13 with the controller's gains driven by the model error
       along the sampled reference (``tracking_error_dynamics``,
       :mod:`co_sim.analysis.tracking_check`, with the reference's authority
       check), and, with ``confirm_bounds``, the co-simulated error of the
       scenario itself compared with it within a stated factor
       (``tracking_confirmation``).

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario (:func:`analysis_scenario`).
    eta0 : array_like, optional
        Operating point (NED m, rad); the scenario's hold pose by default.
    plant : {"fmu", "python"}
        Plant to linearise and to co-simulate.
    fmi_version : {2, 3}
        FMI version of the FMU when ``fmu_path`` is not given.
    fmu_path : Path, optional
        The plant FMU; built or taken from the cache by default.
    confirm_bounds : bool, optional
        Run the confirmation co-simulations.
    simulate_run : callable, optional
        ``simulate_run(scenario, **options) -> RunResult``;
        :func:`co_sim.run.master.simulate` on ``plant`` by default (``options``:
        ``command_delay_steps=1`` for a one-step-delay bound).
    delay_bounds : bool, optional
        Also find, and confirm, the period bounds with one step of command
        delay (:func:`co_sim.analysis.bounds.find_bounds`).

    Raises
    ------
    UsageError
        If the hold thrust reaches a thrust limit or a deadband's edge (the plant
        is not differentiable there).
    """
    from co_sim.fmu.build import scenario_fmu
    from co_sim.run.master import simulate

    eta0 = operating_point(scenario) if eta0 is None else np.asarray(eta0, dtype=float)
    thrust0, gain = _hold_thrust_and_gain(scenario, eta0)
    kp, kv = scenario_gains(scenario)
    ki = scenario_integral_gains(scenario)
    ideal = la.analyze(
        kp,
        kv,
        scenario.control_period_s,
        scenario_plant(scenario),
        hydro_scale=scenario.controller.hydro_scale,
        eta0=eta0,
        ki=ki,
    )

    built = plant == "fmu" and fmu_path is None
    if built:
        fmu_path = scenario_fmu(scenario, fmi_version)
    if simulate_run is None:

        def simulate_run(run_scenario: Scenario, **options: Any):
            # A vehicle's numbers are its FMU's start values: the confirmation runs'
            # vehicle (thrust limits raised) has an FMU of its own, built once.
            run_fmu = scenario_fmu(run_scenario, fmi_version) if built else fmu_path
            return simulate(run_scenario, plant=plant, fmu_path=run_fmu, **options)

    plant_ss = linearize_scenario_plant(scenario, eta0, thrust0, plant=plant, fmu_path=fmu_path)
    version = None
    if plant == "fmu":
        from fmpy import read_model_description

        version = int(read_model_description(str(fmu_path)).fmiVersion[0])
    loop = ScenarioLoop(scenario, plant_ss, eta0)
    bounds = find_bounds(loop, ideal, delay_bounds=delay_bounds)
    loop_record = plant_loop_record(loop, bounds)
    confirmations = []
    tracking_confirmation = None
    if confirm_bounds:
        confirmations = [confirm(b, loop, simulate_run) for b in bounds.to_confirm]
        tracking_confirmation = confirm_tracking(scenario, simulate_run)

    vehicle = scenario.vehicle_description()
    notes = list(bounds.notes)
    deadband_note = la.deadband_note(vehicle, thrust0)
    if deadband_note is not None:
        notes.append(deadband_note)
    analysis = {
        "scenario": scenario.name,
        "package_version": __version__,
        "scenario_config": scenario.to_dict(),
        **ideal,
        "plant_linearization": plant_record(
            scenario, eta0, thrust0, gain, plant_ss, plant, fmu_path, version, loop.integral()
        ),
        "linearised_plant_loop": loop_record,
        "bounds": bounds.entries,
        "confirmation_method": {**METHOD, "plant": plant, "fmi_version": version},
        "confirmations": confirmations,
        "notes": notes,
        # thrusters on curves whose hover thrust is near the deadband (SPEC sec. 10)
        "deadband": {
            "distance_N": la.DEADBAND_DISTANCE_N,
            "thrusters": [k + 1 for k in la.deadband_thrusters(vehicle, thrust0)],
        },
        "sweeps": _sweeps(kp, kv, ki, eta0, loop, bounds),
        "tracking_prediction": tracking_prediction(scenario),
        "model_error_in_motion": motion_model_error(scenario),
        "tracking_error_dynamics": tracking_dynamics_prediction(scenario),
        "tracking_confirmation": tracking_confirmation,
    }
    return jsonable(analysis)


def disagreements(analysis: Mapping[str, Any]) -> list[str]:
    """``bound/group/model`` of each confirmation with a run the linearised loop mispredicts,
    and ``tracking_error`` when the co-simulated tracking error is not within the factor of
    its prediction."""
    found = [
        f"{c['bound']}/{c['group']}/{c['model']}"
        for c in analysis["confirmations"]
        if not (
            c["inside_run"]["agrees_with_linearised_plant"]
            and c["outside_run"]["agrees_with_linearised_plant"]
        )
    ]
    tracking = analysis.get("tracking_confirmation")
    if tracking is not None and not tracking["confirmed"]:
        found.append("tracking_error")
    return found


def write_analysis(analysis: dict[str, Any], out_dir: Path) -> list[Path]:
    """Write :data:`ANALYSIS_FILE`, the figures and the report into ``out_dir``.

    Returns
    -------
    list of Path
        The files written.
    """
    out_dir = Path(out_dir)
    figures = write_analysis_figures(analysis, out_dir)
    analysis["figures"] = [p.name for p in figures]
    json_path = out_dir / ANALYSIS_FILE
    write_file(json_path, json_text(analysis, indent=2) + "\n")
    report = write_report(analysis, out_dir / REPORT_FILE)
    return [json_path, report, *figures]
