"""Tests of ``ftc-cosim analyze`` on another vehicle: the BlueROV2 Heavy's Case 2 (thrusters
1 and 5 lost), its plant, its co-simulated bounds, its CLI and its proposed gains.

(Apart from ``test_analyze.py``'s ODIN and machinery tests so that the two long files run on
two test workers.)"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.analysis import confirmations as cf
from co_sim.analysis import plant_loop as pl
from co_sim.analysis.analyze import (
    analysis_scenario,
    analyze_scenario,
)
from co_sim.analysis.report import render_report
from co_sim.cli import main
from co_sim.cli.analyze import resolve_analysis_scenario
from co_sim.errors import UsageError
from co_sim.fmu.build import scenario_fmu
from co_sim.run.master import simulate
from co_sim.scenario.spec import builtin_scenario
from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component import analysis as la
from ftc_component.axes import AXIS_NAMES

ROTATION = slice(3, 6)
DEFAULT_KP = np.array([4.0, 4.0, 4.0, 100.0, 100.0, 100.0])
DEFAULT_KV = np.array([4.0, 4.0, 4.0, 20.0, 20.0, 20.0])
# ====================== another vehicle: the BlueROV2 Heavy's Case 2 (thrusters 1 and 5 lost)
VEHICLE = "bluerov2_heavy"
SPEED = math.pi * 2.0 / 30.0  # the Case 1 circle: 2 m in 30 s (m/s)


def bluerov_case2(**controller):
    """Case 2 on the BlueROV2: thrusters 1 and 5 lost at 12 s, model +25 %, the circle."""
    base = builtin_scenario("case2")
    faults = [
        {"thruster": 1, "time_s": 12.0, "mode": "lost_propeller"},
        {"thruster": 5, "time_s": 12.0, "mode": "lost_propeller"},
    ]
    spec = {**base.controller.model_dump(mode="json"), **controller}
    return base.with_overrides(
        name="bluerov2_case2", vehicle=VEHICLE, faults=faults, controller=spec
    )


def _with_vehicle(scenario, **thruster_changes):
    """``scenario`` with the BlueROV2's vertical thrusters (5-8) changed."""
    table = load_vehicle(VEHICLE).as_dict()
    for t in table["thrusters"][4:]:
        t.update(thruster_changes)
    return scenario.with_overrides(vehicle=table)


@pytest.fixture(scope="module")
def analysis():
    """The BlueROV2 Case 2 analysed on the Python plant (no confirmation runs)."""
    scenario, eta0 = analysis_scenario(bluerov_case2())
    return analyze_scenario(scenario, eta0, plant="python", confirm_bounds=False)


def test_the_analysis_runs_on_the_vehicles_plant(analysis):
    plant = analysis["plant_linearization"]
    assert plant["vehicle"] == VEHICLE
    assert plant["inputs"] == [f"thrust_cmd[{i}]" for i in range(1, 9)]
    assert len(plant["states"]) == 12 and np.asarray(plant["B"]).shape == (12, 8)
    assert np.asarray(plant["controller_gain"]).shape == (8, 12)
    # The hold thrust: four vertical thrusters carry W - B = 0.98 N.
    vehicle = load_vehicle(VEHICLE)
    assert_allclose(np.sum(plant["thrust0_N"][4:]), vehicle.weight - vehicle.buoyancy, rtol=1e-9)
    assert_allclose(plant["thrust0_N"][:4], 0.0, rtol=0, atol=1e-12)


def test_its_closed_forms_are_the_vehicles(analysis):
    kp, kv = np.array(analysis["gains"]["Kp"]), np.array(analysis["gains"]["Kv"])
    eta0 = analysis["model_error"]["operating_point"]
    expected = la.critical_model_factor_closed_form(kp, kv, load_vehicle(VEHICLE), eta0)
    got = [analysis["critical_model_factor_closed_form"][a] for a in AXIS_NAMES]
    # D_lin < M_A Kv on every axis (or no D_lin at all): no finite bound at rest.
    assert np.isinf(expected).all() and got == [None] * 6
    assert all(analysis["critical_model_factor"][a] is None for a in AXIS_NAMES)


def test_the_bounds_hold_at_the_scenarios_period(analysis):
    bounds = {(b["kind"], b["group"], b["model"]): b["value"] for b in analysis["bounds"]}
    h = analysis["period_s"]
    assert h == 0.01
    for group in ("translation", "rotation"):
        for model in ("double_integrator", "linearised_plant"):
            assert bounds["max_period_no_delay", group, model] > 5.0 * h
    assert analysis["linearised_plant_loop"]["stable"] is True
    assert analysis["model_error"]["stable"] is True


def test_moving_the_quadratic_damping_bounds_the_model_error(analysis):
    motion = analysis["model_error_in_motion"]
    assert_allclose(motion["speed_m_s"], SPEED, rtol=1e-12)
    vehicle = load_vehicle(VEHICLE)
    # Sway (task x at yaw 90 deg) at full speed: (m Kv + d) / (d - m_a Kv), d = 2 D_quad v.
    kv = analysis["gains"]["Kv"][0]
    d = vehicle.D_lin[1] + 2.0 * vehicle.D_quad[1] * SPEED
    sway = (vehicle.m * kv + d) / (d - vehicle.M_A[1, 1] * kv)
    assert_allclose(motion["critical_model_factor_closed_form"]["x"], sway, rtol=1e-9)
    assert_allclose(motion["critical_model_factor_coupled"], sway, rtol=1e-4)
    assert motion["worst_phase_within_limits"] is True and motion["stable"] is True


def test_the_tracking_prediction_is_the_damping_error_over_m_kp(analysis):
    tracking = analysis["tracking_prediction"]
    vehicle = load_vehicle(VEHICLE)
    k, kp = tracking["hydro_scale"], analysis["gains"]["Kp"][0]
    # Largest in pure sway: 25 % of D_quad v^2 (about 2.4 N) over (m + k m_a) Kp; the
    # over-estimated added mass's centripetal force adds < 0.1 % across it.
    force = (k - 1.0) * vehicle.D_quad[1] * SPEED**2
    expected = force / ((vehicle.m + k * vehicle.M_A[1, 1]) * kp)
    assert_allclose(tracking["position_error_max_m"], expected, rtol=1e-3)
    assert 0.8 * expected < tracking["position_error_rms_m"] < expected


def test_the_report_describes_the_vehicles_plant(analysis):
    assert analysis["confirmations"] == [] and "confirmation_skipped" not in analysis
    report = render_report(analysis)
    assert "Not run (`--no-confirm`)." in report
    assert "the Python model of bluerov2_heavy" in report
    assert "surge 1.45, sway inf" in report  # M_jj / D_lin_j


@pytest.mark.slow
def test_the_python_plant_cosimulates_a_vehicle():
    """Issue 22: the Python reference plant runs any vehicle, so the confirmations run on it
    and confirm every bound, as on the FMU."""
    scenario, eta0 = analysis_scenario(bluerov_case2())
    analysis = analyze_scenario(scenario, eta0, plant="python")
    assert analysis["confirmation_method"]["plant"] == "python"
    assert len(analysis["confirmations"]) >= 4
    assert all(c["confirmed"] for c in analysis["confirmations"]), [
        (c["bound"], c["group"], c["model"])
        for c in analysis["confirmations"]
        if not c["confirmed"]
    ]


# ------------------------------------------------------------- the BlueROV2: co-simulation


@pytest.fixture(scope="module")
def bluerov_loop(fmu_cache):
    """``bluerov2_case2``'s loop, linearised on its plant FMU (FMI 2)."""
    scenario, eta0 = analysis_scenario(builtin_scenario("bluerov2_case2"))
    fmu = scenario_fmu(scenario, 2, cache=fmu_cache)
    thrust0, _ = pl.controller_gain(scenario, eta0)
    plant = pl.linearize_scenario_plant(scenario, eta0, thrust0, fmu_path=fmu)
    return pl.ScenarioLoop(scenario, plant, eta0)


def _simulate_on_its_fmu(fmu_cache):
    def simulate_run(scenario, **options):
        # the confirmation runs' vehicle (limits raised to 1e4 N) has its own FMU
        return simulate(scenario, fmu_path=scenario_fmu(scenario, 2, cache=fmu_cache), **options)

    return simulate_run


@pytest.mark.parametrize("group", ["translation", "rotation"])
@pytest.mark.parametrize("model", ["double_integrator", "linearised_plant"])
def test_cosimulation_confirms_the_bluerovs_period_bounds(fmu_cache, bluerov_loop, group, model):
    loop, kind = bluerov_loop, cf.BOUND_KINDS[0]
    kp, kv = pl.scenario_gains(loop.scenario)
    ideal = float(np.min(la.max_stable_period(kp, kv)[list(pl.AXIS_GROUPS[group])]))

    def bound_of(variant):
        if model == "double_integrator":
            return ideal
        return loop.max_period(pl.with_controller(variant, hydro_scale=1.0), group)

    found = cf.isolate(loop, kind, group, bound_of)
    assert found.variant is not None, found.reason
    bound = cf.Bound(kind, group, model, found.value, found.variant)
    c = cf.confirm(bound, loop, _simulate_on_its_fmu(fmu_cache))
    assert c["confirmed"] is True
    for run in (c["inside_run"], c["outside_run"]):
        assert run["agrees_with_linearised_plant"] is True
        assert run["status"] == "completed"
    assert c["inside_run"]["final_ratio"] <= cf.DECAY_LIMIT
    assert c["outside_run"]["peak_ratio"] >= cf.GROWTH_LIMIT
    # wn 4 and 10 rad/s, zeta 1: 2 / Kv is 0.25 s and 0.1 s; the plant's damping moves
    # the sampled loop's bound by under 1 %.
    assert_allclose(found.value, {"translation": 0.25, "rotation": 0.1}[group], rtol=1e-2)


@pytest.mark.slow
def test_cli_confirms_the_bluerovs_bounds(fmu_cache, tmp_path):
    out = tmp_path / "bluerov2_case2"
    assert main(["analyze", "bluerov2_case2", "--out", str(out)]) == 0
    analysis = json.loads((out / "analysis.json").read_text())
    periods = [c for c in analysis["confirmations"] if c["bound"] == cf.BOUND_KINDS[0]]
    assert len(periods) == 4 and all(c["confirmed"] for c in periods)
    for c in analysis["confirmations"]:
        for run in (c["inside_run"], c["outside_run"]):
            assert run["agrees_with_linearised_plant"] is True


def test_a_stiffer_translation_cuts_the_tracking_error_as_one_over_kp():
    from co_sim.analysis.motion import tracking_prediction

    soft = tracking_prediction(bluerov_case2())
    stiff = tracking_prediction(bluerov_case2(wn=[4.0, 4.0, 4.0, 10.0, 10.0, 10.0]))
    for key in ("position_error_rms_m", "position_error_max_m"):
        assert_allclose(stiff[key], soft[key] / 4.0, rtol=1e-12)


def test_confirmation_runs_raise_the_vehicles_limits():
    run = cf.confirmation_scenario(
        _with_vehicle(bluerov_case2(), deadband=0.1), "translation", 0.2, 1.5, 30
    )
    vehicle = run.vehicle_description()
    assert_allclose(vehicle.max_forward, cf.CONFIRMATION_THRUST_MAX_N, rtol=0)
    assert_allclose(vehicle.max_reverse, cf.CONFIRMATION_THRUST_MAX_N, rtol=0)
    assert_allclose(vehicle.deadband, [0.0] * 4 + [0.1] * 4, rtol=0)
    assert run.plant.parameters == {} and run.faults == []
    assert run.controller.hydro_scale == 1.5 and run.trajectory.kind == "hold"


def test_a_hold_thrust_at_a_deadband_edge_is_refused():
    scenario = bluerov_case2()
    thrust0, _ = pl.controller_gain(scenario, pl.operating_point(scenario))
    scenario = _with_vehicle(scenario, deadband=float(thrust0[4]))
    with pytest.raises(UsageError, match="thrusters \\[5\\] is at their deadband's edge"):
        analyze_scenario(scenario, plant="python", confirm_bounds=False)


# ------------------------------------------------------------- the BlueROV2: the CLI


def _args(**changes) -> argparse.Namespace:
    base = {"scenario": "case1", "period": None, "hydro_scale": None, "vehicle": None}
    return argparse.Namespace(**{**base, **changes})


@pytest.mark.parametrize(("vehicle", "name", "n"), [(None, "odin", 8), (VEHICLE, VEHICLE, 8)])
def test_vehicle_option_sets_the_scenarios_vehicle(vehicle, name, n):
    scenario, _ = resolve_analysis_scenario(_args(vehicle=vehicle))
    assert scenario.vehicle_name == name and scenario.n_thrusters == n


_BAD_MASS = """\
name = "bad"
[rigid_body]
m = -1.0
r_G = [0.0, 0.0, 0.0]
I_O = [1.0, 1.0, 1.0]
V = 0.01
r_B = [0.0, 0.0, 0.0]
rho = 1000.0
g = 9.81
[hydrodynamics]
M_A = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1]
D_lin = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1]
D_quad = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1]
[[thrusters]]
position = [0.1, 0.0, 0.0]
direction = [1.0, 0.0, 0.0]
max_forward = 10.0
max_reverse = 10.0
I_idle = 0.1
k_I = 0.1
I_stall = 1.0
"""


@pytest.mark.parametrize(
    ("vehicle", "match"),
    [
        ("no-such-vehicle", "vehicle: vehicle 'no-such-vehicle' is neither a built-in"),
        ("FILE", "rigid_body.m"),
    ],
)
def test_cli_rejects_a_bad_vehicle_with_exit_code_2(tmp_path: Path, capsys, vehicle, match):
    if vehicle == "FILE":
        vehicle = str(tmp_path / "bad.toml")
        Path(vehicle).write_text(_BAD_MASS, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["analyze", "case1", "--vehicle", vehicle, "--out", str(out), "--no-confirm"]) == 2
    err = capsys.readouterr().err
    assert "ftc-cosim analyze: error:" in err and match in err
    assert "Traceback" not in err
    assert not out.exists()


# --------------------------------------------------------------------------- the BlueROV2's gains

PROPOSED_WN = [4.0, 4.0, 4.0, 10.0, 10.0, 10.0]
"""The natural frequencies (rad/s) proposed for the BlueROV2 scenarios, zeta = 1: ODIN's
rotation, twice ODIN's translation (see the test below for why)."""


def test_the_proposed_bluerov_gains_meet_the_issues_criteria():
    from co_sim.analysis.motion import motion_model_error, tracking_prediction

    scenario = bluerov_case2(wn=PROPOSED_WN)
    kp, kv = pl.scenario_gains(scenario)
    h = scenario.control_period_s
    # The sampled-data bound holds with margin at h = 0.01 s: 10x (25x in translation)
    # without delay, 4x with one step of delay (a Jacobi master).
    assert np.min(la.max_stable_period(kp, kv, 0)) >= 10.0 * h * (1.0 - 1e-6)
    assert np.min(la.max_stable_period(kp, kv, 1)) > 4.0 * h
    # The model error leaves a quasi-static tracking error of half Case 2's 12 mm RMS bound
    # (ODIN's wn = 2 would leave 23 mm: 25 % of ~2.4 N of damping over M Kp).
    tracking = tracking_prediction(scenario)
    assert tracking["position_error_rms_m"] < 0.5 * 0.012
    assert tracking["position_error_max_m"] < 0.5 * 0.020
    # Moving at 0.21 m/s, the loop stays stable up to k = 5.9 (k = 1.25 is 1/19 of the way).
    motion = motion_model_error(scenario)
    assert motion["stable"] is True
    assert motion["critical_model_factor_coupled"] > 1.0 + 4.0 * (1.25 - 1.0)
