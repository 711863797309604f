"""Thruster curves in vehicle files (issue 23, SPEC sec. 10): the keys, their refusals, what
``vehicle show`` and ``vehicle check --plot`` print and draw, the vehicle ``bluerov2_heavy_t200``,
and the guard that keeps out of every simulation what the plant cannot run as described: a
vehicle with curves on some thrusters only, a slew limit without a lag."""

from __future__ import annotations

import copy
import json
import math

import pytest
from numpy.testing import assert_allclose
from vehicle_tables import write_vehicle

from co_sim.cli import main
from co_sim.errors import VehicleError
from co_sim.scenario.curve_file import shipped_curve
from co_sim.scenario.vehicle_file import (
    BUILTIN_VEHICLES,
    check_simulatable,
    load_vehicle,
    vehicle_from_dict,
)
from ftc_component.errors import ConfigurationError
from ftc_component.vehicle import (
    DEFAULT_LOST_CURRENT_FRACTION,
    Thruster,
    ThrusterCurve,
)

T200 = "bluerov2_heavy_t200"
ORIGIN = "invalid vehicle data: thrusters.2"
"""Every refusal below is of thruster 3 (``thrusters.2`` in the file's 0-based key)."""

ROWS = [
    [1100.0, -40.0, 20.0],
    [1300.0, -10.0, 5.0],
    [1450.0, 0.0, 0.0],
    [1550.0, 0.0, 0.0],
    [1700.0, 12.0, 4.0],
    [1900.0, 30.0, 15.0],
]
"""A small valid table: reverse the stronger side (-40 N against +30 N), deadband 1450-1550."""

IDEAL_KEYS = {
    "position", "direction", "max_forward", "max_reverse", "deadband", "tau", "I_idle", "k_I",
    "I_stall",
}  # fmt: skip
"""The keys of an ideal thruster's table, as before curves (``ardusub_motor`` when given)."""

REPLACED = ("max_forward", "max_reverse", "deadband", "I_idle", "k_I")


def _heavy() -> dict:
    """The BlueROV2 Heavy's table, built here from the shipped vehicle."""
    return copy.deepcopy(load_vehicle("bluerov2_heavy").as_dict())


def _with_curve(curve, **keys) -> dict:
    """The Heavy with ``curve`` on thruster 3 (the keys a curve replaces removed)."""
    data = _heavy()
    thruster = data["thrusters"][2]
    for name in REPLACED:
        del thruster[name]
    thruster["curve"] = curve
    thruster.update(keys)
    return data


def _refused(data: dict) -> str:
    with pytest.raises(VehicleError) as info:
        vehicle_from_dict(data)
    return str(info.value)


def _toml_value(value) -> str:
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return json.dumps(value)


def _write_vehicle(path, data: dict) -> str:
    """``data`` as a vehicle TOML file at ``path`` (a plain, small serializer)."""
    lines = [f"name = {json.dumps(data['name'])}"]
    for table in ("rigid_body", "hydrodynamics"):
        lines.append(f"[{table}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in data[table].items()]
    for thruster in data["thrusters"]:
        lines.append("[[thrusters]]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in thruster.items()]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(path)


# --- curves by name and inline -----------------------------------------------------------
def test_the_t200_vehicle_is_the_heavy_with_the_shipped_curve_on_every_thruster():
    t200, heavy = load_vehicle(T200), load_vehicle("bluerov2_heavy")
    assert T200 in BUILTIN_VEHICLES
    assert t200.name == T200
    curve = shipped_curve("t200_16v")
    assert all(t.curve == curve for t in t200.thrusters)
    assert_allclose(t200.max_forward, [51.48] * 8, rtol=0.0, atol=0.0)
    assert_allclose(t200.max_reverse, [39.91] * 8, rtol=0.0, atol=0.0)
    assert_allclose(t200.I_idle, 0.0, atol=0.0)
    assert_allclose(t200.k_I, 0.0, atol=0.0)
    assert [t.lost_current_fraction for t in t200.thrusters] == [DEFAULT_LOST_CURRENT_FRACTION] * 8
    assert [t.slew for t in t200.thrusters] == [None] * 8
    # the physics of bluerov2_heavy, unchanged
    for name in ("m", "V", "rho", "g"):
        assert getattr(t200, name) == getattr(heavy, name)
    for name in ("r_G", "r_B", "I_O", "M_A", "D_lin", "D_quad", "positions", "directions"):
        assert_allclose(getattr(t200, name), getattr(heavy, name), rtol=0.0, atol=0.0)
    assert_allclose(t200.I_stall, heavy.I_stall, rtol=0.0, atol=0.0)
    assert t200.has_curves and not heavy.has_curves


@pytest.mark.parametrize(
    ("curve", "neutral"),
    [
        pytest.param(ROWS, 1500.0, id="rows"),
        pytest.param({"rows": ROWS}, 1500.0, id="table"),
        pytest.param({"rows": ROWS, "neutral": 1460.0}, 1460.0, id="table-neutral"),
    ],
)
def test_an_inline_curve_is_the_table_given(curve, neutral):
    vehicle = vehicle_from_dict(_with_curve(curve, slew=200.0, lost_current_fraction=0.25))
    thruster = vehicle.thrusters[2]
    assert thruster.curve == ThrusterCurve(ROWS, neutral)
    assert thruster.curve.neutral == neutral
    assert (thruster.max_forward, thruster.max_reverse) == (30.0, 40.0)
    assert (thruster.slew, thruster.lost_current_fraction) == (200.0, 0.25)
    assert [t.curve for t in vehicle.thrusters].count(None) == 7


def test_a_curve_vehicle_round_trips_through_its_table_and_json():
    data = _with_curve(ROWS, slew=200.0)
    vehicle = vehicle_from_dict(data)
    table = json.loads(json.dumps(vehicle.as_dict()))
    again = vehicle_from_dict(table)
    assert again.as_dict() == vehicle.as_dict()
    assert again.thrusters[2].curve == vehicle.thrusters[2].curve
    assert not {"deadband", "I_idle", "k_I"} & set(table["thrusters"][2])


# --- max_forward / max_reverse with a curve ------------------------------------------------
@pytest.mark.parametrize(
    "limits",
    [{}, {"max_forward": 30.0}, {"max_reverse": 40.0}, {"max_forward": 30.0, "max_reverse": 40.0}],
)
def test_limits_omitted_or_equal_to_the_curves_range_are_taken(limits):
    thruster = vehicle_from_dict(_with_curve(ROWS, **limits)).thrusters[2]
    assert (thruster.max_forward, thruster.max_reverse) == (30.0, 40.0)


@pytest.mark.parametrize(
    ("key", "value", "limit", "row"),
    [
        ("max_forward", 29.0, 30.0, "last"),
        ("max_forward", 30.4, 30.0, "last"),
        ("max_reverse", 30.0, 40.0, "first"),
        ("max_reverse", 40.0000001, 40.0, "first"),
    ],
)
def test_limits_that_differ_from_the_curve_are_refused(key, value, limit, row):
    message = _refused(_with_curve(ROWS, **{key: value}))
    assert message.startswith(f"{ORIGIN}.{key} (thruster 3): must equal the curve's limit")
    assert f"{limit!r} N (its {row} row's thrust)" in message
    assert f"got {value!r}" in message


@pytest.mark.parametrize(("key", "value"), [("I_idle", 0.2), ("k_I", 0.5), ("deadband", 0.0)])
def test_a_curve_and_the_keys_it_replaces_are_refused_together(key, value):
    message = _refused(_with_curve("t200_16v", **{key: value}))
    assert message.startswith(f"{ORIGIN}.{key} (thruster 3): a thruster with a curve takes no")
    assert "not both" in message


# --- bad tables --------------------------------------------------------------------------
def _rows_with(row: int, entry: int, value) -> list:
    rows = copy.deepcopy(ROWS)
    rows[row - 1][entry] = value
    return rows


BAD_TABLES = [
    pytest.param(ROWS[:2], "has 2 row(s), at least 3 are needed", id="two-rows"),
    pytest.param([], "has 0 row(s)", id="empty"),
    pytest.param(_rows_with(5, 0, 1550.0), "row 5: command 1550.0 is not greater", id="command"),
    pytest.param(
        _rows_with(5, 0, 1500.0),
        "row 5: command 1500.0 is not greater than row 4's 1550.0",
        id="command-back",
    ),
    pytest.param(_rows_with(6, 1, 11.0), "row 6: thrust 11.0 N is below row 5's", id="thrust"),
    pytest.param(_rows_with(2, 1, -50.0), "row 2: thrust -50.0 N is below row 1's", id="thrust-2"),
    pytest.param(_rows_with(5, 1, math.nan), "row 5: thrust nan is not a finite", id="nan"),
    pytest.param(_rows_with(1, 0, math.inf), "row 1: command inf is not a finite", id="inf"),
    pytest.param(_rows_with(5, 2, -1.0), "row 5: current -1.0 A is negative", id="current"),
    pytest.param(_rows_with(5, 2, True), "row 5: current True is not a number", id="bool"),
    pytest.param(_rows_with(2, 1, "x"), "row 2: thrust 'x' is not a number", id="string"),
    pytest.param(_rows_with(3, 1, 1e9), "row 3: thrust 1000000000.0 is larger", id="huge"),
    pytest.param(
        [*ROWS[:4], [1600.0, 5.0, 1.0, 9.0], ROWS[5]], "row 5: has 4 entries", id="long-row"
    ),
    pytest.param([*ROWS[:5], 7.0], "row 6: 7.0 is not a row", id="not-a-row"),
    pytest.param([r for r in ROWS if r[1] != 0.0], "no row has thrust exactly 0", id="no-deadband"),
    pytest.param(
        [[1000.0, -50.0, 9.0], [1050.0, 0.0, 0.0], *ROWS[1:]],
        "row 4: thrust 0 starts a second zero interval",
        id="two-zero-intervals",
    ),
    pytest.param(
        [[1100.0, 0.0, 0.0], *ROWS[2:]], "row 1: thrust is 0 at the lowest", id="no-reverse"
    ),
    pytest.param(ROWS[:4], "row 4: thrust is 0 at the highest", id="no-forward"),
    pytest.param({"rows": ROWS, "neutral": 1600.0}, "neutral command 1600.0 lies", id="neutral"),
    pytest.param({"rows": ROWS, "gain": 2.0}, "unknown key(s) 'gain'", id="unknown-key"),
    pytest.param({"neutral": 1500.0}, "has no 'rows'", id="no-rows"),
]


@pytest.mark.parametrize(("curve", "reason"), BAD_TABLES)
def test_a_bad_inline_table_is_refused_naming_the_thruster_and_the_row(curve, reason):
    message = _refused(_with_curve(curve))
    assert message.startswith(f"{ORIGIN}.curve (thruster 3): inline curve: {reason}")


@pytest.mark.parametrize("name", ["t200", "T200_16V", "../curves/t200_16v", "/etc/passwd", ""])
def test_an_unknown_curve_name_is_refused(name):
    message = _refused(_with_curve(name))
    assert message.startswith(f"{ORIGIN}.curve (thruster 3): curve {name!r} is not a shipped")


@pytest.mark.parametrize("curve", [5, 1.5, True])
def test_a_curve_that_is_neither_name_nor_table_is_refused(curve):
    message = _refused(_with_curve(curve))
    assert message.startswith(f"{ORIGIN}.curve (thruster 3): curve must be a shipped curve's")


def test_a_bad_table_in_a_file_exits_2_naming_the_thruster_and_the_row(tmp_path, capsys):
    data = _with_curve(_rows_with(5, 0, 1550.0))
    path = _write_vehicle(tmp_path / "bad.toml", data)
    assert main(["vehicle", "check", path]) == 2
    err = capsys.readouterr().err
    assert "thrusters.2.curve (thruster 3): inline curve: row 5: command 1550.0 is not" in err
    assert "Traceback" not in err


# --- slew and lost_current_fraction ------------------------------------------------------
@pytest.mark.parametrize(
    ("value", "reason"),
    [
        (0.0, "Input should be greater than 0"),
        (-5.0, "Input should be greater than 0"),
        (math.inf, "Input should be a finite number"),
        (math.nan, "Input should be a finite number"),
        ("fast", "Input should be a valid number"),
        (True, "Input should be a valid number"),
        (1e13, "10000000000000.0 is not plausible: need |x| <= 1e+12 N/s"),
    ],
)
def test_a_bad_slew_is_refused_naming_the_thruster(value, reason):
    message = _refused(_with_curve("t200_16v", slew=value))
    assert message.startswith(f"{ORIGIN}.slew (thruster 3): {reason}")


@pytest.mark.parametrize(
    ("value", "reason"),
    [
        (-0.1, "Input should be greater than or equal to 0"),
        (1.5, "Input should be less than or equal to 1"),
        (math.nan, "Input should be a finite number"),
        ("0.1", "Input should be a valid number"),
    ],
)
def test_a_bad_lost_current_fraction_is_refused_naming_the_thruster(value, reason):
    message = _refused(_with_curve("t200_16v", lost_current_fraction=value))
    assert message.startswith(f"{ORIGIN}.lost_current_fraction (thruster 3): {reason}")


@pytest.mark.parametrize(("key", "value"), [("slew", 100.0), ("lost_current_fraction", 0.2)])
def test_slew_and_lost_current_fraction_without_a_curve_are_refused(key, value):
    data = _heavy()
    data["thrusters"][2][key] = value
    message = _refused(data)
    assert message.startswith(f"{ORIGIN}.{key} (thruster 3): applies to a thruster with a curve")


@pytest.mark.parametrize(("slew", "fraction"), [(1e-3, 0.0), (5000.0, 1.0), (1e12, 0.5)])
def test_slew_and_fraction_in_range_are_kept(slew, fraction):
    thruster = vehicle_from_dict(
        _with_curve("t200_16v", slew=slew, lost_current_fraction=fraction)
    ).thrusters[2]
    assert (thruster.slew, thruster.lost_current_fraction) == (slew, fraction)


# --- the Python description --------------------------------------------------------------
def test_thruster_from_curve_takes_the_curves_limits():
    curve = ThrusterCurve(ROWS)
    thruster = Thruster.from_curve([0.1, 0.0, 0.0], [1.0, 0.0, 0.0], curve, 8.0, slew=50.0)
    assert (thruster.max_forward, thruster.max_reverse) == (30.0, 40.0)
    assert (thruster.I_idle, thruster.k_I, thruster.deadband) == (0.0, 0.0, 0.0)
    assert thruster.as_dict()["curve"] == {"rows": ROWS, "neutral": 1500.0}


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"max_forward": 31.0}, r"max_forward: must equal the curve's limit, 30\.0 N"),
        ({"max_reverse": 30.0}, r"max_reverse: must equal the curve's limit, 40\.0 N"),
        ({"I_idle": 0.2}, r"I_idle: must be 0 with a curve"),
        ({"k_I": 0.1}, r"k_I: must be 0 with a curve"),
        ({"deadband": 1.0}, r"deadband: must be 0 with a curve"),
        ({"slew": 0.0}, r"slew: must be > 0"),
        ({"lost_current_fraction": 2.0}, r"lost_current_fraction: must be a fraction in \[0, 1\]"),
        ({"curve": ROWS}, r"curve: must be a ThrusterCurve or None, got list"),
    ],
)
def test_thruster_refuses_a_curve_with_inconsistent_fields(changes, match):
    fields = {
        "position": [0.1, 0.0, 0.0],
        "direction": [1.0, 0.0, 0.0],
        "max_forward": 30.0,
        "max_reverse": 40.0,
        "I_idle": 0.0,
        "k_I": 0.0,
        "I_stall": 8.0,
        "curve": ThrusterCurve(ROWS),
    }
    with pytest.raises(ConfigurationError, match=match):
        Thruster(**(fields | changes))


def test_thruster_refuses_a_slew_without_a_curve():
    with pytest.raises(ConfigurationError, match=r"slew: applies to a thruster with a curve"):
        Thruster([0.1, 0.0, 0.0], [1.0, 0.0, 0.0], 30.0, 30.0, 0.2, 0.1, 8.0, slew=10.0)


# --- vehicle show and vehicle check --plot -----------------------------------------------
def test_show_prints_the_t200_curves_range_deadband_and_asymmetry(capsys):
    assert main(["vehicle", "show", T200]) == 0
    out = capsys.readouterr().out
    assert (
        "  curve 1 (thrusters 1-8; 24 rows): command 1100..1900 us (neutral 1500), thrust "
        "-39.91..51.48 N, deadband 1472..1528 us, asymmetry 29 % (forward stronger than "
        "reverse), current 0..24.3 A\n"
    ) in out
    assert "[-39.91, +51.48]  curve 1  tau 0  slew none" in out
    assert "lost propeller 0.1 of it, stall 25" in out
    assert "not yet applied by the plant and the controller (issue 23)" in out
    assert "rank E = 6 (of 6)" in out


def test_show_lists_each_distinct_curve_with_its_thrusters(tmp_path, capsys):
    data = _with_curve("t200_16v")
    for k in (0, 1, 3):  # thrusters 1, 2 and 4 on the small table, 3 on the T200's
        for name in REPLACED:
            del data["thrusters"][k][name]
        data["thrusters"][k]["curve"] = {"rows": ROWS, "neutral": 1500.0}
    data["thrusters"][3]["slew"] = 75.0
    path = _write_vehicle(tmp_path / "two.toml", data)
    assert main(["vehicle", "show", path]) == 0
    out = capsys.readouterr().out
    assert (
        "  curve 1 (thrusters 1, 2, 4; 6 rows): command 1100..1900 us (neutral 1500), thrust "
        "-40..30 N, deadband 1450..1550 us, asymmetry 33 % (reverse stronger than forward)"
    ) in out
    assert "  curve 2 (thrusters 3; 24 rows): command 1100..1900 us" in out
    assert "curve 1  tau 0  slew 75 N/s" in out
    assert "I = 0.2 + 0.5 |F|, stall 25" in out  # thrusters 5-8 are ideal, shown as before


def test_a_normalised_curve_is_shown_without_a_unit(tmp_path, capsys):
    rows = [[-1.0, -20.0, 10.0], [-0.05, 0.0, 0.0], [0.05, 0.0, 0.0], [1.0, 25.0, 12.0]]
    path = _write_vehicle(tmp_path / "unit.toml", _with_curve(rows))
    assert main(["vehicle", "show", path]) == 0
    out = capsys.readouterr().out
    assert (
        "command -1..1 (neutral 0), thrust -20..25 N, deadband -0.05..0.05, asymmetry 25 %" in out
    )


BLUEROV2_HEAVY_SHOW = """vehicle bluerov2_heavy: 8 thrusters
  BlueROV2 Heavy, von Benzon et al., J. Mar. Sci. Eng. 10 (2022) 1898, Table A1. Added mass
  and damping as magnitudes; third horizontal direction angle 3pi/2 (the table prints
  3pi/4); thrust +-30.4 N from the T200 curve at full command; the current model (I_idle 0.2
  A, k_I 0.5 A/N, I_stall 25 A) is an assumption.
rigid body: m 13.5 kg, r_G (0, 0, 0) m, V 0.0134 m^3, r_B (0, 0, -0.01) m, rho 1000 kg/m^3, g 9.82 m/s^2
  weight W = 132.57 N, buoyancy B = 131.588 N, W - B = 0.982 N
mass matrix M = M_RB + M_A (kg, kg m, kg m^2):
  u        19.86          0          0          0          0          0
  v            0      20.62          0          0          0          0
  w            0          0      32.18          0          0          0
  p            0          0          0      0.449          0          0
  q            0          0          0          0      0.365          0
  r            0          0          0          0          0      0.592
damping: D_lin (13.7, 0, 33, 0, 0.8, 0), D_quad (141, 217, 190, 1.19, 0.47, 1.5)
thrusters: position r (m), direction d, limits (N), deadband (N), lag (s), current (A):
   1  r (0.156, 0.111, 0.085)  d (0.70711, -0.70711, 0)  [-30.4, +30.4]  deadband 0  tau 0  I = 0.2 + 0.5 |F|, stall 25
   2  r (0.15641, -0.11043, 0.085)  d (0.70711, 0.70711, 0)  [-30.4, +30.4]  deadband 0  tau 0  I = 0.2 + 0.5 |F|, stall 25
   3  r (-0.15658, 0.11018, 0.085)  d (-0.70711, -0.70711, 0)  [-30.4, +30.4]  deadband 0  tau 0  I = 0.2 + 0.5 |F|, stall 25
   4  r (-0.156, -0.111, 0.085)  d (-0.70711, 0.70711, 0)  [-30.4, +30.4]  deadband 0  tau 0  I = 0.2 + 0.5 |F|, stall 25
   5  r (0.12, 0.218, 0)  d (0, 0, -1)  [-30.4, +30.4]  deadband 0  tau 0  I = 0.2 + 0.5 |F|, stall 25
   6  r (0.12044, -0.21776, 0)  d (0, 0, -1)  [-30.4, +30.4]  deadband 0  tau 0  I = 0.2 + 0.5 |F|, stall 25
   7  r (-0.12079, 0.21757, 0)  d (0, 0, -1)  [-30.4, +30.4]  deadband 0  tau 0  I = 0.2 + 0.5 |F|, stall 25
   8  r (-0.12, -0.218, 0)  d (0, 0, -1)  [-30.4, +30.4]  deadband 0  tau 0  I = 0.2 + 0.5 |F|, stall 25
configuration matrix E (6 x 8; N and N m per N):
               1          2          3          4          5          6          7          8
  X      0.70711    0.70711   -0.70711   -0.70711          0          0          0          0
  Y     -0.70711    0.70711   -0.70711    0.70711          0          0          0          0
  Z            0          0          0          0         -1         -1         -1         -1
  K     0.060104  -0.060104   0.060104  -0.060104     -0.218    0.21776   -0.21757      0.218
  M     0.060104   0.060104  -0.060104  -0.060104       0.12    0.12044   -0.12079      -0.12
  N      -0.1888    0.18868    0.18863    -0.1888          0          0          0          0
rank E = 6 (of 6); x, y, z, yaw rows: rank 4 (of 4)
tolerable fault sets (1..3 thrusters lost):
  all six axes: 8 of 8 singles, 16 of 28 pairs, 0 of 56 triples (24 of 92)
  x, y, z, yaw (roll, pitch dropped): 8 of 8 singles, 22 of 28 pairs, 28 of 56 triples (58 of 92)
passive stability of the axes degradation may leave free (at rest, level):
  roll: (roll) not passively upright: undamped poles s = 0 +- 1.71j 1/s (no linear damping to stop the swing); need -Re(s) > 1e-06 max|s| for every pole
  pitch: (pitch) passively upright: slowest decay Re(s) = -1.1 1/s, least damping ratio 0.577
  degradation rule holds x, y, z, yaw: 8 of 8 singles, 16 of 28 pairs, 0 of 56 triples (24 of 92)
"""  # noqa: E501
"""``ftc-cosim vehicle show bluerov2_heavy`` as printed by commit 0b8a883, before curves."""


def test_show_of_a_vehicle_without_curves_is_as_before(capsys):
    assert main(["vehicle", "show", "bluerov2_heavy"]) == 0
    assert capsys.readouterr().out == BLUEROV2_HEAVY_SHOW


@pytest.mark.parametrize("name", ["bluerov2_heavy", "odin"])
def test_a_vehicle_without_curves_keeps_its_table_and_is_simulatable(name):
    vehicle = load_vehicle(name)
    assert vehicle.curves == (None,) * vehicle.n_thrusters
    assert check_simulatable(vehicle) is vehicle
    for table in vehicle.as_dict()["thrusters"]:
        assert set(table) - {"ardusub_motor"} == IDEAL_KEYS


def test_check_plot_writes_a_png_and_refuses_to_overwrite_it(tmp_path, capsys):
    plot = tmp_path / "curves.png"
    assert main(["vehicle", "check", T200, "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    assert "1 curve(s) plotted" in out
    assert "curve 1 (thrusters 1-8): command 1100..1900 us" in out
    first = plot.read_bytes()
    assert first.startswith(b"\x89PNG\r\n\x1a\n")
    assert len(first) > 10_000  # a drawn figure, not an empty image
    plot.write_bytes(b"mine")
    assert main(["vehicle", "check", T200, "--plot", str(plot)]) == 2
    captured = capsys.readouterr()
    assert "exists; choose another --plot file or pass --force" in captured.err
    assert "valid" not in captured.out  # refused before anything is printed
    assert plot.read_bytes() == b"mine"
    assert main(["vehicle", "check", T200, "--plot", str(plot), "--force"]) == 0
    assert plot.read_bytes().startswith(b"\x89PNG")


@pytest.mark.parametrize(
    ("vehicle", "plot", "reason"),
    [
        ("bluerov2_heavy", "c.png", "has no thruster curve to plot"),
        (T200, "c.pdf", "the plot is a PNG"),
        (T200, "missing/c.png", "does not exist"),
    ],
)
def test_check_plot_refuses_what_it_cannot_draw(tmp_path, capsys, vehicle, plot, reason):
    assert main(["vehicle", "check", vehicle, "--plot", str(tmp_path / plot)]) == 2
    assert reason in capsys.readouterr().err
    assert not (tmp_path / plot).exists()


# --- the honesty guard -------------------------------------------------------------------
def test_check_simulatable_passes_a_vehicle_with_curves_on_every_thruster():
    vehicle = load_vehicle(T200)
    assert check_simulatable(vehicle) is vehicle


def test_check_simulatable_refuses_curves_on_some_thrusters_only():
    with pytest.raises(
        VehicleError,
        match=r"thruster\(s\) 1, 2, 4, 5, 6, 7, 8 carry no measured curve while "
        r"thruster\(s\) 3 do",
    ):
        check_simulatable(vehicle_from_dict(_with_curve(ROWS)))


def test_check_simulatable_refuses_a_slew_limit_without_a_lag():
    table = copy.deepcopy(load_vehicle(T200).as_dict())
    table["thrusters"][4]["slew"] = 200.0
    table["thrusters"][6]["slew"] = 200.0
    table["thrusters"][6]["tau"] = 0.05
    with pytest.raises(VehicleError, match=r"thruster\(s\) 5 have a slew limit but no lag"):
        check_simulatable(vehicle_from_dict(table))


SIMULATING = [
    pytest.param(
        ["run", "bluerov2_case1", "--duration", "0.05", "--no-figures"], "--out", id="run"
    ),
    pytest.param(["analyze", "bluerov2_case1", "--no-confirm"], "--out", id="analyze"),
    pytest.param(
        ["campaign", "--scenario", "bluerov2_case1", "--max-faults", "1"], "--out", id="campaign"
    ),
    pytest.param(
        ["export-controller", "--scenario", "bluerov2_case1"], "--output", id="export-controller"
    ),
    pytest.param(["export-system", "bluerov2_case1"], "--out", id="export-system"),
]


@pytest.mark.parametrize(("argv", "out_option"), SIMULATING)
def test_every_simulating_command_refuses_a_mixed_vehicle(tmp_path, capsys, argv, out_option):
    mixed = _with_curve("t200_16v")
    mixed["name"] = "mixed_heavy"
    path = write_vehicle(tmp_path / "mixed_heavy.toml", mixed)
    out = tmp_path / ("controller.fmu" if out_option == "--output" else "out")
    assert main([*argv, "--vehicle", str(path), out_option, str(out)]) == 2
    err = capsys.readouterr().err
    assert "vehicle 'mixed_heavy' cannot be simulated: thruster(s) 1, 2, 4, 5, 6, 7, 8" in err
    assert "give every thruster a curve, or none" in err
    assert "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())
