"""Linearisation through measured thruster curves (issue 23, SPEC sec. 10): the Python plant and
the plant FMU in thrust and in command inputs, the curve's local slope at the hover command,
and the thrusters hovering too near their deadband for the linear bounds."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.fmu.build import ensure_fmu
from co_sim.fmu.linearize import linearize_fmu
from co_sim.scenario.vehicle_file import load_vehicle, vehicle_from_dict
from ftc_component.analysis.linearization import (
    DEADBAND_DISTANCE_N,
    DEFAULT_OPERATING_POINT,
    curve_input_gain,
    deadband_note,
    deadband_thrusters,
    linearize_python_plant,
)
from ftc_component.analysis.plant import hover_commands
from ftc_component.errors import ConfigurationError

T200 = "bluerov2_heavy_t200"
ETA0 = np.array(DEFAULT_OPERATING_POINT)
NU0 = np.zeros(6)
THRUST0 = np.array([2.0, -3.0, 5.5, -7.25, 0.6, 1.7, 10.0, -12.0])
"""A hover thrust (N) off every row of ``t200_16v`` and inside both limits."""


@pytest.fixture(scope="module")
def t200():
    return load_vehicle(T200)


@pytest.fixture(scope="module")
def ideal_twin(t200):
    """The T200 vehicle's body and layout with ideal thrusters inside the T200's range."""
    table = copy.deepcopy(load_vehicle("bluerov2_heavy").as_dict())
    for thruster in table["thrusters"]:
        thruster["max_forward"], thruster["max_reverse"] = 51.48, 39.91
    return vehicle_from_dict(table)


@pytest.fixture(scope="module")
def lagged_t200():
    table = copy.deepcopy(load_vehicle(T200).as_dict())
    table["name"] = "t200_lagged"
    for k in (0, 4):
        table["thrusters"][k]["tau"] = 0.05
    return vehicle_from_dict(table)


def _t200_slopes(commands) -> np.ndarray:
    curve = load_vehicle(T200).thrusters[0].curve
    c, t = curve.commands, curve.thrusts
    k = np.searchsorted(c, commands, side="right") - 1
    return (t[k + 1] - t[k]) / (c[k + 1] - c[k])


def test_in_thrust_inputs_the_curve_vehicle_is_its_ideal_twin(t200, ideal_twin):
    curve = linearize_python_plant(ETA0, NU0, THRUST0, t200)
    ideal = linearize_python_plant(ETA0, NU0, THRUST0, ideal_twin)
    assert_allclose(curve.A, ideal.A, rtol=0.0, atol=1e-9)
    assert_allclose(curve.B, ideal.B, rtol=1e-6, atol=1e-9)


def test_a_thrust_scale_scales_the_input_matrix(t200, ideal_twin):
    sag = linearize_python_plant(ETA0, NU0, THRUST0, t200, thrust_scale=0.85)
    ideal = linearize_python_plant(ETA0, NU0, THRUST0, ideal_twin)
    assert_allclose(sag.B, 0.85 * ideal.B, rtol=1e-6, atol=1e-9)


def test_in_command_inputs_each_column_carries_the_local_slope(t200, ideal_twin):
    commands = hover_commands(t200, THRUST0)
    slopes = curve_input_gain(t200, THRUST0)
    assert_allclose(slopes, _t200_slopes(commands), rtol=1e-12)
    assert_allclose(curve_input_gain(t200, THRUST0, 0.85), 0.85 * slopes, rtol=1e-15)
    by_command = linearize_python_plant(ETA0, NU0, THRUST0, t200, inputs="command")
    ideal = linearize_python_plant(ETA0, NU0, THRUST0, ideal_twin)
    assert_allclose(by_command.B, ideal.B * slopes, rtol=1e-6, atol=1e-9)


def test_inside_the_deadband_a_command_has_no_effect(t200):
    thrust0 = np.zeros(8)
    assert np.all(hover_commands(t200, thrust0) == 1500.0)
    assert np.all(curve_input_gain(t200, thrust0) == 0.0)
    by_command = linearize_python_plant(ETA0, NU0, thrust0, t200, inputs="command")
    assert np.all(by_command.B == 0.0)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("inputs", ["thrust", "command"])
@pytest.mark.parametrize("name", [T200, "lagged"])
def test_the_fmu_linearises_as_the_python_plant(
    fmu_cache, t200, lagged_t200, version, inputs, name
):
    vehicle = t200 if name == T200 else lagged_t200
    fmu = ensure_fmu(version, vehicle=vehicle, cache=fmu_cache)
    options = {"thrust_scale": 0.9, "inputs": inputs}
    from_fmu = linearize_fmu(fmu, ETA0, NU0, THRUST0, vehicle, **options)
    python = linearize_python_plant(ETA0, NU0, THRUST0, vehicle, **options)
    assert from_fmu.A.shape == python.A.shape == (12 + len(vehicle_lags(vehicle)),) * 2
    assert_allclose(from_fmu.A, python.A, rtol=1e-7, atol=1e-9)
    assert_allclose(from_fmu.B, python.B, rtol=1e-7, atol=1e-9)
    if name == "lagged":  # the lag states' rows: d(lag rate)/d(input) = gain / tau
        gain = 0.9 * (1.0 if inputs == "thrust" else _t200_slopes(hover_commands(vehicle, THRUST0)))
        gain = np.broadcast_to(gain, (8,))
        assert_allclose(python.B[12, 0], gain[0] / 0.05, rtol=1e-6)
        assert_allclose(python.B[13, 4], gain[4] / 0.05, rtol=1e-6)


def vehicle_lags(vehicle) -> list[int]:
    return [k for k, tau in enumerate(vehicle.tau) if tau > 0.0]


# --- near the deadband -------------------------------------------------------------------
@pytest.mark.parametrize(
    ("thrust0", "distance", "near"),
    [
        ([0.0, 0.5, -0.99, 1.0, 2.0, -3.0, 0.25, 10.0], DEADBAND_DISTANCE_N, (0, 1, 2, 6)),
        ([0.0, 0.5, -0.99, 1.0, 2.0, -3.0, 0.25, 10.0], 0.3, (0, 6)),
        ([0.0, 0.5, -0.99, 1.0, 2.0, -3.0, 0.25, 10.0], 5.0, (0, 1, 2, 3, 4, 5, 6)),
        (THRUST0, DEADBAND_DISTANCE_N, (4,)),
    ],
)
def test_thrusters_hovering_near_the_deadband_are_named(t200, thrust0, distance, near):
    assert deadband_thrusters(t200, thrust0, distance) == near
    note = deadband_note(t200, thrust0, distance)
    assert note is not None
    assert f"thruster(s) {near[0] + 1} (" in note
    assert "the linear bounds do not apply" in note


def test_no_thruster_near_the_deadband_gives_no_note(t200):
    far = np.full(8, 5.0)
    assert deadband_thrusters(t200, far) == ()
    assert deadband_note(t200, far) is None
    assert deadband_thrusters(load_vehicle("bluerov2_heavy"), np.zeros(8)) == ()


@pytest.mark.parametrize(
    ("thrust0", "distance", "match"),
    [
        (np.zeros(7), 1.0, "must be 8 finite forces"),
        (np.full(8, np.nan), 1.0, "must be 8 finite forces"),
        (np.zeros(8), 0.0, "deadband distance"),
        (np.zeros(8), -1.0, "deadband distance"),
    ],
)
def test_bad_arguments_are_refused(t200, thrust0, distance, match):
    with pytest.raises(ConfigurationError, match=match):
        deadband_thrusters(t200, thrust0, distance)


def test_the_hover_commands_need_curves():
    with pytest.raises(ConfigurationError, match=r"carry no curve: they take no command"):
        hover_commands(load_vehicle("bluerov2_heavy"), np.zeros(8))
