"""Fault detection in the loop: no false alarm in 1000 s of noisy currents, Case 2 detected."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.log import FDI_TOPIC, read_run_log
from co_sim.run.master import simulate
from co_sim.scenario.spec import builtin_scenario

_ONSET_S = 12.0
_LATENCY_BOUND_S = 0.2


def _with_detector(scenario, **changes):
    controller = scenario.controller.model_dump(mode="json")
    controller["fault_belief"] = "detector"
    return scenario.with_overrides(controller=controller, **changes)


@pytest.mark.parametrize("kind", ["circle", "hold"])
def test_nominal_1000_s_with_current_noise_has_no_false_alarm(plant_fmu2, kind):
    base = builtin_scenario("case1")
    trajectory = base.trajectory.model_dump(mode="json")
    trajectory["kind"] = kind
    scenario = _with_detector(base, duration_s=1000.0, trajectory=trajectory)
    assert scenario.noise.current_std_A == 0.05
    assert scenario.faults == []
    result = simulate(scenario, plant="fmu", fmu_path=plant_fmu2)
    assert result.status == "completed"
    assert result.steps == 100_000
    assert result.summary["fault_detected_at_s"] == [None] * 8
    assert np.all(result.arrays["psi"] == 1.0)
    # the detector had something to watch: the thrusters worked throughout
    assert np.max(np.abs(result.arrays["thrust_cmd"])) > 1.0
    assert result.summary["position_error_max_m"] < 0.01


@pytest.fixture(scope="module")
def case2_detector(plant_fmu2, tmp_path_factory):
    """Case 2 with the current-based detector instead of the oracle, logged."""
    scenario = _with_detector(builtin_scenario("case2"))
    log_path = tmp_path_factory.mktemp("fdi") / "log.mcap"
    result = simulate(scenario, plant="fmu", fmu_path=plant_fmu2, log_path=log_path)
    return scenario, result, read_run_log(log_path), log_path


def test_case2_both_faults_detected_within_bound(case2_detector):
    scenario, result, _, _ = case2_detector
    assert result.status == "completed"
    assert result.summary["fault_onsets_s"] == {"1": _ONSET_S, "8": _ONSET_S}
    detected = result.summary["fault_detected_at_s"]
    for thruster in (1, 8):
        latency = detected[thruster - 1] - _ONSET_S
        assert 0.0 < latency <= _LATENCY_BOUND_S, (thruster, latency)
    assert [t for i, t in enumerate(detected) if i not in (0, 7)] == [None] * 6


@pytest.mark.parametrize(
    ("key", "bound"),
    [
        ("position_error_rms_m", 12e-3),
        ("position_error_max_m", 20e-3),
        ("attitude_error_rms_deg", 0.5),
    ],
)
def test_case2_detector_keeps_accuracy_bounds(case2_detector, key, bound):
    _, result, _, _ = case2_detector
    assert result.summary[key] < bound


def test_case2_detector_thrust_and_fault_matrix(case2_detector):
    _, result, log, _ = case2_detector
    t = log.steps["t"]
    thrust = log.steps["thrust"]
    assert np.all(np.abs(thrust) <= 40.0)
    after = t >= _ONSET_S - 1e-9
    assert np.all(thrust[after][:, [0, 7]] == 0.0)
    assert np.any(np.abs(thrust[~after][:, 0]) > 1.0)
    detected = result.summary["fault_detected_at_s"]
    for thruster in (1, 8):
        believed_failed = t >= detected[thruster - 1] - 1e-9
        assert_allclose(log.steps["psi"][:, thruster - 1], np.where(believed_failed, 0.0, 1.0),
                        rtol=0, atol=0)
    assert np.all(log.steps["psi"][:, 1:7] == 1.0)


def test_case2_detector_current_noise_and_fdi_events(case2_detector):
    _, result, log, log_path = case2_detector
    # step k measures the plant's output sampled after step k - 1's doStep
    noise = log.steps["current_meas"][1:] - log.steps["current"][:-1]
    assert_allclose(np.std(noise), 0.05, rtol=0.03)
    assert_allclose(np.mean(noise), 0.0, atol=2e-3)
    assert log.topics[FDI_TOPIC] == 2
    from mcap.reader import make_reader

    from co_sim.log.ros2 import decode_message

    with open(log_path, "rb") as f:
        events = [
            decode_message(schema, channel, message.data)
            for schema, channel, message in make_reader(f).iter_messages(topics=[FDI_TOPIC])
        ]
    detected = result.summary["fault_detected_at_s"]
    by_thruster = {e["thruster"]: e for e in events}
    assert sorted(by_thruster) == [1, 8]
    for thruster, event in by_thruster.items():
        assert event["mode"] == 1  # isolated as a lost propeller
        assert event["kind"] == "fault_declared"
        assert_allclose(event["t"], detected[thruster - 1], rtol=0, atol=1e-9)
