"""The plant FMU of a vehicle with measured thruster curves (issue 23, SPEC sec. 10).

Its inputs are ESC commands ``command[1..n]``; each thruster delivers ``thrust_scale *
curve(command)`` through its lag and slew limit and draws the curve's current. Checked here
in FMI 2 and 3, Co-Simulation (:class:`~co_sim.fmu.plant.FmuPlant` and fmpy) and Model
Exchange (fmpy's CVODE), against the tables, against closed forms, and against the Python
reference plant.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from numpy.testing import assert_allclose, assert_array_equal

from co_sim.errors import FmuBuildError, PlantError, UsageError
from co_sim.fmu import variables as fv
from co_sim.fmu.build import ensure_fmu
from co_sim.fmu.plant import FmuPlant, PythonPlant
from co_sim.fmu.render import render_config_header, render_model_description
from co_sim.scenario.vehicle_file import load_vehicle, vehicle_from_dict
from ftc_component.errors import ConfigurationError

T200 = "bluerov2_heavy_t200"
VERSIONS = (2, 3)

ROWS = [
    [1100.0, -40.0, 20.0],
    [1300.0, -10.0, 5.0],
    [1450.0, 0.0, 0.0],
    [1550.0, 0.0, 0.5],
    [1700.0, 12.0, 4.0],
    [1900.0, 30.0, 15.0],
]
"""An inline table unlike the T200's: reverse the stronger side, a current inside the deadband."""

LAG_S = 0.05
SLEW_N_PER_S = 100.0
"""Thruster 3 of the test vehicle: lag and slew limit (the slew binds: 51.48 N / 0.05 s)."""


def _test_table() -> dict:
    """The T200 vehicle with thruster 2 on :data:`ROWS`, thruster 3 lagged and slewed,
    thruster 4 lagged only, thruster 6 losing 30 % of its current with its propeller."""
    table = copy.deepcopy(load_vehicle(T200).as_dict())
    table["name"] = "t200_test"
    thrusters = table["thrusters"]
    second = thrusters[1]
    del second["max_forward"], second["max_reverse"]
    second["curve"] = {"rows": ROWS}
    thrusters[2]["tau"] = LAG_S
    thrusters[2]["slew"] = SLEW_N_PER_S
    thrusters[3]["tau"] = 0.1
    thrusters[5]["lost_current_fraction"] = 0.3
    return table


@pytest.fixture(scope="module")
def t200():
    return load_vehicle(T200)


@pytest.fixture(scope="module")
def test_vehicle():
    return vehicle_from_dict(_test_table())


@pytest.fixture(scope="module", params=VERSIONS, ids=lambda v: f"fmi{v}")
def t200_fmu(request, fmu_cache: Path, t200) -> Path:
    return ensure_fmu(request.param, vehicle=t200, cache=fmu_cache)


@pytest.fixture(scope="module", params=VERSIONS, ids=lambda v: f"fmi{v}")
def test_fmu(request, fmu_cache: Path, test_vehicle) -> Path:
    return ensure_fmu(request.param, vehicle=test_vehicle, cache=fmu_cache)


def _plant(fmu: Path, vehicle, **options) -> FmuPlant:
    return FmuPlant(fmu, vehicle, np.zeros(6), np.zeros(6), **options)


def _outputs(plant, command) -> tuple[np.ndarray, np.ndarray]:
    """``(thrust, current)`` (N, A) the plant gives for the held ``command`` (one per thruster)."""
    plant.set_thrust_cmd(np.asarray(command, dtype=float))
    sample = plant.sample()
    n = plant.n_thrusters
    return sample[12 : 12 + n].copy(), sample[12 + n : 12 + 2 * n].copy()


# --- the interface -----------------------------------------------------------------------
@pytest.mark.parametrize("version", VERSIONS)
def test_a_curve_vehicles_fmu_takes_commands_and_a_thrust_scale(version, t200):
    text = render_model_description(t200, version)
    names = {v.name for v in fv.variable_table(t200)}
    assert {f"command[{k}]" for k in range(1, 9)} <= names
    assert not any(name.startswith("thrust_cmd[") for name in names)
    assert fv.THRUST_SCALE in names
    assert "is clipped to its ends" in text
    assert "a command outside the table 1100..1900 is clipped to its ends" in text
    assert fv.thruster_input_names(t200) == fv.indexed_names("command", 8)
    assert fv.thruster_input_names(load_vehicle("odin")) == fv.THRUST_CMD_NAMES
    header = render_config_header(t200)
    assert "#define ODIN_HAS_CURVES 1" in header
    assert "ODIN_HAS_CURVES" not in render_config_header(load_vehicle("odin"))


def test_the_curve_fmu_passes_fmpy_validation(t200_fmu):
    assert validate_fmu(str(t200_fmu)) == []


def test_the_commands_keep_the_value_references_of_thrust_cmd(t200):
    table = {v.name: v for v in fv.variable_table(t200)}
    ideal = {v.name: v for v in fv.variable_table(load_vehicle("bluerov2_heavy"))}
    for k in range(1, 9):
        assert table[f"command[{k}]"].vr == ideal[f"thrust_cmd[{k}]"].vr
        assert table[f"command[{k}]"].start == 1500.0  # the neutral command: no thrust
    moved = {n: v.vr for n, v in table.items() if n in ideal and ideal[n].vr != v.vr}
    assert moved == {}
    assert table[fv.THRUST_SCALE].vr == fv.layout(8).vr_count


def test_a_vehicle_with_curves_on_some_thrusters_gets_no_fmu():
    table = copy.deepcopy(load_vehicle("bluerov2_heavy").as_dict())
    table["thrusters"][2] = {
        key: value
        for key, value in load_vehicle(T200).as_dict()["thrusters"][2].items()
        if key not in ("max_forward", "max_reverse")
    }
    mixed = vehicle_from_dict(table)
    with pytest.raises(FmuBuildError, match=r"thruster\(s\) 1, 2, 4, 5, 6, 7, 8 carry no curve"):
        fv.variable_table(mixed)


def test_the_fmu_of_another_vehicle_is_refused(fmu_cache, t200, test_vehicle, plant_fmu2):
    with pytest.raises(UsageError, match="takes forces .ideal thrusters. but"):
        _plant(plant_fmu2, t200)
    with pytest.raises(UsageError, match="was built for another vehicle"):
        _plant(ensure_fmu(2, vehicle=test_vehicle, cache=fmu_cache), t200)
    with pytest.raises(UsageError, match="takes ESC commands"):
        _plant(ensure_fmu(2, vehicle=t200, cache=fmu_cache), load_vehicle("bluerov2_heavy"))
    with pytest.raises(UsageError, match="thrust_scale 0.9 applies to a vehicle with"):
        _plant(plant_fmu2, load_vehicle("odin"), thrust_scale=0.9)


# --- thrust and current: the table -------------------------------------------------------
def test_at_every_row_thrust_and_current_are_the_tables(t200_fmu, t200):
    plant = _plant(t200_fmu, t200)
    curve = t200.thrusters[0].curve
    for command, thrust, current in curve.rows:
        got_thrust, got_current = _outputs(plant, [command] * 8)
        assert_allclose(got_thrust, thrust, rtol=1e-12, atol=0.0)
        assert_allclose(got_current, current, rtol=1e-12, atol=0.0)
    plant.close()


def test_each_thruster_follows_its_own_table(test_fmu, test_vehicle):
    plant = _plant(test_fmu, test_vehicle)
    for command, thrust, current in ROWS:
        got_thrust, got_current = _outputs(plant, [command] * 8)
        assert got_thrust[1] == thrust  # thruster 2's inline table, exactly
        assert got_current[1] == current
    plant.close()


@pytest.mark.parametrize("fraction", [0.5, 0.25, 0.9])
def test_between_rows_the_curve_is_the_linear_interpolation(t200_fmu, t200, fraction):
    plant = _plant(t200_fmu, t200)
    curve = t200.thrusters[0].curve
    c, t, i = curve.commands, curve.thrusts, curve.currents
    for k in range(len(c) - 1):
        command = c[k] + fraction * (c[k + 1] - c[k])
        got_thrust, got_current = _outputs(plant, [command] * 8)
        assert_allclose(got_thrust, t[k] + fraction * (t[k + 1] - t[k]), rtol=1e-12, atol=1e-14)
        assert_allclose(got_current, i[k] + fraction * (i[k + 1] - i[k]), rtol=1e-12, atol=1e-14)
    plant.close()


def test_random_commands_give_the_python_curves_numbers_bit_for_bit(t200_fmu, t200):
    plant = _plant(t200_fmu, t200)
    curve = t200.thrusters[0].curve
    rng = np.random.default_rng(23)
    for command in rng.uniform(1050.0, 1950.0, size=(50, 8)):
        got_thrust, got_current = _outputs(plant, command)
        assert_array_equal(got_thrust, [curve.thrust(float(u)) for u in command])
        assert_array_equal(got_current, [curve.current(float(u)) for u in command])
    plant.close()


@pytest.mark.parametrize("command", [1472.0, 1480.0, 1500.0, 1527.999999, 1528.0])
def test_inside_the_deadband_the_thrust_is_exactly_zero(t200_fmu, t200, command):
    plant = _plant(t200_fmu, t200)
    thrust, current = _outputs(plant, [command] * 8)
    assert np.all(thrust == 0.0)
    assert np.all(current == 0.0)
    plant.close()


@pytest.mark.parametrize(
    ("command", "thrust", "current"),
    [
        (1099.0, -39.91, 24.30),
        (900.0, -39.91, 24.30),
        (1901.0, 51.48, 23.83),
        (2400.0, 51.48, 23.83),
    ],
)
def test_a_command_outside_the_table_is_clipped_to_its_end(
    t200_fmu, t200, command, thrust, current
):
    plant = _plant(t200_fmu, t200)
    got_thrust, got_current = _outputs(plant, [command] * 8)
    assert np.all(got_thrust == thrust)
    assert np.all(got_current == current)
    plant.close()


# --- faults, efficiency, thrust scale ----------------------------------------------------
def test_faults_and_efficiency(test_fmu, test_vehicle):
    plant = _plant(test_fmu, test_vehicle)
    t200 = test_vehicle.thrusters[0].curve
    fault = np.array([1, 2, 0, 0, 2, 1, 0, 0])
    efficiency = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 1.0])
    plant.set_faults(fault, efficiency)
    command = np.array([1700.0, 1300.0, 1500.0, 1500.0, 1500.0, 1860.0, 1820.0, 1820.0])
    thrust, current = _outputs(plant, command)
    # lost (1, 6) and jammed (2, 5) thrusters deliver nothing
    assert thrust[0] == thrust[1] == thrust[4] == thrust[5] == 0.0
    assert thrust[6] == 0.5 * 37.46  # efficiency multiplies the thrust ...
    assert current[6] == current[7] == 13.99  # ... not the current
    assert current[0] == 0.1 * 4.58  # lost: the default fraction of the table's current
    assert current[5] == 0.3 * 19.13  # lost: the thruster's own fraction
    assert current[1] == 25.0  # jammed under a command outside the deadband: I_stall
    assert current[4] == t200.current(1500.0) == 0.0  # jammed inside it: the table's 0 A
    plant.close()


@pytest.mark.parametrize("scale", [0.85, 1.2])
def test_thrust_scale_multiplies_the_thrust_not_the_current(t200_fmu, t200, scale):
    plant = _plant(t200_fmu, t200, thrust_scale=scale)
    python = PythonPlant(t200, np.zeros(6), np.zeros(6), thrust_scale=scale)
    for command, thrust, current in t200.thrusters[0].curve.rows:
        for p in (plant, python):
            got_thrust, got_current = _outputs(p, [command] * 8)
            assert_array_equal(got_thrust, scale * thrust)
            assert_array_equal(got_current, current)
    plant.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_the_fmu_refuses_a_thrust_scale_not_above_zero(version, fmu_cache, t200):
    fmu = ensure_fmu(version, vehicle=t200, cache=fmu_cache)
    with pytest.raises(Exception, match="thrust_scale must be > 0"):
        _plant(fmu, t200, thrust_scale=0.0)


def test_the_python_plant_refuses_a_thrust_scale_for_ideal_thrusters():
    with pytest.raises(ConfigurationError, match="scales the thrust of measured curves"):
        PythonPlant(load_vehicle("bluerov2_heavy"), np.zeros(6), np.zeros(6), thrust_scale=0.85)
    with pytest.raises(ConfigurationError, match="finite number > 0"):
        PythonPlant(load_vehicle(T200), np.zeros(6), np.zeros(6), thrust_scale=math.inf)


# --- lag and slew ------------------------------------------------------------------------
def _slewed_step(times: np.ndarray, target: float) -> np.ndarray:
    """Thruster 3's thrust after a step of its target at 0: at the slew rate until the lag's
    own rate falls below it, then the lag's exponential."""
    knee = (target - SLEW_N_PER_S * LAG_S) / SLEW_N_PER_S
    ramp = SLEW_N_PER_S * times
    tail = target - SLEW_N_PER_S * LAG_S * np.exp(-(times - knee) / LAG_S)
    return np.where(times < knee, ramp, tail)


@pytest.mark.parametrize(
    ("kind", "atol"),
    # CS: RK4 steps of 1 ms across the knee, where the rate's slope jumps by slew / tau
    [("CoSimulation", 1e-4), ("ModelExchange", 2e-5)],
)
def test_the_slew_limit_bounds_the_lag(test_fmu, kind, atol):
    start = {"command[3]": 1900.0}
    result = simulate_fmu(
        str(test_fmu),
        fmi_type=kind,
        start_values=start,
        stop_time=0.8,
        output_interval=0.01,
        relative_tolerance=1e-10,
        output=["thrust[3]", "thrust[4]", "current[3]"],
    )
    times, thrust = result["time"], result["thrust[3]"]
    assert_allclose(thrust, _slewed_step(times, 51.48), rtol=0.0, atol=atol)
    rate = np.diff(thrust) / np.diff(times)
    assert np.max(rate) <= SLEW_N_PER_S * (1.0 + 1e-9)
    assert np.max(rate) >= SLEW_N_PER_S * (1.0 - 1e-6)  # the limit binds
    assert np.all(result["thrust[4]"] == 0.0)  # the neutral command: no thrust
    assert np.all(result["current[3]"] == 23.83)  # the current follows the command


@pytest.mark.parametrize("version", VERSIONS)
def test_a_slew_limit_without_a_lag_is_refused(version, fmu_cache):
    table = _test_table()
    table["thrusters"][2]["tau"] = 0.0  # slew 100 N/s stays
    vehicle = vehicle_from_dict(table)
    fmu = ensure_fmu(version, vehicle=vehicle, cache=fmu_cache)
    with pytest.raises(
        PlantError, match=r"thruster 3 has a slew limit of 100 N/s but tau\[3\] = 0"
    ):
        _plant(fmu, vehicle)
    with pytest.raises(ConfigurationError, match=r"thruster\(s\) 3 of t200_test have a slew"):
        PythonPlant(vehicle, np.zeros(6), np.zeros(6))


# --- the Python plant is the FMU ---------------------------------------------------------
def test_python_plant_equals_the_fmu_open_loop(test_fmu, test_vehicle):
    eta0 = np.array([0.0, 0.0, 1.0, 0.0, 0.0, math.pi / 2])
    fmu = FmuPlant(test_fmu, test_vehicle, eta0, np.zeros(6), thrust_scale=0.9)
    python = PythonPlant(test_vehicle, eta0, np.zeros(6), thrust_scale=0.9)
    rng = np.random.default_rng(5)
    h = 0.01
    for k in range(300):
        if k == 100:
            for plant in (fmu, python):
                plant.set_faults([0, 0, 0, 1, 0, 0, 2, 0], [1.0, 0.7, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
        command = 1500.0 + 60.0 * np.sin(0.05 * k + np.arange(8)) + rng.normal(0.0, 20.0, 8)
        if k % 50 == 0:
            command[2] = 1900.0 if (k // 50) % 2 else 1100.0  # slewed steps on thruster 3
        for plant in (fmu, python):
            plant.exchange(command, k * h, h)
        a, b = fmu.sample(), python.sample()
        assert_allclose(a, b, rtol=0.0, atol=1e-9)
    assert np.max(np.abs(fmu.sample()[:3])) > 0.01  # the vehicle moved
    fmu.close()
