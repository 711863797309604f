"""A pure-Python plant of any vehicle with the FMU's fixed-step RK4, for cross-checks."""

from __future__ import annotations

import math

import numpy as np

from .axes import N_DOF
from .errors import ConfigurationError
from .faults import FAULT_JAMMED, FAULT_LOST_PROPELLER
from .kinematics import check_pitch, kinematics_matrix
from .thrusters import (
    commanded_effort,
    delivered_thrust,
    motor_current,
    validate_efficiency,
    validate_fault_modes,
)
from .vehicle import ThrusterCurve, Vehicle, VehicleModel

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
            "current_ned must be 3 finite velocities (north, east, down; m/s), "
            f"got {current_ned!r}"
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
    """

    def __init__(
        self,
        vehicle: Vehicle,
        internal_step: float = 1e-3,
        eta0: np.ndarray | None = None,
        nu0: np.ndarray | None = None,
        thrust_scale: float = 1.0,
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
        x = self.state
        target = self.field.commanded_effort(self.thrust_cmd)  # held over the step
        for _ in range(n):
            k1 = self._derivative(x, target)
            k2 = self._derivative(x + 0.5 * h * k1, target)
            k3 = self._derivative(x + 0.5 * h * k2, target)
            k4 = self._derivative(x + h * k3, target)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        check_pitch(float(x[4]))
        self.state = x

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
