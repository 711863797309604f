"""Thruster model: limits, deadband, lag, efficiency, fault modes, motor current (SPEC 2, 8)."""

from __future__ import annotations

import numpy as np

from .errors import ConfigurationError
from .faults import FAULT_HEALTHY, FAULT_JAMMED, FAULT_LOST_PROPELLER
from .vehicle.description import Vehicle

__all__ = [
    "validate_fault_modes",
    "validate_efficiency",
    "limit_command",
    "limit_command_values",
    "commanded_effort",
    "effort_derivative",
    "delivered_thrust",
    "motor_current",
    "linear_thrusts",
    "curve_output_commands",
]


def validate_fault_modes(fault: np.ndarray, n: int) -> np.ndarray:
    """Return ``fault`` as an int array of ``n`` modes in 0..2, or raise.

    ``n`` is the vehicle's number of thrusters (``vehicle.n_thrusters``).

    Raises
    ------
    ConfigurationError
        If the shape is not (n,) or a mode is not 0, 1 or 2.
    """
    modes = np.asarray(fault)
    if modes.shape != (n,):
        msg = f"fault must hold {n} modes, got shape {modes.shape}"
        raise ConfigurationError(msg)
    bad = [i + 1 for i, f in enumerate(modes) if f not in (0, 1, 2)]
    if bad:
        msg = f"fault mode of thruster(s) {bad} is not 0, 1 or 2: {modes.tolist()}"
        raise ConfigurationError(msg)
    return modes.astype(np.int64)


def validate_efficiency(efficiency: np.ndarray, n: int) -> np.ndarray:
    """Return ``efficiency`` as ``n`` floats in [0, 1] (``n`` the vehicle's thrusters), or raise.

    Raises
    ------
    ConfigurationError
        If the shape is not (n,) or a value is not finite and in [0, 1].
    """
    eff = np.asarray(efficiency, dtype=float)
    if eff.shape != (n,):
        msg = f"efficiency must hold {n} values, got shape {eff.shape}"
        raise ConfigurationError(msg)
    if not np.all(np.isfinite(eff)) or np.any(eff < 0.0) or np.any(eff > 1.0):
        msg = f"efficiency values must lie in [0, 1], got {eff.tolist()}"
        raise ConfigurationError(msg)
    return eff


def limit_command(
    thrust_cmd: np.ndarray,
    max_forward: np.ndarray,
    max_reverse: np.ndarray,
    deadband: np.ndarray | float = 0.0,
) -> np.ndarray:
    """Each commanded force (N) after its deadband and its forward/reverse limits.

    ``0`` where ``|cmd| < deadband``, else ``cmd`` clipped to
    ``[-max_reverse, max_forward]`` (the plant FMU's rule, SPEC sec. 8); every
    argument is a number or one value per thruster (N, limits > 0). The one home
    of the command -> effort rule (the reference plant, the analysis and the fault
    detector all take it from here).
    """
    cmd = np.asarray(thrust_cmd, dtype=float)
    clipped = np.clip(cmd, -np.asarray(max_reverse, dtype=float), max_forward)
    return np.where(np.abs(cmd) < deadband, 0.0, clipped)


def limit_command_values(
    thrust_cmd: list[float],
    limits: list[tuple[float, float, float]],
) -> list[float]:
    """:func:`limit_command` on plain floats, for a per-step loop: each command (N)
    after its deadband and limits, ``limits[i] = (max_forward, max_reverse, deadband)``
    (N, of thruster ``i``).

    The same rule and the same numbers as :func:`limit_command` (a test holds them
    equal); a numpy call costs about 8 us here, which the fault detector's update,
    run every control step, would pay for eight floats.
    """
    held = []
    for cmd, (max_forward, max_reverse, deadband) in zip(thrust_cmd, limits, strict=True):
        if -deadband < cmd < deadband:
            held.append(0.0)
        elif cmd > max_forward:
            held.append(max_forward)
        elif cmd < -max_reverse:
            held.append(-max_reverse)
        else:
            held.append(cmd)
    return held


def commanded_effort(vehicle: Vehicle, thrust_cmd: np.ndarray) -> np.ndarray:
    """Each thruster's effort (n, N) for held commands (n, N): :func:`limit_command`
    with the vehicle's limits and deadbands (the effort a lag settles to)."""
    return limit_command(thrust_cmd, vehicle.max_forward, vehicle.max_reverse, vehicle.deadband)


def effort_derivative(effort: np.ndarray, thrust_cmd: np.ndarray, vehicle: Vehicle) -> np.ndarray:
    """First-order lag ``d(effort)/dt = (sat(cmd) - effort) / tau`` (N/s).

    ``sat`` is :func:`commanded_effort` (each thruster's limits and deadband) and
    ``tau`` each thruster's lag; a thruster without lag (``tau_i = 0``) has
    derivative 0, as in the plant FMU.
    """
    target = commanded_effort(vehicle, thrust_cmd)
    tau = vehicle.tau
    lagged = tau > 0.0
    return np.divide(
        target - np.asarray(effort, dtype=float),
        tau,
        out=np.zeros(vehicle.n_thrusters),
        where=lagged,
    )


def delivered_thrust(effort: np.ndarray, fault: np.ndarray, efficiency: np.ndarray) -> np.ndarray:
    """Force (N) each thruster delivers: ``efficiency * effort`` when healthy, else 0."""
    healthy = np.asarray(fault) == FAULT_HEALTHY
    return np.where(healthy, np.asarray(efficiency) * np.asarray(effort), 0.0)


def motor_current(effort: np.ndarray, fault: np.ndarray, vehicle: Vehicle) -> np.ndarray:
    """Motor current (A) of each thruster for its effort ``u`` (N).

    ``I_idle + k_I |u|`` when healthy or partially degraded, ``I_idle`` with a
    lost propeller (mode 1), ``I_stall`` when jammed (mode 2) and the effort is
    non-zero (``I_idle`` at zero effort), with each thruster's own current model
    (``vehicle.I_idle``, ``vehicle.k_I``, ``vehicle.I_stall``).
    """
    model = vehicle
    effort = np.asarray(effort, dtype=float)
    fault = np.asarray(fault)
    working = model.I_idle + model.k_I * np.abs(effort)
    jammed = np.where(effort != 0.0, model.I_stall, model.I_idle)
    current = np.where(fault == FAULT_LOST_PROPELLER, model.I_idle, working)
    return np.where(fault == FAULT_JAMMED, jammed, current)


def linear_thrusts(outputs, max_forward, max_reverse, sign: float = -1.0) -> np.ndarray:
    """Thruster forces (N) from normalised outputs by the linear map ``F = s u * limit``.

    Parameters
    ----------
    outputs : array_like, shape (N, n)
        Normalised outputs ``u`` (ArduSub: ``(PWM - 1500) / 400`` times
        ``MOT_n_DIRECTION``), finite.
    max_forward, max_reverse : array_like, shape (n,)
        Each thruster's limits (N, > 0): the force along ``+d_i`` for ``s u = 1`` and
        along ``-d_i`` for ``s u = -1``.
    sign : float, optional
        ``s``, +1 or -1: the sense along ``d_i`` of a positive output (-1: a positive
        ArduSub output pushes along ``-d_i``, SPEC sec. 12).

    Returns
    -------
    ndarray, shape (N, n)
        ``s u max_forward`` where ``s u >= 0``, else ``s u max_reverse``.
    """
    u = _checked_outputs(outputs, sign)
    forward = np.broadcast_to(np.asarray(max_forward, dtype=float), (u.shape[1],))
    reverse = np.broadcast_to(np.asarray(max_reverse, dtype=float), (u.shape[1],))
    v = sign * u
    return v * np.where(v >= 0.0, forward, reverse)


def curve_output_commands(outputs, curves, sign: float = -1.0) -> np.ndarray:
    """ESC commands (each curve's unit) from normalised outputs, for thrusters on curves.

    ``s u`` (the output along ``+d_i``) in [-1, 1] maps linearly onto the curve's
    command range on each side of its neutral: ``neutral + s u (c_max - neutral)`` for
    ``s u >= 0``, ``neutral + s u (neutral - c_min)`` below (ArduSub's PWM on the T200,
    ``1500 + 400 s u`` us); beyond full command the curve clips. The thrust is then the
    curve's, :meth:`~ftc_component.vehicle.thruster_curve.ThrusterCurve.thrust`.

    Parameters
    ----------
    outputs : array_like, shape (N, n)
        Normalised outputs ``u``, finite.
    curves : sequence of ThrusterCurve
        Each thruster's curve (n of them).
    sign : float, optional
        ``s``, as in :func:`linear_thrusts`.

    Returns
    -------
    ndarray, shape (N, n)
    """
    u = _checked_outputs(outputs, sign, len(curves))
    v = sign * u
    neutral = np.array([c.neutral for c in curves])
    low = np.array([c.commands[0] for c in curves])
    high = np.array([c.commands[-1] for c in curves])
    return neutral + v * np.where(v >= 0.0, high - neutral, neutral - low)


def _checked_outputs(outputs, sign: float, n: int | None = None) -> np.ndarray:
    """Normalised outputs as a finite N x n float array (``n`` columns when given), and a
    sense ``sign`` of +1 or -1."""
    u = np.asarray(outputs, dtype=float)
    if u.ndim != 2 or (n is not None and u.shape[1] != n) or not np.all(np.isfinite(u)):
        msg = f"outputs must be a finite N x {'n' if n is None else n} array, got shape {u.shape}"
        raise ConfigurationError(msg)
    if sign not in (1.0, -1.0):
        msg = f"sign must be +1 or -1, got {sign!r}"
        raise ConfigurationError(msg)
    return u
