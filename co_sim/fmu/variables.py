"""The plant FMU's variables, defined once: names, value references, start values (SPEC sec. 3).

This module is the one definition of the FMU's interface. ``co_sim.fmu.render``
writes from :func:`variable_table` both ``modelDescription.xml`` files (FMI 2.0
and 3.0) and the C header ``config.h`` (value references, sizes, start values);
``tests/co_sim/fmu/test_fmu_build.py`` checks the checked-in copies equal the rendering.

Value references are unique across types and identical in FMI 2.0 and FMI 3.0
(FMI 3.0 adds the independent variable ``time`` at 0). A block added later (the
ocean current ``current_ned``, SPEC sec. 9) comes after the older ones, whose
value references do not move. Names are structured and 1-based:
``thrust_cmd[1]`` .. ``thrust_cmd[n]``, ``M_A[1,1]`` .. ``M_A[6,6]``.
The module-level constants describe the FMU of the default vehicle
(``co_sim.scenario.vehicle_file.DEFAULT_VEHICLE``, its thruster count read from
its file); the table of any ``n`` comes from :func:`layout` and :func:`variable_table`.
"""

from __future__ import annotations

import json
import uuid
from dataclasses import dataclass

from co_sim.errors import FmuBuildError
from co_sim.scenario.vehicle_file import DEFAULT_VEHICLE, load_vehicle
from ftc_component.axes import N_DOF

__all__ = [
    "MODEL_IDENTIFIER",
    "INSTANTIATION_TOKEN",
    "instantiation_token",
    "N_STATES",
    "VR_TIME",
    "ParameterBlock",
    "Variable",
    "Layout",
    "parameter_blocks",
    "layout",
    "variable_table",
    "THRUST_CMD",
    "EFFICIENCY",
    "FAULT",
    "ETA",
    "NU",
    "THRUST",
    "CURRENT",
    "ETA0",
    "NU0",
    "DER_ETA",
    "DER_NU",
    "THRUST_LAG",
    "DER_THRUST_LAG",
    "CURRENT_NED",
    "PHYSICAL_PARAMETERS",
    "PARAMETERS",
    "INTERNAL_STEP",
    "THRUST_CMD_NAMES",
    "EFFICIENCY_NAMES",
    "FAULT_NAMES",
    "ETA_NAMES",
    "NU_NAMES",
    "THRUST_NAMES",
    "CURRENT_NAMES",
    "ETA0_NAMES",
    "NU0_NAMES",
    "CURRENT_NED_NAMES",
    "STATE_NAMES",
    "VARIABLES",
    "variable_name",
    "indexed_names",
    "THRUST_CMD_BASE",
    "COMMAND_BASE",
    "THRUST_SCALE",
    "has_curves",
    "thruster_input_base",
    "thruster_input_names",
]

MODEL_IDENTIFIER = "odin"
"""The FMU's model identifier (shared library ``odin.so``)."""

_TOKEN_NAMESPACE = uuid.UUID("04b272b9-28bb-4aae-b2b9-f133cdaeffb3")
"""The namespace of the plant FMUs' tokens."""


def instantiation_token(vehicle) -> str:
    """The plant FMU's instantiation token for ``vehicle`` (the FMI 2.0 ``guid`` and FMI 3.0
    ``instantiationToken``): a name-based UUID (``uuid5``) of the vehicle's whole
    description, so that two vehicles' FMUs never accept each other's model description
    and the same vehicle always builds the same token."""
    text = json.dumps(vehicle.as_dict(), sort_keys=True, separators=(",", ":"))
    return "{" + str(uuid.uuid5(_TOKEN_NAMESPACE, text)) + "}"


INSTANTIATION_TOKEN = instantiation_token(load_vehicle(DEFAULT_VEHICLE))
"""The token of the default vehicle's FMU (the checked-in ``fmu_src`` copies are its)."""

VR_TIME = 0
"""The independent variable ``time`` (FMI 3.0 only)."""

_FIRST_VR = 1

_AXES_CURRENT = ("north", "east", "down")
"""The axes of the ocean current inputs ``current_ned[1..3]`` (SPEC sec. 9)."""


THRUST_CMD_BASE = "thrust_cmd"
"""The base name of an ideal-thruster vehicle's inputs (N)."""

COMMAND_BASE = "command"
"""The base name of a curve vehicle's inputs: ESC commands (SPEC sec. 10)."""

THRUST_SCALE = "thrust_scale"
"""The name of a curve vehicle's plant parameter scaling every curve's thrust."""


def indexed_names(base: str, count: int) -> tuple[str, ...]:
    """FMU structured names ``base[1]`` .. ``base[count]`` (SPEC sec. 3)."""
    return tuple(f"{base}[{i}]" for i in range(1, count + 1))


def _matrix_names(base: str, rows: int, cols: int) -> tuple[str, ...]:
    return tuple(f"{base}[{i},{j}]" for i in range(1, rows + 1) for j in range(1, cols + 1))


@dataclass(frozen=True)
class ParameterBlock:
    """One physical parameter of the generic vehicle model (SPEC sec. 8) as FMU variables.

    Attributes
    ----------
    name : str
        Base name; also the C field and the ``Vehicle`` attribute it comes from.
    shape : tuple of int
        ``()`` a scalar, ``(k,)`` a vector ``name[1..k]``, ``(k, l)`` a matrix
        ``name[i,j]`` stored row-major.
    unit : str
        Unit of every entry ('' for none).
    lower : {'none', 'positive', 'nonnegative'}
        The bound the FMU enforces on every entry when it is set.
    description : str
        What the entries mean.
    """

    name: str
    shape: tuple[int, ...]
    unit: str
    lower: str
    description: str

    @property
    def size(self) -> int:
        """Number of entries."""
        size = 1
        for extent in self.shape:
            size *= extent
        return size

    @property
    def names(self) -> tuple[str, ...]:
        """The FMU names of the entries, row-major."""
        if not self.shape:
            return (self.name,)
        if len(self.shape) == 1:
            return indexed_names(self.name, self.shape[0])
        return _matrix_names(self.name, *self.shape)


def parameter_blocks(n_thrusters: int) -> tuple[ParameterBlock, ...]:
    """The generic model's parameters in value-reference (and C struct) order."""
    n = int(n_thrusters)
    return (
        ParameterBlock("m", (), "kg", "positive", "mass"),
        ParameterBlock("r_G", (3,), "m", "none", "centre of gravity, body frame about CO"),
        ParameterBlock("I_O", (3, 3), "kg.m2", "none", "inertia tensor about CO"),
        ParameterBlock("V", (), "m3", "positive", "displaced volume"),
        ParameterBlock("r_B", (3,), "m", "none", "centre of buoyancy, body frame about CO"),
        ParameterBlock("rho", (), "kg/m3", "positive", "water density"),
        ParameterBlock("g", (), "m/s2", "positive", "gravity"),
        ParameterBlock("M_A", (6, 6), "", "none", "added mass matrix (kg, kg m, kg m^2)"),
        ParameterBlock("D_lin", (6,), "", "nonnegative", "linear damping (N s/m, N m s)"),
        ParameterBlock("D_quad", (6,), "", "nonnegative", "quadratic damping (N s^2/m^2, N m s^2)"),
        ParameterBlock("position", (n, 3), "m", "none", "thruster position r_i, body frame"),
        ParameterBlock("direction", (n, 3), "", "none", "thruster unit direction d_i"),
        ParameterBlock("max_forward", (n,), "N", "positive", "largest thrust along +d_i"),
        ParameterBlock("max_reverse", (n,), "N", "positive", "largest thrust along -d_i"),
        ParameterBlock("deadband", (n,), "N", "nonnegative", "commands below it give no thrust"),
        ParameterBlock(
            "tau", (n,), "s", "nonnegative", "first-order thruster lag (0: ideal thruster)"
        ),
        ParameterBlock("I_idle", (n,), "A", "nonnegative", "motor idle current"),
        ParameterBlock("k_I", (n,), "A/N", "nonnegative", "motor current per newton of effort"),
        ParameterBlock("I_stall", (n,), "A", "nonnegative", "motor current of a jammed thruster"),
    )


@dataclass(frozen=True)
class Layout:
    """First value reference of each block, for ``n_thrusters`` thrusters."""

    n_thrusters: int
    first: dict[str, int]
    count: dict[str, int]

    def block(self, key: str) -> tuple[int, ...]:
        """The value references of block ``key``."""
        return tuple(range(self.first[key], self.first[key] + self.count[key]))

    @property
    def n_states(self) -> int:
        """Model Exchange states: ``eta`` (6), ``nu`` (6), ``thrust_lag`` (n)."""
        return 2 * N_DOF + self.n_thrusters

    @property
    def n_param_values(self) -> int:
        """Entries of the physical parameters."""
        return self.count["params"]

    @property
    def vr_count(self) -> int:
        """Value references 0 .. vr_count - 1 are used."""
        return max(self.first[key] + self.count[key] for key in self.first)


def layout(n_thrusters: int, curves: bool = False) -> Layout:
    """The value-reference layout of an FMU with ``n_thrusters`` thrusters.

    ``curves``: the FMU of a vehicle whose thrusters carry measured curves (SPEC sec.
    10), which adds the parameter ``thrust_scale`` after every other block; its inputs
    ``command[1..n]`` take the value references of ``thrust_cmd[1..n]`` (block key
    ``"thrust_cmd"``), so no other value reference moves.
    """
    n = int(n_thrusters)
    n_params = sum(b.size for b in parameter_blocks(n))
    counts = {
        "thrust_cmd": n,
        "efficiency": n,
        "fault": n,
        "eta": N_DOF,
        "nu": N_DOF,
        "thrust": n,
        "current": n,
        "eta0": N_DOF,
        "nu0": N_DOF,
        "params": n_params,
        "internal_step": 1,
        "der_eta": N_DOF,
        "der_nu": N_DOF,
        "thrust_lag": n,
        "der_thrust_lag": n,
        # after every older block, so that no earlier value reference moved (SPEC sec. 9)
        "current_ned": len(_AXES_CURRENT),
    }
    if curves:
        counts["thrust_scale"] = 1  # after every older block (SPEC sec. 10)
    first, vr = {}, _FIRST_VR
    for key, count in counts.items():
        first[key] = vr
        vr += count
    return Layout(n, first, counts)


@dataclass(frozen=True)
class Variable:
    """One FMU variable as both model descriptions and the C header see it.

    ``kind`` is ``'Real'`` or ``'Integer'`` (FMI 3.0: ``Float64`` / ``Int32``);
    ``derivative`` the value reference of the state this is the derivative of.
    """

    name: str
    vr: int
    kind: str
    causality: str
    variability: str
    description: str
    unit: str = ""
    initial: str | None = None
    start: float | int | None = None
    min: float | int | None = None
    max: float | int | None = None
    derivative: int | None = None


_AXES_ETA = (
    ("m", "x (north)"),
    ("m", "y (east)"),
    ("m", "z (down)"),
    ("rad", "phi (roll)"),
    ("rad", "theta (pitch)"),
    ("rad", "psi (yaw)"),
)
_AXES_NU = (
    ("m/s", "u (surge)"),
    ("m/s", "v (sway)"),
    ("m/s", "w (heave)"),
    ("rad/s", "p (roll rate)"),
    ("rad/s", "q (pitch rate)"),
    ("rad/s", "r (yaw rate)"),
)
_RATE_UNIT = {"m": "m/s", "rad": "rad/s", "m/s": "m/s2", "rad/s": "rad/s2", "N": "N/s"}


def _parameter_starts(vehicle) -> list[float]:
    """The vehicle's numbers in the order of :func:`parameter_blocks` (row-major)."""
    import numpy as np

    values: list[float] = []
    for block in parameter_blocks(vehicle.n_thrusters):
        if block.name == "position":
            array = vehicle.positions
        elif block.name == "direction":
            array = vehicle.directions
        else:
            array = getattr(vehicle, block.name)
        values.extend(float(v) for v in np.asarray(array, dtype=float).ravel())
    return values


def has_curves(vehicle) -> bool:
    """Whether ``vehicle``'s plant FMU takes ESC commands through measured curves
    (SPEC sec. 10): every thruster carries a curve. A vehicle where only some do is
    refused before an FMU is rendered (:func:`co_sim.scenario.vehicle_file.check_simulatable`)."""
    return bool(vehicle.thrusters) and all(t.curve is not None for t in vehicle.thrusters)


def thruster_input_base(vehicle) -> str:
    """The base name of the thruster inputs of ``vehicle``'s plant FMU: ``"command"`` (the
    ESC commands, in the units of each curve's command column) for a curve vehicle,
    ``"thrust_cmd"`` (N) for one with ideal thrusters. A master writes
    ``ControlOutput.command`` to the first and ``ControlOutput.thrust_cmd`` to the second."""
    return COMMAND_BASE if has_curves(vehicle) else THRUST_CMD_BASE


def thruster_input_names(vehicle) -> tuple[str, ...]:
    """``command[1..n]`` or ``thrust_cmd[1..n]``: :func:`thruster_input_base`, indexed."""
    return indexed_names(thruster_input_base(vehicle), vehicle.n_thrusters)


def _command_description(i: int, curve) -> str:
    low, high = curve.command_range
    dead_low, dead_high = curve.deadband
    return (
        f"ESC command of thruster {i}, in its curve's command units (PWM us for t200_16v): "
        f"thrust and current are the curve's, linear between its rows, 0 N over the "
        f"deadband {dead_low:g}..{dead_high:g}; a command outside the table "
        f"{low:g}..{high:g} is clipped to its ends"
    )


def _curve_inputs(vehicle, lay: Layout, cont: str) -> list[Variable]:
    """The inputs ``command[1..n]`` of a curve vehicle, starting at each curve's neutral."""
    return [
        Variable(f"{COMMAND_BASE}[{i + 1}]", vr, "Real", "input", cont,
                 _command_description(i + 1, thruster.curve), start=float(thruster.curve.neutral))
        for i, (vr, thruster) in enumerate(zip(lay.block("thrust_cmd"), vehicle.thrusters,
                                              strict=True))
    ]  # fmt: skip


def variable_table(vehicle, internal_step: float = 1e-3) -> tuple[Variable, ...]:
    """Every variable of the FMU of ``vehicle`` (a ``ftc_component.vehicle.Vehicle``).

    The physical parameters start at the vehicle's numbers; ``time`` (FMI 3.0
    only) is not listed. Ordered by value reference. A curve vehicle
    (:func:`has_curves`) has the inputs ``command[1..n]`` in place of ``thrust_cmd[1..n]``
    and the parameter ``thrust_scale`` last (SPEC sec. 10).
    """
    n = vehicle.n_thrusters
    curves = has_curves(vehicle)
    without = [i for i, t in enumerate(vehicle.thrusters, start=1) if t.curve is None]
    if without and len(without) < n:
        listed = ", ".join(map(str, without))
        msg = (
            f"vehicle {vehicle.name!r}: thruster(s) {listed} carry no curve while the others "
            "do; a plant FMU takes either ESC commands for every thruster or forces for every "
            "one (SPEC sec. 10)"
        )
        raise FmuBuildError(msg)
    lay = layout(n, curves)
    out: list[Variable] = []
    cont, fixed = "continuous", "fixed"
    if curves:
        out += _curve_inputs(vehicle, lay, cont)
    else:
        for i, vr in enumerate(lay.block("thrust_cmd")):
            out.append(
                Variable(f"thrust_cmd[{i + 1}]", vr, "Real", "input", cont,
                         f"commanded force of thruster {i + 1}", "N", start=0.0)
            )  # fmt: skip
    for i, vr in enumerate(lay.block("efficiency")):
        out.append(
            Variable(f"efficiency[{i + 1}]", vr, "Real", "input", cont,
                     f"delivered fraction of thruster {i + 1} (partial loss)",
                     start=1.0, min=0.0, max=1.0)
        )  # fmt: skip
    for i, vr in enumerate(lay.block("fault")):
        out.append(
            Variable(f"fault[{i + 1}]", vr, "Integer", "input", "discrete",
                     f"fault mode of thruster {i + 1}: 0 healthy, 1 lost propeller, 2 jammed",
                     start=0, min=0, max=2)
        )  # fmt: skip
    for (unit, axis), vr, i in zip(_AXES_ETA, lay.block("eta"), range(N_DOF), strict=True):
        out.append(Variable(f"eta[{i + 1}]", vr, "Real", "output", cont,
                            f"pose, NED frame: {axis}", unit, "calculated"))  # fmt: skip
    for (unit, axis), vr, i in zip(_AXES_NU, lay.block("nu"), range(N_DOF), strict=True):
        out.append(Variable(f"nu[{i + 1}]", vr, "Real", "output", cont,
                            f"body-frame velocity: {axis}", unit, "calculated"))  # fmt: skip
    for i, vr in enumerate(lay.block("thrust")):
        out.append(Variable(f"thrust[{i + 1}]", vr, "Real", "output", cont,
                            f"force delivered by thruster {i + 1}", "N", "calculated"))  # fmt: skip
    for i, vr in enumerate(lay.block("current")):
        out.append(Variable(f"current[{i + 1}]", vr, "Real", "output", cont,
                            f"motor current of thruster {i + 1}", "A", "calculated"))  # fmt: skip
    for (unit, axis), vr, i in zip(_AXES_ETA, lay.block("eta0"), range(N_DOF), strict=True):
        out.append(Variable(f"eta0[{i + 1}]", vr, "Real", "parameter", fixed,
                            f"initial pose: {axis}", unit, "exact", 0.0))  # fmt: skip
    for (unit, axis), vr, i in zip(_AXES_NU, lay.block("nu0"), range(N_DOF), strict=True):
        out.append(Variable(f"nu0[{i + 1}]", vr, "Real", "parameter", fixed,
                            f"initial body velocity: {axis}", unit, "exact", 0.0))  # fmt: skip
    starts = iter(_parameter_starts(vehicle))
    vr = lay.first["params"]
    for block in parameter_blocks(n):
        bound = 0.0 if block.lower == "nonnegative" else None
        for name in block.names:
            out.append(Variable(name, vr, "Real", "parameter", fixed, block.description,
                                block.unit, "exact", next(starts), min=bound))  # fmt: skip
            vr += 1
    out.append(
        Variable("internal_step", lay.first["internal_step"], "Real", "parameter", fixed,
                 "Co-Simulation: step of the internal fixed-step RK4 solver", "s", "exact",
                 float(internal_step))
    )  # fmt: skip
    states = [v for v in out if v.name.startswith(("eta[", "nu["))]
    for state, vr in zip(states, lay.block("der_eta") + lay.block("der_nu"), strict=True):
        out.append(Variable(f"der({state.name})", vr, "Real", "local", cont,
                            f"time derivative of {state.name}", _RATE_UNIT[state.unit],
                            "calculated", derivative=state.vr))  # fmt: skip
    for i, vr in enumerate(lay.block("thrust_lag")):
        out.append(Variable(f"thrust_lag[{i + 1}]", vr, "Real", "local", cont,
                            f"effort of thruster {i + 1} behind its first-order lag; "
                            "a constant, unused state when its tau = 0", "N",
                            "calculated"))  # fmt: skip
    for i, vr in enumerate(lay.block("der_thrust_lag")):
        out.append(Variable(f"der(thrust_lag[{i + 1}])", vr, "Real", "local", cont,
                            f"time derivative of thrust_lag[{i + 1}] (0 when its tau = 0)",
                            "N/s", "calculated",
                            derivative=lay.first["thrust_lag"] + i))  # fmt: skip
    for i, (axis, vr) in enumerate(zip(_AXES_CURRENT, lay.block("current_ned"), strict=True)):
        out.append(Variable(f"current_ned[{i + 1}]", vr, "Real", "input", cont,
                            f"ocean current velocity, NED frame: {axis} (enters C_A and D "
                            "through the relative velocity)", "m/s", start=0.0))  # fmt: skip
    if curves:
        out.append(
            Variable("thrust_scale", lay.first["thrust_scale"], "Real", "parameter", fixed,
                     "factor (> 0) on every thruster curve's thrust in the plant only, e.g. "
                     "0.85 for a sagging battery; the current is the curve's", "", "exact",
                     1.0)
        )  # fmt: skip
    return tuple(out)


_DEFAULT_N = load_vehicle(DEFAULT_VEHICLE).n_thrusters
_DEFAULT = layout(_DEFAULT_N)

N_STATES = _DEFAULT.n_states
"""Model Exchange states: ``eta`` (6), ``nu`` (6), ``thrust_lag`` (8).

The number is fixed by the XML: with every ``tau[i] == 0`` the 8 lag states stay
constant (zero derivative) and are not used.
"""

THRUST_CMD = _DEFAULT.block("thrust_cmd")
"""Inputs ``thrust_cmd[1..8]``: commanded thruster forces (N)."""
EFFICIENCY = _DEFAULT.block("efficiency")
"""Inputs ``efficiency[1..8]``: delivered fraction in [0, 1]."""
FAULT = _DEFAULT.block("fault")
"""Inputs ``fault[1..8]`` (Integer / Int32): 0 healthy, 1 lost propeller, 2 jammed."""
ETA = _DEFAULT.block("eta")
"""Outputs ``eta[1..6]``: pose ``[x, y, z, phi, theta, psi]`` (NED m, rad)."""
NU = _DEFAULT.block("nu")
"""Outputs ``nu[1..6]``: body velocity ``[u, v, w, p, q, r]`` (m/s, rad/s)."""
THRUST = _DEFAULT.block("thrust")
"""Outputs ``thrust[1..8]``: delivered thruster forces (N)."""
CURRENT = _DEFAULT.block("current")
"""Outputs ``current[1..8]``: motor currents (A)."""
ETA0 = _DEFAULT.block("eta0")
"""Parameters ``eta0[1..6]``: initial pose."""
NU0 = _DEFAULT.block("nu0")
"""Parameters ``nu0[1..6]``: initial body velocity."""

PHYSICAL_PARAMETERS = tuple(name for block in parameter_blocks(_DEFAULT_N) for name in block.names)
"""The generic model's parameter entries (``m``, ``r_G[1]``, ..., ``I_stall[8]``), in VR order."""

INTERNAL_STEP = _DEFAULT.first["internal_step"]
"""Parameter ``internal_step`` (s): the Co-Simulation RK4 step."""

PARAMETERS: dict[str, int] = {
    **{name: _DEFAULT.first["params"] + i for i, name in enumerate(PHYSICAL_PARAMETERS)},
    "internal_step": INTERNAL_STEP,
}
"""Scalar parameters by name: the physical parameter entries and ``internal_step``."""

DER_ETA = _DEFAULT.block("der_eta")
"""Locals ``der(eta[1..6])``."""
DER_NU = _DEFAULT.block("der_nu")
"""Locals ``der(nu[1..6])``."""
THRUST_LAG = _DEFAULT.block("thrust_lag")
"""Locals ``thrust_lag[1..8]``: the thruster efforts behind the lag (N)."""
DER_THRUST_LAG = _DEFAULT.block("der_thrust_lag")
"""Locals ``der(thrust_lag[1..8])`` (N/s)."""
CURRENT_NED = _DEFAULT.block("current_ned")
"""Inputs ``current_ned[1..3]``: ocean current velocity, NED frame (m/s); the last VRs."""

THRUST_CMD_NAMES = indexed_names("thrust_cmd", _DEFAULT_N)
EFFICIENCY_NAMES = indexed_names("efficiency", _DEFAULT_N)
FAULT_NAMES = indexed_names("fault", _DEFAULT_N)
ETA_NAMES = indexed_names("eta", N_DOF)
NU_NAMES = indexed_names("nu", N_DOF)
THRUST_NAMES = indexed_names("thrust", _DEFAULT_N)
CURRENT_NAMES = indexed_names("current", _DEFAULT_N)
ETA0_NAMES = indexed_names("eta0", N_DOF)
NU0_NAMES = indexed_names("nu0", N_DOF)
CURRENT_NED_NAMES = indexed_names("current_ned", len(_AXES_CURRENT))
_THRUST_LAG_NAMES = indexed_names("thrust_lag", _DEFAULT_N)

STATE_NAMES = ETA_NAMES + NU_NAMES + _THRUST_LAG_NAMES
"""The Model Exchange continuous states, in the order of the state vector."""

VARIABLES: dict[str, int] = {
    **dict(zip(THRUST_CMD_NAMES, THRUST_CMD, strict=True)),
    **dict(zip(EFFICIENCY_NAMES, EFFICIENCY, strict=True)),
    **dict(zip(FAULT_NAMES, FAULT, strict=True)),
    **dict(zip(ETA_NAMES, ETA, strict=True)),
    **dict(zip(NU_NAMES, NU, strict=True)),
    **dict(zip(THRUST_NAMES, THRUST, strict=True)),
    **dict(zip(CURRENT_NAMES, CURRENT, strict=True)),
    **dict(zip(ETA0_NAMES, ETA0, strict=True)),
    **dict(zip(NU0_NAMES, NU0, strict=True)),
    **PARAMETERS,
    **{f"der({n})": vr for n, vr in zip(ETA_NAMES, DER_ETA, strict=True)},
    **{f"der({n})": vr for n, vr in zip(NU_NAMES, DER_NU, strict=True)},
    **dict(zip(_THRUST_LAG_NAMES, THRUST_LAG, strict=True)),
    **{f"der({n})": vr for n, vr in zip(_THRUST_LAG_NAMES, DER_THRUST_LAG, strict=True)},
    **dict(zip(CURRENT_NED_NAMES, CURRENT_NED, strict=True)),
}
"""Every variable common to FMI 2.0 and 3.0, name -> value reference
(FMI 3.0 adds ``time`` at :data:`VR_TIME`)."""

_NAME_OF = {vr: name for name, vr in VARIABLES.items()}


def variable_name(value_reference: int) -> str:
    """The FMU variable name of ``value_reference``.

    Raises
    ------
    KeyError
        If no variable has this value reference.
    """
    if value_reference == VR_TIME:
        return "time"
    return _NAME_OF[value_reference]
