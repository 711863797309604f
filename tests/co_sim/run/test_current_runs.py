"""Co-simulation in an ocean current (SPEC sec. 9): the steady error, integral action, logs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from co_sim.cli import main
from co_sim.log import read_run_log
from co_sim.log.step_layout import LOG_FORMAT_VERSION, layout_for
from co_sim.log.writer import RunLogWriter
from co_sim.scenario.current import current_series
from co_sim.scenario.sensors import SensorModel
from co_sim.scenario.spec import CASE_CURRENT_NED_MPS, CurrentSpec, builtin_scenario
from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.kinematics import rotation_matrix

STEADY_FORMULA_RTOL = 0.20
"""How close the steady error without integral action comes to ``D(v_c) v_c / (M Kp)``."""


def _summary(out):
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def current_runs(tmp_path_factory, fmu_cache):
    """``case2``, and ``case2_current`` with its default integral gains and with ``--ki 0``."""
    root = tmp_path_factory.mktemp("current")
    runs = {"case2": ["case2"], "ki": ["case2_current"], "ki0": ["case2_current", "--ki", "0"]}
    for name, argv in runs.items():
        assert main(["run", *argv, "--out", str(root / name), "--no-figures"]) == 0
    return root


def _steady_error_formula(scenario) -> float:
    """``|D(v_c) v_c| / (M Kp)`` (m): the force the current's drag puts on the vehicle held
    on its path, over what the law's position gain makes of an error, ODIN's numbers."""
    vehicle = load_vehicle("odin")
    attitude = np.radians(scenario.trajectory.attitude_deg)
    body = rotation_matrix(np.r_[0.0, 0.0, 0.0, attitude]).T @ np.array(CASE_CURRENT_NED_MPS)
    drag = (vehicle.D_lin[:3] + vehicle.D_quad[:3] * np.abs(body)) * body
    mass = vehicle.m + vehicle.M_A[0, 0]  # a sphere: one mass on every translational axis
    kp = scenario.controller.wn[0] ** 2
    return float(np.linalg.norm(drag) / (mass * kp))


@pytest.mark.slow
def test_without_integral_action_the_current_leaves_the_predicted_steady_error(current_runs):
    scenario = builtin_scenario("case2_current")
    steady = _summary(current_runs / "ki0")["position_error_steady_m"]
    predicted = _steady_error_formula(scenario)
    assert 0.030 < predicted < 0.035  # SPEC sec. 9: about 3.5 cm for ODIN at 0.2 m/s
    assert steady == pytest.approx(predicted, rel=STEADY_FORMULA_RTOL)


@pytest.mark.slow
def test_the_default_integral_gains_remove_it_within_the_limits(current_runs):
    with_ki, case2 = _summary(current_runs / "ki"), _summary(current_runs / "case2")
    assert with_ki["status"] == "completed"
    assert with_ki["position_error_steady_m"] < 0.005
    assert with_ki["position_error_rms_m"] < 2.0 * case2["position_error_rms_m"]
    log = read_run_log(current_runs / "ki" / "log.mcap")
    assert np.all(np.abs(log.steps["thrust"]) <= 40.0)
    after = log.steps["t"] >= 12.0
    assert np.all(log.steps["thrust"][after][:, [0, 7]] == 0.0)


@pytest.mark.slow
def test_the_log_holds_the_current_and_replays(current_runs, capsys):
    log_path = current_runs / "ki" / "log.mcap"
    log = read_run_log(log_path)
    assert log.run["log_format_version"] == LOG_FORMAT_VERSION == 3
    assert_array_equal(log.steps["current_ned"], np.tile(CASE_CURRENT_NED_MPS, (log.n_steps, 1)))
    assert main(["replay", str(log_path), "--verify"]) == 0
    assert "reproduced bit for bit" in capsys.readouterr().out


@pytest.mark.slow
def test_a_closed_loop_rerun_without_the_integral_brings_the_steady_error_back(
    current_runs, tmp_path, capsys
):
    log_path = current_runs / "ki" / "log.mcap"
    out = tmp_path / "no_ki"
    assert main(["replay", str(log_path), "--closed-loop", "--ki", "0", "--out", str(out)]) == 0
    report = json.loads((out / "closed_loop.json").read_text())
    assert report["what_if"] and not report["identical"]
    old, new = report["position_error"]["old"], report["position_error"]["new"]
    assert old["position_error_steady_m"] < 0.005 < 0.025 < new["position_error_steady_m"]
    ki0 = _summary(current_runs / "ki0")["position_error_steady_m"]
    assert new["position_error_steady_m"] == pytest.approx(ki0, rel=1e-9)  # the same run
    capsys.readouterr()


# --- the current's process -------------------------------------------------------------------
def test_a_constant_current_is_constant():
    spec = CurrentSpec(velocity_ned_mps=[0.1, -0.2, 0.0])
    assert_array_equal(current_series(spec, 3, 0.01, 5), np.tile([0.1, -0.2, 0.0], (5, 1)))


def test_the_gauss_markov_current_is_seeded_stationary_and_limited():
    spec = CurrentSpec(
        velocity_ned_mps=[0.2, 0.0, 0.0], std_mps=[0.05, 0.1, 0.0], time_constant_s=0.2,
        limit_mps=[1.0, 0.15, 1.0],
    )  # fmt: skip
    series = current_series(spec, 7, 0.01, 50_000)
    assert_array_equal(series, current_series(spec, 7, 0.01, 50_000))
    assert not np.array_equal(series, current_series(spec, 8, 0.01, 50_000))
    assert_array_equal(series[0], [0.2, 0.0, 0.0])  # starts at the mean
    assert_allclose(series[:, 0].mean(), 0.2, atol=0.005)
    assert_allclose(series[:, 0].std(), 0.05, rtol=0.05)
    assert np.all(np.abs(series[:, 1]) <= 0.15) and np.any(np.abs(series[:, 1]) == 0.15)
    assert_array_equal(series[:, 2], 0.0)
    # lag-1 correlation of the exact discretisation: exp(-h / T)
    x = series[:, 0] - series[:, 0].mean()
    assert_allclose(np.dot(x[1:], x[:-1]) / np.dot(x, x), np.exp(-0.01 / 0.2), atol=2e-3)


def test_the_current_leaves_the_sensor_noise_as_it_was():
    noise = builtin_scenario("case1").noise
    plain, drifting = SensorModel(noise, 5, 8), SensorModel(noise, 5, 8)
    current_series(CurrentSpec(std_mps=[0.1, 0.1, 0.1]), 5, 0.01, 1000)  # its own stream
    pose = np.zeros((100, 12))
    currents = np.zeros((100, 8))
    plain.noise_into(pose, currents)
    other_pose, other_currents = np.zeros((100, 12)), np.zeros((100, 8))
    drifting.noise_into(other_pose, other_currents)
    assert_array_equal(pose, other_pose)
    assert_array_equal(currents, other_currents)


@pytest.mark.parametrize(
    ("current", "match"),
    [
        ({"velocity_ned_mps": [3.0, 0.0, 0.0]}, r"outside limit_mps"),
        ({"std_mps": [-0.1, 0.0, 0.0]}, r"current\.std_mps\.0"),
        ({"time_constant_s": 0.0}, r"current\.time_constant_s"),
        ({"speed": 1.0}, r"current\.speed: unknown key"),
    ],
)
def test_a_bad_current_table_is_refused_naming_the_key(current, match):
    from co_sim.errors import ScenarioError

    with pytest.raises(ScenarioError, match=match):
        builtin_scenario("case1").with_overrides(current=current)


# --- older logs ---------------------------------------------------------------------------
def test_a_version_1_log_reads_with_no_current(tmp_path):
    layout = layout_for(8, 1)
    records = layout.new_records(3)
    records["step"] = np.arange(3)
    records["t"] = np.arange(3) * 0.01
    path = tmp_path / "v1.mcap"
    writer = RunLogWriter(path, {"scenario": {"name": "old"}}, 10_000_000, layout=layout).open()
    writer.close({"status": "completed"}, records=records, stop=3)
    log = read_run_log(path)
    assert log.run["log_format_version"] == 1
    assert log.n_steps == 3
    assert_array_equal(log.steps["current_ned"], np.zeros((3, 3)))


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "case2_current", "--master", "libcosim"],
        ["export-system", "--scenario", "case2_current"],
        ["export-system", "--format", "ssp", "case2_current", "-o"],
    ],
)
def test_the_osp_side_refuses_a_current_it_would_drop(argv, tmp_path, capsys):
    target = tmp_path / ("system.ssp" if argv[-1] == "-o" else "out")
    argv = [*argv, str(target)] if argv[-1] == "-o" else [*argv, "--out", str(target)]
    assert main(argv) == 2
    assert "has an ocean current, which OSP systems and SSP packages" in capsys.readouterr().err
    assert not target.exists()
