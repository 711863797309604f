"""A vehicle: rigid body, hydrodynamics and thrusters, validated (SPEC sec. 8)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..axes import N_DOF
from ..errors import ConfigurationError
from .thruster_curve import ThrusterCurve
from .validation import (
    added_mass_matrix,
    check_inertia_about_gravity_centre,
    check_mass_conditioning,
    check_plausible,
    check_thruster_count,
    finite_array,
    free_text,
    inertia_matrix,
    nonnegative_array,
    nonnegative_number,
    plain_name,
    positive_number,
    rigid_body_mass,
    unit_fraction,
    unit_vector,
)

__all__ = ["Thruster", "Vehicle", "check_deadband", "MAX_ARDUSUB_MOTOR", "check_ardusub_motor"]
__all__ += ["DEFAULT_LOST_CURRENT_FRACTION", "check_curve_limit"]

DEFAULT_LOST_CURRENT_FRACTION = 0.1
"""The fraction of its curve's current a thruster with a lost propeller draws (SPEC sec. 10).

A motor's current is its no-load current plus the load torque over its torque constant;
the propeller's hydrodynamic torque is nearly all of a thruster's load, so without it the
motor (an unloaded motor, a lost propeller, a broken shaft) draws its no-load current and
the bare rotor's drag in water, which also grows with speed. For a T200-class motor that is
some 5 % of the loaded current; 0.1 is an estimate (not measured) on the high side, so the
fault detector is shown the smaller drop (90 % of the expected current, not 95 %) and its
margin is not flattered. A vehicle file states its own with ``lost_current_fraction``."""

MAX_ARDUSUB_MOTOR = 8
"""Highest ArduSub motor number (``SERVOn_FUNCTION`` 33..40 drive motors 1..8, SPEC sec. 12)."""


def _checked(name: str, check: Callable[..., Any], *args: Any) -> Any:
    """``check(*args)``, its ``ConfigurationError`` prefixed with the field ``name``."""
    try:
        return check(*args)
    except ConfigurationError as exc:
        msg = f"{name}: {exc}"
        raise ConfigurationError(msg) from None


def _plausible(name: str, check: Callable[..., Any], *args: Any) -> Any:
    """:func:`_checked`, then the value checked plausible (``PLAUSIBLE[name]``)."""
    value = _checked(name, check, *args)
    _checked(name, check_plausible, name, value)
    return value


def check_ardusub_motor(value: Any) -> int | None:
    """``value`` as an ArduSub motor number (an int in 1..:data:`MAX_ARDUSUB_MOTOR`), or None.

    Raises
    ------
    ConfigurationError
        For a bool, a non-integer or a number out of range.
    """
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        msg = f"must be an integer ArduSub motor number 1..{MAX_ARDUSUB_MOTOR}, got {value!r}"
        raise ConfigurationError(msg)
    if not 1 <= int(value) <= MAX_ARDUSUB_MOTOR:
        msg = f"must be an ArduSub motor number 1..{MAX_ARDUSUB_MOTOR}, got {int(value)}"
        raise ConfigurationError(msg)
    return int(value)


def check_deadband(deadband: float, max_forward: float, max_reverse: float) -> None:
    """Raise unless the deadband (N) is below both thrust limits (N).

    A deadband at or above a limit would leave the thruster unable to push that way.
    """
    if deadband >= min(max_forward, max_reverse):
        msg = (
            f"must be below both thrust limits (max_forward {max_forward!r} N, "
            f"max_reverse {max_reverse!r} N), got {deadband!r} N"
        )
        raise ConfigurationError(msg)


def check_curve_limit(name: str, value: float | None, curve: ThrusterCurve) -> float:
    """The limit ``name`` (``max_forward`` or ``max_reverse``, N) of a thruster with ``curve``.

    A curve's ends are its thruster's limits: ``max_forward = F(max command)``,
    ``max_reverse = -F(min command)``. ``value`` None (not given) is that; a given value
    must equal it exactly, so that a vehicle cannot state one box and push another.

    Raises
    ------
    ConfigurationError
        For a value that differs from the curve's.
    """
    low, high = curve.thrust_range
    limit = high if name == "max_forward" else -low
    if value is not None and value != limit:
        end = "last" if name == "max_forward" else "first"
        msg = (
            f"must equal the curve's limit, {limit!r} N (its {end} row's thrust), or be "
            f"omitted (a thruster with a curve takes its limits from it), got {value!r}"
        )
        raise ConfigurationError(msg)
    return limit


_REPLACED_BY_CURVE = {
    "I_idle": "the curve's current replaces I_idle + k_I |F|",
    "k_I": "the curve's current replaces I_idle + k_I |F|",
    "deadband": "the curve's zero interval is the deadband, in command units",
}
"""The fields of an ideal thruster a curve replaces (0, unused, with a curve), and why."""


@dataclass(frozen=True, eq=False)
class Thruster:
    """One thruster: where it sits, which way it pushes, its limits and current model.

    Body frame about the origin CO: x forward, y starboard, z down.

    Attributes
    ----------
    position : ndarray, shape (3,)
        ``r_i``, where the thrust acts (m).
    direction : ndarray, shape (3,)
        ``d_i``, the unit direction of positive thrust.
    max_forward, max_reverse : float
        Largest thrust along ``+d_i`` and along ``-d_i`` (N, > 0; may differ).
    deadband : float
        Commands below this magnitude give no thrust (N, >= 0; 0 is none).
    tau : float
        First-order lag time constant (s, >= 0; 0 is an ideal thruster).
    I_idle, k_I, I_stall : float
        Motor current model (SPEC sec. 2): idle current (A), slope (A/N),
        stall current of a jammed thruster (A); each >= 0.
    ardusub_motor : int or None
        The ArduSub motor (1..8, AP_Motors6DOF's numbering; SPEC sec. 12) that drives
        this thruster, for reading dive logs; None when not stated. A positive ArduSub
        output pushes along ``-d_i``.
    curve : ThrusterCurve or None
        The measured curve (SPEC sec. 10): command -> thrust and current. With a curve,
        ``max_forward`` and ``max_reverse`` must be the curve's ends (see
        :func:`check_curve_limit`; :meth:`from_curve` fills them), the curve's current
        replaces ``I_idle + k_I |F|`` (``I_idle`` and ``k_I`` must be 0, unused) and its
        zero interval is the deadband (``deadband`` must be 0). None: an ideal thruster.
    slew : float or None
        Largest rate of change of the thrust (N/s, finite, > 0; only with a curve);
        None is no limit.
    lost_current_fraction : float
        With a curve: the fraction (0..1) of the curve's current at the command that the
        motor draws with its propeller lost (:data:`DEFAULT_LOST_CURRENT_FRACTION`).
        Unused without a curve (a lost propeller then draws ``I_idle``).

    Notes
    -----
    A vehicle's thrusters carry curves all or none: the plant FMU of a curve vehicle takes
    ESC commands (``command[k]``) and the controller inverts the curves it believes.
    """

    position: np.ndarray
    direction: np.ndarray
    max_forward: float
    max_reverse: float
    I_idle: float
    k_I: float
    I_stall: float
    deadband: float = 0.0
    tau: float = 0.0
    ardusub_motor: int | None = None
    curve: ThrusterCurve | None = None
    slew: float | None = None
    lost_current_fraction: float = DEFAULT_LOST_CURRENT_FRACTION

    @classmethod
    def from_curve(
        cls, position: Any, direction: Any, curve: ThrusterCurve, I_stall: float, **options: Any
    ) -> Thruster:
        """A thruster on ``curve``: its limits the curve's ends, no linear current model.

        ``options`` are the other fields (``tau``, ``slew``, ``lost_current_fraction``,
        ``ardusub_motor``).
        """
        return cls(
            position=position,
            direction=direction,
            max_forward=check_curve_limit("max_forward", None, curve),
            max_reverse=check_curve_limit("max_reverse", None, curve),
            I_idle=0.0,
            k_I=0.0,
            I_stall=I_stall,
            curve=curve,
            **options,
        )

    def _curve_values(self, values: dict[str, Any]) -> None:
        """Check the curve, ``slew`` and ``lost_current_fraction`` into ``values``."""
        curve = self.curve
        if curve is not None and not isinstance(curve, ThrusterCurve):
            msg = f"curve: must be a ThrusterCurve or None, got {type(curve).__name__}"
            raise ConfigurationError(msg)
        values["lost_current_fraction"] = _checked(
            "lost_current_fraction", unit_fraction, self.lost_current_fraction
        )
        if self.slew is not None:
            if curve is None:
                msg = "slew: applies to a thruster with a curve (SPEC sec. 10); this has none"
                raise ConfigurationError(msg)
            values["slew"] = _plausible("slew", positive_number, self.slew)
        if curve is None:
            return
        for name in ("max_forward", "max_reverse"):
            _checked(name, check_curve_limit, name, values[name], curve)
        for name, reason in _REPLACED_BY_CURVE.items():
            if values[name] != 0.0:
                msg = f"{name}: must be 0 with a curve ({reason}), got {values[name]!r}"
                raise ConfigurationError(msg)

    def __post_init__(self) -> None:
        values = {
            "position": _plausible("position", finite_array, self.position, (3,)),
            "direction": _checked("direction", unit_vector, self.direction),
        }
        for name in ("max_forward", "max_reverse"):
            values[name] = _plausible(name, positive_number, getattr(self, name))
        for name in ("I_idle", "k_I", "I_stall", "deadband", "tau"):
            values[name] = _plausible(name, nonnegative_number, getattr(self, name))
        _checked(
            "deadband",
            check_deadband,
            values["deadband"],
            values["max_forward"],
            values["max_reverse"],
        )
        values["ardusub_motor"] = _checked("ardusub_motor", check_ardusub_motor, self.ardusub_motor)
        self._curve_values(values)
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @property
    def wrench_direction(self) -> np.ndarray:
        """``[d_i; r_i x d_i]`` (6,): the body wrench (N, N m) of 1 N of this thruster."""
        return np.concatenate([self.direction, np.cross(self.position, self.direction)])

    def as_dict(self) -> dict[str, Any]:
        """Plain data (lists and floats), the layout of a vehicle file's thruster table.

        A thruster with a curve gives it as a table (``{rows, neutral}``) and leaves out
        the fields the curve replaces (``deadband``, ``I_idle``, ``k_I``); a thruster
        without one gives exactly the keys it always has.
        """
        if self.curve is not None:
            return self._curve_dict()
        return {
            "position": self.position.tolist(),
            "direction": self.direction.tolist(),
            "max_forward": self.max_forward,
            "max_reverse": self.max_reverse,
            "deadband": self.deadband,
            "tau": self.tau,
            "I_idle": self.I_idle,
            "k_I": self.k_I,
            "I_stall": self.I_stall,
        } | ({} if self.ardusub_motor is None else {"ardusub_motor": self.ardusub_motor})

    def _curve_dict(self) -> dict[str, Any]:
        curve = self.curve
        return {
            "position": self.position.tolist(),
            "direction": self.direction.tolist(),
            "max_forward": self.max_forward,
            "max_reverse": self.max_reverse,
            "tau": self.tau,
            "I_stall": self.I_stall,
            "curve": {"rows": [list(row) for row in curve.rows], "neutral": curve.neutral},
            "lost_current_fraction": self.lost_current_fraction,
        } | (
            ({} if self.slew is None else {"slew": self.slew})
            | ({} if self.ardusub_motor is None else {"ardusub_motor": self.ardusub_motor})
        )


def _thruster_array(thrusters: tuple[Thruster, ...], name: str) -> np.ndarray:
    array = np.array([getattr(t, name) for t in thrusters], dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Vehicle:
    """An over-actuated vehicle, validated: the one description every model reads.

    SI units, body frame about the origin CO (x forward, y starboard, z down).
    Arrays are stored read-only; compare two vehicles by :meth:`as_dict`.

    Attributes
    ----------
    name : str
        What the vehicle is called (``odin``, ``bluerov2_heavy``, ...).
    m : float
        Mass (kg, > 0).
    r_G : ndarray, shape (3,)
        Centre of gravity (m).
    I_O : ndarray, shape (3, 3)
        Inertia tensor about CO (kg m^2), symmetric positive definite; 3 numbers
        are taken as its diagonal.
    V : float
        Displaced volume (m^3, > 0).
    r_B : ndarray, shape (3,)
        Centre of buoyancy (m).
    rho : float
        Water density (kg/m^3, > 0).
    g : float
        Gravity (m/s^2, > 0).
    M_A : ndarray, shape (6, 6)
        Added mass, symmetric positive semi-definite; 6 numbers are its diagonal
        (Fossen's ``-X_udot, ..., -N_rdot``).
    D_lin, D_quad : ndarray, shape (6,)
        Linear (N s/m, N m s) and quadratic (N s^2/m^2, N m s^2) damping, each >= 0:
        ``D(nu) = diag(D_lin) + diag(D_quad * |nu|)``.
    thrusters : tuple of Thruster
        At least one.
    description : str
        Free text: the source of the numbers, their caveats.

    Raises
    ------
    ConfigurationError
        Naming the field, for a name that is not plain (the rule of scenario
        names, :func:`~.validation.plain_name`), a description with control
        characters (:func:`~.validation.free_text`), a wrong shape, a non-finite
        or implausible value (:data:`~.validation.PLAUSIBLE`), a non-positive
        mass, volume, density or gravity, an inertia or added mass that is not
        (semi-)definite, a mass matrix too ill-conditioned to invert
        (:data:`~.validation.MAX_MASS_CONDITION`), negative damping, an invalid
        thruster, or more than :data:`~.validation.MAX_THRUSTERS` of them.
    """

    name: str
    m: float
    r_G: np.ndarray
    I_O: np.ndarray
    V: float
    r_B: np.ndarray
    rho: float
    g: float
    M_A: np.ndarray
    D_lin: np.ndarray
    D_quad: np.ndarray
    thrusters: tuple[Thruster, ...]
    description: str = field(default="")

    def __post_init__(self) -> None:
        _checked("name", plain_name, self.name)
        _checked("description", free_text, self.description)
        values: dict[str, Any] = {}
        for name in ("m", "V", "rho", "g"):
            values[name] = _plausible(name, positive_number, getattr(self, name))
        values["r_G"] = _plausible("r_G", finite_array, self.r_G, (3,))
        values["r_B"] = _plausible("r_B", finite_array, self.r_B, (3,))
        values["I_O"] = _checked("I_O", inertia_matrix, self.I_O)
        _checked(
            "I_O", check_inertia_about_gravity_centre, values["m"], values["r_G"], values["I_O"]
        )
        values["M_A"] = _checked("M_A", added_mass_matrix, self.M_A)
        mass = rigid_body_mass(values["m"], values["r_G"], values["I_O"]) + values["M_A"]
        _checked("M_A", check_mass_conditioning, mass)
        values["D_lin"] = _plausible("D_lin", nonnegative_array, self.D_lin, N_DOF)
        values["D_quad"] = _plausible("D_quad", nonnegative_array, self.D_quad, N_DOF)
        thrusters = tuple(self.thrusters) if isinstance(self.thrusters, Sequence) else None
        if not thrusters:
            msg = f"thrusters: must list at least one Thruster, got {self.thrusters!r}"
            raise ConfigurationError(msg)
        _checked("thrusters", check_thruster_count, len(thrusters))
        wrong = [i for i, t in enumerate(thrusters) if not isinstance(t, Thruster)]
        if wrong:
            msg = f"thrusters: entries {wrong} are not Thruster objects"
            raise ConfigurationError(msg)
        motors = [t.ardusub_motor for t in thrusters if t.ardusub_motor is not None]
        repeated = sorted({m for m in motors if motors.count(m) > 1})
        if repeated:
            owners = [
                [i + 1 for i, t in enumerate(thrusters) if t.ardusub_motor == m] for m in repeated
            ]
            msg = (
                f"thrusters: ardusub_motor must be unique within a vehicle; motors {repeated} "
                f"are given to thrusters {owners}"
            )
            raise ConfigurationError(msg)
        values["thrusters"] = thrusters
        for name, value in values.items():
            object.__setattr__(self, name, value)

    # --- thrusters as arrays --------------------------------------------------------
    @property
    def n_thrusters(self) -> int:
        """Number of thrusters ``n``."""
        return len(self.thrusters)

    @property
    def positions(self) -> np.ndarray:
        """Thruster positions ``r_i`` (n x 3, m)."""
        return np.array([t.position for t in self.thrusters])

    @property
    def directions(self) -> np.ndarray:
        """Thruster unit directions ``d_i`` (n x 3)."""
        return np.array([t.direction for t in self.thrusters])

    @property
    def max_forward(self) -> np.ndarray:
        """Largest thrust of each thruster along ``+d_i`` (n, N)."""
        return _thruster_array(self.thrusters, "max_forward")

    @property
    def max_reverse(self) -> np.ndarray:
        """Largest thrust of each thruster along ``-d_i`` (n, N, positive numbers)."""
        return _thruster_array(self.thrusters, "max_reverse")

    @property
    def thrust_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` (n each, N): ``-max_reverse <= F_i <= max_forward``."""
        return -self.max_reverse, self.max_forward

    @property
    def allocation_limit(self) -> np.ndarray:
        """``min(max_forward_i, max_reverse_i)`` of each thruster (n, N).

        The symmetric box ``|F_i| <= limit_i`` the saturation-aware allocators
        keep: the smaller side of each thruster bounds both.
        """
        array = np.minimum(self.max_forward, self.max_reverse)
        array.setflags(write=False)
        return array

    @property
    def deadband(self) -> np.ndarray:
        """Deadband of each thruster (n, N)."""
        return _thruster_array(self.thrusters, "deadband")

    @property
    def tau(self) -> np.ndarray:
        """Lag time constant of each thruster (n, s)."""
        return _thruster_array(self.thrusters, "tau")

    @property
    def I_idle(self) -> np.ndarray:
        """Idle current of each thruster (n, A)."""
        return _thruster_array(self.thrusters, "I_idle")

    @property
    def k_I(self) -> np.ndarray:
        """Current slope of each thruster (n, A/N)."""
        return _thruster_array(self.thrusters, "k_I")

    @property
    def I_stall(self) -> np.ndarray:
        """Stall current of each thruster (n, A)."""
        return _thruster_array(self.thrusters, "I_stall")

    @property
    def curves(self) -> tuple[ThrusterCurve | None, ...]:
        """Each thruster's measured curve, None for an ideal thruster (n)."""
        return tuple(t.curve for t in self.thrusters)

    @property
    def has_curves(self) -> bool:
        """Whether any thruster carries a measured curve (SPEC sec. 10)."""
        return any(t.curve is not None for t in self.thrusters)

    # --- rigid body -----------------------------------------------------------------
    @property
    def weight(self) -> float:
        """``W = m g`` (N)."""
        return self.m * self.g

    @property
    def buoyancy(self) -> float:
        """``B = rho g V`` (N), evaluated as ``V rho g``."""
        return self.V * self.rho * self.g

    def as_dict(self) -> dict[str, Any]:
        """Plain data (lists, floats, strings), the layout of a vehicle file."""
        return {
            "name": self.name,
            "description": self.description,
            "rigid_body": {
                "m": self.m,
                "r_G": self.r_G.tolist(),
                "I_O": self.I_O.tolist(),
                "V": self.V,
                "r_B": self.r_B.tolist(),
                "rho": self.rho,
                "g": self.g,
            },
            "hydrodynamics": {
                "M_A": self.M_A.tolist(),
                "D_lin": self.D_lin.tolist(),
                "D_quad": self.D_quad.tolist(),
            },
            "thrusters": [t.as_dict() for t in self.thrusters],
        }
