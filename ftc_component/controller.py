"""The task-space control block of Eq. 12/16 with fault-aware thrust allocation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from .allocation import (
    DEFAULT_ALLOCATOR,
    Allocator,
    ThrustBox,
    allocator_by_name,
    check_feasible,
    validate_psi,
)
from .allocation import (
    WeightedPseudoinverse as _WeightedPseudoinverse,
)
from .angles import wrap_angle
from .axes import FULL_TASK, N_DOF, PITCH_LIMIT_RAD
from .errors import ConfigurationError
from .kinematics import (
    check_pitch,
    kinematics_matrix,
    kinematics_matrix_dot,
)
from .vehicle import Vehicle, VehicleModel, held_task_axes
from .vehicle.source_terms import damping_term, kirchhoff_terms, linear_form, restoring_terms
from .vehicle.thruster_curve import command_map

__all__ = [
    "DEFAULT_WN",
    "DEFAULT_ZETA",
    "INTEGRAL_FRACTION",
    "default_ki",
    "Gains",
    "ControlOutput",
    "TaskSpaceController",
    "wrap_angle",
]

DEFAULT_WN = (2.0, 2.0, 2.0, 10.0, 10.0, 10.0)
"""Natural frequencies (rad/s) of x, y, z, roll, pitch, yaw (SPEC sec. 5)."""

DEFAULT_ZETA = 1.0
"""Damping ratio of every axis (SPEC sec. 5)."""

INTEGRAL_FRACTION = 0.25
"""``Ki = INTEGRAL_FRACTION * wn^3`` per axis for the integral term (:func:`default_ki`).

With ``Kp = wn^2``, ``Kv = 2 wn`` (zeta 1) the error polynomial
``s^3 + 2 wn s^2 + wn^2 s + Ki`` then has its roots at ``-1.42 wn`` and
``(-0.29 +- 0.30j) wn``: damping ratio 0.69 at the least damped pair, Routh's
margin ``Kv Kp / Ki = 8``. A smaller fraction (1/8 puts all three roots on the
real axis, the slowest at ``-0.19 wn``) removes a steady error more slowly; a
larger one (1/2) leaves the pair at damping 0.39. ``ftc-cosim analyze`` reports
the poles and sampled-data bounds of the gains in use."""

_TWO_PI = 2.0 * math.pi
_COS_PITCH_LIMIT = math.cos(PITCH_LIMIT_RAD)


def default_ki(wn=DEFAULT_WN) -> tuple[float, ...]:
    """The integral gains (1/s^3) chosen for natural frequencies ``wn`` (rad/s, (6,)):
    ``INTEGRAL_FRACTION * wn^3`` per axis (2 for ODIN's translational 2 rad/s)."""
    return tuple(INTEGRAL_FRACTION * float(w) ** 3 for w in _axis_vector(wn, "wn"))


def _axis_vector(value, name: str) -> np.ndarray:
    vec = np.array(np.broadcast_to(np.asarray(value, dtype=float), (N_DOF,)))
    if not np.all(np.isfinite(vec)):
        msg = f"{name} must be finite, got {np.asarray(value).tolist()}"
        raise ConfigurationError(msg)
    return vec


@dataclass(frozen=True)
class Gains:
    """Task-space gains per axis x, y, z, phi, theta, psi (Eq. 12, and an integral term).

    Attributes
    ----------
    kp : ndarray, shape (6,)
        Position gains (1/s^2), >= 0.
    kv : ndarray, shape (6,)
        Velocity gains (1/s), >= 0.
    ki : ndarray, shape (6,)
        Integral gains (1/s^3), >= 0; zero (the paper's law) by default. With
        ``Ki > 0`` Eq. 16's bracket gains ``Ki int(e)`` and an axis's error obeys
        ``e^(3) + Kv e'' + Kp e' + Ki e = 0`` (SPEC sec. 9).
    """

    kp: np.ndarray
    kv: np.ndarray
    ki: np.ndarray = field(default_factory=lambda: np.zeros(N_DOF))

    @property
    def has_integral(self) -> bool:
        """True when some axis has ``Ki > 0``."""
        return bool(np.any(self.ki > 0.0))

    def __post_init__(self) -> None:
        for name in ("kp", "kv", "ki"):
            vec = _axis_vector(getattr(self, name), name)
            if np.any(vec < 0.0):
                msg = f"{name} must be >= 0 on every axis, got {vec.tolist()}"
                raise ConfigurationError(msg)
            vec.flags.writeable = False
            object.__setattr__(self, name, vec)

    @classmethod
    def from_natural_frequency(cls, wn, zeta=1.0, ki=0.0) -> Gains:
        """``Kp = wn^2``, ``Kv = 2 zeta wn`` per axis (``wn`` rad/s, scalar or (6,)),
        and the integral gains ``ki`` (1/s^3, scalar or (6,)) as given."""
        w = _axis_vector(wn, "wn")
        z = _axis_vector(zeta, "zeta")
        if np.any(w <= 0.0) or np.any(z <= 0.0):
            msg = f"wn and zeta must be > 0, got wn={w.tolist()}, zeta={z.tolist()}"
            raise ConfigurationError(msg)
        return cls(kp=w * w, kv=2.0 * z * w, ki=_axis_vector(ki, "ki"))

    @classmethod
    def default(cls) -> Gains:
        """SPEC sec. 5: ``wn = 2`` rad/s for x, y, z and 10 rad/s for roll, pitch, yaw; zeta 1."""
        return cls.from_natural_frequency(DEFAULT_WN, DEFAULT_ZETA)


class ControlOutput:
    """One control step's command and diagnostics.

    Attributes
    ----------
    thrust_cmd : ndarray, shape (n,)
        Commanded thruster forces (N); exactly 0 for failed thrusters.
    command : ndarray, shape (n,)
        What the plant's thruster inputs take. For a vehicle whose thrusters carry
        measured curves (SPEC sec. 10) the command of each thruster's curve (its
        unit: us for a PWM table) for ``thrust_cmd``, by the believed curve's
        inverse with deadband compensation (``ThrusterCurve.command``: a non-zero
        thrust maps to the command just outside the deadband, exactly 0 to the
        neutral command). For an ideal vehicle the very object ``thrust_cmd`` (N).
    held_dofs : tuple of int
        Task axes (0..5: x, y, z, phi, theta, psi) the allocation holds.
    beta : ndarray, shape (6,)
        ``S B_dot nu - S B M^-1 zeta`` of Eq. 10 over all six axes (m/s^2, rad/s^2).
    mu : ndarray, shape (6, n)
        ``S B M^-1 E`` of Eq. 10 over all six axes ((m/s^2, rad/s^2) per N).
    unallocated : ndarray, shape (6,)
        ``a - mu F`` on the held axes (m/s^2, rad/s^2); 0 on axes not held.
        Exactly 0 for ``pinv`` and ``pinv_fast``, which solve ``mu F = a``.
    saturated : bool
        Some ``|thrust_cmd|`` would exceed the limit under Eq. 16 (on measured
        curves: leave the step's box, the curves' range within the slew window):
        the saturation-aware allocators then depart from it; with ``pinv`` and
        ``pinv_fast`` it flags that the plant will clip.

    Notes
    -----
    The fast path does not need ``beta`` and ``mu`` to compute the command, so
    it hands over a function that computes them on first access (a co-simulation
    master that never reads them does not pay for them); the values are those
    the direct path computes (tested to 1e-12).
    """

    __slots__ = (
        "thrust_cmd",
        "command",
        "held_dofs",
        "unallocated",
        "saturated",
        "_beta",
        "_mu",
        "_lazy",
    )

    def __init__(
        self, thrust_cmd, held_dofs, beta, mu, unallocated, saturated, lazy=None, command=None
    ):
        self.thrust_cmd = thrust_cmd
        self.command = thrust_cmd if command is None else command
        self.held_dofs = held_dofs
        self.unallocated = unallocated
        self.saturated = saturated
        self._beta = beta
        self._mu = mu
        self._lazy = lazy

    def _resolve(self) -> None:
        self._beta, self._mu = self._lazy()
        self._lazy = None

    @property
    def beta(self) -> np.ndarray:
        """``beta`` of Eq. 10 (6,), m/s^2 and rad/s^2."""
        if self._beta is None:
            self._resolve()
        return self._beta

    @property
    def mu(self) -> np.ndarray:
        """``mu`` of Eq. 10 (6, 8)."""
        if self._mu is None:
            self._resolve()
        return self._mu

    def __repr__(self) -> str:
        command = "" if self.command is self.thrust_cmd else f", command={self.command!r}"
        return (
            f"ControlOutput(thrust_cmd={self.thrust_cmd!r}{command}, "
            f"held_dofs={self.held_dofs!r}, unallocated={self.unallocated!r}, "
            f"saturated={self.saturated!r})"
        )


_PACKED_SHAPE = (5 * N_DOF,)  # step_packed's input: eta, nu, x_d, x_d_dot, x_d_ddot
_ZERO_WRENCH = np.zeros(N_DOF)
_ZERO_WRENCH.flags.writeable = False


_NU = ("u", "v", "w", "p", "q", "r")
_NU_DOT = ("ud", "vd", "wd", "pd", "qd", "rd")


def _model_wrench_source(model: VehicleModel) -> str:
    """The source of ``wrench(cf, sf, ct, st, *nu, *nu_dot) -> (tau, zeta)`` from ``model``.

    ``zeta = C(nu) nu + D(nu) nu + g(eta)`` with ``C`` in Kirchhoff's form of
    ``M`` (``C nu = [n2 x a; n1 x a + n2 x b]``, ``(a; b) = M nu``), ``D`` diagonal
    ``hydro_scale (D_lin + D_quad |nu|)`` and Fossen's ``g`` from ``W``, ``B``,
    ``r_G``, ``r_B``; ``tau = M nu_dot + zeta``. Every constant is a literal of the
    model's value and every product with an entry that is exactly 0 is left out:
    the terms are those of the matrices' sparsity, the same for every vehicle.
    """
    vehicle, hs = model.vehicle, model.hydro_scale
    mass = model.mass.tolist()
    restoring = restoring_terms(vehicle)
    lines = [f"def wrench(cf, sf, ct, st, {', '.join(_NU)}, {', '.join(_NU_DOT)}):"]
    momentum = ("a1", "a2", "a3", "b1", "b2", "b3")
    for i, name in enumerate(momentum):
        lines.append(f"    {name} = {linear_form(zip(mass[i], _NU, strict=True))}")
    coriolis = kirchhoff_terms(_NU, momentum)
    quad = (hs * vehicle.D_quad).tolist()
    lin = (hs * vehicle.D_lin).tolist()
    for i, x in enumerate(_NU):
        parts = [coriolis[i]]
        damping = damping_term(quad[i], lin[i], x)
        if damping:
            parts.append(damping)
        g = linear_form(restoring[i])
        if g != "0.0":
            parts.append(g)
        lines.append(f"    z{i} = {' + '.join(parts)}")
    for i in range(N_DOF):
        inertial = linear_form(zip(mass[i], _NU_DOT, strict=True))
        lines.append(f"    t{i} = {inertial} + z{i}")
    lines.append("    return (t0, t1, t2, t3, t4, t5), (z0, z1, z2, z3, z4, z5)")
    return "\n".join(lines) + "\n"


class _FastVehicle:
    """A :class:`VehicleModel`'s terms for the six-axis fast step, in plain floats.

    ``wrench(cf, sf, ct, st, *nu, *nu_dot) -> (tau, zeta)`` (the cosines and sines of
    roll and pitch, the 6 of ``nu`` and the 6 of ``nu_dot``) is compiled once from the model's
    matrices (:func:`_model_wrench_source`); ``mass_inv`` and ``minv_e``
    (``M^-1`` and ``M^-1 E``) serve the diagnostics ``beta`` and ``mu``.
    """

    def __init__(self, model: VehicleModel):
        self.source = _model_wrench_source(model)
        namespace: dict = {}
        # only float reprs enter the source (linear_form); no name or text of the file
        exec(compile(self.source, "<vehicle fast step>", "exec"), namespace)
        self.wrench = namespace["wrench"]
        self.mass_inv = model.mass_inv
        self.minv_e = model.mass_inv @ model.thruster_config


def _packed(eta, nu, x_d, x_d_dot, x_d_ddot) -> list[float]:
    """The 30 floats ``[eta, nu, x_d, x_d_dot, x_d_ddot]`` the fast path reads."""
    return (
        np.asarray(eta, dtype=float).tolist()
        + np.asarray(nu, dtype=float).tolist()
        + np.asarray(x_d, dtype=float).tolist()
        + np.asarray(x_d_dot, dtype=float).tolist()
        + np.asarray(x_d_ddot, dtype=float).tolist()
    )


def _command(f: list[float], x_dot, kp, kv) -> tuple[float, ...]:
    """``v = x_ddot_d + Kv (x_dot_d - x_dot) + Kp (x_d - x)``, angle errors wrapped.

    ``f`` is the 30 floats ``[eta, nu, x_d, x_d_dot, x_d_ddot]``, ``x_dot`` the
    task-space velocity ``B nu``, ``kp``/``kv`` the six diagonal gains; unrolled
    over the six axes (the per-step hot path).
    """
    (x, y, z, phi, th, ps, _, _, _, _, _, _, xd0, xd1, xd2, xd3, xd4, xd5,
     vd0, vd1, vd2, vd3, vd4, vd5, ad0, ad1, ad2, ad3, ad4, ad5) = f  # fmt: skip
    kp0, kp1, kp2, kp3, kp4, kp5 = kp
    kv0, kv1, kv2, kv3, kv4, kv5 = kv
    xdot0, xdot1, xdot2, xdot3, xdot4, xdot5 = x_dot
    pi, two_pi = math.pi, _TWO_PI  # angles.wrap_angle, inlined on the hot path
    return (
        ad0 + kv0 * (vd0 - xdot0) + kp0 * (xd0 - x),
        ad1 + kv1 * (vd1 - xdot1) + kp1 * (xd1 - y),
        ad2 + kv2 * (vd2 - xdot2) + kp2 * (xd2 - z),
        ad3 + kv3 * (vd3 - xdot3) + kp3 * (pi - (pi - (xd3 - phi)) % two_pi),
        ad4 + kv4 * (vd4 - xdot4) + kp4 * (pi - (pi - (xd4 - th)) % two_pi),
        ad5 + kv5 * (vd5 - xdot5) + kp5 * (pi - (pi - (xd5 - ps)) % two_pi),
    )


def _common_limit(limit: float | np.ndarray) -> float | None:
    """The one limit (N) every thruster shares, or None when they differ."""
    values = np.ravel(np.asarray(limit, dtype=float))
    first = float(values[0])
    return first if bool(np.all(values == first)) else None


def _checked_limit(limit, n_thrusters: int) -> float | np.ndarray:
    """A scalar limit as a float, per-thruster limits as a read-only (n,) array (N, > 0)."""
    try:
        values = None if isinstance(limit, (bool, str)) else np.asarray(limit, dtype=float)
    except (TypeError, ValueError):
        values = None
    if (
        values is None
        or values.shape not in ((), (n_thrusters,))
        or not (np.all(np.isfinite(values)) and np.all(values > 0.0))
    ):
        msg = f"thrust_limit must be a finite number > 0 N or {n_thrusters} of them, got {limit!r}"
        raise ConfigurationError(msg)
    if values.shape == ():
        return float(values)
    values = values.copy()
    values.flags.writeable = False
    return values


def _frozen_array(values) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.flags.writeable = False
    return array


def _curve_bounds(vehicle: Vehicle, thrust_limit) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lower, upper)`` (n each, N) of a curve vehicle's allocation box, None when ideal.

    Each thruster's believed curve's range ``[F(min command), F(max command)]``
    (SPEC sec. 10), intersected with ``[-thrust_limit_i, thrust_limit_i]`` when a
    limit is given.

    Raises
    ------
    ConfigurationError
        When some thrusters carry a curve and others do not (naming those without).
    """
    curves = vehicle.curves
    if all(curve is None for curve in curves):
        return None
    missing = [i + 1 for i, curve in enumerate(curves) if curve is None]
    if missing:
        msg = (
            f"vehicle {vehicle.name!r}: thruster(s) {missing} have no curve while the others "
            "do; a vehicle's thrusters are all ideal or all on measured curves (SPEC sec. 10)"
        )
        raise ConfigurationError(msg)
    lower = np.array([curve.thrust_range[0] for curve in curves])
    upper = np.array([curve.thrust_range[1] for curve in curves])
    if thrust_limit is not None:
        limit = np.broadcast_to(_checked_limit(thrust_limit, len(curves)), lower.shape)
        lower, upper = np.maximum(lower, -limit), np.minimum(upper, limit)
    return _frozen_array(lower), _frozen_array(upper)


def _checked_period(period) -> float | None:
    """The control period (s) of the slew window, a finite number > 0, or None."""
    if period is None:
        return None
    if isinstance(period, bool) or not isinstance(period, (int, float)):
        msg = f"period must be a number of seconds > 0, got {period!r}"
        raise ConfigurationError(msg)
    if not (math.isfinite(period) and period > 0.0):
        msg = f"period must be a finite number of seconds > 0, got {period!r}"
        raise ConfigurationError(msg)
    return float(period)


class TaskSpaceController:
    """Eq. 16: ``F = Psi mu^T (mu Psi mu^T)^-1 [(x_ddot_d - beta) + Kv e_dot + Kp e]``.

    The task is ``x = S eta`` with ``S`` the held axes (all six unless graceful
    degradation drops some); ``mu = S B M^-1 E`` and
    ``beta = S B_dot nu - S B M^-1 zeta`` (Eq. 10) use the controller's model of
    the vehicle, whose ``M_A``, ``C_A`` and ``D`` are scaled by ``hydro_scale``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (SPEC sec. 8; ODIN is ``odin.toml``): the model is Fossen's on it
        (:class:`~ftc_component.vehicle.VehicleModel`), with its ``n`` thrusters.
    gains : Gains, optional
        ``Gains.default()`` when omitted.
    hydro_scale : float, optional
        Factor on the model's ``M_A``, ``C_A``, ``D`` (Case 2: 1.25), > 0.
    allocator : str or Allocator, optional
        A name of :data:`allocation.ALLOCATOR_NAMES` (looked up in the
        registry) or an :class:`allocation.Allocator`. ``pinv``: Eq. 16
        evaluated directly in task space; ``pinv_fast``: the same through the
        cached weighted pseudoinverse of the constant ``E``
        (``tau = M B^-1 (v - B_dot nu) + zeta``, ``F = E_Psi^+ tau``);
        ``redistributed`` / ``box_qp``: Eq. 16 whenever it is within
        ``thrust_limit``, else :func:`allocate_redistributed` /
        :func:`allocate_box_qp`.
    degrade : bool, optional
        False: a fault set leaving the six-axis task infeasible raises
        ``InfeasibleTaskError`` (the paper has no answer). True: the first
        feasible task of :data:`~ftc_component.vehicle.DEGRADATION_ORDER` is held.
    anti_windup : bool, optional
        Stop the integral term's integration after a saturated step (True, the
        default); False integrates regardless (for comparison only: the
        integrator then winds up while the thrusters cannot deliver).
    thrust_limit : float or array_like, shape (n,), optional
        Per-thruster limit (N) of the saturation-aware allocators;
        the vehicle's :attr:`Vehicle.allocation_limit` by default,
        ``min(max_forward, max_reverse)`` of
        each thruster (the allocators keep ``|F_i| <= limit_i``, a symmetric box:
        the smaller side bounds both). For a vehicle on measured curves (SPEC
        sec. 10) the box is each believed curve's asymmetric range
        ``[F(min command), F(max command)]`` (:attr:`thrust_bounds`), intersected
        with ``[-thrust_limit_i, thrust_limit_i]`` when a limit is given.
    period : float, optional
        The control period ``h`` (s) of the slew window. A curve vehicle's thruster
        with ``slew`` (N/s) is kept by the saturation-aware allocators within
        ``slew * h`` of its last allocated thrust (the window intersected with
        its box; a failed thruster keeps its box, as it is held at 0). Without
        ``period``, ``h`` is the time since the previous step (none at the first).

    Attributes
    ----------
    allocator : Allocator
        The allocator the controller was built with (read-only).
    allocator_name : str
        Its public name.
    thrust_bounds : tuple of ndarray or None
        ``(lower, upper)`` (n each, N, read-only) of a curve vehicle's box; None for
        an ideal vehicle (whose box is ``[-thrust_limit, thrust_limit]``).
    curves : tuple of ThrusterCurve or None
        The believed curves of a curve vehicle (``command`` inverts them), None for
        an ideal vehicle.

    Notes
    -----
    How a step allocates is read from the allocator's properties, never from
    its name: with ``uses_constant_e_fast_path`` the six-axis step goes through
    the cached pseudoinverse of ``E``, and with ``handles_saturation`` a step
    whose answer exceeds ``thrust_limit`` is re-allocated by
    :meth:`Allocator.allocate` on ``mu``; otherwise every step calls
    :meth:`Allocator.allocate` on ``mu``. The six-axis fast step evaluates
    ``B``, ``B_dot nu`` and ``zeta`` in plain floats and multiplies by the
    pseudoinverse cached per ``psi``. With fewer held axes ``mu`` is no longer
    ``T E`` with ``T`` square, and every allocator works on ``mu`` directly.
    The fast step's model terms are unrolled once from the vehicle's matrices
    (:class:`_FastVehicle`: ``M``, Kirchhoff's ``C`` from
    ``M nu``, the diagonal ``D``, Fossen's ``g``; the products with entries that are
    exactly 0 left out), the same law in plain floats for every vehicle (tested
    against the numpy path).

    A vehicle on measured curves takes the same law; only the box (asymmetric,
    and with ``slew`` a window around the last thrust) and the output's
    ``command`` (the curves' inverse) differ. An ideal vehicle's step is the one
    above, untouched.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        *,
        gains: Gains | None = None,
        hydro_scale: float = 1.0,
        allocator: str | Allocator = DEFAULT_ALLOCATOR,
        degrade: bool = False,
        thrust_limit: float | None = None,
        anti_windup: bool = True,
        period: float | None = None,
    ):
        if not isinstance(allocator, Allocator):
            allocator = allocator_by_name(allocator)
        if not (math.isfinite(hydro_scale) and hydro_scale > 0.0):
            msg = f"hydro_scale must be a finite number > 0, got {hydro_scale!r}"
            raise ConfigurationError(msg)
        if not isinstance(vehicle, Vehicle):
            msg = f"the controller's model needs a Vehicle, got {type(vehicle).__name__}"
            raise ConfigurationError(msg)
        self.model = VehicleModel(vehicle, hydro_scale)
        default_limit = vehicle.allocation_limit
        self.vehicle = vehicle
        self.n_thrusters = int(self.model.thruster_config.shape[1])
        self.gains = Gains.default() if gains is None else gains
        if not isinstance(self.gains, Gains):
            msg = f"gains must be a Gains instance, got {type(self.gains).__name__}"
            raise ConfigurationError(msg)
        self.hydro_scale = float(hydro_scale)
        self._allocator = allocator
        # The allocator's properties, read once: the per-step branches test these bools.
        self._fast_path = allocator.uses_constant_e_fast_path
        self._handles_saturation = allocator.handles_saturation
        self.degrade = bool(degrade)
        self.thrust_limit = _checked_limit(
            default_limit if thrust_limit is None else thrust_limit, self.n_thrusters
        )
        self.thrust_bounds = _curve_bounds(vehicle, thrust_limit)
        self.curves = None if self.thrust_bounds is None else vehicle.curves
        # the curves' inverse on plain floats, and the box's ends as floats when every
        # thruster shares them (the per-step test of a curve vehicle's fast step)
        self._commands = None if self.curves is None else command_map(self.curves)
        self._common_bounds = None
        if self.thrust_bounds is not None:
            low, high = (_common_limit(bound) for bound in self.thrust_bounds)
            if low is not None and high is not None:
                self._common_bounds = (low, high)
        slew = [t.slew for t in vehicle.thrusters]
        # the slew window's rates (N/s; inf where a thruster has none), None when no
        # thruster has one (an ideal vehicle never has)
        self._slew = (
            None
            if self.curves is None or all(rate is None for rate in slew)
            else np.array([math.inf if rate is None else float(rate) for rate in slew])
        )
        self.period = _checked_period(period)
        self._fv = _FastVehicle(self.model)
        self._limit_all = _common_limit(self.thrust_limit)
        self._mass = self.model.mass
        self._mass_inv = self.model.mass_inv
        self._config = self.model.thruster_config
        self._minv_e = self._mass_inv @ self._config
        self._kp = tuple(float(k) for k in self.gains.kp)
        self._kv = tuple(float(k) for k in self.gains.kv)
        self._integral_on = self.gains.has_integral
        self.anti_windup = bool(anti_windup)
        self._pinv = _WeightedPseudoinverse(self._config)
        self.reset()

    @property
    def allocator(self) -> Allocator:
        """The allocator this controller was built with."""
        return self._allocator

    @property
    def allocator_name(self) -> str:
        """The allocator's public name (a value of :data:`allocation.ALLOCATOR_NAMES`)."""
        return self._allocator.name

    def reset(self) -> None:
        """Forget the fault belief and the last command (a fresh controller)."""
        self._psi_key: bytes | None = None
        self._psi = np.ones(self.n_thrusters)
        self._held: tuple[int, ...] = FULL_TASK
        self.integral = np.zeros(N_DOF)  # int(e) dt per task axis (m s, rad s)
        self._t_integrated: float | None = None
        # set by the first step's belief update (the key above matches no psi), so a
        # vehicle whose healthy thrusters cannot hold all six axes builds too
        self._pinv_matrix: np.ndarray | None = None
        self.last_output: ControlOutput | None = None
        # a curve vehicle's box of the step under way (its slew window, when any)
        self._box: ThrustBox | None = None
        if self.thrust_bounds is not None:
            self._box = ThrustBox(*self.thrust_bounds)
        self._t_last: float | None = None

    def _update_fault_belief(self, psi: np.ndarray) -> None:
        weights = validate_psi(psi, self.n_thrusters)
        if self.degrade:
            held = held_task_axes(self.vehicle, weights)
        else:
            check_feasible(self._config, weights, FULL_TASK)
            held = FULL_TASK
        self._psi = weights.copy()
        if held != self._held:
            self.integral[:] = 0.0  # a new task starts its integral afresh
        self._held = held
        if held == FULL_TASK:
            self._pinv_matrix = self._pinv.pinv(self._psi)
        self._psi_key = psi.tobytes()

    def step(
        self,
        t: float,
        eta_meas: np.ndarray,
        nu_meas: np.ndarray,
        x_d: np.ndarray,
        x_d_dot: np.ndarray,
        x_d_ddot: np.ndarray,
        psi: np.ndarray,
    ) -> ControlOutput:
        """One control step: thrust commands for the measured state and reference.

        Parameters
        ----------
        t : float
            Time (s); the law itself is time-invariant.
        eta_meas : ndarray, shape (6,)
            Measured pose (NED m, rad).
        nu_meas : ndarray, shape (6,)
            Measured body velocity (m/s, rad/s).
        x_d, x_d_dot, x_d_ddot : ndarray, shape (6,)
            Task-space reference and its derivatives.
        psi : ndarray, shape (n,)
            Fault belief, the diagonal of ``Psi`` in [0, 1].

        Raises
        ------
        InfeasibleTaskError
            With ``degrade=False`` when ``psi`` leaves the six-axis task
            infeasible, or when no task can be held.
        KinematicSingularityError
            When the measured pitch reaches the Euler singularity.
        """
        psi = np.asarray(psi, dtype=float)
        if psi.tobytes() != self._psi_key:
            self._update_fault_belief(psi)
        if self._integral_on:
            x_d_ddot = self._integrate(t, eta_meas, x_d, x_d_ddot)
        if self._slew is not None:
            self._slew_window(t)
        if not self._fast_path or self._held != FULL_TASK:
            out = self._step_direct(eta_meas, nu_meas, x_d, x_d_dot, x_d_ddot)
        else:
            out = self._step_fast(_packed(eta_meas, nu_meas, x_d, x_d_dot, x_d_ddot))
        self.last_output = out
        return out

    def step_packed(self, t: float, packed: np.ndarray, psi: np.ndarray) -> ControlOutput:
        """:meth:`step` with its five vector inputs in one contiguous (30,) array.

        ``packed = [eta_meas, nu_meas, x_d, x_d_dot, x_d_ddot]`` (the layout of
        the co-simulation log's step record), read in one call: a master's fast
        path. Gives exactly what :meth:`step` gives (tested bit for bit).
        """
        v = np.asarray(packed, dtype=float)
        if v.shape != _PACKED_SHAPE:
            msg = f"packed must hold 30 values (eta, nu, x_d, x_d_dot, x_d_ddot), got {v.shape}"
            raise ConfigurationError(msg)
        psi = np.asarray(psi, dtype=float)
        if psi.tobytes() != self._psi_key:
            self._update_fault_belief(psi)
        if self._integral_on:
            v = v.copy()
            v[24:30] = self._integrate(t, v[0:6], v[12:18], v[24:30])
        if self._slew is not None:
            self._slew_window(t)
        if not self._fast_path or self._held != FULL_TASK:
            out = self._step_direct(v[0:6], v[6:12], v[12:18], v[18:24], v[24:30])
        else:
            out = self._step_fast(v.tolist())
        self.last_output = out
        return out

    def _slew_window(self, t: float) -> None:
        """This step's box: each curve's range within ``slew * h`` of the last thrust.

        ``h`` is :attr:`period`, else the time since the previous step (the first
        step then has the curves' box only). The last thrust is first clipped into
        the curve's range (a ``pinv`` answer may lie beyond it), so the window
        always meets the range; a failed thruster (``psi = 0``) keeps the whole
        range (it is held at 0).
        """
        t = float(t)
        h = self.period
        if h is None:
            h = None if self._t_last is None else t - self._t_last
        self._t_last = t
        lower, upper = self.thrust_bounds
        if h is None or not h > 0.0:
            self._box = ThrustBox(lower, upper)
            return
        last = self.last_output
        previous = np.zeros(self.n_thrusters) if last is None else last.thrust_cmd
        previous = np.minimum(np.maximum(previous, lower), upper)
        reach = self._slew * h
        failed = self._psi == 0.0
        low = np.where(failed, lower, np.maximum(lower, previous - reach))
        high = np.where(failed, upper, np.minimum(upper, previous + reach))
        self._box = ThrustBox(low, high)

    def _curve_output(self, thrust, held, beta, mu, unallocated, saturated, lazy=None):
        """A curve vehicle's :class:`ControlOutput`: its ``command`` the believed curves'
        inverse (deadband-compensated) of ``thrust`` (N)."""
        command = np.array(self._commands(thrust.tolist()))
        return ControlOutput(thrust, held, beta, mu, unallocated, saturated, lazy, command)

    def _integrate(self, t: float, eta_meas, x_d, x_d_ddot) -> np.ndarray:
        """Advance ``int(e)`` to ``t`` and return ``x_ddot_d + Ki int(e)`` (Eq. 16's bracket).

        ``e = x_d - x`` (angles wrapped) is integrated by the rectangle rule over
        the time since the last step, on the held axes only, and not at all after
        a saturated step (anti-windup: the allocation could not deliver the
        command, so the error is not the integrator's to remove). The integral
        restarts at 0 when the held axes change (:meth:`_update_fault_belief`).
        """
        held = self._held
        last = self.last_output
        dt = 0.0 if self._t_integrated is None else float(t) - self._t_integrated
        self._t_integrated = float(t)
        wound = self.anti_windup and last is not None and last.saturated
        if dt > 0.0 and not wound:
            error = np.asarray(x_d, dtype=float) - np.asarray(eta_meas, dtype=float)
            error[3:] = wrap_angle(error[3:])
            rows = list(held)
            self.integral[rows] += dt * error[rows]
        return np.asarray(x_d_ddot, dtype=float) + self.gains.ki * self.integral

    def _step_fast(self, f: list[float]) -> ControlOutput:
        """The m = 6 fast path of a vehicle: ``tau = M B^-1 (v - B_dot nu) + zeta``.

        In plain floats on the 30 floats ``[eta, nu, x_d, x_d_dot, x_d_ddot]``:
        the kinematics (``J1``, ``B nu``, ``B_dot nu``; inlined: the per-step hot path),
        ``B^-1`` in closed form and the model terms of :class:`_FastVehicle`, then
        ``F = E_Psi^+ tau``.
        """
        (x, y, z, phi, th, ps, u, v, w, p, q, r, xd0, xd1, xd2, xd3, xd4, xd5,
         vd0, vd1, vd2, vd3, vd4, vd5, ad0, ad1, ad2, ad3, ad4, ad5) = f  # fmt: skip
        cf, sf = math.cos(phi), math.sin(phi)
        ct, st = math.cos(th), math.sin(th)
        cp, sp = math.cos(ps), math.sin(ps)
        if not ct > _COS_PITCH_LIMIT:
            check_pitch(th)
        tt = st / ct
        r11, r12, r13 = cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st
        r21, r22, r23 = sp * ct, cp * cf + sp * st * sf, -cp * sf + sp * cf * st
        r31, r32, r33 = -st, ct * sf, ct * cf
        sq_cr = sf * q + cf * r
        cq_sr = cf * q - sf * r
        phid = p + tt * sq_cr
        psd = sq_cr / ct
        ox, oy, oz = q * w - r * v, r * u - p * w, p * v - q * u
        ct2 = ct * ct
        bdn = (
            r11 * ox + r12 * oy + r13 * oz,
            r21 * ox + r22 * oy + r23 * oz,
            r31 * ox + r32 * oy + r33 * oz,
            phid * tt * cq_sr + cq_sr * sq_cr / ct2,
            -phid * sq_cr,
            phid * cq_sr / ct + cq_sr * st * sq_cr / ct2,
        )
        # the command of _command, unrolled here: x_dot = B nu, angle errors wrapped
        kp0, kp1, kp2, kp3, kp4, kp5 = self._kp
        kv0, kv1, kv2, kv3, kv4, kv5 = self._kv
        pi, two_pi = math.pi, _TWO_PI
        c0 = ad0 + kv0 * (vd0 - (r11 * u + r12 * v + r13 * w)) + kp0 * (xd0 - x)
        c1 = ad1 + kv1 * (vd1 - (r21 * u + r22 * v + r23 * w)) + kp1 * (xd1 - y)
        c2 = ad2 + kv2 * (vd2 - (r31 * u + r32 * v + r33 * w)) + kp2 * (xd2 - z)
        c3 = ad3 + kv3 * (vd3 - phid) + kp3 * (pi - (pi - (xd3 - phi)) % two_pi)
        c4 = ad4 + kv4 * (vd4 - cq_sr) + kp4 * (pi - (pi - (xd4 - th)) % two_pi)
        c5 = ad5 + kv5 * (vd5 - psd) + kp5 * (pi - (pi - (xd5 - ps)) % two_pi)
        b0, b1, b2, b3, b4, b5 = bdn
        w0, w1, w2, w3, w4, w5 = c0 - b0, c1 - b1, c2 - b2, c3 - b3, c4 - b4, c5 - b5
        trig = (cf, sf, ct, st)
        j1 = (r11, r12, r13, r21, r22, r23, r31, r32, r33)
        # nu_dot_des = B^-1 (v - B_dot nu), B^-1 = blockdiag(J1^T, J2^-1).
        tau, zeta = self._fv.wrench(
            cf, sf, ct, st, u, v, w, p, q, r,
            r11 * w0 + r21 * w1 + r31 * w2,
            r12 * w0 + r22 * w1 + r32 * w2,
            r13 * w0 + r23 * w1 + r33 * w2,
            w3 - st * w5,
            cf * w4 + sf * ct * w5,
            -sf * w4 + cf * ct * w5,
        )  # fmt: skip
        thrust = self._pinv_matrix @ np.array(tau)
        if self._box is not None:
            return self._fast_curve(thrust, (c0, c1, c2, c3, c4, c5), trig, j1, bdn, zeta)
        limit = self.thrust_limit
        bound = self._limit_all
        if bound is None:
            saturated = bool(np.any(np.abs(thrust) > limit))
        else:
            forces = thrust.tolist()
            saturated = max(forces) > bound or min(forces) < -bound
        diagnostics = partial(self._fast_diagnostics, trig, j1, bdn, zeta)
        if saturated and self._handles_saturation:
            beta, mu = diagnostics()
            demand = np.array([c0, c1, c2, c3, c4, c5]) - beta
            res = self._allocator.allocate(mu, demand, self._psi, limit, task_axes=FULL_TASK)
            return ControlOutput(res.thrust, FULL_TASK, beta, mu, res.unallocated, res.saturated)
        return ControlOutput(thrust, FULL_TASK, None, None, _ZERO_WRENCH, saturated, diagnostics)

    def _fast_curve(self, thrust, command, trig, j1, bdn, zeta) -> ControlOutput:
        """The end of :meth:`_step_fast` for a curve vehicle: its box, then the inverse."""
        forces = thrust.tolist()
        bounds = self._common_bounds
        if bounds is not None and self._slew is None:
            saturated = min(forces) < bounds[0] or max(forces) > bounds[1]
        else:
            low, high = self._box
            saturated = not all(
                lo <= f <= hi for f, lo, hi in zip(forces, low.tolist(), high.tolist(), strict=True)
            )
        diagnostics = partial(self._fast_diagnostics, trig, j1, bdn, zeta)
        if saturated and self._handles_saturation:
            beta, mu = diagnostics()
            demand = np.array(command) - beta
            res = self._allocator.allocate(mu, demand, self._psi, self._box, task_axes=FULL_TASK)
            return self._curve_output(
                res.thrust, FULL_TASK, beta, mu, res.unallocated, res.saturated
            )
        command = np.array(self._commands(forces))
        return ControlOutput(
            thrust, FULL_TASK, None, None, _ZERO_WRENCH, saturated, diagnostics, command
        )

    def _fast_diagnostics(self, trig, j1, bdn, zeta):
        """``(beta, mu)`` of Eq. 10 from the vehicle fast step's floats.

        ``beta = B_dot nu - B M^-1 zeta``, ``mu = B M^-1 E``.
        """
        cf, sf, ct, st = trig
        tt = st / ct
        b = np.zeros((N_DOF, N_DOF))
        b.flat[_B_FLAT] = (*j1, 1.0, sf * tt, cf * tt, cf, -sf, sf / ct, cf / ct)
        fv = self._fv
        beta = np.array(bdn) - b @ (fv.mass_inv @ np.array(zeta))
        return beta, b @ fv.minv_e

    def _step_direct(self, eta_meas, nu_meas, x_d, x_d_dot, x_d_ddot) -> ControlOutput:
        eta = np.asarray(eta_meas, dtype=float)
        nu = np.asarray(nu_meas, dtype=float)
        b = kinematics_matrix(eta)
        b_dot = kinematics_matrix_dot(eta, nu)
        zeta = self.model.nonlinear_forces(eta, nu)
        mu = b @ self._minv_e
        beta = b_dot @ nu - b @ (self._mass_inv @ zeta)
        packed = _packed(eta, nu, x_d, x_d_dot, x_d_ddot)
        cmd = np.array(_command(packed, (b @ nu).tolist(), self._kp, self._kv))
        demand = cmd - beta
        axes = self._held
        rows = list(axes)
        box = self.thrust_limit if self._box is None else self._box
        res = self._allocator.allocate(mu[rows], demand[rows], self._psi, box, task_axes=axes)
        unallocated = np.zeros(N_DOF)
        unallocated[rows] = res.unallocated
        if self._box is not None:
            return self._curve_output(res.thrust, axes, beta, mu, unallocated, res.saturated)
        return ControlOutput(res.thrust, axes, beta, mu, unallocated, res.saturated)


_B_FLAT = np.array([0, 1, 2, 6, 7, 8, 12, 13, 14, 21, 22, 23, 28, 29, 34, 35])
"""Flat indices of ``J1`` (rows 0-2, cols 0-2) and ``J2`` (rows 3-5, cols 3-5) in ``B``."""
