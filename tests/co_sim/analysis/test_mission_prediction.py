"""``analyze`` predicts any reference's tracking error (Eq. 13 driven by the model error),
and the co-simulated error confirms it within the stated factor."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.analysis.analyze import disagreements
from co_sim.analysis.confirmations import CONFIRMATION_THRUST_MAX_N
from co_sim.analysis.tracking_check import (
    TRACKING_FACTOR,
    TRACKING_FLOOR_M,
    confirm_tracking,
    error_statistics,
    tracking_confirmation_scenario,
    tracking_dynamics_prediction,
)
from co_sim.fmu.build import scenario_fmu
from co_sim.run.master import simulate
from co_sim.run.result import RunResult
from co_sim.scenario.build import build_trajectory
from co_sim.scenario.spec import builtin_scenario
from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component import analysis as la
from ftc_component.controller import DEFAULT_WN
from ftc_component.errors import ConfigurationError
from ftc_component.mission import WaypointTrajectory


def _line(speed: float, n: int, h: float = 0.01):
    t = np.arange(n) * h
    x_d = np.zeros((n, 6))
    x_d[:, 0] = speed * t
    x_d[:, 2] = 1.0
    x_d_dot = np.zeros((n, 6))
    x_d_dot[:, 0] = speed
    return t, x_d, x_d_dot, np.zeros((n, 6))


@pytest.mark.parametrize("wn", [2.0, 4.0])
@pytest.mark.parametrize("vehicle_name", ["odin", "bluerov2_heavy"])
def test_with_an_exact_model_the_error_obeys_eq13(wn, vehicle_name):
    """No model error, no current: each axis is ``e'' + 2 wn e' + wn^2 e = 0`` from ``e0``."""
    t, x_d, x_d_dot, x_d_ddot = _line(0.0, 400)
    e0 = np.array([0.01, -0.02, 0.005, 0.002, -0.001, 0.003])
    e = la.error_dynamics_along(
        wn * wn, 2 * wn, 1.0, load_vehicle(vehicle_name), t, x_d, x_d_dot, x_d_ddot, e0=e0
    )
    closed_form = (1.0 + wn * t)[:, None] * np.exp(-wn * t)[:, None] * e0
    assert_allclose(e, closed_form, rtol=0, atol=1e-9)


@pytest.mark.parametrize("vehicle_name", ["odin", "bluerov2_heavy"])
def test_its_steady_state_is_the_quasi_static_error(vehicle_name):
    """At constant speed, once the transient has decayed, the quasi-static formula's value."""
    vehicle = load_vehicle(vehicle_name)
    wn = np.array(DEFAULT_WN)  # ODIN's rotation needs 10 rad/s against a 25 % damping error
    t, x_d, x_d_dot, x_d_ddot = _line(0.3, 3000)
    e = la.error_dynamics_along(wn**2, 2 * wn, 1.25, vehicle, t, x_d, x_d_dot, x_d_ddot)
    steady = la.steady_tracking_error(wn**2, 1.25, vehicle, x_d[-1], [0.3, 0, 0, 0, 0, 0])
    assert abs(steady[0]) > 1e-3  # the model error leaves a surge error worth predicting
    assert_allclose(e[-1], steady, rtol=1e-6, atol=1e-12)


def test_an_integral_term_removes_the_steady_error():
    vehicle = load_vehicle("bluerov2_heavy")
    t, x_d, x_d_dot, x_d_ddot = _line(0.3, 6000)
    e = la.error_dynamics_along(16.0, 8.0, 1.25, vehicle, t, x_d, x_d_dot, x_d_ddot, ki=16.0)
    assert np.max(np.abs(e[:, 0])) > 1e-3
    assert abs(e[-1, 0]) < 1e-3 * np.max(np.abs(e[:, 0]))


def test_uneven_times_are_refused():
    t, x_d, x_d_dot, x_d_ddot = _line(0.1, 5)
    t[3] += 0.004
    with pytest.raises(ConfigurationError, match="evenly spaced"):
        la.error_dynamics_along(4.0, 4.0, 1.0, load_vehicle("odin"), t, x_d, x_d_dot, x_d_ddot)


def test_cross_track_statistics_measure_the_distance_to_the_path():
    trajectory = WaypointTrajectory([[0, 0, 1], [10, 0, 1]], 0.5, period=0.1)
    t = np.arange(100) * 0.1
    x_d, _, _ = trajectory.sample(t)
    error = np.zeros((t.size, 6))
    error[:, 1] = 0.03  # 3 cm to port of the leg, all the way
    stats = error_statistics(t, error, x_d, trajectory)
    assert_allclose(stats["cross_track_rms_m"], 0.03, rtol=1e-12)
    assert_allclose(stats["position_error_rms_m"], 0.03, rtol=1e-12)


def test_the_confirmation_flies_the_scenario_itself_without_noise_or_limits():
    base = builtin_scenario("bluerov2_survey")
    probe = tracking_confirmation_scenario(base)
    assert probe.trajectory == base.trajectory
    assert probe.faults == base.faults
    assert probe.current == base.current
    assert all(v == 0.0 for v in probe.noise.model_dump().values())
    lower, upper = probe.plant_thrust_bounds()
    assert np.all(upper == CONFIRMATION_THRUST_MAX_N)
    assert np.all(-lower == CONFIRMATION_THRUST_MAX_N)


@pytest.mark.parametrize(("factor", "confirmed"), [(1.0, True), (2.0, False), (1.2, True)])
def test_the_confirmation_compares_within_the_factor(monkeypatch, factor, confirmed):
    import co_sim.analysis.tracking_check as tc

    scenario = builtin_scenario("odin_waypoints").with_overrides(duration_s=20.0)
    trajectory = build_trajectory(scenario)
    t = np.arange(scenario.steps) * scenario.control_period_s
    x_d, _, _ = trajectory.sample(t)
    predicted = np.zeros_like(x_d)
    predicted[:, 1] = 0.02 * (1.0 + np.sin(0.3 * t))
    monkeypatch.setattr(tc, "_predicted_error", lambda s, tr: (t, predicted, x_d))

    def fake_run(run_scenario):
        arrays = {"t": t, "x_d": x_d, "eta_true": x_d - factor * predicted}
        return RunResult("completed", run_scenario.steps, 0.0, arrays)

    record = confirm_tracking(scenario, fake_run, trajectory)
    assert record["confirmed"] is confirmed
    assert_allclose(record["ratio"]["position_error_rms_m"], 1.0 / factor, rtol=1e-9)
    assert disagreements({"confirmations": [], "tracking_confirmation": record}) == (
        [] if confirmed else ["tracking_error"]
    )


def test_the_factor_is_stated():
    assert TRACKING_FACTOR == 1.25


def test_the_prediction_carries_the_authority_check():
    record = tracking_dynamics_prediction(builtin_scenario("bluerov2_survey"))
    assert record["kind"] == "lawnmower"
    assert record["within_authority"] is False
    assert record["authority"]["phases"][1]["worst_ratio"] > 1.0
    assert record["cross_track_rms_m"] < record["position_error_rms_m"]


@pytest.mark.parametrize("name", ["bluerov2_survey", "odin_waypoints", "case2", "bluerov2_case2"])
def test_prediction_and_co_simulation_agree_within_the_factor(name, fmu_cache):
    """Measured here: predicted / co-simulated RMS within 1 % on every built-in below."""
    scenario = builtin_scenario(name)

    def run(probe):
        return simulate(probe, plant="fmu", fmu_path=scenario_fmu(probe, 2))

    record = confirm_tracking(scenario, run)
    assert record["status"] == "completed"
    assert record["confirmed"], record["ratio"]
    for ratio in record["ratio"].values():
        assert 1.0 / TRACKING_FACTOR <= ratio <= TRACKING_FACTOR
        assert abs(ratio - 1.0) < 0.02
    if scenario.trajectory.is_mission:
        assert "cross_track_rms_m" in record["ratio"]


@pytest.mark.parametrize("name", ["case1", "bluerov2_case1"])
def test_an_exact_model_predicts_no_error_and_the_sampling_stays_below_the_floor(name):
    """Nothing to predict: the co-simulation's own sampling error (about 40 um) agrees."""
    scenario = builtin_scenario(name)

    def run(probe):
        return simulate(probe, plant="fmu", fmu_path=scenario_fmu(probe, 2))

    record = confirm_tracking(scenario, run)
    assert record["predicted"]["position_error_rms_m"] == 0.0
    assert 0.0 < record["co_simulated"]["position_error_rms_m"] < TRACKING_FLOOR_M
    assert record["confirmed"]


@pytest.mark.parametrize(("simulated", "confirmed"), [(0.5e-4, True), (3e-4, False)])
def test_a_zero_prediction_is_confirmed_only_within_the_floor(monkeypatch, simulated, confirmed):
    import co_sim.analysis.tracking_check as tc

    scenario = builtin_scenario("case1").with_overrides(duration_s=5.0)
    t = np.arange(scenario.steps) * scenario.control_period_s
    x_d, _, _ = build_trajectory(scenario).sample(t)
    monkeypatch.setattr(tc, "_predicted_error", lambda s, tr: (t, np.zeros_like(x_d), x_d))

    def fake_run(run_scenario):
        eta = x_d.copy()
        eta[:, 2] += simulated
        arrays = {"t": t, "x_d": x_d, "eta_true": eta}
        return RunResult("completed", run_scenario.steps, 0.0, arrays)

    assert confirm_tracking(scenario, fake_run)["confirmed"] is confirmed
