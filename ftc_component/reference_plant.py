"""A pure-Python plant of any vehicle with the FMU's fixed-step RK4, for cross-checks."""

from __future__ import annotations

import math

import numpy as np

from .axes import N_DOF, PITCH_LIMIT_RAD
from .errors import ConfigurationError
from .faults import FAULT_HEALTHY, FAULT_JAMMED, FAULT_LOST_PROPELLER
from .kinematics import check_pitch, kinematics_matrix
from .thrusters import (
    commanded_effort,
    delivered_thrust,
    motor_current,
    validate_efficiency,
    validate_fault_modes,
)
from .vehicle import ThrusterCurve, Vehicle, VehicleModel
from .vehicle.source_terms import damping_term, kirchhoff_terms, linear_form, restoring_terms

__all__ = [
    "substep_count",
    "checked_thrust_scale",
    "curve_targets",
    "curve_motor_current",
    "PlantField",
    "plant_derivative",
    "ReferencePlant",
]


def substep_count(step: float, internal_step: float) -> int:
    """Number of equal RK4 substeps the plant takes over a communication step.

    ``ceil(step / internal_step)`` with a relative slack of 1e-9, so a 10 ms step
    at a 1 ms internal step is exactly 10 substeps. The FMU uses the same rule.
    """
    return max(1, math.ceil(step / internal_step * (1.0 - 1e-9)))


def _curves_of(vehicle: Vehicle) -> tuple[ThrusterCurve, ...] | None:
    """Every thruster's curve, or None for a vehicle of ideal thrusters.

    Raises
    ------
    ConfigurationError
        For a vehicle where only some thrusters carry a curve (naming those without).
    """
    curves = vehicle.curves
    if all(c is None for c in curves):
        return None
    without = [i for i, c in enumerate(curves, start=1) if c is None]
    if without:
        msg = (
            f"thruster(s) {', '.join(map(str, without))} of {vehicle.name} carry no curve "
            "while the others do: the plant takes ESC commands for every thruster or forces "
            "for every one (SPEC sec. 10)"
        )
        raise ConfigurationError(msg)
    return tuple(curves)


def checked_thrust_scale(thrust_scale: float, vehicle: Vehicle) -> float:
    """``thrust_scale`` as a float when it is finite and > 0, and 1 unless ``vehicle``'s
    thrusters carry curves (SPEC sec. 10: the factor acts on the curves' thrust).

    Raises
    ------
    ConfigurationError
        Otherwise, naming the value.
    """
    value = float(thrust_scale)
    if not (math.isfinite(value) and value > 0.0):
        msg = f"thrust_scale must be a finite number > 0, got {thrust_scale!r}"
        raise ConfigurationError(msg)
    if value != 1.0 and not vehicle.has_curves:
        msg = (
            f"thrust_scale {value!r} scales the thrust of measured curves (SPEC sec. 10); "
            f"{vehicle.name}'s thrusters have none"
        )
        raise ConfigurationError(msg)
    return value


def curve_targets(
    curves: tuple[ThrusterCurve, ...], command: np.ndarray, thrust_scale: float = 1.0
) -> np.ndarray:
    """``thrust_scale * curve_k(command_k)`` (n, N): the thrust each command settles to.

    The plant FMU's arithmetic (``fmu_src/model/model.c``): each curve's forward map (linear
    between rows, clipped at the table's ends, exactly 0 over the deadband), then the factor.
    """
    return np.array(
        [thrust_scale * cv.thrust(float(c)) for cv, c in zip(curves, command, strict=True)]
    )


def curve_motor_current(vehicle: Vehicle, command: np.ndarray, fault: np.ndarray) -> np.ndarray:
    """Motor current (A) of each thruster of a curve vehicle at its command (SPEC sec. 10).

    The curve's current at the command when healthy or degraded (``efficiency`` and
    ``thrust_scale`` do not change it); with a lost propeller (mode 1) the thruster's
    ``lost_current_fraction`` of it (an unloaded motor); jammed (mode 2) ``I_stall`` while
    the command lies outside the deadband (the ESC drives the stalled motor), the table's
    current inside it. As the plant FMU computes it.
    """
    out = np.empty(vehicle.n_thrusters)
    for k, (thruster, c, mode) in enumerate(zip(vehicle.thrusters, command, fault, strict=True)):
        curve = thruster.curve
        table = curve.current(float(c))
        if mode == FAULT_LOST_PROPELLER:
            out[k] = thruster.lost_current_fraction * table
        elif mode == FAULT_JAMMED:
            out[k] = thruster.I_stall if curve.thrust(float(c)) != 0.0 else table
        else:
            out[k] = table
    return out


class PlantField:
    """The plant's vector field: Fossen's model behind the plant FMU's thruster model.

    The state is ``[eta, nu]`` (NED m, rad; body m/s, rad/s) followed by the
    effort (N) of each thruster with a first-order lag (:attr:`lagged`, in
    order). A thruster's effort ``u_i`` is its lag state, or without a lag its
    command after the deadband and the limits (``sat``); it delivers
    ``efficiency_i u_i`` when healthy and 0 in fault modes 1 and 2, and its lag
    follows ``(sat(cmd_i) - u_i) / tau_i``. In an ocean current ``v_c`` (NED m/s)
    the relative velocity ``nu_r = nu - [J1(eta)^T v_c; 0]`` enters ``C_A`` and
    ``D`` (SPEC sec. 9), as in the plant FMU's C model (``fmu_src/model/model.c``).

    A vehicle whose thrusters carry measured curves (SPEC sec. 10) takes ESC commands
    (the curves' units) in place of forces: a thruster settles to ``thrust_scale *
    curve(command)`` (:func:`curve_targets`) instead of ``sat(cmd)``, its lag's rate is
    clamped to ``+-slew`` when it has a slew limit, ``d u / dt = clamp((T - u) / tau,
    -slew, slew)``, and its current is :func:`curve_motor_current` (the composition the C
    model documents at its top).

    Parameters
    ----------
    model : VehicleModel
        The plant's (true) model: its ``thruster_config``, ``mass_inv`` and
        ``nonlinear_forces(eta, nu, current_ned)``, and its vehicle's thrusters.
    thrust_scale : float, optional
        A curve vehicle's factor on every curve's thrust (a sagging battery); 1 by default.
    """

    def __init__(self, model: VehicleModel, thrust_scale: float = 1.0):
        self.model = model
        self.vehicle = model.vehicle
        self.n_thrusters = int(model.thruster_config.shape[1])
        taus = np.asarray(self.vehicle.tau, dtype=float)
        self.lagged = np.flatnonzero(taus > 0.0)
        self._taus = taus[self.lagged]
        self._all_lagged = self.lagged.size == self.n_thrusters
        self.n_states = 2 * N_DOF + self.lagged.size
        self.curves = _curves_of(self.vehicle)
        self.thrust_scale = checked_thrust_scale(thrust_scale, self.vehicle)
        slew = [0.0 if t.slew is None else float(t.slew) for t in self.vehicle.thrusters]
        self._slew = np.array(slew)[self.lagged]
        self._slewed = bool(np.any(self._slew > 0.0))
        unlagged = [i + 1 for i in range(self.n_thrusters) if slew[i] > 0.0 and taus[i] <= 0.0]
        if unlagged:
            msg = (
                f"thruster(s) {', '.join(map(str, unlagged))} of {self.vehicle.name} have a "
                "slew limit but no lag (tau = 0): the plant's slew limit bounds the rate of "
                "the thrust lag, so it needs tau > 0"
            )
            raise ConfigurationError(msg)

    def commanded_effort(self, thrust_cmd: np.ndarray) -> np.ndarray:
        """The thrust each held input settles to (n, N): ``sat(cmd)``, each command after
        its deadband and its limits, or a curve vehicle's :func:`curve_targets`."""
        if self.curves is not None:
            return curve_targets(self.curves, thrust_cmd, self.thrust_scale)
        return commanded_effort(self.vehicle, thrust_cmd)

    def effort(self, state: np.ndarray, thrust_cmd: np.ndarray) -> np.ndarray:
        """Each thruster's effort ``u`` (n, N) in ``state`` under the commands (n, N)."""
        if self._all_lagged:
            return state[2 * N_DOF :]
        return self._effort_toward(state, self.commanded_effort(thrust_cmd))

    def _effort_toward(self, state: np.ndarray, target: np.ndarray) -> np.ndarray:
        """:meth:`effort` given the settled thrusts ``target`` of the held commands."""
        if self._all_lagged:
            return state[2 * N_DOF :]
        if not self.lagged.size:
            return target
        effort = target.copy()
        effort[self.lagged] = state[2 * N_DOF :]
        return effort

    def motor_current(
        self, effort: np.ndarray, fault: np.ndarray, thrust_cmd: np.ndarray | None = None
    ) -> np.ndarray:
        """Each thruster's motor current (A) for its effort (N) and fault mode; a curve
        vehicle's from its commands ``thrust_cmd`` (:func:`curve_motor_current`)."""
        if self.curves is not None:
            if thrust_cmd is None:
                msg = "a curve vehicle's motor current needs the commands"
                raise ConfigurationError(msg)
            return curve_motor_current(self.vehicle, thrust_cmd, fault)
        return motor_current(effort, fault, self.vehicle)

    def __call__(
        self,
        state: np.ndarray,
        thrust_cmd: np.ndarray,
        fault: np.ndarray,
        efficiency: np.ndarray,
        current_ned: np.ndarray | None = None,
    ) -> np.ndarray:
        """The derivative of ``state`` for the held inputs of SPEC sec. 3 (and 9).

        Raises
        ------
        KinematicSingularityError
            When evaluated at ``|theta|`` at the Euler singularity.
        """
        target = self.commanded_effort(thrust_cmd)
        return self.derivative_toward(state, target, fault, efficiency, current_ned)

    def derivative_toward(
        self,
        state: np.ndarray,
        target: np.ndarray,
        fault: np.ndarray,
        efficiency: np.ndarray,
        current_ned: np.ndarray | None = None,
    ) -> np.ndarray:
        """:meth:`__call__` given ``target = commanded_effort(commands)`` (n, N), the
        thrusts the held commands settle to: an integrator computes it once per held
        input, not at every evaluation (the same numbers).
        """
        model = self.model
        eta, nu = state[:N_DOF], state[N_DOF : 2 * N_DOF]
        effort = self._effort_toward(state, target)
        tau = model.thruster_config @ delivered_thrust(effort, fault, efficiency)
        check_pitch(float(eta[4]))
        eta_dot = kinematics_matrix(eta) @ nu
        nu_dot = model.mass_inv @ (tau - model.nonlinear_forces(eta, nu, current_ned))
        if not self.lagged.size:
            return np.concatenate([eta_dot, nu_dot])
        lag_dot = (target[self.lagged] - effort[self.lagged]) / self._taus
        if self._slewed:
            slew = self._slew
            lag_dot = np.where(slew > 0.0, np.clip(lag_dot, -slew, slew), lag_dot)
        return np.concatenate([eta_dot, nu_dot, lag_dot])


_NU = ("u", "v", "w", "p", "q", "r")
_NU_R = ("ur", "vr", "wr", "p", "q", "r")  # relative to the water: only the linear part moves

_SAFE_PITCH = 1.5
"""|theta| (rad) below which :func:`~ftc_component.kinematics.check_pitch` cannot raise
(``cos(1.5) = 0.07 > cos(PITCH_LIMIT_RAD)``): the fast field calls it only beyond."""

if not math.cos(_SAFE_PITCH) > math.cos(PITCH_LIMIT_RAD):  # pragma: no cover - a constant
    raise AssertionError("_SAFE_PITCH must lie inside the pitch limit")


def _field_source(field: PlantField, in_current: bool) -> str:
    """The source of ``derivative(s, tgt, gain, cn, ce, cd) -> tuple`` of ``field``.

    ``s`` is the plant state ``[eta, nu, lagged efforts]``, ``tgt`` the thrust each held
    command settles to (n, N), ``gain`` each thruster's ``efficiency`` when healthy and
    0 otherwise, ``(cn, ce, cd)`` the current (NED m/s; read only when ``in_current``).
    The terms of :meth:`PlantField.derivative_toward` in the same order of operations,
    each constant a literal of the model's value (products with an exact 0 left out):
    ``E`` and ``M^-1`` unrolled, Kirchhoff's ``C_RB`` and ``C_A`` from the momenta of
    ``M_RB`` and ``M_A``, the diagonal ``D`` and Fossen's ``g``.
    """
    model, vehicle = field.model, field.vehicle
    n, lagged = field.n_thrusters, field.lagged.tolist()
    lag_of = {k: j for j, k in enumerate(lagged)}
    hs = model.hydro_scale
    lags = [f"l{j}" for j in range(len(lagged))]
    efforts = [f"l{lag_of[k]}" if k in lag_of else f"t{k}" for k in range(n)]
    lines = ["def derivative(s, tgt, gain, cn, ce, cd):"]
    lines.append(
        f"    x, y, z, phi, th, ps, u, v, w, p, q, r, {''.join(x + ', ' for x in lags)}= s"
    )
    lines.append(f"    {''.join(f't{k}, ' for k in range(n))}= tgt")
    lines.append(f"    {''.join(f'g{k}, ' for k in range(n))}= gain")
    for k in range(n):
        lines.append(f"    d{k} = g{k} * {efforts[k]}")
    config = model.thruster_config.tolist()
    for i in range(N_DOF):
        row = zip(config[i], (f"d{k}" for k in range(n)), strict=True)
        lines.append(f"    w{i} = {linear_form(row)}")
    lines += [
        f"    if not -{_SAFE_PITCH!r} < th < {_SAFE_PITCH!r}:",
        "        check_pitch(th)",
        "    cf, sf = cos(phi), sin(phi)",
        "    ct, st, tt = cos(th), sin(th), tan(th)",
        "    cp, sp = cos(ps), sin(ps)",
        "    r11, r12, r13 = cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st",
        "    r21, r22, r23 = sp * ct, cp * cf + sp * st * sf, -cp * sf + sp * cf * st",
        "    r31, r32, r33 = -st, ct * sf, ct * cf",
        "    e0 = r11 * u + r12 * v + r13 * w",
        "    e1 = r21 * u + r22 * v + r23 * w",
        "    e2 = r31 * u + r32 * v + r33 * w",
        "    e3 = p + sf * tt * q + cf * tt * r",
        "    e4 = cf * q - sf * r",
        "    e5 = sf / ct * q + cf / ct * r",
    ]
    if in_current:  # nu_r = nu - [J1^T v_c; 0]
        lines += [
            "    ur = u - (r11 * cn + r21 * ce + r31 * cd)",
            "    vr = v - (r12 * cn + r22 * ce + r32 * cd)",
            "    wr = w - (r13 * cn + r23 * ce + r33 * cd)",
        ]
    relative = _NU_R if in_current else _NU
    rigid, added = model.rigid_body_mass.tolist(), model.added_mass.tolist()
    rigid_momentum = ("ra1", "ra2", "ra3", "rb1", "rb2", "rb3")
    added_momentum = ("aa1", "aa2", "aa3", "ab1", "ab2", "ab3")
    for i, (a, b) in enumerate(zip(rigid_momentum, added_momentum, strict=True)):
        lines.append(f"    {a} = {linear_form(zip(rigid[i], _NU, strict=True))}")
        lines.append(f"    {b} = {linear_form(zip(added[i], relative, strict=True))}")
    if in_current:  # C_RB(nu) nu + C_A(nu_r) nu_r
        coriolis = [
            f"({rigid_term}) + ({added_term})"
            for rigid_term, added_term in zip(
                kirchhoff_terms(_NU, rigid_momentum),
                kirchhoff_terms(_NU_R, added_momentum),
                strict=True,
            )
        ]
    else:  # (C_RB(nu) + C_A(nu)) nu: the matrices' sum, then the product
        momentum = ("a1", "a2", "a3", "b1", "b2", "b3")
        for name in momentum:
            lines.append(f"    {name} = r{name} + a{name}")
        coriolis = list(kirchhoff_terms(_NU, momentum))
    restoring = restoring_terms(vehicle)
    quad = (hs * vehicle.D_quad).tolist()
    lin = (hs * vehicle.D_lin).tolist()
    for i, x in enumerate(relative):
        parts = [f"({coriolis[i]})"]
        damping = damping_term(quad[i], lin[i], x)
        if damping:
            parts.append(damping)
        g = linear_form(restoring[i])
        if g != "0.0":
            parts.append(f"({g})")
        lines.append(f"    f{i} = {' + '.join(parts)}")
        lines.append(f"    h{i} = w{i} - f{i}")
    inverse = model.mass_inv.tolist()
    h = [f"h{i}" for i in range(N_DOF)]
    for i in range(N_DOF):
        lines.append(f"    n{i} = {linear_form(zip(inverse[i], h, strict=True))}")
    taus = field._taus.tolist()
    slews = field._slew.tolist()
    for j, k in enumerate(lagged):
        lines.append(f"    k{j} = (t{k} - l{j}) / {taus[j]!r}")
        if slews[j] > 0.0:  # np.clip(rate, -slew, slew)
            cap = slews[j]
            lines.append(
                f"    k{j} = {cap!r} if k{j} > {cap!r} else (-{cap!r} if k{j} < -{cap!r} else k{j})"
            )
    out = [f"e{i}" for i in range(N_DOF)] + [f"n{i}" for i in range(N_DOF)]
    out += [f"k{j}" for j in range(len(lagged))]
    lines.append(f"    return ({', '.join(out)})")
    return "\n".join(lines) + "\n"


class _FastField:
    """:meth:`PlantField.derivative_toward` in plain floats, compiled once per vehicle.

    ``still(s, tgt, gain, cn, ce, cd)`` (no current) and ``drift(...)`` (in a current)
    from :func:`_field_source`; :meth:`gains` turns the held fault modes and
    efficiencies into the ``gain`` both take.
    """

    def __init__(self, field: PlantField):
        self.sources = (_field_source(field, False), _field_source(field, True))
        compiled = []
        for source in self.sources:
            # only float reprs and fixed names enter the source; no text of the vehicle file
            namespace = {
                "cos": math.cos,
                "sin": math.sin,
                "tan": math.tan,
                "check_pitch": check_pitch,
            }
            exec(compile(source, "<plant fast field>", "exec"), namespace)
            compiled.append(namespace["derivative"])
        self.still, self.drift = compiled

    @staticmethod
    def gains(fault: np.ndarray, efficiency: np.ndarray) -> list[float]:
        """Each thruster's factor on its effort: ``efficiency`` when healthy, else 0."""
        return [
            float(e) if m == FAULT_HEALTHY else 0.0
            for m, e in zip(
                np.asarray(fault).tolist(), np.asarray(efficiency).tolist(), strict=True
            )
        ]

    def derivative(self, state, target, fault, efficiency, current_ned=None) -> tuple:
        """:meth:`PlantField.derivative_toward`'s numbers as a tuple of floats."""
        gain = self.gains(fault, efficiency)
        s = np.asarray(state, dtype=float).tolist()
        tgt = np.asarray(target, dtype=float).tolist()
        if current_ned is None or not np.any(np.asarray(current_ned) != 0.0):
            return self.still(s, tgt, gain, 0.0, 0.0, 0.0)
        cn, ce, cd = np.asarray(current_ned, dtype=float).tolist()
        return self.drift(s, tgt, gain, cn, ce, cd)


def plant_derivative(
    state: np.ndarray,
    thrust_cmd: np.ndarray,
    fault: np.ndarray,
    efficiency: np.ndarray,
    model: VehicleModel,
    current_ned: np.ndarray | None = None,
) -> np.ndarray:
    """Derivative of the plant state ``[eta, nu, efforts of the lagged thrusters]``.

    One evaluation of :class:`PlantField` (build one to evaluate it many times).

    Parameters
    ----------
    state : ndarray
        ``eta`` (6, NED m and rad), ``nu`` (6, body m/s and rad/s) and the efforts
        (N) of the thrusters with a lag (:attr:`PlantField.lagged`).
    thrust_cmd, fault, efficiency : ndarray
        The plant inputs of SPEC sec. 3, held over the step.
    model : VehicleModel
        The plant's (true) model.
    current_ned : array_like, optional
        The ocean current (3,, NED m/s); None or zero: none.
    """
    return PlantField(model)(state, thrust_cmd, fault, efficiency, current_ned)


def _checked_current(current_ned) -> np.ndarray | None:
    """``current_ned`` as a read-only (3,) array of finite m/s, or None for no current."""
    if current_ned is None:
        return None
    try:
        values = np.array(current_ned, dtype=float)
    except (TypeError, ValueError):
        values = None
    if values is None or values.shape != (3,) or not np.all(np.isfinite(values)):
        msg = (
            f"current_ned must be 3 finite velocities (north, east, down; m/s), got {current_ned!r}"
        )
        raise ConfigurationError(msg)
    if not np.any(values != 0.0):
        return None
    values.flags.writeable = False
    return values


class ReferencePlant:
    """A vehicle integrated with classical RK4 at a fixed internal step.

    Mirrors the FMU's Co-Simulation interface: set inputs, ``do_step``, read
    outputs. Time is ``t0 + n h`` as passed by the caller, never accumulated.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (SPEC sec. 8) on Fossen's model, with its ``n`` thrusters,
        their limits, deadbands, lags and current models.
    internal_step : float, optional
        RK4 step (s), 1 ms by default, as the FMU's ``internal_step`` parameter.
    eta0, nu0 : array_like, optional
        Initial pose (NED m, rad) and body velocity (m/s, rad/s).
    thrust_scale : float, optional
        A curve vehicle's factor on every curve's thrust (SPEC sec. 10), 1 by default.

    Notes
    -----
    A curve vehicle's inputs are ESC commands (the plant FMU's ``command[1..n]``), which
    start at each curve's neutral command; an ideal vehicle's are forces (N), from 0.

    The RK4 loop runs on plain floats through a field compiled once from the vehicle's
    matrices (``_FastField``: :meth:`PlantField.derivative_toward`'s terms unrolled, about
    10x faster per evaluation), one array per step; the private ``_fast=False`` runs it on
    :attr:`field`, the numpy reference, instead (tests hold the two equal to rounding).
    """

    def __init__(
        self,
        vehicle: Vehicle,
        internal_step: float = 1e-3,
        eta0: np.ndarray | None = None,
        nu0: np.ndarray | None = None,
        thrust_scale: float = 1.0,
        _fast: bool = True,
    ):
        if not (internal_step > 0.0 and math.isfinite(internal_step)):
            msg = f"internal_step must be a positive number of seconds, got {internal_step!r}"
            raise ConfigurationError(msg)
        if not isinstance(vehicle, Vehicle):
            msg = f"the reference plant needs a Vehicle, got {type(vehicle).__name__}"
            raise ConfigurationError(msg)
        self.model = VehicleModel(vehicle)
        self.vehicle = vehicle
        self.field = PlantField(self.model, thrust_scale)
        # the plain-float field of the RK4 loop; None: the numpy one (the reference)
        self._fast = _FastField(self.field) if _fast else None
        self.n_thrusters = self.field.n_thrusters
        self.internal_step = float(internal_step)
        self.state = np.zeros(self.field.n_states)
        if eta0 is not None:
            self.state[:6] = eta0
        if nu0 is not None:
            self.state[6:12] = nu0
        check_pitch(float(self.state[4]))
        n = self.n_thrusters
        curves = self.field.curves
        self.thrust_cmd = (
            np.zeros(n) if curves is None else np.array([float(c.neutral) for c in curves])
        )
        self.fault = np.zeros(n, dtype=np.int64)
        self.efficiency = np.ones(n)
        self.current_ned: np.ndarray | None = None

    def set_inputs(
        self,
        thrust_cmd: np.ndarray,
        fault: np.ndarray | None = None,
        efficiency: np.ndarray | None = None,
    ) -> None:
        """Set the held inputs: commands (N; a curve vehicle's ESC commands), fault modes,
        efficiencies."""
        n = self.n_thrusters
        cmd = np.asarray(thrust_cmd, dtype=float)
        if cmd.shape != (n,) or not np.all(np.isfinite(cmd)):
            what = "forces" if self.field.curves is None else "commands"
            msg = f"thrust_cmd must be {n} finite {what}, got {cmd!r}"
            raise ConfigurationError(msg)
        self.thrust_cmd = cmd.copy()
        if fault is not None:
            self.fault = validate_fault_modes(fault, n)
        if efficiency is not None:
            self.efficiency = validate_efficiency(efficiency, n)

    def set_current(self, current_ned: np.ndarray | None) -> None:
        """Set the held ocean current ``v_c`` (3,, NED m/s; SPEC sec. 9); None or 0: none.

        Raises
        ------
        ConfigurationError
            If ``current_ned`` is not three finite numbers.
        """
        self.current_ned = _checked_current(current_ned)

    def _derivative(self, state: np.ndarray, target: np.ndarray) -> np.ndarray:
        return self.field.derivative_toward(
            state, target, self.fault, self.efficiency, self.current_ned
        )

    def do_step(self, step: float) -> None:
        """Advance the state by ``step`` seconds in equal RK4 substeps."""
        if not (step > 0.0 and math.isfinite(step)):
            msg = f"communication step must be > 0 s, got {step!r}"
            raise ConfigurationError(msg)
        n = substep_count(step, self.internal_step)
        h = step / n
        target = self.field.commanded_effort(self.thrust_cmd)  # held over the step
        if self._fast is not None:
            self.state = self._fast_steps(n, h, target)
            return
        x = self.state
        for _ in range(n):
            k1 = self._derivative(x, target)
            k2 = self._derivative(x + 0.5 * h * k1, target)
            k3 = self._derivative(x + 0.5 * h * k2, target)
            k4 = self._derivative(x + h * k3, target)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        check_pitch(float(x[4]))
        self.state = x

    def _fast_steps(self, n: int, h: float, target: np.ndarray) -> np.ndarray:
        """:meth:`do_step`'s ``n`` RK4 substeps of ``h`` on plain floats (:class:`_FastField`):
        the same operations element by element, one array at the end."""
        fast = self._fast
        gain = fast.gains(self.fault, self.efficiency)
        tgt = np.asarray(target, dtype=float).tolist()
        if self.current_ned is None:
            f, current = fast.still, (0.0, 0.0, 0.0)
        else:
            f, current = fast.drift, tuple(self.current_ned.tolist())
        half, sixth = 0.5 * h, h / 6.0
        x = self.state.tolist()
        for _ in range(n):
            k1 = f(x, tgt, gain, *current)
            k2 = f([a + half * b for a, b in zip(x, k1, strict=True)], tgt, gain, *current)
            k3 = f([a + half * b for a, b in zip(x, k2, strict=True)], tgt, gain, *current)
            k4 = f([a + h * b for a, b in zip(x, k3, strict=True)], tgt, gain, *current)
            x = [
                a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True)
            ]
        check_pitch(x[4])
        return np.array(x)

    @property
    def eta(self) -> np.ndarray:
        """Pose ``[x, y, z, phi, theta, psi]`` (NED m, rad)."""
        return self.state[:6].copy()

    @property
    def nu(self) -> np.ndarray:
        """Body velocity ``[u, v, w, p, q, r]`` (m/s, rad/s)."""
        return self.state[6:12].copy()

    def _effort(self) -> np.ndarray:
        return np.array(self.field.effort(self.state, self.thrust_cmd), dtype=float)

    @property
    def thrust(self) -> np.ndarray:
        """Delivered thruster forces (N) for the present state and inputs."""
        return delivered_thrust(self._effort(), self.fault, self.efficiency)

    @property
    def current(self) -> np.ndarray:
        """Motor currents (A) for the present state and inputs."""
        return self.field.motor_current(self._effort(), self.fault, self.thrust_cmd)
