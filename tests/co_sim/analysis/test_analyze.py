"""Tests of ``ftc-cosim analyze``: FMU linearisation, the sampled plant loop, confirmations,
ODIN's cases (the BlueROV2 Heavy's Case 2: ``test_analyze_bluerov.py``)."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose
from repo_paths import REPO
from vehicle_fixtures import SEC2, odin_with, six_of_bluerov

from co_sim.analysis import confirmations as cf
from co_sim.analysis import plant_loop as pl
from co_sim.analysis import records
from co_sim.analysis.analyze import (
    ANALYSIS_FILE,
    OUTPUT_FILES,
    analysis_scenario,
    analyze_scenario,
    write_analysis,
)
from co_sim.analysis.figures import ANALYSIS_FIGURES, plot_bode, plot_nyquist
from co_sim.analysis.report import REPORT_FILE
from co_sim.cli import main
from co_sim.errors import PlantError, UsageError
from co_sim.fmu.build import ensure_fmu
from co_sim.fmu.linearize import FmuModelExchange, linearize_fmu
from co_sim.run.result import RunResult
from co_sim.scenario.spec import builtin_scenario
from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component import analysis as la
from ftc_component.axes import AXIS_NAMES
from ftc_component.errors import ConfigurationError, KinematicSingularityError
from ftc_component.kinematics import kinematics_matrix
from ftc_component.vehicle import model as vehicle_model
from ftc_component.vehicle import thruster_config_matrix as vehicle_config_matrix

ROTATION = slice(3, 6)
DEFAULT_KP = np.array([4.0, 4.0, 4.0, 100.0, 100.0, 100.0])
DEFAULT_KV = np.array([4.0, 4.0, 4.0, 20.0, 20.0, 20.0])
ODIN = load_vehicle("odin")


# --------------------------------------------------------------------------- FMU linearisation

OPERATING_POINTS = {
    "rest": (ODIN, la.DEFAULT_OPERATING_POINT, np.zeros(6), np.zeros(8)),
    "moving": (
        ODIN,
        [1.0, -2.0, 3.0, 0.2, -0.3, 1.0],
        [0.3, -0.2, 0.1, 0.2, 0.1, -0.3],
        np.linspace(-20.0, 20.0, 8),
    ),
    "lag": (
        odin_with(thrust_tau=0.05),
        [0.0, 0.0, 1.0, -0.1, 0.4, -2.0],
        [-0.2, 0.1, 0.05, -0.1, 0.2, 0.3],
        np.array([5.0, -3.0, 2.0, 0.0, 10.0, -10.0, 7.0, 1.0]),
    ),
    "heavy": (
        odin_with(m=140.0, dt2=80.0),
        [0.0, 0.0, 0.5, 0.05, 0.05, 0.3],
        np.zeros(6),
        np.full(8, 3.0),
    ),
}


@pytest.mark.parametrize("point", sorted(OPERATING_POINTS))
def test_fmu_linearisation_equals_python_to_1e6_relative(plant_fmu, point):
    params, eta0, nu0, thrust0 = OPERATING_POINTS[point]
    fmu = linearize_fmu(plant_fmu, eta0, nu0, thrust0, params)
    python = la.linearize_python_plant(eta0, nu0, thrust0, params)
    n = 20 if np.any(params.tau > 0.0) else 12
    assert (fmu.nstates, fmu.ninputs, fmu.noutputs) == (n, 8, 12)
    _assert_fmu_equals_python(fmu, python, _round_off_allowance(params, eta0, nu0, thrust0))


def _model_terms(params, eta0, nu0):
    """``M``, ``E``, ``C(nu0)``, ``D(nu0)``, ``g(eta0)`` of a vehicle's model."""
    return (
        vehicle_model.mass_matrix(params),
        vehicle_config_matrix(params),
        vehicle_model.coriolis_matrix(nu0, params),
        vehicle_model.damping_matrix(nu0, params),
        vehicle_model.restoring_forces(eta0, params),
    )


def _round_off_allowance(params, eta0, nu0, thrust0):
    """Bound on how far two roundings of one central-difference Jacobian differ.

    Row ``i`` of the vector field is a sum of terms whose magnitudes add up to
    ``S_i`` (``|J| |nu|`` for the pose rows; ``|M^-1| (|E| |u| + |C| |nu| +
    |D| |nu| + |g|)`` for the velocity rows; ``|u| / tau`` for a lag's effort
    rows), so each evaluation is off by at most a few ``eps * S_i`` and a
    central difference with step ``h_j`` by ``eps * S_i / h_j``. Two
    implementations that round differently (the C model and this oracle) can
    differ by twice that; a factor 4 covers the few operations per term.
    ``params`` is a vehicle; the lag states are those of
    :func:`ftc_component.analysis.lag_thrusters`.
    """
    eta0, nu0, thrust0 = (np.asarray(v, dtype=float) for v in (eta0, nu0, thrust0))
    mass, config, coriolis, damping, restoring = _model_terms(params, eta0, nu0)
    m_inv = np.abs(np.linalg.inv(mass))
    terms = (
        np.abs(config) @ np.abs(thrust0)
        + (np.abs(coriolis) + np.abs(damping)) @ np.abs(nu0)
        + np.abs(restoring)
    )
    rows = [np.abs(kinematics_matrix(eta0)) @ np.abs(nu0), m_inv @ terms]
    lagged = list(la.lag_thrusters(params))
    if lagged:
        taus = params.tau[lagged]
        rows.append(2.0 * np.abs(thrust0[lagged]) / taus)
    scale = np.concatenate(rows)
    step = la.DEFAULT_LINEARIZATION_STEP
    x0 = np.concatenate([eta0, nu0, thrust0[lagged]])
    h_state = step * np.maximum(1.0, np.abs(x0))
    h_input = step * np.maximum(1.0, np.abs(thrust0))
    eps = np.finfo(float).eps
    return {
        "A": 8.0 * eps * scale[:, None] / h_state[None, :],
        "B": 8.0 * eps * scale[:, None] / h_input[None, :],
    }


def _assert_fmu_equals_python(fmu, python, allowance) -> None:
    """Per entry to 1e-6 relative, plus what rounding alone can make two
    implementations' central differences differ by."""
    for name in ("A", "B"):
        got, want = np.asarray(getattr(fmu, name)), np.asarray(getattr(python, name))
        excess = np.abs(got - want) - (1e-6 * np.abs(want) + allowance[name])
        assert np.max(excess) <= 0.0, f"{name}: {np.unravel_index(np.argmax(excess), excess.shape)}"
        assert np.max(np.abs(got - want)) <= 1e-6 * np.max(np.abs(want))
    assert_allclose(fmu.C, python.C, rtol=0, atol=0)


# The BlueROV2 Heavy, and six of its thrusters with asymmetric limits, deadbands and
# two lags (tests/vehicle_fixtures.py): (vehicle, eta0, nu0, thrust0).
VEHICLE_POINTS = {
    "rest": ("bluerov2_heavy", la.DEFAULT_OPERATING_POINT, np.zeros(6), np.zeros(8)),
    "moving": (
        "bluerov2_heavy",
        [1.0, -2.0, 3.0, 0.2, -0.3, 1.0],
        [0.3, -0.2, 0.1, 0.2, 0.1, -0.3],
        np.linspace(-20.0, 20.0, 8),
    ),
    "hexa": (
        "hexa",
        [0.0, 0.0, 1.0, -0.1, 0.4, -2.0],
        [-0.2, 0.1, 0.05, -0.1, 0.2, 0.3],
        np.array([5.0, -3.0, 2.0, 0.3, 4.0, -1.0]),
    ),
}


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def vehicle_fmus(request, fmu_cache):
    """The plant FMUs of the BlueROV2 and of the six-thruster vehicle, one FMI version."""
    vehicles = {"bluerov2_heavy": load_vehicle("bluerov2_heavy"), "hexa": six_of_bluerov()}
    return {
        name: (vehicle, ensure_fmu(request.param, cache=fmu_cache, vehicle=vehicle))
        for name, vehicle in vehicles.items()
    }


@pytest.mark.parametrize("point", sorted(VEHICLE_POINTS))
def test_vehicle_fmu_linearisation_equals_python_to_1e6_relative(vehicle_fmus, point):
    name, eta0, nu0, thrust0 = VEHICLE_POINTS[point]
    vehicle, path = vehicle_fmus[name]
    fmu = linearize_fmu(path, eta0, nu0, thrust0, vehicle)
    python = la.linearize_python_plant(eta0, nu0, thrust0, vehicle)
    n = vehicle.n_thrusters
    nstates = 12 + len(la.lag_thrusters(vehicle))
    assert (fmu.nstates, fmu.ninputs, fmu.noutputs) == (nstates, n, 12)
    _assert_fmu_equals_python(fmu, python, _round_off_allowance(vehicle, eta0, nu0, thrust0))


def test_model_exchange_refuses_an_fmu_of_another_thruster_count(plant_fmu2):
    with pytest.raises(PlantError, match="has 8 thrusters, the plant six_of_bluerov has 6"):
        FmuModelExchange(plant_fmu2, six_of_bluerov())


def test_fmu_linearisation_recovers_the_model_at_rest(plant_fmu2):
    params = SEC2
    sys = linearize_fmu(plant_fmu2, la.DEFAULT_OPERATING_POINT, np.zeros(6), np.zeros(8), ODIN)
    m_inv = np.linalg.inv(vehicle_model.mass_matrix(ODIN))
    assert_allclose(sys.B[6:], m_inv @ vehicle_config_matrix(ODIN), rtol=1e-9, atol=1e-12)
    # The central difference of |u| u at 0 with step h is h: the stated step
    # (1e-6 relative, at least 1e-6 absolute) shows up exactly in the damping.
    h = la.DEFAULT_LINEARIZATION_STEP
    d_fd = np.diag([params.dt2 + params.dt1 * h] * 3 + [params.d2 + params.d1 * h] * 3)
    assert_allclose(sys.A[6:, 6:], -m_inv @ d_fd, rtol=1e-8, atol=1e-12)


def test_plant_record_states_the_step_it_was_linearised_with():
    scenario = builtin_scenario("case1")
    eta0 = pl.operating_point(scenario)
    thrust0, gain = pl.controller_gain(scenario, eta0)
    plant = pl.linearize_scenario_plant(scenario, eta0, thrust0, plant="python")
    record = records.plant_record(scenario, eta0, thrust0, gain, plant, "python", None, None)
    assert record["step_relative"] == la.DEFAULT_LINEARIZATION_STEP
    assert record["step_rule"] == la.linearization_step_rule(record["step_relative"])
    assert record["step_rule"] == (
        "central differences, h_j = 1e-6 * max(1, |x0_j|) per state and input"
    )
    assert "python_agreement" not in record and record["fmi_version"] is None


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"eta0": [0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0]}, KinematicSingularityError, "singular"),
        ({"eta0": [0.0] * 5}, ConfigurationError, "eta0 must be 6 finite values"),
        ({"nu0": [np.nan] * 6}, ConfigurationError, "nu0 must be 6 finite values"),
        ({"thrust0": np.zeros(7)}, ConfigurationError, "thrust0 must be 8 finite values"),
        ({"step": 0.0}, ConfigurationError, "linearisation step"),
    ],
)
def test_fmu_linearisation_rejects_bad_input(plant_fmu2, kwargs, error, match):
    args = {"eta0": np.zeros(6), "nu0": np.zeros(6), "thrust0": np.zeros(8), "vehicle": ODIN}
    args.update(kwargs)
    with pytest.raises(error, match=match):
        linearize_fmu(plant_fmu2, **args)


def test_model_exchange_instance_reads_the_derivative(plant_fmu3):
    with FmuModelExchange(plant_fmu3, ODIN) as me:
        assert me.fmi_version == 3
        x = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.2])
        dx = me.derivative(x, np.zeros(8))
    # eta_dot = B(eta) nu: at zero roll and pitch the yaw rate is r.
    assert dx.shape == (12,)
    assert_allclose(dx[5], 0.2, rtol=1e-12)
    assert_allclose(dx[:2], [0.1 * math.cos(1.0), 0.1 * math.sin(1.0)], rtol=1e-12)


# --------------------------------------------------------------------------- sampled plant loop


def _double_integrator_plant() -> tuple[control.StateSpace, np.ndarray]:
    """A plant ``x_ddot = M^-1 E F`` in every axis (no damping, no kinematics)."""
    minv_e = np.linalg.inv(vehicle_model.mass_matrix(ODIN)) @ vehicle_config_matrix(ODIN)
    a = np.zeros((12, 12))
    a[:6, 6:] = np.eye(6)
    b = np.zeros((12, 8))
    b[6:] = minv_e
    return control.ss(a, b, np.eye(12), np.zeros((12, 8))), np.linalg.pinv(minv_e)


@pytest.mark.parametrize(("kp", "kv"), [(4.0, 4.0), (100.0, 20.0), (2.0, 0.8), (1.0, 3.0)])
def test_plant_loop_on_a_double_integrator_reproduces_the_ideal_bound(kp, kv):
    plant, alloc = _double_integrator_plant()
    gain = alloc @ np.hstack([-kp * np.eye(6), -kv * np.eye(6)])
    assert_allclose(pl.max_stable_period(plant, gain), min(2.0 / kv, 2.0 * kv / kp), rtol=2e-6)
    for h in (0.3 * min(2.0 / kv, 2.0 * kv / kp), 0.01):
        assert_allclose(
            pl.group_spectral_radius(plant, gain, h),
            la.sampled_spectral_radius(kp, kv, h),
            rtol=1e-9,
        )


@pytest.mark.parametrize("period", [0.01, 0.3, 1.7])
def test_sampled_loop_equals_python_control_c2d_and_feedback(period):
    plant, alloc = _double_integrator_plant()
    plant = control.ss(plant.A - 0.5 * np.eye(12), plant.B, plant.C, plant.D)
    gain = alloc @ np.hstack([-np.diag([4.0, 4, 4, 9, 9, 9]), -np.diag([3.0, 3, 3, 6, 6, 6])])
    mine = pl.sampled_loop(plant, gain, period)
    theirs = control.feedback(
        control.c2d(plant, period, method="zoh"), control.ss([], [], [], gain, dt=period), sign=1
    )
    assert mine.dt == period
    assert_allclose(np.sort(np.abs(mine.poles())), np.sort(np.abs(theirs.poles())), rtol=1e-9)
    assert_allclose(mine.A, theirs.A, rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="module")
def case1_loop(plant_fmu2):
    scenario = builtin_scenario("case1")
    eta0 = pl.operating_point(scenario)
    thrust0, _ = pl.controller_gain(scenario, eta0)
    plant = pl.linearize_scenario_plant(scenario, eta0, thrust0, fmu_path=plant_fmu2)
    return pl.ScenarioLoop(scenario, plant, eta0)


def test_modes_split_evenly_between_the_axis_groups(case1_loop):
    values, groups = pl.mode_groups(case1_loop.loop(None, 0.01).A)
    assert sorted(groups) == ["rotation"] * 6 + ["translation"] * 6
    translation = [abs(v) for v, g in zip(values, groups, strict=True) if g == "translation"]
    assert max(translation) < 1.0


def test_sampled_critical_factor_tends_to_the_continuous_one(case1_loop):
    scenario = case1_loop.scenario.with_overrides(control_period_s=1e-3)
    sampled = case1_loop.critical_factor(scenario, "rotation")
    continuous = la.critical_model_factor(
        [4.0, 4.0, 4.0, 100.0, 100.0, 100.0], [4.0, 4.0, 4.0, 20.0, 20.0, 20.0], vehicle=ODIN
    )
    assert_allclose(sampled, np.min(continuous[ROTATION]), rtol=5e-3)
    assert math.isinf(case1_loop.critical_factor(scenario, "translation"))


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda p, k: pl.group_spectral_radius(p, k, 0.0), "control period must be"),
        (lambda p, k: pl.group_spectral_radius(p, k, 0.01, "heave"), "group must be one of"),
        (lambda p, k: pl.critical_model_factor(p, lambda _: k, 0.01, cap=1.0), "cap"),
        (lambda p, k: pl.max_stable_period(p, -k), "unstable even at h"),
    ],
)
def test_plant_loop_rejects_bad_input(call, match):
    plant, alloc = _double_integrator_plant()
    gain = alloc @ np.hstack([-4.0 * np.eye(6), -4.0 * np.eye(6)])
    with pytest.raises(ConfigurationError, match=match):
        call(plant, gain)


# --------------------------------------------------------------------------- confirmation runs


def _result(norms: np.ndarray, status: str = "completed") -> RunResult:
    """A fake run whose x error follows ``norms`` (the vehicle at rest)."""
    n = len(norms)
    eta = np.zeros((n, 6))
    eta[:, 0] = norms
    arrays = {
        "t": np.arange(n) * 0.1,
        "eta_true": eta,
        "nu_true": np.zeros((n, 6)),
        "x_d": np.zeros((n, 6)),
        "x_d_dot": np.zeros((n, 6)),
    }
    return RunResult(status=status, steps=n, wall_time_s=0.0, arrays=arrays)


@pytest.mark.parametrize(
    ("norms", "status", "verdict"),
    [
        (0.01 * 0.8 ** np.arange(40), "completed", "stable"),
        (0.01 * 1.2 ** np.arange(40), "completed", "unstable"),
        (np.full(40, 0.01), "completed", "undecided"),
        (0.01 * 0.8 ** np.arange(10), "controller_error: pitch", "unstable"),
        (0.01 * np.r_[np.ones(5), 9.0, 0.1 * np.ones(34)], "completed", "stable"),
        (0.01 * np.r_[np.ones(5), 10.5, 0.1 * np.ones(34)], "completed", "unstable"),
    ],
)
def test_run_verdict_follows_the_stated_rule(norms, status, verdict):
    out = cf.run_verdict(_result(norms, status), (0, 1, 2), [2.0] * 6)
    assert out["verdict"] == verdict
    assert_allclose(out["peak_ratio"], np.max(norms) / norms[0], rtol=1e-12)


def test_confirmation_scenario_isolates_the_linear_question():
    base = builtin_scenario("case2")
    run = cf.confirmation_scenario(base, "rotation", period=0.4, hydro_scale=1.3, steps=25)
    assert run.trajectory.kind == "hold"
    assert run.trajectory.attitude_deg == base.trajectory.attitude_deg
    assert run.faults == []
    assert run.noise.position_std_m == 0.0 and run.noise.attitude_mean_deg == 0.0
    limits = run.vehicle_description()
    assert np.all(limits.max_forward == cf.CONFIRMATION_THRUST_MAX_N)
    assert np.all(limits.max_reverse == cf.CONFIRMATION_THRUST_MAX_N)
    assert run.controller.hydro_scale == 1.3 and run.controller.thrust_limit_N is None
    assert run.initial.eta_offset == [0.0, 0.0, 0.0, 0.2, 0.2, 0.2]
    assert run.steps == 25 and run.control_period_s == 0.4


@pytest.mark.parametrize(
    ("kind", "value", "inside", "outside"),
    [("max_period_no_delay", 0.5, 0.4, 0.625), ("critical_model_factor", 1.4, 1.32, 1.5)],
)
def test_probes_are_0p8_and_1p25_of_the_bound(kind, value, inside, outside):
    assert_allclose(cf.probe_values(kind, value, cf.INSIDE_FACTOR), inside, rtol=1e-12)
    assert_allclose(cf.probe_values(kind, value, cf.OUTSIDE_FACTOR), outside, rtol=1e-12)


# --------------------------------------------------------------------------- figures


def test_bode_and_nyquist_helpers_draw_the_loop():
    from matplotlib.figure import Figure

    fig = Figure()
    ax_mag, ax_phase, ax_nyq = fig.subplots(3)
    omega = np.array([0.5, 2.0, 8.0])
    lines = plot_bode((ax_mag, ax_phase), DEFAULT_KP, DEFAULT_KV, task_axes=[0, 3], omega=omega)
    assert len(lines) == 4
    for line, kp, kv in ((lines[0], 4.0, 4.0), (lines[2], 100.0, 20.0)):
        expected = 20.0 * np.log10(np.sqrt(kp**2 + (kv * omega) ** 2) / omega**2)
        assert_allclose(line.get_ydata(), expected, rtol=1e-9)
    nyq = plot_nyquist(ax_nyq, DEFAULT_KP, DEFAULT_KV, period=0.01, task_axes=[0], omega=omega)
    loop = la.loop_transfer(4.0, 4.0, 0.01)
    expected = np.array([complex(loop(np.exp(1j * w * 0.01))) for w in omega])
    assert_allclose(nyq[0].get_xdata(), expected.real, rtol=1e-9)
    assert_allclose(nyq[0].get_ydata(), expected.imag, rtol=1e-9)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda ax: plot_bode([ax], 4.0, 4.0), "two Axes"),
        (lambda ax: plot_nyquist(ax, 4.0, 4.0, radius=0.0), "radius must be"),
        (lambda ax: plot_nyquist(ax, 4.0, 4.0, radius="3"), "radius must be"),
    ],
)
def test_loop_plots_reject_bad_input(call, match):
    from matplotlib.figure import Figure

    with pytest.raises(ConfigurationError, match=match):
        call(Figure().subplots())


def test_output_files_name_each_file_once():
    assert (ANALYSIS_FILE, REPORT_FILE, *ANALYSIS_FIGURES.values()) == OUTPUT_FILES
    assert len(set(OUTPUT_FILES)) == len(OUTPUT_FILES)


def test_write_analysis_writes_only_output_files(tmp_path):
    analysis = analyze_scenario(builtin_scenario("case1"), plant="python", confirm_bounds=False)
    written = write_analysis(analysis, tmp_path)
    names = [p.name for p in written]
    assert sorted(names) == sorted(p.name for p in tmp_path.iterdir())
    # Without confirmations, every output file but the confirmations figure.
    assert sorted(names) == sorted(set(OUTPUT_FILES) - {ANALYSIS_FIGURES["confirmations"]})
    assert json.loads((tmp_path / ANALYSIS_FILE).read_text())["figures"] == names[2:]


# --------------------------------------------------------------------------- the CLI


@pytest.fixture(scope="module")
def analysis_run(fmu_env, tmp_path_factory):
    """``ftc-cosim analyze case1 --out DIR`` as a user runs it (FMU plant)."""
    out = tmp_path_factory.mktemp("analysis") / "case1"
    code = main(["analyze", "case1", "--out", str(out)])
    analysis = json.loads((out / "analysis.json").read_text())
    return code, analysis, out


def _confirmation(analysis, bound, group, model):
    matches = [
        c
        for c in analysis["confirmations"]
        if (c["bound"], c["group"], c["model"]) == (bound, group, model)
    ]
    assert len(matches) == 1
    return matches[0]


@pytest.mark.slow
def test_cli_writes_every_file_with_the_required_keys(analysis_run):
    code, analysis, out = analysis_run
    assert code == 0
    for name in OUTPUT_FILES:
        assert (out / name).is_file(), name
        if name.endswith(".png"):
            assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(analysis["gains"]["Kp"]) == 6 and len(analysis["gains"]["Kv"]) == 6
    assert_allclose(analysis["gains"]["Kp"], [4, 4, 4, 100, 100, 100], rtol=1e-12)
    for axis in AXIS_NAMES:
        assert np.asarray(analysis["error_poles"][axis]).shape == (2, 2)
        for delay in ("no_delay", "one_step_delay"):
            assert analysis["max_period_s"][delay][axis] > 0.0
        assert axis in analysis["critical_model_factor"]
        for key in ("gain_margin", "phase_margin_deg", "crossover_rad_s"):
            assert analysis["margins"][axis][key] > 0.0
    assert len(analysis["confirmations"]) == 6
    for c in analysis["confirmations"]:
        for key in (
            "bound",
            "value",
            "inside_stable",
            "outside_stable",
            "inside_run",
            "outside_run",
        ):
            assert key in c
    report = (out / "report.md").read_text()
    for heading in (
        "## Summary",
        "## Sampled data",
        "## Model error",
        "## Loop margins",
        "## Confirmation by co-simulation",
    ):
        assert heading in report
    assert "| max_period_no_delay | rotation |" in report


@pytest.mark.slow
@pytest.mark.parametrize(
    ("bound", "group", "model"),
    [
        ("max_period_no_delay", "translation", "double_integrator"),
        ("max_period_no_delay", "translation", "linearised_plant"),
        ("max_period_no_delay", "rotation", "linearised_plant"),
        ("critical_model_factor", "rotation", "continuous_linearisation"),
        ("critical_model_factor", "rotation", "linearised_plant_sampled"),
    ],
)
def test_cosimulation_confirms_each_bound(analysis_run, bound, group, model):
    c = _confirmation(analysis_run[1], bound, group, model)
    assert c["inside_stable"] is True
    assert c["outside_stable"] is False and c["outside_unstable"] is True
    assert c["confirmed"] is True
    assert c["inside_run"]["final_ratio"] <= cf.DECAY_LIMIT
    assert c["outside_run"]["peak_ratio"] >= cf.GROWTH_LIMIT
    assert c["isolation_check"]["spectral_radius"] < 1.0
    assert_allclose(c["inside_value"], cf.probe_values(bound, c["value"], 0.8), rtol=1e-12)
    assert_allclose(c["outside_value"], cf.probe_values(bound, c["value"], 1.25), rtol=1e-12)


@pytest.mark.slow
def test_double_integrator_rotation_bound_is_conservative_in_cosimulation(analysis_run):
    # The hold interval lets ODIN's angular damping (I / d2 = 0.02 s) act on
    # the velocity between samples: 1.25 x the double-integrator bound is
    # still stable, as the linearised sampled loop predicts.
    c = _confirmation(analysis_run[1], "max_period_no_delay", "rotation", "double_integrator")
    assert_allclose(c["value"], 0.1, rtol=1e-6)
    assert c["inside_stable"] is True and c["outside_stable"] is True
    assert c["confirmed"] is False
    assert c["outside_run"]["predicted_stable"] is True


@pytest.mark.slow
def test_every_run_behaves_as_the_linearised_sampled_loop_predicts(analysis_run):
    runs = [
        c[key] for c in analysis_run[1]["confirmations"] for key in ("inside_run", "outside_run")
    ]
    assert len(runs) == 12
    for run in runs:
        assert run["agrees_with_linearised_plant"] is True, run["value"]
        assert run["status"] == "completed"


@pytest.mark.slow
def test_bounds_match_the_closed_forms(analysis_run):
    analysis = analysis_run[1]
    bounds = {(b["kind"], b["group"], b["model"]): b["value"] for b in analysis["bounds"]}
    assert_allclose(
        bounds["max_period_no_delay", "translation", "double_integrator"], 0.5, rtol=1e-6
    )
    # The linearised plant's translational bound lies inside the 1.25x probe
    # of the ideal one, its rotational bound an order of magnitude beyond.
    real_t = bounds["max_period_no_delay", "translation", "linearised_plant"]
    assert 0.5 < real_t < 0.625
    assert bounds["max_period_no_delay", "rotation", "linearised_plant"] > 1.0
    params = SEC2
    closed_form = 1.0 + params.inertia * 20.0 / params.d2  # SPEC sec. 5
    continuous = bounds["critical_model_factor", "rotation", "continuous_linearisation"]
    assert_allclose(continuous, closed_form, rtol=2e-2)
    assert_allclose(
        bounds["critical_model_factor", "rotation", "linearised_plant_sampled"],
        continuous,
        rtol=1e-2,
    )
    assert bounds["critical_model_factor", "translation", "continuous_linearisation"] is None
    agreement = analysis["plant_linearization"]["python_agreement"]
    assert agreement["A_max_abs_diff_over_max_abs"] < 1e-6
    assert agreement["B_max_abs_diff_over_max_abs"] < 1e-6


@pytest.mark.slow
def test_cli_refuses_to_overwrite(analysis_run, capsys):
    _, _, out = analysis_run
    before = (out / "analysis.json").read_bytes()
    assert main(["analyze", "case1", "--out", str(out), "--no-confirm"]) == 2
    assert "already holds" in capsys.readouterr().err
    assert (out / "analysis.json").read_bytes() == before


def test_python_plant_gives_the_same_bounds_as_the_fmu(plant_fmu2):
    kw = {"confirm_bounds": False}
    scenario = builtin_scenario("case2")
    by_python = analyze_scenario(scenario, plant="python", **kw)
    by_fmu = analyze_scenario(scenario, plant="fmu", fmu_path=plant_fmu2, **kw)
    assert (
        by_python["confirmations"] == []
        and "python_agreement" not in (by_python["plant_linearization"])
    )
    for a, b in zip(by_python["bounds"], by_fmu["bounds"], strict=True):
        assert (a["kind"], a["group"], a["model"]) == (b["kind"], b["group"], b["model"])
        if a["value"] is None:
            assert b["value"] is None
        else:
            assert_allclose(a["value"], b["value"], rtol=1e-5)
    # Case 2's k = 1.25 lies inside the rotational bound of the default gains.
    assert by_fmu["model_error"]["hydro_scale"] == 1.25
    assert by_fmu["linearised_plant_loop"]["hydro_scale"] == 1.25
    assert by_fmu["model_error"]["stable"] is True
    assert by_fmu["linearised_plant_loop"]["stable"] is True


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--kp", "4", "4", "4", "0", "100", "100"], "Kp must be > 0"),
        (["--kv", "4", "4", "4", "20", "-20", "20"], "Kv must be > 0"),
        (["--operating-point", "0", "0", "0", "0", "90", "0"], "Euler singularity"),
        (["--operating-point", "0", "0", "0", "0", "-90", "0"], "Euler singularity"),
    ],
)
def test_cli_rejects_bad_input_with_exit_code_2(tmp_path, capsys, extra, match):
    out = tmp_path / "out"
    assert main(["analyze", "case1", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert "ftc-cosim analyze: error:" in err and match in err
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--period", "0"], "argument --period: '0' must be a time > 0 s"),
        (["--period", "-0.01"], "argument --period: '-0.01' must be a time > 0 s"),
        (["--period", "nan"], "argument --period: 'nan' must be a time > 0 s"),
        (["--period", "fast"], "argument --period: 'fast' is not a number of seconds"),
        (
            ["--hydro-scale", "0"],
            "argument --hydro-scale: hydro_scale (model-error factor k) must be a finite "
            "number > 0, got '0'",
        ),
        (["--hydro-scale", "inf"], "hydro_scale (model-error factor k) must be a finite"),
        (["--hydro-scale", "k"], "argument --hydro-scale: 'k' is not a number"),
    ],
)
def test_cli_rejects_a_bad_period_or_factor_when_parsing(tmp_path, capsys, extra, match):
    # The shared command-line types (co_sim.cli.types) refuse them before anything runs.
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["analyze", "case1", "--out", str(out), *extra])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "ftc-cosim analyze: error:" in err and match in err
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"period": 0.0}, "control period must be a finite number > 0 s"),
        ({"period": math.nan}, "control period must be"),
        ({"hydro_scale": -1.0}, "hydro_scale (model-error factor k) must be"),
        ({"kp": [4.0] * 5 + [math.inf]}, "Kp must be finite"),
        ({"pose_deg": [0.0, 0.0, math.nan, 0.0, 0.0, 0.0]}, "operating point must be finite"),
    ],
)
def test_analysis_scenario_rejects_bad_overrides(overrides, match):
    with pytest.raises(UsageError, match=re.escape(match)):
        analysis_scenario(builtin_scenario("case1"), **overrides)


@pytest.mark.parametrize(
    ("name", "plant", "vehicle_thrust_n", "thrusters"),
    [
        ("case1", {"parameters": {"thrust_max": 0.5}}, None, "[5, 6, 7, 8]"),
        ("bluerov2_case1", None, 0.2, "[5, 6, 7, 8]"),
    ],
)
def test_a_hold_thrust_at_a_limit_is_refused_naming_the_thrusters(
    fmu_env, name, plant, vehicle_thrust_n, thrusters
):
    # The hold thrust at level is 0.519 N (ODIN) and 0.245 N (BlueROV2) on the
    # vertical thrusters 5-8; a limit below it leaves no derivative to linearise.
    scenario = builtin_scenario(name)
    if plant is not None:
        scenario = scenario.with_overrides(plant=plant)
    if vehicle_thrust_n is not None:
        vehicle = dict(scenario.vehicle)
        vehicle["thrusters"] = [
            {**t, "max_forward": vehicle_thrust_n, "deadband": 0.0} for t in vehicle["thrusters"]
        ]
        scenario = scenario.with_overrides(vehicle=vehicle)
    vehicle_name = scenario.vehicle_name
    match = f"reaches the limits of {vehicle_name}'s thrusters {thrusters}: the plant cannot"
    with pytest.raises(UsageError, match=re.escape(match)):
        analyze_scenario(scenario)


@pytest.mark.parametrize(("name", "k"), [("case1", 1.0), ("case2", 1.25)])
def test_analysis_scenario_keeps_the_scenarios_model_factor(name, k):
    scenario, eta0 = analysis_scenario(builtin_scenario(name))
    assert scenario.controller.hydro_scale == k
    assert_allclose(eta0, pl.operating_point(builtin_scenario(name)), rtol=0, atol=0)
    overridden, _ = analysis_scenario(builtin_scenario(name), hydro_scale=1.5)
    assert overridden.controller.hydro_scale == 1.5


def test_analysis_scenario_applies_gains_period_and_pose():
    scenario, eta0 = analysis_scenario(
        builtin_scenario("case1"),
        kp=[1.0, 4.0, 9.0, 16.0, 25.0, 36.0],
        kv=[2.0, 4.0, 6.0, 4.0, 5.0, 6.0],
        period=0.07,
        pose_deg=[3.0, 4.0, 1.5, 10.0, -20.0, 45.0],
    )
    assert_allclose(scenario.controller.wn, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], rtol=1e-12)
    assert_allclose(scenario.controller.zeta, [1.0, 1.0, 1.0, 0.5, 0.5, 0.5], rtol=1e-12)
    assert scenario.control_period_s == 0.07
    assert_allclose(scenario.duration_s, round(30.0 / 0.07) * 0.07, rtol=1e-12)
    assert_allclose(eta0, [3.0, 4.0, 1.5, *np.radians([10.0, -20.0, 45.0])], rtol=1e-12)
    assert scenario.trajectory.depth_m == 1.5
    assert_allclose(scenario.trajectory.attitude_deg, [10.0, -20.0, 45.0], rtol=1e-12)


def test_the_run_path_imports_neither_the_analysis_nor_python_control():
    # Every command's parser, and a run's modules: no python-control, no analysis, no scipy
    # (which alone took ~0.14 s of every command's start, for a filter built once a run).
    script = (
        "import sys\n"
        "from co_sim.cli import build_parser\n"
        "import co_sim.cli.run, co_sim.run.master\n"
        "build_parser()\n"
        "bad = sorted(m for m in sys.modules if m in ('control', 'scipy') or m.startswith(("
        "'control.', 'ftc_component.analysis', 'co_sim.analysis.', 'scipy.')))\n"
        "print(bad)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    out = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "[]"


def test_cli_rejects_an_unknown_scenario(tmp_path, capsys):
    assert main(["analyze", "no-such-case", "--out", str(tmp_path / "o")]) == 2
    assert "neither a built-in" in capsys.readouterr().err
