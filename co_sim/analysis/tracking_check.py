"""The tracking error of any reference: Eq. 13 driven by the model error, and its co-simulation."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from co_sim.analysis.confirmations import _raised_thrust_limits
from co_sim.analysis.plant_loop import scenario_gains, scenario_integral_gains, scenario_plant
from co_sim.scenario.spec import Scenario
from ftc_component import analysis as la
from ftc_component.angles import wrap_angle

__all__ = [
    "TRACKING_DYNAMICS_MODEL",
    "TRACKING_FACTOR",
    "TRACKING_FLOOR_M",
    "TRACKING_CONFIRMATION_METHOD",
    "tracking_dynamics_prediction",
    "tracking_confirmation_scenario",
    "error_statistics",
    "confirm_tracking",
]

TRACKING_DYNAMICS_MODEL = (
    "Eq. 16 linearised about the scenario's sampled reference (every control step): per task "
    "axis Eq. 13 with the controller's Kp, Kv (and Ki), driven by the force the model error "
    "leaves, f = (M - M_hat) nu_dot_d - (n_hat - n)(x_d, nu_d), with the plant's n in the "
    "scenario's mean current, and d(n_hat - n)/d nu subtracting from Kv: e_ddot = B M^-1 "
    "[f + J B^-1 e_dot - M_hat B^-1 (Kv e_dot + Kp e + Ki z)], RK4 over the samples; no noise, "
    "no saturation, no thruster lag"
)
"""What ``tracking_error_dynamics`` describes, as recorded in ``analysis.json``."""

TRACKING_FACTOR = 1.25
"""The co-simulated RMS error must lie within this factor of the prediction (both ways):
``1 / 1.25 <= predicted / co-simulated <= 1.25``, for the position error's norm and, on a
mission, the cross-track error. Measured on the built-in scenarios the two agree to 1 %
(see ``analysis.json``); the factor leaves room for the linearisation's neglect of the
error's own effect on ``B`` and on the model error."""

TRACKING_FLOOR_M = 1.0e-4
"""RMS errors (m) that differ by less than this agree whatever their ratio: an exact model
predicts no error at all, and the co-simulation still has the sampling's own (the zero-order
hold over h against the continuous reference: 39 um RMS for ``case1`` at h = 10 ms, 29 um
for ``bluerov2_case1``)."""

TRACKING_CONFIRMATION_METHOD = (
    "the scenario itself (its reference, faults and mean current) co-simulated with noise off "
    "and every thrust limit raised to 1e4 N (so that saturation does not mask the linear "
    "behaviour under test; the authority check says whether the real limits hold); its RMS "
    "position error (and, on a mission, RMS cross-track error) within a factor 1.25 of the "
    "prediction, or within 0.1 mm of it"
)
"""The tracking confirmation's protocol, as recorded in ``analysis.json``."""

_TRACE_POINTS = 400


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values * values))) if values.size else math.nan


def error_statistics(
    times: np.ndarray, error: np.ndarray, x_d: np.ndarray, trajectory
) -> dict[str, Any]:
    """RMS and maximum of a tracking error ``e = x_d - x`` (m, rad), and its cross-track.

    The position error is ``|e[:3]|`` (m), the attitude error ``|wrap(e[3:])|``
    (deg); on a mission (a trajectory with a ``path``) the cross-track error is the
    distance from ``x_d - e`` (the vehicle's position) to the path's polyline
    (:func:`ftc_component.mission.polyline_distance`).
    """
    position = np.linalg.norm(error[:, :3], axis=1)
    attitude = np.degrees(np.linalg.norm(wrap_angle(error[:, 3:]), axis=1))
    stats: dict[str, Any] = {
        "samples": int(times.size),
        "position_error_rms_m": _rms(position),
        "position_error_max_m": float(np.max(position)),
        "attitude_error_rms_deg": _rms(attitude),
        "attitude_error_max_deg": float(np.max(attitude)),
    }
    path = getattr(trajectory, "path", None)
    if path is not None:
        from ftc_component.mission import polyline_distance

        cross, _, _ = polyline_distance(x_d[:, :3] - error[:, :3], path)
        stats["cross_track_rms_m"] = _rms(cross)
        stats["cross_track_max_m"] = float(np.max(cross))
    return stats


def _predicted_error(scenario: Scenario, trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    kp, kv = scenario_gains(scenario)
    times = np.arange(scenario.steps) * scenario.control_period_s
    x_d, x_d_dot, x_d_ddot = trajectory.sample(times)
    offset = np.array(scenario.initial.eta_offset, dtype=float)
    offset[3:] = np.radians(offset[3:])
    error = la.error_dynamics_along(
        kp,
        kv,
        scenario.controller.hydro_scale,
        scenario_plant(scenario),
        times,
        x_d,
        x_d_dot,
        x_d_ddot,
        ki=scenario_integral_gains(scenario),
        current_ned=np.asarray(scenario.current.velocity_ned_mps, dtype=float),
        e0=-offset,
    )
    return times, error, x_d


def _trace(times: np.ndarray, values: np.ndarray) -> dict[str, list]:
    keep = np.unique(np.linspace(0, times.size - 1, min(times.size, _TRACE_POINTS)).round())
    keep = keep.astype(int)
    return {"t_s": times[keep].tolist(), "position_error_m": values[keep].tolist()}


def tracking_dynamics_prediction(scenario: Scenario, trajectory=None) -> dict[str, Any]:
    """The tracking error the scenario's model error drives along its reference, any kind.

    :func:`ftc_component.analysis.error_dynamics_along` at every control step of the
    run (:data:`TRACKING_DYNAMICS_MODEL`), summarised by :func:`error_statistics`,
    with the authority check of the reference (:mod:`co_sim.run.authority_check`):
    where the reference needs more thrust than the thrusters give, the real run
    saturates and the prediction (which has no limits) does not hold there.

    Returns
    -------
    dict
        ``model``, ``kind`` (the trajectory's), ``hydro_scale``, the statistics,
        ``within_authority`` and ``authority`` (per fault phase), and a decimated
        ``trace`` of the position error's norm (m).
    """
    from co_sim.run.authority_check import scenario_authority
    from co_sim.scenario.build import build_trajectory

    if trajectory is None:
        trajectory = build_trajectory(scenario)
    times, error, x_d = _predicted_error(scenario, trajectory)
    authority = scenario_authority(scenario, trajectory)
    return {
        "model": TRACKING_DYNAMICS_MODEL,
        "kind": scenario.trajectory.kind,
        "hydro_scale": scenario.controller.hydro_scale,
        **error_statistics(times, error, x_d, trajectory),
        "within_authority": authority.within,
        "authority": authority.to_dict(),
        "trace": _trace(times, np.linalg.norm(error[:, :3], axis=1)),
    }


def tracking_confirmation_scenario(scenario: Scenario) -> Scenario:
    """The co-simulation that confirms :func:`tracking_dynamics_prediction`.

    The scenario itself (reference, faults, current, controller), with no noise
    and every thrust limit at ``CONFIRMATION_THRUST_MAX_N`` (the controller's
    ``thrust_limit_N`` following the vehicle's): the loop the prediction describes.
    """
    data = scenario.to_dict()
    controller = dict(data["controller"])
    controller.update(thrust_limit_N=None)
    return scenario.with_overrides(
        name=f"{scenario.name}-confirm-tracking",
        noise={key: 0.0 for key in data["noise"]},
        controller=controller,
        **_raised_thrust_limits(scenario, data),
    )


def _within(predicted: float, simulated: float) -> bool | None:
    if not (math.isfinite(predicted) and math.isfinite(simulated)):
        return None
    if abs(predicted - simulated) <= TRACKING_FLOOR_M:
        return True
    if simulated <= 0.0 or predicted <= 0.0:
        return False
    ratio = predicted / simulated
    return 1.0 / TRACKING_FACTOR <= ratio <= TRACKING_FACTOR


def confirm_tracking(
    scenario: Scenario, simulate_run: Callable[..., Any], trajectory=None
) -> dict[str, Any]:
    """Co-simulate :func:`tracking_confirmation_scenario` and compare with the prediction.

    Returns
    -------
    dict
        ``method`` (:data:`TRACKING_CONFIRMATION_METHOD`), ``factor``
        (:data:`TRACKING_FACTOR`), ``status`` and ``steps`` of the run, ``predicted``
        and ``co_simulated`` (:func:`error_statistics` over the run's steps), per
        compared quantity its ``ratio`` (predicted / co-simulated; None when the
        co-simulated one is 0), the RMS of the difference of the two position errors
        (m), and ``confirmed``: the run completed and every compared RMS is within the
        factor, or within :data:`TRACKING_FLOOR_M` of the prediction.
    """
    from co_sim.scenario.build import build_trajectory

    if trajectory is None:
        trajectory = build_trajectory(scenario)
    times, predicted, x_d = _predicted_error(scenario, trajectory)
    run_scenario = tracking_confirmation_scenario(scenario)
    result = simulate_run(run_scenario)
    n = int(result.steps)
    record: dict[str, Any] = {
        "method": TRACKING_CONFIRMATION_METHOD,
        "factor": TRACKING_FACTOR,
        "status": result.status,
        "steps": n,
        "confirmed": False,
    }
    if n < 2:
        return record
    arrays = result.arrays
    simulated = arrays["x_d"][:n] - arrays["eta_true"][:n]
    simulated[:, 3:] = wrap_angle(simulated[:, 3:])
    mine = error_statistics(times[:n], predicted[:n], x_d[:n], trajectory)
    theirs = error_statistics(arrays["t"][:n], simulated, arrays["x_d"][:n], trajectory)
    compared = ["position_error_rms_m"]
    if "cross_track_rms_m" in mine:
        compared.append("cross_track_rms_m")
    ratios = {key: (mine[key] / theirs[key] if theirs[key] > 0.0 else None) for key in compared}
    verdicts = [_within(mine[key], theirs[key]) for key in compared]
    difference = np.linalg.norm(predicted[:n, :3] - simulated[:, :3], axis=1)
    record.update(
        {
            "predicted": mine,
            "co_simulated": theirs,
            "compared": compared,
            "ratio": ratios,
            "position_difference_rms_m": _rms(difference),
            "confirmed": bool(result.completed and all(v is True for v in verdicts)),
        }
    )
    return record
