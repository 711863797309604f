"""The authority check: the thrust a reference demands, healthy and after faults, against limits."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.cli import main
from co_sim.cli.run import _check_authority
from co_sim.errors import UsageError
from co_sim.run.authority_check import HEALTHY_LABEL, fault_phases, scenario_authority
from co_sim.scenario.spec import builtin_scenario
from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.allocation import WeightedPseudoinverse
from ftc_component.axes import AXIS_NAMES
from ftc_component.errors import ConfigurationError
from ftc_component.kinematics import (
    body_rates_from_task,
    kinematics_matrix,
    kinematics_matrix_dot,
)
from ftc_component.mission import LawnmowerTrajectory
from ftc_component.mission.authority import (
    FaultPhase,
    check_authority,
    kinematics_along,
    reference_body_motion,
    reference_wrench,
)
from ftc_component.vehicle import VehicleModel, held_task_axes


def _tilted_lawnmower(period=0.05):
    """A lawnmower with roll and pitch, so that every term of B and B_dot is exercised."""
    return LawnmowerTrajectory(
        (1.0, -2.0), 0.3, 6.0, 3, 2.0, 1.5, 0.4, period=period, dwell=3.0, roll=0.1, pitch=-0.2
    )


def _sampled(trajectory, end=60.0):
    times = np.arange(0.0, end, trajectory.period)
    return (times, *trajectory.sample(times))


@pytest.mark.parametrize("vehicle_name", ["odin", "bluerov2_heavy"])
@pytest.mark.parametrize("current", [None, (0.1, -0.2, 0.05)])
@pytest.mark.parametrize("hydro_scale", [1.0, 1.25])
def test_the_demanded_wrench_is_the_model_on_the_reference(vehicle_name, current, hydro_scale):
    """Vectorised over samples, the same numbers as the per-sample model and kinematics."""
    model = VehicleModel(load_vehicle(vehicle_name), hydro_scale)
    times, x_d, x_d_dot, x_d_ddot = _sampled(_tilted_lawnmower())
    tau = reference_wrench(model, x_d, x_d_dot, x_d_ddot, current)
    nu_all, nu_dot_all = reference_body_motion(x_d, x_d_dot, x_d_ddot)
    for k in range(0, times.size, 37):
        eta = x_d[k]
        nu = body_rates_from_task(eta, x_d_dot[k])
        nu_dot = body_rates_from_task(eta, x_d_ddot[k] - kinematics_matrix_dot(eta, nu) @ nu)
        want = model.mass @ nu_dot + model.nonlinear_forces(eta, nu, current)
        assert_allclose(nu_all[k], nu, rtol=0, atol=1e-12)
        assert_allclose(nu_dot_all[k], nu_dot, rtol=0, atol=1e-12)
        assert_allclose(tau[k], want, rtol=1e-12, atol=1e-10)


def test_kinematics_along_is_b_of_each_sample():
    _, x_d, _, _ = _sampled(_tilted_lawnmower(), end=20.0)
    b = kinematics_along(x_d)
    for k in range(0, x_d.shape[0], 29):
        assert_allclose(b[k], kinematics_matrix(x_d[k]), rtol=0, atol=1e-15)


def _straight_line(speed, n=200, h=0.1):
    """Constant surge at ``speed`` along x, level: the demand is the surge damping only."""
    t = np.arange(n) * h
    x_d = np.zeros((n, 6))
    x_d[:, 0] = speed * t
    x_d_dot = np.zeros((n, 6))
    x_d_dot[:, 0] = speed
    return t, x_d, x_d_dot, np.zeros((n, 6))


@pytest.mark.parametrize(("limit_factor", "within"), [(0.77, False), (1.3, True), (1.0001, True)])
def test_the_ratio_is_eq15_thrust_over_the_limit(limit_factor, within):
    vehicle = load_vehicle("bluerov2_heavy")
    model = VehicleModel(vehicle)
    t, x_d, x_d_dot, x_d_ddot = _straight_line(0.6)
    tau = reference_wrench(model, x_d, x_d_dot, x_d_ddot)
    thrust = WeightedPseudoinverse(model.thruster_config).pinv(np.ones(8)) @ tau[0]
    worst = int(np.argmax(np.abs(thrust)))
    limit = np.full(8, abs(thrust[worst]) * limit_factor)
    report = check_authority(
        vehicle, t, x_d, x_d_dot, x_d_ddot, [FaultPhase("healthy", 0.0, np.ones(8), limit)]
    )
    phase = report.phases[0]
    assert phase.within is within
    assert report.within is within
    assert_allclose(phase.worst_ratio, 1.0 / limit_factor, rtol=1e-12)
    assert phase.worst_thruster == worst + 1
    assert_allclose(phase.worst_thrust_N, thrust[worst], rtol=1e-12)
    assert phase.over_samples == (0 if within else t.size)
    if not within:
        assert f"thruster {worst + 1} needs" in phase.reason
        assert phase.first_over_s == pytest.approx(0.0)
        assert phase.last_over_s == pytest.approx(t[-1])


def test_a_fault_phase_counts_only_its_samples_and_its_working_thrusters():
    vehicle = load_vehicle("bluerov2_heavy")
    t, x_d, x_d_dot, x_d_ddot = _straight_line(0.4)
    psi = np.ones(8)
    psi[[0, 4]] = 0.0
    limit = np.full(8, 30.4)
    phases = [
        FaultPhase("healthy", 0.0, np.ones(8), limit),
        FaultPhase("lost 1 and 5", 7.0, psi, limit),
    ]
    report = check_authority(vehicle, t, x_d, x_d_dot, x_d_ddot, phases)
    healthy, faulty = report.phases
    assert healthy.samples == t.size
    assert faulty.samples == np.count_nonzero(t >= 7.0)
    model = VehicleModel(vehicle)
    tau = reference_wrench(model, x_d, x_d_dot, x_d_ddot)[0]
    thrust = WeightedPseudoinverse(model.thruster_config).pinv(psi) @ tau
    assert thrust[0] == 0.0 and thrust[4] == 0.0
    assert_allclose(faulty.worst_ratio, np.max(np.abs(thrust)) / 30.4, rtol=1e-12)
    assert faulty.worst_ratio > healthy.worst_ratio


def test_an_infeasible_fault_set_has_no_answer_unless_the_controller_degrades():
    vehicle = load_vehicle("bluerov2_heavy")
    t, x_d, x_d_dot, x_d_ddot = _straight_line(0.2)
    psi = np.ones(8)
    psi[[0, 1]] = 0.0  # two horizontal thrusters: six axes no longer
    phase = FaultPhase("lost 1 and 2", 0.0, psi, np.full(8, 30.4))
    report = check_authority(vehicle, t, x_d, x_d_dot, x_d_ddot, [phase])
    assert not report.phases[0].feasible
    assert not report.within
    assert "no task" in report.phases[0].reason
    degraded = check_authority(vehicle, t, x_d, x_d_dot, x_d_ddot, [phase], degrade=True)
    held = degraded.phases[0].held_axes
    assert degraded.phases[0].feasible
    assert held == [AXIS_NAMES[i] for i in held_task_axes(vehicle, psi)]
    assert len(held) < 6
    assert np.isfinite(degraded.phases[0].worst_ratio)


def test_a_saturation_aware_allocator_reports_the_wrench_it_cannot_produce():
    vehicle = load_vehicle("bluerov2_heavy")
    t, x_d, x_d_dot, x_d_ddot = _straight_line(0.8, n=20)
    phase = FaultPhase("healthy", 0.0, np.ones(8), np.full(8, 5.0))
    eq15 = check_authority(vehicle, t, x_d, x_d_dot, x_d_ddot, [phase]).phases[0]
    qp = check_authority(vehicle, t, x_d, x_d_dot, x_d_ddot, [phase], allocator="box_qp")
    box = qp.phases[0]
    assert eq15.unallocated_max is None
    assert not box.within
    assert box.unallocated_wrench_max[0] > 1.0  # surge force left unmet (N)
    assert "leaves up to" in box.reason


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"psi": np.ones(7)}, "psi must be 8 weights"),
        ({"limit": np.zeros(8)}, "limit must be 8 finite numbers > 0"),
        ({"start_s": float("nan")}, "start_s must be a finite number"),
    ],
)
def test_bad_phases_are_refused(change, match):
    vehicle = load_vehicle("bluerov2_heavy")
    t, x_d, x_d_dot, x_d_ddot = _straight_line(0.2, n=5)
    fields = {"label": "p", "start_s": 0.0, "psi": np.ones(8), "limit": np.full(8, 30.4)}
    phase = FaultPhase(**{**fields, **change})
    with pytest.raises(ConfigurationError, match=match):
        check_authority(vehicle, t, x_d, x_d_dot, x_d_ddot, [phase])


def test_a_non_finite_reference_is_refused():
    vehicle = load_vehicle("odin")
    t, x_d, x_d_dot, x_d_ddot = _straight_line(0.2, n=5)
    x_d_dot[2, 1] = np.nan
    with pytest.raises(ConfigurationError, match="x_d_dot must be a finite array"):
        check_authority(vehicle, t, x_d, x_d_dot, x_d_ddot, [])


# --- a scenario's check, and the run command's warning and --strict ---------------------


def test_a_scenarios_phases_are_healthy_then_each_fault_instant():
    scenario = builtin_scenario("bluerov2_survey")
    phases = fault_phases(scenario)
    assert [p.label for p in phases][0] == HEALTHY_LABEL
    assert len(phases) == 2
    assert phases[1].start_s == pytest.approx(80.0)
    assert phases[1].psi.tolist() == [0, 1, 1, 1, 0, 1, 1, 1]
    assert "thrusters 1, 5 lost" in phases[1].label


@pytest.mark.parametrize(
    ("name", "within"),
    [("case2", True), ("bluerov2_case2", True), ("bluerov2_survey", False)],
)
def test_builtin_references_against_their_authority(name, within):
    """The survey at 0.5 m/s needs more than thrusters 2-4 give once 1 and 5 are lost."""
    report = scenario_authority(builtin_scenario(name))
    assert report.within is within
    assert report.phases[0].within  # every reference is flyable by the healthy vehicle


def test_the_survey_is_within_authority_after_the_fault_at_0_4_m_s():
    base = builtin_scenario("bluerov2_survey")
    trajectory = {k: v for k, v in base.trajectory.model_dump().items() if v is not None}
    trajectory["speed_mps"] = 0.4
    slower = base.with_overrides(trajectory=trajectory, duration_s=450.0)
    report = scenario_authority(slower)
    assert report.within
    assert report.phases[1].worst_ratio < 0.9


def test_run_warns_of_a_reference_beyond_authority(capsys):
    _check_authority([builtin_scenario("bluerov2_survey")], strict=False)
    err = capsys.readouterr().err
    assert "warning: bluerov2_survey: from 80 s (thrusters 1, 5 lost)" in err
    assert "thruster 4 needs" in err


def test_run_is_quiet_for_a_reference_within_authority(capsys):
    _check_authority([builtin_scenario("case2")], strict=True)
    assert capsys.readouterr().err == ""


def test_run_strict_refuses_before_the_run(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "bluerov2_survey", "--strict", "--out", str(out), "--no-figures"])
    assert code == 2
    err = capsys.readouterr().err
    assert "--strict: the reference of bluerov2_survey exceeds" in err
    assert "x_d = (" in err
    assert not out.exists()


def test_strict_check_raises_a_usage_error():
    with pytest.raises(UsageError, match="exceeds the thrusters' authority"):
        _check_authority([builtin_scenario("bluerov2_survey")], strict=True)


# --- a mission's bad input that the other mission tests leave to the scenario layer ------


@pytest.mark.parametrize(
    ("times", "match"),
    [
        ([0.0, 5.0, 5.0], r"times must increase: times\[2\] = 5\.0 is not after times\[1\]"),
        ([0.0, 5.0, 4.0], r"times must increase: times\[2\] = 4\.0 is not after times\[1\]"),
        ([-1.0, 5.0, 6.0], r"times\[0\] must be >= 0"),
    ],
)
def test_a_pose_path_whose_times_do_not_increase_is_refused(times, match):
    from ftc_component.mission import PathTrajectory

    poses = [[0, 0, 1, 0, 0, 0], [1, 0, 1, 0, 0, 0], [2, 0, 1, 0, 0, 0]]
    with pytest.raises(ConfigurationError, match=match):
        PathTrajectory(times, poses, period=0.01)
