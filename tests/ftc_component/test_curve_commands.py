"""The controller on measured thruster curves (SPEC sec. 10): asymmetric box, slew, commands."""

from __future__ import annotations

import ast

import numpy as np
import pytest
from numpy.testing import assert_allclose
from vehicle_fixtures import COARSE_T200_ROWS, curve_vehicle

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.controller import Gains, TaskSpaceController
from ftc_component.errors import ConfigurationError
from ftc_component.vehicle.thruster_curve import ThrusterCurve, command_map, command_map_source

ROWS = COARSE_T200_ROWS
CURVE = ThrusterCurve(ROWS)
DEADBAND = (1472.0, 1528.0)
LOWER, UPPER = -39.91, 51.48
ALLOCATORS = ("pinv", "pinv_fast", "redistributed", "box_qp")


def _curve_vehicle(slew=None, tau=0.0, curve=CURVE, only=None):
    """bluerov2_heavy's body with ``curve`` on every thruster (or only on ``only``)."""
    return curve_vehicle(curve, only=only, slew=slew, tau=tau)


def _inputs(rng, scale):
    eta = rng.normal(0.0, scale, 6)
    eta[3:5] = np.clip(0.2 * eta[3:5], -0.5, 0.5)  # away from the pitch singularity
    nu = rng.normal(0.0, scale, 6)
    return eta, nu, eta + rng.normal(0.0, scale, 6), rng.normal(0, scale, 6), np.zeros(6)


GAINS = Gains.from_natural_frequency((4.0, 4.0, 4.0, 10.0, 10.0, 10.0))


# -- the inverse -----------------------------------------------------------------------


def _attainable_thrusts():
    rng = np.random.default_rng(11)
    rows = np.array([row[1] for row in ROWS if row[1] != 0.0])
    middles = (rows[:-1] + rows[1:]) / 2.0
    grid = np.linspace(LOWER, UPPER, 2001)
    spread = rng.uniform(LOWER, UPPER, 5000)
    tiny = np.array([1e-9, -1e-9, 1e-3, -1e-3, 0.39, -0.39])
    values = np.concatenate([rows, middles, grid, spread, tiny])
    return values[values != 0.0]


def test_the_inverse_round_trips_every_attainable_thrust():
    thrusts = _attainable_thrusts()
    commands = CURVE.command(thrusts)
    assert_allclose(CURVE.thrust(commands), thrusts, rtol=1e-12, atol=1e-12)
    inside = (commands > DEADBAND[0]) & (commands < DEADBAND[1])
    assert not np.any(inside), thrusts[inside]
    scalar = np.array([CURVE.command(float(f)) for f in thrusts])
    assert scalar.tobytes() == commands.tobytes()


PLATEAU = ThrusterCurve(
    (
        (1100.0, -30.0, 20.0),
        (1200.0, -10.0, 5.0),
        (1300.0, -10.0, 5.0),  # a flat reverse stretch: the largest command gives -10 N
        (1480.0, 0.0, 0.0),
        (1520.0, 0.0, 0.0),
        (1600.0, 5.0, 1.0),
        (1700.0, 5.0, 1.0),  # a flat forward stretch: the smallest command gives 5 N
        (1900.0, 40.0, 18.0),
    )
)
"""A table with flat stretches outside the deadband (thrust non-decreasing, not increasing)."""


@pytest.mark.parametrize(
    "curves",
    [
        (
            CURVE,
            ThrusterCurve(((-1.0, -2.0, 1.0), (-0.1, 0.0, 0.1), (0.2, 0.0, 0.1), (1.0, 3.0, 2.0))),
            CURVE,
        ),
        tuple(t.curve for t in load_vehicle("bluerov2_heavy_t200").thrusters[:3]),
        (PLATEAU, CURVE, PLATEAU),
    ],
    ids=["coarse-and-normalised", "t200_16v", "plateaus"],
)
def test_the_controllers_inverse_is_the_curves_bit_for_bit(curves):
    inverse = command_map(curves)
    rng = np.random.default_rng(31)
    rows = [row[1] for curve in curves for row in curve.rows]
    thrusts = np.concatenate(
        [_attainable_thrusts(), rows, [0.0, -0.0, 60.0, -60.0, 1e300, -1e300, np.nan]]
    )
    for _ in range(3):
        rng.shuffle(thrusts)
        size = thrusts.size
        for i in range(0, size, 3):
            row = thrusts[[i, (i + 1) % size, (i + 2) % size]]
            got = np.array(inverse(row.tolist()))
            want = np.array([curve.command(float(f)) for curve, f in zip(curves, row, strict=True)])
            assert got.tobytes() == want.tobytes()


def test_the_unrolled_inverse_is_made_of_numbers_comparisons_and_arithmetic_only():
    """The generated source holds float literals, its own local names, comparisons and
    arithmetic: no call, attribute, subscript or string a vehicle file could reach."""
    source = command_map_source((CURVE, PLATEAU))
    tree = ast.parse(source)
    (function,) = tree.body
    assert function.name == "commands"
    allowed = {"thrusts", "x"} | {f"f{k}" for k in range(2)} | {f"u{k}" for k in range(2)}
    for node in ast.walk(function):
        assert not isinstance(node, (ast.Call, ast.Attribute, ast.Subscript, ast.Import)), node
        if isinstance(node, ast.Constant):
            assert type(node.value) is float, node.value
        if isinstance(node, ast.Name):
            assert node.id in allowed, node.id


# -- the controller's output -----------------------------------------------------------


@pytest.mark.parametrize("allocator", ALLOCATORS)
def test_a_curve_vehicles_command_is_the_inverse_of_its_thrust(allocator):
    controller = TaskSpaceController(_curve_vehicle(), allocator=allocator, gains=GAINS)
    rng = np.random.default_rng(5)
    for k in range(200):
        psi = np.ones(8)
        if k >= 100:
            psi[[0, 4]] = 0.0
        out = controller.step(0.01 * k, *_inputs(rng, [0.001, 0.05, 0.3][k % 3]), psi)
        assert out.command is not out.thrust_cmd
        assert out.command.tobytes() == CURVE.command(out.thrust_cmd).tobytes()
        # pinv and pinv_fast do not keep the box: beyond it the command is the table's end
        attainable = np.clip(out.thrust_cmd, LOWER, UPPER)
        assert_allclose(CURVE.thrust(out.command), attainable, rtol=1e-12, atol=1e-12)
        inside = (out.command > DEADBAND[0]) & (out.command < DEADBAND[1])
        assert np.all(out.thrust_cmd[inside] == 0.0)
        if k >= 100:
            assert np.all(out.command[[0, 4]] == CURVE.neutral)


@pytest.mark.parametrize("allocator", ALLOCATORS)
def test_an_ideal_vehicles_command_is_its_thrust(allocator):
    controller = TaskSpaceController(load_vehicle("odin"), allocator=allocator)
    out = controller.step(0.0, *_inputs(np.random.default_rng(1), 0.1), np.ones(8))
    assert out.command is out.thrust_cmd
    assert controller.thrust_bounds is None and controller.curves is None


# -- the box -------------------------------------------------------------------------


@pytest.mark.parametrize("allocator", ["redistributed", "box_qp"])
def test_the_box_is_the_curves_asymmetric_range(allocator):
    controller = TaskSpaceController(_curve_vehicle(), allocator=allocator, gains=GAINS)
    assert_allclose(controller.thrust_bounds[0], np.full(8, LOWER), rtol=0, atol=0)
    assert_allclose(controller.thrust_bounds[1], np.full(8, UPPER), rtol=0, atol=0)
    rng = np.random.default_rng(9)
    beyond_reverse = 0
    for k in range(300):
        out = controller.step(0.01 * k, *_inputs(rng, 2.0), np.ones(8))
        assert np.all(out.thrust_cmd >= LOWER) and np.all(out.thrust_cmd <= UPPER)
        beyond_reverse += int(np.any(out.thrust_cmd > -LOWER))
    # the forward side beyond the reverse limit is used (the smaller side's symmetric
    # box of before would not allow any of it)
    assert beyond_reverse > 10


def test_a_thrust_limit_narrows_the_curves_box():
    controller = TaskSpaceController(_curve_vehicle(), thrust_limit=30.0)
    assert_allclose(controller.thrust_bounds[0], np.full(8, -30.0), rtol=0, atol=0)
    assert_allclose(controller.thrust_bounds[1], np.full(8, 30.0), rtol=0, atol=0)


@pytest.mark.parametrize("allocator", ["redistributed", "box_qp"])
@pytest.mark.parametrize(("slew", "period"), [(200.0, 0.01), (50.0, 0.01), (400.0, 0.02)])
def test_the_saturation_aware_allocators_keep_each_thruster_within_slew_h(allocator, slew, period):
    vehicle = _curve_vehicle(slew=slew, tau=0.05)
    controller = TaskSpaceController(vehicle, allocator=allocator, gains=GAINS, period=period)
    rng = np.random.default_rng(13)
    previous = np.zeros(8)
    limited = 0
    for k in range(300):
        psi = np.ones(8)
        if k >= 150:
            psi[1] = 0.0
        out = controller.step(period * k, *_inputs(rng, [0.01, 0.5, 2.0][k % 3]), psi)
        step = out.thrust_cmd - previous
        working = psi > 0.0
        assert np.all(np.abs(step[working]) <= slew * period * (1.0 + 1e-12))
        assert np.all(out.thrust_cmd >= LOWER) and np.all(out.thrust_cmd <= UPPER)
        limited += int(np.any(np.abs(step[working]) >= slew * period * (1.0 - 1e-9)))
        previous = out.thrust_cmd
    assert limited > 10  # the window bound the answer


def test_without_a_period_the_slew_window_is_the_time_since_the_last_step():
    slew = 100.0
    controller = TaskSpaceController(
        _curve_vehicle(slew=slew, tau=0.05), allocator="box_qp", gains=GAINS
    )
    rng = np.random.default_rng(17)
    times = np.cumsum(rng.choice([0.005, 0.01, 0.03], 60))
    previous = None
    for k, t in enumerate(times):
        out = controller.step(float(t), *_inputs(rng, 2.0), np.ones(8))
        if k == 0:
            # no window at the first step: the demand saturates the curves' range
            assert np.max(np.abs(out.thrust_cmd)) > slew * 0.03
        else:
            h = float(t) - float(times[k - 1])
            assert np.all(np.abs(out.thrust_cmd - previous) <= slew * h * (1.0 + 1e-9))
        previous = out.thrust_cmd


@pytest.mark.parametrize("allocator", ALLOCATORS)
def test_step_packed_equals_step_bit_for_bit_on_curves(allocator):
    vehicle = _curve_vehicle(slew=300.0, tau=0.05)
    a = TaskSpaceController(vehicle, allocator=allocator, gains=GAINS, period=0.01)
    b = TaskSpaceController(vehicle, allocator=allocator, gains=GAINS, period=0.01)
    rng = np.random.default_rng(19)
    for k in range(100):
        inputs = _inputs(rng, [0.01, 1.0][k % 2])
        psi = np.ones(8)
        psi[3] = 0.0 if k > 50 else 1.0
        x = a.step(0.01 * k, *inputs, psi)
        y = b.step_packed(0.01 * k, np.concatenate(inputs), psi)
        assert x.thrust_cmd.tobytes() == y.thrust_cmd.tobytes()
        assert x.command.tobytes() == y.command.tobytes()


def test_the_fast_step_equals_the_direct_step_on_curves():
    vehicle = _curve_vehicle()
    fast = TaskSpaceController(vehicle, allocator="pinv_fast", gains=GAINS, hydro_scale=1.25)
    direct = TaskSpaceController(vehicle, allocator="pinv", gains=GAINS, hydro_scale=1.25)
    rng = np.random.default_rng(23)
    for k in range(100):
        inputs = _inputs(rng, 0.3)
        x = fast.step(0.01 * k, *inputs, np.ones(8))
        y = direct.step(0.01 * k, *inputs, np.ones(8))
        assert_allclose(x.thrust_cmd, y.thrust_cmd, rtol=1e-9, atol=1e-9)
        assert_allclose(x.command, y.command, rtol=1e-9, atol=1e-7)
        assert x.saturated == y.saturated


def test_reset_forgets_the_last_thrust_of_the_slew_window():
    vehicle = _curve_vehicle(slew=100.0, tau=0.05)
    controller = TaskSpaceController(vehicle, allocator="box_qp", gains=GAINS, period=0.01)
    rng = np.random.default_rng(29)
    inputs = [_inputs(rng, 2.0) for _ in range(5)]
    first = [controller.step(0.01 * k, *x, np.ones(8)).thrust_cmd for k, x in enumerate(inputs)]
    controller.reset()
    again = [controller.step(0.01 * k, *x, np.ones(8)).thrust_cmd for k, x in enumerate(inputs)]
    for a, b in zip(first, again, strict=True):
        assert a.tobytes() == b.tobytes()


def test_a_vehicle_with_curves_on_some_thrusters_only_is_refused():
    vehicle = _curve_vehicle(only={0, 1, 2, 3, 4, 5})
    with pytest.raises(ConfigurationError, match=r"thruster\(s\) \[7, 8\] have no curve"):
        TaskSpaceController(vehicle)


@pytest.mark.parametrize("period", [0.0, -0.01, float("nan"), "0.01", True])
def test_a_bad_period_is_refused(period):
    with pytest.raises(ConfigurationError, match="period must be"):
        TaskSpaceController(_curve_vehicle(), period=period)
