"""Tests of the motor-current fault detector on seeded synthetic current streams."""

import dataclasses
import json
import math
import time

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from vehicle_fixtures import hexa, odin_with

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.errors import ConfigurationError
from ftc_component.fault_detection import (
    DEFAULT_THRESHOLD,
    DEFAULT_WINDOW,
    CurrentFaultDetector,
    ThrusterCurrentModel,
    expected_detection_latency,
    false_alarm_bound,
    fault_signature,
    in_control_run_length,
    thruster_current_models,
)
from ftc_component.faults import FAULT_JAMMED, FAULT_LOST_PROPELLER
from ftc_component.thrusters import (
    commanded_effort,
    effort_derivative,
    limit_command,
    limit_command_values,
    motor_current,
    validate_efficiency,
    validate_fault_modes,
)

SIGMA = 0.05  # A
PERIOD = 0.01  # s
PARAMS = load_vehicle("odin")
N_THRUSTERS = PARAMS.n_thrusters
K_I = float(PARAMS.k_I[0])


def _currents(effort, fault, rng, params=PARAMS, sigma=SIGMA):
    """Measured currents (A): the plant's motor current plus N(0, sigma) noise."""
    clean = motor_current(effort, fault, params)
    return clean + sigma * rng.standard_normal(np.shape(clean))


def _run(detector, cmds, currents, t0=0.0):
    """Feed sample k (measured at t0 + (k+1) h) and return the last output."""
    out = None
    for k in range(len(cmds)):
        out = detector.update(t0 + (k + 1) * PERIOD, cmds[k], currents[k])
    return out


def _realistic_commands(n, rng):
    """Sinusoids of 2-30 N per thruster with offsets; some near or at zero, one saturating."""
    t = PERIOD * np.arange(1, n + 1)[:, None]
    amp = rng.uniform(2.0, 30.0, N_THRUSTERS)
    amp[5] = 0.3  # a thruster kept near zero
    amp[6] = 55.0  # a thruster that saturates at thrust_max
    freq = rng.uniform(0.02, 0.5, N_THRUSTERS)
    phase = rng.uniform(0.0, 2.0 * np.pi, N_THRUSTERS)
    offset = rng.uniform(-3.0, 3.0, N_THRUSTERS)
    offset[5] = 0.0
    cmds = offset + amp * np.sin(2.0 * np.pi * freq * t + phase)
    cmds[:, 7] = 0.0  # a thruster the allocation leaves idle
    return cmds


@pytest.mark.parametrize("seed", [11, 12])
def test_no_false_alarm_in_1000_s_nominal_run(seed):
    rng = np.random.default_rng(seed)
    n = 100_000  # 1000 s at 10 ms
    cmds = _realistic_commands(n, rng)
    currents = _currents(commanded_effort(PARAMS, cmds), np.zeros(N_THRUSTERS, int), rng)
    det = CurrentFaultDetector(PARAMS, current_noise_sigma=SIGMA, period=PERIOD)
    residuals = np.empty((n, N_THRUSTERS))
    observable = np.empty((n, N_THRUSTERS), dtype=bool)
    changed = 0
    start = time.perf_counter()
    for k in range(n):
        out = det.update((k + 1) * PERIOD, cmds[k], currents[k])
        residuals[k] = out.residual
        observable[k] = out.observable
        changed += out.changed
    elapsed = time.perf_counter() - start
    assert changed == 0
    assert_array_equal(out.psi, np.ones(N_THRUSTERS))
    assert_array_equal(out.mode, np.zeros(N_THRUSTERS, dtype=int))
    assert out.detected_at == (None,) * N_THRUSTERS
    assert max(out.evidence) < 1.0
    # The residual is the noise in sigmas: the healthy current model is exact.
    assert_allclose(residuals.mean(axis=0), 0.0, atol=0.02)
    assert_allclose(residuals.std(axis=0), 1.0, atol=0.02)
    # Near-zero and idle thrusters are never observable; a saturating one mostly is.
    assert not observable[:, 5].any()
    assert not observable[:, 7].any()
    assert observable[:, 6].mean() > 0.9
    # Guard against per-step heavy work (the speed figure is in the benchmark).
    assert elapsed < 15.0


def _latencies(level, mode, n_trials, seed, healthy_steps=100, fault_steps=60, det=None):
    """Latency (s) per thruster and trial of a fault at ``t_f`` under a constant command."""
    rng = np.random.default_rng(seed)
    det = (
        CurrentFaultDetector(PARAMS, current_noise_sigma=SIGMA, period=PERIOD)
        if det is None
        else det
    )
    signs = np.where(np.arange(N_THRUSTERS) % 2 == 0, 1.0, -1.0)
    cmd = level * signs
    effort = commanded_effort(PARAMS, cmd)
    n = healthy_steps + fault_steps
    fault = np.zeros((n, N_THRUSTERS), dtype=int)
    fault[healthy_steps:] = mode  # active from the interval after t_f = healthy_steps * h
    t_f = healthy_steps * PERIOD
    result = np.full((n_trials, N_THRUSTERS), np.inf)
    modes = np.zeros((n_trials, N_THRUSTERS), dtype=int)
    for trial in range(n_trials):
        det.reset()
        currents = _currents(np.broadcast_to(effort, (n, N_THRUSTERS)), fault, rng)
        out = _run(det, np.broadcast_to(cmd, (n, N_THRUSTERS)), currents)
        for i, at in enumerate(out.detected_at):
            if at is not None:
                result[trial, i] = at - t_f
        modes[trial] = out.mode
    return result, modes


@pytest.mark.parametrize("level", [3.0, 4.0, 5.0, 10.0, 20.0, 40.0, 60.0])
def test_lost_propeller_detected_within_0_2_s(level):
    latency, modes = _latencies(level, 1, n_trials=25, seed=int(level * 10))
    assert (latency <= 0.2 + 1e-9).all()
    # Never sooner than the persistence window after the first faulty sample.
    assert (latency >= DEFAULT_WINDOW * PERIOD - 1e-9).all()
    assert_array_equal(modes, 1)


@pytest.mark.parametrize("level", [0.01, 0.5, 3.0, 20.0, 40.0, 60.0])
def test_jam_detected_after_exactly_the_window(level):
    latency, modes = _latencies(level, 2, n_trials=5, seed=7)
    # The jam shifts the residual by >= 76 sigma: every sample adds the capped increment.
    assert_allclose(latency, DEFAULT_WINDOW * PERIOD, atol=1e-9)
    assert_array_equal(modes, 2)


@pytest.mark.parametrize(
    ("level", "mode"),
    [(1.0, 1), (1.5, 1), (2.0, 1), (3.0, 1), (5.0, 1), (0.5, 2), (30.0, 2)],
)
def test_measured_latency_matches_expected(level, mode):
    latency, modes = _latencies(level, mode, n_trials=50, seed=3, fault_steps=150)
    assert np.isfinite(latency).all()
    assert_array_equal(modes, mode)
    expected = expected_detection_latency(
        level, mode, current_noise_sigma=SIGMA, period=PERIOD, vehicle=PARAMS
    )
    # Wald's approximation neglects the overshoot: within 15 % plus one sample.
    assert abs(latency.mean() - expected) <= 0.15 * expected + PERIOD


def test_mode_isolation_and_latch():
    rng = np.random.default_rng(5)
    cmd = np.array([10.0, -10.0, 8.0, -6.0, 5.0, -4.0, 12.0, 20.0])
    fault = np.array([1, 2, 0, 0, 0, 2, 0, 1])
    n = 100
    currents = _currents(np.broadcast_to(cmd, (n, 8)), np.broadcast_to(fault, (n, 8)), rng)
    det = CurrentFaultDetector(PARAMS)
    outs = [det.update((k + 1) * PERIOD, cmd, currents[k]) for k in range(n)]
    last = outs[-1]
    assert_array_equal(last.mode, fault)
    assert_array_equal(last.psi, np.where(fault > 0, 0.0, 1.0))
    assert [at is not None for at in last.detected_at] == (fault > 0).tolist()
    first = [k for k, o in enumerate(outs) if o.changed]
    assert first == [DEFAULT_WINDOW - 1]
    # Latch: the thrusters recover, the declaration stays; no further change.
    healthy = _currents(np.broadcast_to(cmd, (200, 8)), np.zeros(8, int), rng)
    again = _run(det, np.broadcast_to(cmd, (200, 8)), healthy, t0=n * PERIOD)
    assert_array_equal(again.mode, fault)
    assert again.detected_at == last.detected_at
    assert not again.changed
    assert again.psi is last.psi  # shared until a declaration changes it
    with pytest.raises(ValueError, match="read-only"):
        again.psi[0] = 1.0


@pytest.mark.parametrize(
    ("level", "observable"),
    [
        (0.0, False),
        (0.5, False),
        (1.4, False),
        (1.6, True),
        (10.0, True),
        (-10.0, True),
        (60.0, True),
    ],
)
def test_observable_flag(level, observable):
    det = CurrentFaultDetector(PARAMS)
    cmd = np.full(8, level)
    out = det.update(PERIOD, cmd, motor_current(cmd, np.zeros(8, int), PARAMS))
    assert out.observable == (observable,) * 8


@pytest.mark.parametrize("mode", [1, 2])
def test_fault_at_zero_command_is_unobservable_not_detected(mode):
    rng = np.random.default_rng(9)
    n = 1000
    cmd = np.array([0.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0])
    fault = np.array([mode, 0, 0, 0, 0, 0, 0, 0])
    currents = _currents(np.broadcast_to(cmd, (n, 8)), np.broadcast_to(fault, (n, 8)), rng)
    det = CurrentFaultDetector(PARAMS)
    observable = []
    for k in range(n):
        out = det.update((k + 1) * PERIOD, cmd, currents[k])
        observable.append(out.observable[0])
    assert not any(observable)
    assert out.psi[0] == 1.0
    assert out.mode[0] == 0
    # As soon as the thruster is asked to work, the fault shows.
    cmd_on = cmd.copy()
    cmd_on[0] = 5.0
    faulty = _currents(np.broadcast_to(cmd_on, (10, 8)), np.broadcast_to(fault, (10, 8)), rng)
    out = _run(det, np.broadcast_to(cmd_on, (10, 8)), faulty, t0=n * PERIOD)
    assert out.mode[0] == mode
    assert_allclose(out.detected_at[0], (n + DEFAULT_WINDOW) * PERIOD, atol=1e-9)


@pytest.mark.parametrize(("spike_a", "length"), [(50.0, 1), (50.0, 2), (-5.0, 2), (8.0, 2)])
def test_short_outliers_never_latch(spike_a, length):
    det = CurrentFaultDetector(PARAMS)
    cmd = np.full(8, 10.0)
    clean = motor_current(cmd, np.zeros(8, int), PARAMS)
    k = 0
    for _ in range(5):
        for _ in range(length):
            k += 1
            out = det.update(k * PERIOD, cmd, clean + spike_a)
        for _ in range(10):
            k += 1
            out = det.update(k * PERIOD, cmd, clean)
    assert_array_equal(out.psi, 1.0)
    # The same outlier held for the window is a fault.
    for _ in range(DEFAULT_WINDOW):
        k += 1
        out = det.update(k * PERIOD, cmd, clean + spike_a)
    assert_array_equal(out.psi, 0.0)


def test_reset_restores_a_fresh_detector():
    rng = np.random.default_rng(2)
    n = 300
    cmd = np.linspace(-20.0, 20.0, 8)
    fault = np.array([1, 0, 0, 2, 0, 0, 0, 1])
    currents = _currents(np.broadcast_to(cmd, (n, 8)), np.broadcast_to(fault, (n, 8)), rng)
    det = CurrentFaultDetector(PARAMS)
    first = _run(det, np.broadcast_to(cmd, (n, 8)), currents)
    assert (first.psi == 0.0).sum() == 3
    det.reset()
    fresh = CurrentFaultDetector(PARAMS)
    for k in range(n):
        a = det.update((k + 1) * PERIOD, cmd, currents[k])
        b = fresh.update((k + 1) * PERIOD, cmd, currents[k])
        assert a.as_dict() == b.as_dict()


def test_output_is_json_ready():
    det = CurrentFaultDetector(PARAMS)
    cmd = np.full(8, 10.0)
    fault = np.array([2, 0, 0, 0, 0, 0, 0, 0])
    current = motor_current(cmd, fault, PARAMS)
    for k in range(DEFAULT_WINDOW):
        out = det.update((k + 1) * PERIOD, cmd, current)
    text = json.dumps(out.as_dict(), allow_nan=False)
    back = json.loads(text)
    assert back["detected_at"][0] == pytest.approx(DEFAULT_WINDOW * PERIOD, abs=1e-12)
    assert back["detected_at"][1:] == [None] * 7
    assert back["mode"] == [2, 0, 0, 0, 0, 0, 0, 0]


def _lag_stream(n, tau, rng, substeps=10):
    """Step commands and the lagged effort integrated with RK4 at 1 ms, as the plant does."""
    params = odin_with(thrust_tau=tau)
    levels = rng.uniform(-30.0, 30.0, (n // 50 + 1, N_THRUSTERS))
    cmds = np.repeat(levels, 50, axis=0)[:n]
    effort = np.zeros(N_THRUSTERS)
    efforts = np.empty((n, N_THRUSTERS))
    h = PERIOD / substeps
    for k in range(n):
        for _ in range(substeps):
            k1 = effort_derivative(effort, cmds[k], params)
            k2 = effort_derivative(effort + 0.5 * h * k1, cmds[k], params)
            k3 = effort_derivative(effort + 0.5 * h * k2, cmds[k], params)
            k4 = effort_derivative(effort + h * k3, cmds[k], params)
            effort = effort + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        efforts[k] = effort
    return params, cmds, efforts


def test_thruster_lag_is_tracked():
    rng = np.random.default_rng(4)
    n = 2000
    params, cmds, efforts = _lag_stream(n, 0.1, rng)
    currents = _currents(efforts, np.zeros(8, int), rng, params=params)
    aware = CurrentFaultDetector(params)
    residuals = np.empty((n, 8))
    for k in range(n):
        out = aware.update((k + 1) * PERIOD, cmds[k], currents[k])
        residuals[k] = out.residual
    assert_array_equal(out.psi, 1.0)
    assert_allclose(residuals.std(axis=0), 1.0, atol=0.06)
    # A detector that ignores the lag misreads the transients as faults.
    naive = _run(CurrentFaultDetector(PARAMS), cmds, currents)
    assert (naive.psi == 0.0).any()


def test_in_control_run_length_matches_simulation():
    # Low threshold and no cap, so false alarms are frequent enough to count.
    h, d = 4.0, 1.7
    rng = np.random.default_rng(8)
    level = d * SIGMA / K_I  # command giving the shift d
    det = CurrentFaultDetector(PARAMS, threshold=h, window=1)
    cmd = np.full(8, level)
    clean = motor_current(cmd, np.zeros(8, int), PARAMS)
    lengths = []
    for _ in range(150):
        det.reset()
        noise = SIGMA * rng.standard_normal((4000, 8))
        first = np.full(8, np.nan)
        for k in range(4000):
            out = det.update((k + 1) * PERIOD, cmd, clean + noise[k])
            if out.changed:
                hit = np.isnan(first) & (out.psi == 0.0)
                first[hit] = k + 1
                if not np.isnan(first).any():
                    break
        assert not np.isnan(first).any()
        lengths.extend(first.tolist())
    arl = in_control_run_length(d, h)
    assert_allclose(arl, 269.4, rtol=1e-3)
    assert_allclose(np.mean(lengths), arl, rtol=0.12)
    assert np.mean(lengths) >= math.exp(h)  # Lorden's bound ARL0 >= exp(h)


@pytest.mark.parametrize(
    ("n", "expected"),
    [(1.6e6, 1.6e6 * math.exp(-DEFAULT_THRESHOLD)), (0.0, 0.0), (1e12, 1.0)],
)
def test_false_alarm_bound(n, expected):
    assert_allclose(false_alarm_bound(n), expected, rtol=1e-12)
    assert false_alarm_bound(1.6e6) < 1e-4


def test_expected_latency_properties():
    lat = [expected_detection_latency(f, vehicle=PARAMS) for f in (0.5, 1.0, 2.0, 3.0, 10.0)]
    assert all(a > b for a, b in zip(lat[:-1], lat[1:], strict=True))
    assert_allclose(lat[-1], DEFAULT_WINDOW * PERIOD, rtol=1e-12)
    assert expected_detection_latency(3.0, vehicle=PARAMS) <= 0.2
    assert expected_detection_latency(0.0, vehicle=PARAMS) == math.inf
    assert expected_detection_latency(0.0, 2, vehicle=PARAMS) == math.inf
    assert_allclose(
        expected_detection_latency(-2.0, vehicle=PARAMS),
        expected_detection_latency(2.0, vehicle=PARAMS),
        rtol=1e-12,
    )
    assert_allclose(
        expected_detection_latency(80.0, vehicle=PARAMS),
        expected_detection_latency(40.0, vehicle=PARAMS),
        rtol=1e-12,
    )
    # Only k_I |u| / sigma matters: half the noise at 1 N is the default noise at 2 N.
    det = CurrentFaultDetector(PARAMS, current_noise_sigma=SIGMA / 2)
    assert_allclose(det.expected_latency(1.0), lat[2], rtol=1e-12)
    assert lat[2] < lat[1]


@pytest.mark.parametrize(
    ("cmd", "current", "match"),
    [
        (np.zeros(7), np.full(8, 0.2), r"thrust_cmd must be a real array of shape \(8,\)"),
        (np.zeros((8, 1)), np.full(8, 0.2), r"thrust_cmd must be a real array of shape"),
        (np.zeros(8), np.full(9, 0.2), r"current must be a real array of shape \(8,\)"),
        (np.zeros(8), [0.2] * 7, r"current must hold 8 values, got 7"),
        (np.zeros(8), ["a"] * 8, r"current must be 8 numbers \(A\)"),
        (np.zeros(8), np.array([0.2] * 7 + [np.nan]), r"current must be finite.*\[8\]"),
        ([0.0] * 3 + [np.inf] + [0.0] * 4, np.full(8, 0.2), r"thrust_cmd must be finite.*\[4\]"),
        (np.zeros(8, dtype=bool), np.full(8, 0.2), r"thrust_cmd must be a real array"),
    ],
)
def test_bad_update_inputs_raise_and_leave_state(cmd, current, match):
    det = CurrentFaultDetector(PARAMS)
    ref = CurrentFaultDetector(PARAMS)
    good_cmd = np.full(8, 10.0)
    jam = motor_current(good_cmd, np.full(8, 2), PARAMS)
    det.update(PERIOD, good_cmd, jam)
    ref.update(PERIOD, good_cmd, jam)
    with pytest.raises(ConfigurationError, match=match):
        det.update(2 * PERIOD, cmd, current)
    assert (
        det.update(2 * PERIOD, good_cmd, jam).as_dict()
        == ref.update(2 * PERIOD, good_cmd, jam).as_dict()
    )


@pytest.mark.parametrize(
    ("t", "match"),
    [
        (0.01, "after the previous update"),
        (0.005, "after the previous update"),
        (float("nan"), "finite time"),
        ("soon", "time in seconds"),
    ],
)
def test_time_must_increase(t, match):
    det = CurrentFaultDetector(PARAMS)
    det.update(0.01, np.zeros(8), np.full(8, 0.2))
    with pytest.raises(ConfigurationError, match=match):
        det.update(t, np.zeros(8), np.full(8, 0.2))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"current_noise_sigma": 0.0}, "current_noise_sigma must be a finite number > 0"),
        ({"current_noise_sigma": float("inf")}, "current_noise_sigma must be"),
        ({"period": -0.01}, "period must be a finite number > 0"),
        ({"window": 0}, r"window must be an integer >= 1"),
        ({"window": 2.5}, r"window must be an integer >= 1"),
        ({"window": True}, r"window must be an integer >= 1"),
        ({"threshold": -1.0}, "threshold must be a finite number > 0"),
        ({"min_snr": -1.0}, r"min_snr must be a finite number >= 0"),
    ],
)
def test_bad_configuration_raises(kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        CurrentFaultDetector(PARAMS, **kwargs)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: expected_detection_latency(3.0, 0, vehicle=PARAMS), "mode must be 1"),
        (
            lambda: expected_detection_latency(float("nan"), vehicle=PARAMS),
            "thrust must be a finite force",
        ),
        (lambda: false_alarm_bound(-1.0), "n_samples must be a finite number >= 0"),
        (lambda: in_control_run_length(float("inf")), "shift must be a finite number"),
    ],
)
def test_bad_helper_arguments_raise(call, match):
    with pytest.raises(ConfigurationError, match=match):
        call()


# ================================= any vehicle: the hexa, each thruster its own current model
N_HEXA = 6
"""The thrusters of the test fixtures' hexa (``vehicle_fixtures.hexa``)."""
HEALTHY_SAMPLES = 3000  # 30 s
FAULT_SAMPLES = 200  # 2 s


@pytest.fixture(scope="module")
def third():
    return hexa()


def _commands(samples: int, rng) -> np.ndarray:
    """Steady commands of 8-20 N per thruster, signs mixed, with a little ripple (N)."""
    level = np.array([12.0, -9.0, 15.0, -11.0, 8.0, -10.0])
    ripple = rng.uniform(-1.0, 1.0, (samples, N_HEXA))
    return level + ripple


def _lagged_effort(vehicle, cmds: np.ndarray) -> np.ndarray:
    """The plant's effort per sample: each command limited, lagged exactly where tau_i > 0."""
    target = limit_command(cmds, vehicle.max_forward, vehicle.max_reverse, vehicle.deadband)
    tau = vehicle.tau
    decay = np.where(tau > 0.0, np.exp(-PERIOD / np.where(tau > 0.0, tau, 1.0)), 0.0)
    effort = np.empty_like(target)
    state = np.zeros(N_HEXA)
    for k in range(len(target)):
        state = target[k] + (state - target[k]) * decay
        effort[k] = state
    return effort


def _outputs(det, cmds, currents):
    """Feed sample k (measured at (k+1) h) and return every output."""
    out, outs = None, []
    for k in range(len(cmds)):
        out = det.update((k + 1) * PERIOD, cmds[k], currents[k])
        outs.append(out)
    return outs


# --- per-thruster models -------------------------------------------------------------------
def test_each_thruster_has_its_own_model(third):
    models = thruster_current_models(third)
    assert len(models) == N_HEXA
    for model, t in zip(models, third.thrusters, strict=True):
        assert model == ThrusterCurrentModel(
            t.max_forward, t.max_reverse, t.deadband, t.tau, t.I_idle, t.k_I, t.I_stall
        )
    assert len({m.k_I for m in models}) == N_HEXA  # all different
    odin = thruster_current_models(load_vehicle("odin"))
    assert odin == (ThrusterCurrentModel(40.0, 40.0, 0.0, 0.0, 0.2, 0.1, 8.0),) * 8


@pytest.mark.parametrize("thruster", range(1, N_HEXA + 1))
@pytest.mark.parametrize("thrust", [7.0, -7.0, 0.3, 60.0, -60.0])
def test_signatures_use_each_thrusters_own_model(third, thruster, thrust):
    t = third.thrusters[thruster - 1]
    if abs(thrust) < t.deadband:
        effort = 0.0
    else:
        effort = min(thrust, t.max_forward) if thrust > 0 else min(-thrust, t.max_reverse)
    lost = fault_signature(thrust, FAULT_LOST_PROPELLER, vehicle=third, thruster=thruster)
    jam = fault_signature(thrust, FAULT_JAMMED, vehicle=third, thruster=thruster)
    assert_allclose(lost, -t.k_I * effort / SIGMA, rtol=1e-15)
    expected_jam = (t.I_stall - t.I_idle - t.k_I * effort) / SIGMA if effort else 0.0
    assert_allclose(jam, expected_jam, rtol=1e-15)
    det = CurrentFaultDetector(vehicle=third, current_noise_sigma=SIGMA, period=PERIOD)
    assert det.fault_signature(thrust, FAULT_LOST_PROPELLER, thruster) == lost
    assert det.fault_signature(thrust, FAULT_JAMMED, thruster) == jam


def test_deadband_and_reverse_limit_are_the_thrusters_own(third):
    # thruster 1: deadband 0.6 N, reverse limit 28 N; thruster 4: none, 31 N
    assert fault_signature(0.5, vehicle=third, thruster=1) == 0.0
    assert fault_signature(0.5, vehicle=third, thruster=4) == -0.20 * 0.5 / SIGMA
    assert_allclose(fault_signature(-50.0, vehicle=third, thruster=1), -0.30 * 28.0 / SIGMA)
    assert_allclose(fault_signature(-50.0, vehicle=third, thruster=4), -0.20 * 31.0 / SIGMA)
    assert_allclose(fault_signature(50.0, vehicle=third, thruster=1), -0.30 * 40.0 / SIGMA)


def test_expected_latency_differs_with_the_current_slope(third):
    det = CurrentFaultDetector(vehicle=third, current_noise_sigma=SIGMA, period=PERIOD)
    weak, strong = det.expected_latency(1.0, thruster=4), det.expected_latency(1.0, thruster=6)
    assert weak > strong  # k_I 0.20 against 0.45 A/N
    assert weak == expected_detection_latency(
        1.0, vehicle=third, thruster=4, current_noise_sigma=SIGMA, period=PERIOD
    )
    assert strong >= 3 * PERIOD


# --- isolation on a simulated current stream -----------------------------------------------
@pytest.mark.parametrize("lost", range(1, N_HEXA + 1))
def test_a_lost_propeller_is_isolated_to_its_thruster(third, lost):
    rng = np.random.default_rng(100 + lost)
    cmds = _commands(HEALTHY_SAMPLES + FAULT_SAMPLES, rng)
    effort = _lagged_effort(third, cmds)
    healthy = np.zeros(N_HEXA, dtype=int)
    faulty = healthy.copy()
    faulty[lost - 1] = FAULT_LOST_PROPELLER
    clean = np.vstack(
        [
            motor_current(effort[:HEALTHY_SAMPLES], healthy, vehicle=third),
            motor_current(effort[HEALTHY_SAMPLES:], faulty, vehicle=third),
        ]
    )
    currents = clean + SIGMA * rng.standard_normal(clean.shape)
    det = CurrentFaultDetector(vehicle=third, current_noise_sigma=SIGMA, period=PERIOD)
    outs = _outputs(det, cmds, currents)
    before = outs[HEALTHY_SAMPLES - 1]
    assert_array_equal(before.psi, np.ones(N_HEXA))  # no false alarm in 30 s
    assert max(before.evidence) < 0.5
    residuals = np.array([o.residual for o in outs[:HEALTHY_SAMPLES]])
    assert np.all(np.abs(residuals.mean(axis=0)) < 0.1)  # each thruster's own model fits
    last = outs[-1]
    expected_psi = np.ones(N_HEXA)
    expected_psi[lost - 1] = 0.0
    assert_array_equal(last.psi, expected_psi)
    assert last.mode.tolist() == faulty.tolist()
    onset = HEALTHY_SAMPLES * PERIOD
    latency = last.detected_at[lost - 1] - onset
    assert 3 * PERIOD - 1e-9 <= latency <= 0.1
    assert [t for i, t in enumerate(last.detected_at) if i != lost - 1] == [None] * (N_HEXA - 1)
    # Every residual is measured against that thruster's own model: I_idle_i + k_I_i |u_i|.
    for k in (HEALTHY_SAMPLES - 1, HEALTHY_SAMPLES + 5):
        own = (currents[k] - third.I_idle - third.k_I * np.abs(effort[k])) / SIGMA
        assert_allclose(outs[k].residual, own, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    ("thruster", "command"),
    [(1, 0.5), (3, -0.3), (1, -50.0), (4, -50.0), (6, 40.0)],
    ids=["in-deadband-1", "in-deadband-3", "reverse-28N", "reverse-31N", "forward-26N"],
)
def test_the_detector_applies_each_thrusters_deadband_and_limits(third, thruster, command):
    """A healthy thruster held in its deadband or past a limit: no alarm, residual unbiased.

    Ignoring thruster 1's 0.6 N deadband would expect 0.15 A more than the idle current it
    draws at 0.5 N, a lost propeller's signature exactly; clipping at another limit would
    misread the current by k_I times the difference.
    """
    rng = np.random.default_rng(thruster)
    cmds = np.zeros((400, N_HEXA))
    cmds[:, thruster - 1] = command
    effort = _lagged_effort(third, cmds)
    clean = motor_current(effort, np.zeros(N_HEXA, dtype=int), vehicle=third)
    currents = clean + SIGMA * rng.standard_normal(clean.shape)
    det = CurrentFaultDetector(vehicle=third, current_noise_sigma=SIGMA, period=PERIOD)
    outs = _outputs(det, cmds, currents)
    assert_array_equal(outs[-1].psi, np.ones(N_HEXA))
    bias = np.mean([o.residual[thruster - 1] for o in outs], axis=0)
    assert abs(bias) < 0.2
    assert outs[-1].observable[thruster - 1] is bool(effort[-1, thruster - 1] != 0.0)


def test_one_model_for_all_thrusters_misreads_this_vehicle(third):
    """Control: the same healthy stream, judged with thruster 1's model for all, is biased."""
    rng = np.random.default_rng(7)
    cmds = _commands(500, rng)
    effort = _lagged_effort(third, cmds)
    clean = motor_current(effort, np.zeros(N_HEXA, dtype=int), vehicle=third)
    currents = clean + SIGMA * rng.standard_normal(clean.shape)
    uniform = _with_one_model(third)
    wrong = CurrentFaultDetector(vehicle=uniform, current_noise_sigma=SIGMA, period=PERIOD)
    right = CurrentFaultDetector(vehicle=third, current_noise_sigma=SIGMA, period=PERIOD)
    bias_wrong = np.mean([o.residual for o in _outputs(wrong, cmds, currents)[10:]], axis=0)
    bias_right = np.mean([o.residual for o in _outputs(right, cmds, currents)[10:]], axis=0)
    assert abs(bias_wrong[0]) < 0.2  # thruster 1's own model
    assert np.all(np.abs(bias_wrong[1:]) > 5.0)  # the others': off by 7.9 to 34 sigmas
    assert np.all(np.abs(bias_right) < 0.2)


def _with_one_model(vehicle):
    """``vehicle`` with every thruster given thruster 1's current model, no deadband, no lag."""
    first = vehicle.thrusters[0]
    same = tuple(
        dataclasses.replace(
            t, I_idle=first.I_idle, k_I=first.k_I, I_stall=first.I_stall, deadband=0.0, tau=0.0
        )
        for t in vehicle.thrusters
    )
    return dataclasses.replace(vehicle, thrusters=same)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda d: d.update(PERIOD, np.zeros(8), np.zeros(8)), r"shape \(6,\)"),
        (lambda d: d.update(PERIOD, [0.0] * 5, [0.0] * 6), "thrust_cmd must hold 6 values"),
        (lambda d: d.fault_signature(1.0, FAULT_LOST_PROPELLER, 7), r"thruster number in 1..6"),
        (lambda d: d.expected_latency(1.0, thruster=0), r"thruster number in 1..6"),
    ],
)
def test_wrong_sizes_name_n(third, call, match):
    det = CurrentFaultDetector(vehicle=third)
    with pytest.raises(ConfigurationError, match=match):
        call(det)


def test_the_thrusters_must_be_a_vehicle():
    with pytest.raises(ConfigurationError, match="the thrusters come from a Vehicle, got dict"):
        CurrentFaultDetector({"k_I": 0.1})


# --- thruster helpers for any n --------------------------------------------------------------
def test_limit_command_is_deadband_then_limits(third):
    cmd = np.array([0.5, 0.5, -0.3, 50.0, -50.0, -19.5])
    out = limit_command(cmd, third.max_forward, third.max_reverse, third.deadband)
    assert_array_equal(out, [0.0, 0.5, 0.0, 43.0, -18.0, -19.0])
    assert_array_equal(limit_command(cmd, 40.0, 40.0), np.clip(cmd, -40.0, 40.0))


def test_the_plain_float_limit_is_limit_command(third):
    fwd, rev, dead = third.max_forward, third.max_reverse, third.deadband
    limits = list(zip(fwd.tolist(), rev.tolist(), dead.tolist(), strict=True))
    at_edges = [
        sign * np.nextafter(edge, toward)
        for edge in (fwd, rev, dead)
        for sign in (-1.0, 1.0)
        for toward in (-np.inf, edge, np.inf)
    ]
    rng = np.random.default_rng(3)
    rows = [*at_edges, np.zeros(N_HEXA), np.full(N_HEXA, 1e300), np.full(N_HEXA, -1e300)]
    rows += [*rng.uniform(-60.0, 60.0, size=(200, N_HEXA)), *rng.uniform(-2.0, 2.0, (200, N_HEXA))]
    for cmd in rows:
        expected = limit_command(cmd, third.max_forward, third.max_reverse, third.deadband)
        got = limit_command_values(cmd.tolist(), limits)
        assert all(type(v) is float for v in got)
        assert_array_equal(got, expected)
    with pytest.raises(ValueError, match="argument 2 is longer than argument 1"):
        limit_command_values([1.0], limits)


def test_motor_current_and_lag_per_thruster(third):
    effort = np.array([2.0, -3.0, 0.0, 4.0, -5.0, 6.0])
    modes = np.array([0, 1, 2, 2, 0, 0])
    current = motor_current(effort, modes, vehicle=third)
    expected = [
        third.I_idle[0] + third.k_I[0] * 2.0,
        third.I_idle[1],  # lost propeller
        third.I_idle[2],  # jammed at zero effort
        third.I_stall[3],
        third.I_idle[4] + third.k_I[4] * 5.0,
        third.I_idle[5] + third.k_I[5] * 6.0,
    ]
    assert_allclose(current, expected, rtol=1e-15)
    rate = effort_derivative(effort, np.full(N_HEXA, 30.0), third)
    assert_array_equal(rate[[0, 1, 2, 3, 5]], 0.0)  # no lag: the effort is the limited command
    assert_allclose(rate[4], (25.0 - -5.0) / 0.05, rtol=1e-15)


def test_validators_take_n():
    assert validate_fault_modes([0, 1, 2, 0, 0, 0], n=6).dtype == np.int64
    assert_array_equal(validate_efficiency(np.full(6, 0.5), n=6), np.full(6, 0.5))
    with pytest.raises(ConfigurationError, match="fault must hold 6 modes"):
        validate_fault_modes(np.zeros(8, dtype=int), n=6)
    with pytest.raises(ConfigurationError, match="efficiency must hold 6 values"):
        validate_efficiency(np.ones(8), n=6)
    with pytest.raises(ConfigurationError, match="fault must hold 8 modes"):
        validate_fault_modes(np.zeros(6, dtype=int), n=8)
