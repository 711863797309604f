"""The BlueROV2 Heavy on T200 curves end to end (issue 23): runs, commands, detector, replay."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.cli import main
from co_sim.log import read_run_log
from co_sim.run.replay import replay_commands
from co_sim.scenario.spec import builtin_scenario

T200_LOWER, T200_UPPER = -39.91, 51.48
DEADBAND = (1472.0, 1528.0)
FAULT_TIME_S = 12.0
RUNS = {
    "case1": ("bluerov2_t200_case1", []),
    "case2": ("bluerov2_t200_case2", []),
    "sag": ("bluerov2_t200_sag", []),
    "detector": ("bluerov2_t200_case2", ["--fault-belief", "detector"]),
}

pytestmark = pytest.mark.slow  # builds the T200 vehicle's plant FMU and runs 4 x 30 s


@pytest.fixture(scope="module")
def runs(fmu_env, tmp_path_factory):
    out = tmp_path_factory.mktemp("t200")
    done = {}
    for key, (scenario, options) in RUNS.items():
        directory = out / key
        assert main(["run", scenario, "--out", str(directory), "--no-figures", *options]) == 0
        summary = json.loads((directory / "summary.json").read_text())
        done[key] = (summary, read_run_log(directory / "log.mcap"), directory / "log.mcap")
    return done


@pytest.mark.parametrize("key", ["case1", "case2"])
def test_the_t200_cases_track_within_the_issues_bounds(runs, key):
    summary, _, _ = runs[key]
    assert summary["status"] == "completed"
    assert summary["position_error_rms_m"] < 0.012
    assert summary["position_error_max_m"] < 0.020


@pytest.mark.parametrize("key", list(RUNS))
def test_every_logged_thrust_lies_within_the_curves_range(runs, key):
    _, log, _ = runs[key]
    thrust, thrust_cmd = log.steps["thrust"], log.steps["thrust_cmd"]
    assert thrust.min() >= T200_LOWER and thrust.max() <= T200_UPPER
    assert thrust_cmd.min() >= T200_LOWER and thrust_cmd.max() <= T200_UPPER


@pytest.mark.parametrize("key", list(RUNS))
def test_no_command_lies_inside_the_deadband_unless_its_thrust_is_zero(runs, key):
    _, log, _ = runs[key]
    command = log.steps["command"]
    inside = (command > DEADBAND[0]) & (command < DEADBAND[1])
    assert np.all(log.steps["thrust_cmd"][inside] == 0.0)
    assert np.all(log.steps["thrust"][inside] == 0.0)
    # and a command is logged: the ESC's, in us, not the thrust
    assert command.min() > 1100.0 - 1e-9 and command.max() < 1900.0 + 1e-9
    assert np.all(np.abs(command - 1500.0) < 400.0 + 1e-9)


@pytest.mark.parametrize("key", ["case2", "sag", "detector"])
def test_from_the_fault_thrusters_1_and_5_deliver_nothing(runs, key):
    _, log, _ = runs[key]
    after = log.steps["t"] >= FAULT_TIME_S
    assert np.all(log.steps["thrust"][after][:, [0, 4]] == 0.0)


def test_the_detector_declares_thrusters_1_and_5_and_nothing_else_in_time(runs):
    summary, _, _ = runs["detector"]
    detected = summary["fault_detected_at_s"]
    assert [i + 1 for i, t in enumerate(detected) if t is not None] == [1, 5]
    for i in (0, 4):
        assert FAULT_TIME_S < detected[i] <= FAULT_TIME_S + 0.5


@pytest.mark.parametrize("key", ["case1", "case2"])
def test_the_summary_reports_the_commands_and_no_actuator_model_error(runs, key):
    summary, log, _ = runs[key]
    assert_allclose(summary["command_min"], log.steps["command"].min(axis=0), rtol=0, atol=0)
    assert_allclose(summary["command_max"], log.steps["command"].max(axis=0), rtol=0, atol=0)
    assert summary["actuator_thrust_ratio"] == pytest.approx(1.0, abs=1e-12)
    assert summary["actuator_thrust_error_rms_N"] < 1e-12


def test_the_sag_runs_actuator_model_error_is_its_thrust_scale(runs):
    summary, log, _ = runs["sag"]
    scale = builtin_scenario("bluerov2_t200_sag").plant.thrust_scale
    assert scale == 0.85
    assert summary["actuator_thrust_ratio"] == pytest.approx(scale, rel=1e-9)
    healthy = (log.steps["fault"] == 0) & (log.steps["thrust_cmd"] != 0.0)
    error = log.steps["thrust"][healthy] - log.steps["thrust_cmd"][healthy]
    assert summary["actuator_thrust_error_rms_N"] == pytest.approx(
        float(np.sqrt(np.mean(error**2))), rel=1e-12
    )


@pytest.mark.parametrize("key", ["case2", "detector"])
def test_replay_reproduces_the_commands_bit_for_bit(runs, key):
    _, log, _ = runs[key]
    result = replay_commands(log, verify=True, use_logged_psi=key != "detector")
    assert result.mismatch is None and result.error is None
    assert result.steps == log.n_steps
    assert result.command.tobytes() == log.steps["command"].tobytes()


def test_replay_verify_catches_a_command_that_differs(runs):
    _, log, _ = runs["case2"]
    log.steps["command"] = log.steps["command"].copy()
    log.steps["command"][500, 3] = np.nextafter(log.steps["command"][500, 3], 2000.0)
    try:
        result = replay_commands(log, verify=True)
    finally:
        log.steps["command"][500, 3] = np.nextafter(log.steps["command"][500, 3], 0.0)
    assert result.mismatch is not None
    assert (result.mismatch.step, result.mismatch.field, result.mismatch.index) == (
        500,
        "command",
        3,
    )


def test_a_closed_loop_rerun_of_a_curve_log_is_identical(runs, tmp_path):
    _, _, path = runs["case2"]
    out = tmp_path / "rerun"
    assert main(["replay", str(path), "--verify", "--closed-loop", "-o", str(out)]) == 0


def test_a_1000_s_nominal_run_on_curves_raises_no_alarm(fmu_env):
    """The detector on the T200's measured currents (tens of mA near neutral), 1000 s of
    the Case 1 circle with SPEC sec. 5's current noise: no thruster is ever declared."""
    from co_sim.fmu.build import scenario_fmu
    from co_sim.run.master import simulate

    base = builtin_scenario("bluerov2_t200_case1")
    controller = base.controller.model_dump(mode="json")
    controller["fault_belief"] = "detector"
    scenario = base.with_overrides(controller=controller, duration_s=1000.0)
    assert scenario.noise.current_std_A > 0.0
    assert scenario.faults == []
    result = simulate(scenario, fmu_path=scenario_fmu(scenario, 2))
    assert result.status == "completed"
    assert result.steps == 100_000
    assert result.summary["fault_detected_at_s"] == [None] * 8
    assert np.all(result.arrays["psi"] == 1.0)
    # the thrusters worked, and often outside the deadband (their current told something)
    command = result.arrays["command"]
    outside = (command < DEADBAND[0]) | (command > DEADBAND[1])
    assert outside.mean() > 0.5
