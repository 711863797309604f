"""The fault detector on measured thruster curves: the believed curve's current (SPEC sec. 10)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from vehicle_fixtures import COARSE_T200_ROWS, curve_vehicle

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.errors import ConfigurationError
from ftc_component.fault_detection import (
    CurrentFaultDetector,
    expected_detection_latency,
    fault_signature,
)
from ftc_component.vehicle.thruster_curve import ThrusterCurve

ROWS = COARSE_T200_ROWS
CURVE = ThrusterCurve(ROWS)
I_STALL = 25.0
LOST_FRACTION = 0.2
SIGMA = 0.05


def _curve_vehicle(only=None):
    return curve_vehicle(CURVE, only=only, I_stall=I_STALL, lost_current_fraction=LOST_FRACTION)


VEHICLE = _curve_vehicle()


def _table_current(command):
    """The table's current by linear interpolation, computed here (np.interp)."""
    c, _, i = (np.array(col) for col in zip(*ROWS, strict=True))
    return np.interp(command, c, i)


def test_the_expected_current_is_the_curves_current_at_the_command():
    detector = CurrentFaultDetector(VEHICLE, current_noise_sigma=SIGMA)
    rng = np.random.default_rng(1)
    for k in range(200):
        command = rng.uniform(1050.0, 1950.0, 8)  # beyond the table too: clipped
        offset = rng.normal(0.0, SIGMA, 8)
        out = detector.update(0.01 * (k + 1), command, _table_current(command) + offset)
        assert_allclose(out.residual, offset / SIGMA, rtol=1e-9, atol=1e-9)


def test_a_long_healthy_run_raises_no_alarm():
    # 100 s at 10 ms of commands across the whole table, most near neutral, where the
    # current is a few tens of mA (the T200's quadratic low end) and in the deadband 0 A
    detector = CurrentFaultDetector(VEHICLE, current_noise_sigma=SIGMA)
    rng = np.random.default_rng(2)
    worst = 0.0
    for k in range(10_000):
        near = rng.uniform(1440.0, 1560.0, 8)
        anywhere = rng.uniform(1100.0, 1900.0, 8)
        command = np.where(rng.random(8) < 0.7, near, anywhere)
        current = _table_current(command) + rng.normal(0.0, SIGMA, 8)
        out = detector.update(0.01 * (k + 1), command, current)
        worst = max(worst, max(out.evidence))
    assert not np.any(out.mode)
    assert worst < 1.0


@pytest.mark.parametrize(("command", "latency_max_s"), [(1700.0, 0.05), (1300.0, 0.05)])
def test_a_lost_propeller_draws_the_fraction_and_is_isolated(command, latency_max_s):
    detector = CurrentFaultDetector(VEHICLE, current_noise_sigma=SIGMA)
    rng = np.random.default_rng(3)
    commands = np.full(8, command)
    for k in range(100):
        current = _table_current(commands) + rng.normal(0.0, SIGMA, 8)
        detector.update(0.01 * (k + 1), commands, current)
    for k in range(100, 200):
        current = _table_current(commands) + rng.normal(0.0, SIGMA, 8)
        current[2] = LOST_FRACTION * _table_current(command) + rng.normal(0.0, SIGMA)
        out = detector.update(0.01 * (k + 1), commands, current)
    assert out.mode.tolist() == [0, 0, 1, 0, 0, 0, 0, 0]
    assert out.detected_at[2] - 1.0 <= latency_max_s


def test_a_jammed_rotor_outside_the_deadband_is_isolated_in_window_samples():
    detector = CurrentFaultDetector(VEHICLE, current_noise_sigma=SIGMA)
    rng = np.random.default_rng(4)
    commands = np.full(8, 1560.0)
    for k in range(20):
        current = _table_current(commands) + rng.normal(0.0, SIGMA, 8)
        if k >= 10:
            current[5] = I_STALL + rng.normal(0.0, SIGMA)
        out = detector.update(0.01 * (k + 1), commands, current)
    assert out.mode.tolist() == [0, 0, 0, 0, 0, 2, 0, 0]
    assert out.detected_at[5] == pytest.approx(0.13, abs=1e-12)  # the third sample


def test_in_the_deadband_a_lost_propeller_is_unobservable_and_not_declared():
    detector = CurrentFaultDetector(VEHICLE, current_noise_sigma=SIGMA)
    rng = np.random.default_rng(5)
    commands = np.full(8, 1500.0)
    for k in range(2000):
        current = rng.normal(0.0, SIGMA, 8)  # 0 A healthy, 0 A lost: the same
        out = detector.update(0.01 * (k + 1), commands, current)
    assert not np.any(out.mode)
    assert not any(out.observable)
    assert max(out.evidence) == 0.0


@pytest.mark.parametrize("thrust", [-30.0, -5.0, -0.2, 0.2, 1.0, 5.0, 45.0])
def test_the_signatures_follow_the_curves_current(thrust):
    command = CURVE.command(thrust)
    healthy = float(_table_current(command))
    lost = fault_signature(thrust, 1, vehicle=VEHICLE, thruster=3, current_noise_sigma=SIGMA)
    jam = fault_signature(thrust, 2, vehicle=VEHICLE, thruster=3, current_noise_sigma=SIGMA)
    assert lost == pytest.approx(-(1.0 - LOST_FRACTION) * healthy / SIGMA, rel=1e-12)
    assert jam == pytest.approx((I_STALL - healthy) / SIGMA, rel=1e-12)


def test_at_zero_thrust_no_fault_is_seen():
    assert fault_signature(0.0, 1, vehicle=VEHICLE, current_noise_sigma=SIGMA) == 0.0
    assert fault_signature(0.0, 2, vehicle=VEHICLE, current_noise_sigma=SIGMA) == 0.0
    assert expected_detection_latency(0.0, vehicle=VEHICLE) == float("inf")


def test_the_latency_grows_as_the_thrust_nears_the_deadband():
    latencies = [
        expected_detection_latency(f, vehicle=VEHICLE, current_noise_sigma=SIGMA)
        for f in (20.0, 5.0, 1.0, 0.3)
    ]
    assert all(a <= b + 1e-12 for a, b in zip(latencies, latencies[1:], strict=False))
    assert latencies[-1] > 10 * latencies[0]
    assert latencies[0] == pytest.approx(0.03, abs=1e-12)  # window samples of 10 ms


def test_an_ideal_vehicle_keeps_the_linear_current_model():
    odin = load_vehicle("odin")
    detector = CurrentFaultDetector(odin, current_noise_sigma=SIGMA)
    command = np.linspace(-30.0, 30.0, 8)
    current = odin.I_idle + odin.k_I * np.abs(command)
    out = detector.update(0.01, command, current)
    assert_allclose(out.residual, np.zeros(8), rtol=0, atol=1e-12)


def test_a_vehicle_with_curves_on_some_thrusters_only_is_refused():
    with pytest.raises(ConfigurationError, match=r"thruster\(s\) \[1, 8\] have no curve"):
        CurrentFaultDetector(_curve_vehicle(only=set(range(1, 7))))
