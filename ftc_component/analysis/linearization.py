"""Numerical linearisation of the plant model and of the control block (central differences)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import control
import numpy as np

from ..angles import wrap_angle
from ..axes import N_DOF
from ..errors import ConfigurationError
from ..kinematics import check_pitch, kinematics_matrix, kinematics_matrix_dot
from ..vehicle import Vehicle, VehicleModel
from ._validation import validate_gains, validate_positive
from .plant import checked_vehicle, hover_commands, plant_state0, plant_vector_field

__all__ = [
    "DEFAULT_OPERATING_POINT",
    "DEFAULT_LINEARIZATION_STEP",
    "linearization_step_rule",
    "checked_operating_point",
    "checked_velocity",
    "linearize",
    "linearize_python_plant",
    "linearize_task_space_law",
    "task_space_acceleration_gain",
    "DEADBAND_DISTANCE_N",
    "curve_input_gain",
    "deadband_thrusters",
    "deadband_note",
]

DEADBAND_DISTANCE_N = 1.0
"""How close (N) a hover thrust may come to a curve's deadband before the linear analysis
is said not to apply to that thruster (:func:`deadband_thrusters`).

A curve's thrust is exactly 0 over its deadband, so the deadband's edge is 0 N on either
side. Within 1 N of it the T200 (``t200_16v``) is far from linear: its slope changes by a
factor 2 from row to row (0.098 N/us from 1528 to 1532 us, 0.049 N/us from 1532 to 1540,
0.079 N/us from 1540 to 1580), a thrust that changes sign makes the command jump across
the 56 us deadband, and 1 us of PWM is 0.05-0.1 N there, a tenth of the distance. A
linearisation at the hover command holds for perturbations much smaller than the distance
to the edge only, so bounds computed from it (margins, error dynamics) are not claimed for
a thruster hovering closer."""

DEFAULT_OPERATING_POINT = (0.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2.0)
"""Operating point ``eta0`` (NED m, rad): at rest, attitude ``[0, 0, 90 deg]`` (SPEC sec. 5)."""

DEFAULT_LINEARIZATION_STEP = 1e-6
"""Central-difference step (relative, see :func:`linearize`)."""


def _perturbation(step: float, value: float) -> float:
    """The central-difference step of one coordinate at ``value``: relative, at least ``step``."""
    return step * max(1.0, abs(value))


def _short_number(value: float) -> str:
    """``value`` in the fewest digits that give it back, exponent unpadded (``1e-6``)."""
    mantissa, _, exponent = repr(float(value)).partition("e")
    return f"{mantissa}e{int(exponent)}" if exponent else mantissa


def linearization_step_rule(step: float = DEFAULT_LINEARIZATION_STEP) -> str:
    """The perturbation rule of :func:`linearize` in words, for records and reports.

    Parameters
    ----------
    step : float, optional
        Relative central-difference step; :data:`DEFAULT_LINEARIZATION_STEP` by default.

    Returns
    -------
    str
        E.g. ``"central differences, h_j = 1e-6 * max(1, |x0_j|) per state and input"``.
    """
    step = validate_positive(step, "linearisation step", "")
    return f"central differences, h_j = {_short_number(step)} * max(1, |x0_j|) per state and input"


def checked_operating_point(eta0: Any = None) -> np.ndarray:
    """The operating point of a linearisation: ``eta0`` checked, or the default.

    Parameters
    ----------
    eta0 : array_like, shape (6,), optional
        Pose (NED m, rad); :data:`DEFAULT_OPERATING_POINT` when None.

    Returns
    -------
    ndarray, shape (6,)

    Raises
    ------
    ConfigurationError
        If ``eta0`` is not 6 finite values.
    KinematicSingularityError
        If ``|theta|`` is at the Euler singularity (90 deg).
    """
    eta = np.asarray(DEFAULT_OPERATING_POINT if eta0 is None else eta0, dtype=float)
    if eta.shape != (N_DOF,) or not np.all(np.isfinite(eta)):
        msg = f"operating point eta0 must be 6 finite values (m, rad), got {eta0!r}"
        raise ConfigurationError(msg)
    check_pitch(float(eta[4]))
    return eta


def checked_velocity(nu0: Any = None) -> np.ndarray:
    """The body velocity of a linearisation: ``nu0`` checked, or at rest.

    Parameters
    ----------
    nu0 : array_like, shape (6,), optional
        Body velocity ``[u, v, w, p, q, r]`` (m/s, rad/s); zeros when None.

    Returns
    -------
    ndarray, shape (6,)

    Raises
    ------
    ConfigurationError
        If ``nu0`` is not 6 finite values.
    """
    nu = np.zeros(N_DOF) if nu0 is None else np.asarray(nu0, dtype=float)
    if nu.shape != (N_DOF,) or not np.all(np.isfinite(nu)):
        msg = f"nu0 must be 6 finite values (m/s, rad/s), got {nu0!r}"
        raise ConfigurationError(msg)
    return nu


def linearize(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x0: Any,
    u0: Any,
    step: float = DEFAULT_LINEARIZATION_STEP,
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians of ``y = f(x, u)`` at ``(x0, u0)`` by central differences.

    Column ``j`` of ``A`` is ``(f(x0 + h_j e_j, u0) - f(x0 - h_j e_j, u0)) / (2 h_j)``
    with ``h_j = step * max(1, |x0_j|)``, and likewise for ``B``
    (:func:`linearization_step_rule` states the rule for records). The
    truncation error is ``O(h^2)``; the default
    :data:`DEFAULT_LINEARIZATION_STEP` balances it against round-off for O(1)
    states in SI units. ``f`` is called ``1 + 2 (n + m)``
    times and need not be smooth away from the operating point (the
    ``|nu| nu`` damping is fine). For a vector field ``x_dot = f(x, u)``
    (``p = n``) this is the state-space pair ``(A, B)``; for an output or a
    control law it is the pair of feedthrough gains.

    Parameters
    ----------
    f : callable
        ``f(x, u) -> ndarray (p,)``.
    x0 : array_like, shape (n,)
        State (or first argument) at the operating point.
    u0 : array_like, shape (m,)
        Input (or second argument) at the operating point; may be empty.
    step : float, optional
        Relative perturbation.

    Returns
    -------
    A : ndarray, shape (p, n)
    B : ndarray, shape (p, m)

    Raises
    ------
    ConfigurationError
        If ``step`` is not positive, or ``f`` returns a value of changing
        shape or a non-finite value.
    """
    step = validate_positive(step, "linearisation step", "")
    x0 = np.array(x0, dtype=float).ravel()
    u0 = np.array(u0, dtype=float).ravel()
    n, m = x0.size, u0.size
    y0 = np.asarray(f(x0, u0), dtype=float)
    if y0.ndim != 1 or not np.all(np.isfinite(y0)):
        msg = f"f(x0, u0) must return a 1-D array of finite values, got {y0!r}"
        raise ConfigurationError(msg)
    p = y0.size

    def evaluate(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        value = np.asarray(f(x, u), dtype=float)
        if value.shape != (p,) or not np.all(np.isfinite(value)):
            msg = f"f(x, u) must return {p} finite values near the operating point, got {value!r}"
            raise ConfigurationError(msg)
        return value

    a = np.empty((p, n))
    b = np.empty((p, m))
    for j in range(n):
        h = _perturbation(step, x0[j])
        dx = np.zeros(n)
        dx[j] = h
        a[:, j] = (evaluate(x0 + dx, u0) - evaluate(x0 - dx, u0)) / (2.0 * h)
    for j in range(m):
        h = _perturbation(step, u0[j])
        du = np.zeros(m)
        du[j] = h
        b[:, j] = (evaluate(x0, u0 + du) - evaluate(x0, u0 - du)) / (2.0 * h)
    return a, b


def _plant_system_name(plant: Vehicle) -> str:
    """``<vehicle name>_plant`` (``odin_plant`` for ODIN's vehicle file)."""
    return f"{plant.name}_plant"


def linearize_python_plant(
    eta0: Any,
    nu0: Any,
    thrust0: Any,
    vehicle: Vehicle,
    step: float = DEFAULT_LINEARIZATION_STEP,
    *,
    thrust_scale: float = 1.0,
    inputs: str = "thrust",
) -> control.StateSpace:
    """Linearise the Python plant (true model, healthy thrusters) of any vehicle.

    The vector field is :func:`~.plant.plant_vector_field`, the one the
    :class:`~ftc_component.reference_plant.ReferencePlant` integrates: Fossen's
    model behind the plant FMU's thruster model (deadband, forward/reverse
    limits, lag); it is differentiated by :func:`linearize`.
    Keep each ``thrust0`` inside its limits and off a deadband's edge: the clip
    and the deadband are not differentiable there.

    Parameters
    ----------
    eta0 : array_like, shape (6,)
        Pose (NED m, rad).
    nu0 : array_like, shape (6,)
        Body velocity (m/s, rad/s).
    thrust0 : array_like, shape (n,)
        Commanded thruster forces (N), one per thruster.
    vehicle : Vehicle
        The plant. The efforts of thrusters with a lag (``tau > 0``,
        :func:`~.plant.lag_thrusters`) are states too, at equilibrium with ``thrust0``.
    step : float, optional
        Relative central-difference step.
    thrust_scale : float, optional
        A curve vehicle's plant factor on every curve's thrust (SPEC sec. 10).
    inputs : {"thrust", "command"}, optional
        For a curve vehicle: the inputs are the thrusts (N) demanded of the thrusters,
        turned into commands by the inverse of the vehicle's curves (the controller's
        belief) and back into thrust by the plant's (``"thrust"``, the default, the
        loop the analysis closes with the controller's thrust output), or the ESC
        commands the plant FMU takes (``"command"``: each B column is the thrust column
        times ``thrust_scale`` times the curve's local slope at the hover command,
        :func:`curve_input_gain`; 0 inside the deadband). The linearisation is taken
        through the curves by the central differences, so it holds only while the
        hover thrust stays away from the deadband (:func:`deadband_thrusters`). An
        ideal vehicle's inputs are forces (N) either way.

    Returns
    -------
    control.StateSpace
        States ``[eta, nu]`` (12, plus one effort per lagged thruster), inputs
        the n commanded forces (N) or commands, outputs ``[eta, nu]`` (12), ``D = 0``.

    Raises
    ------
    KinematicSingularityError
        If ``|theta0|`` is at the Euler singularity.
    ConfigurationError
        On wrong shapes or non-finite values.
    """
    plant = checked_vehicle(vehicle)
    n = plant.n_thrusters
    eta0 = np.asarray(eta0, dtype=float)
    nu0 = np.asarray(nu0, dtype=float)
    thrust0 = np.asarray(thrust0, dtype=float)
    for name, value, size in (("eta0", eta0, N_DOF), ("nu0", nu0, N_DOF)):
        if value.shape != (size,) or not np.all(np.isfinite(value)):
            msg = f"{name} must be {size} finite values, got {value.tolist()}"
            raise ConfigurationError(msg)
    if thrust0.shape != (n,) or not np.all(np.isfinite(thrust0)):
        msg = f"thrust0 must be {n} finite forces (N), got {thrust0.tolist()}"
        raise ConfigurationError(msg)
    check_pitch(float(eta0[4]))
    x0 = plant_state0(plant, eta0, nu0, thrust0, thrust_scale=thrust_scale)
    field = plant_vector_field(plant, thrust_scale=thrust_scale, inputs=inputs)
    u0 = hover_commands(plant, thrust0) if plant.has_curves and inputs == "command" else thrust0
    a, b = linearize(field, x0, u0, step)
    c = np.zeros((2 * N_DOF, x0.size))
    c[:, : 2 * N_DOF] = np.eye(2 * N_DOF)
    d = np.zeros((2 * N_DOF, n))
    return control.ss(a, b, c, d, name=_plant_system_name(plant))


def curve_input_gain(vehicle: Vehicle, thrust0: Any, thrust_scale: float = 1.0) -> np.ndarray:
    """``d thrust / d command`` (n,; N per command unit, N/us for ``t200_16v``) of each
    thruster of a curve vehicle at its hover command.

    ``thrust_scale`` times the slope of the curve's segment that holds the command
    :func:`~.plant.hover_commands` gives for ``thrust0`` (N): the factor by which a
    command-input linearisation's B column is the thrust column; 0 inside the deadband.

    Raises
    ------
    ConfigurationError
        If a thruster carries no curve or ``thrust0`` is not n finite forces.
    """
    plant = checked_vehicle(vehicle)
    thrust0 = np.asarray(thrust0, dtype=float)
    if thrust0.shape != (plant.n_thrusters,) or not np.all(np.isfinite(thrust0)):
        msg = f"thrust0 must be {plant.n_thrusters} finite forces (N), got {thrust0.tolist()}"
        raise ConfigurationError(msg)
    commands = hover_commands(plant, thrust0)
    slopes = [c.slope(float(u)) for c, u in zip(plant.curves, commands, strict=True)]
    return float(thrust_scale) * np.array(slopes)


def deadband_thrusters(
    vehicle: Vehicle, thrust0: Any, distance: float = DEADBAND_DISTANCE_N
) -> tuple[int, ...]:
    """Thrusters (0-based) whose hover thrust lies within ``distance`` (N) of their curve's
    deadband, where the linear analysis does not apply (:data:`DEADBAND_DISTANCE_N`).

    A curve's thrust is 0 over its deadband, so its edge is 0 N: a thruster is listed when
    ``|thrust0_k| < distance``. Thrusters without a curve are never listed (an ideal
    thruster's deadband is refused by the analysis on its own, within a linearisation step).

    Parameters
    ----------
    vehicle : Vehicle
        The plant.
    thrust0 : array_like, shape (n,)
        The hover (hold) thrust of each thruster (N), e.g. the controller's output at the
        operating point.
    distance : float, optional
        How close is too close (N, > 0).

    Raises
    ------
    ConfigurationError
        On a wrong shape, a non-finite thrust or a distance that is not > 0.
    """
    plant = checked_vehicle(vehicle)
    distance = validate_positive(distance, "deadband distance", "N")
    thrust0 = np.asarray(thrust0, dtype=float)
    if thrust0.shape != (plant.n_thrusters,) or not np.all(np.isfinite(thrust0)):
        msg = f"thrust0 must be {plant.n_thrusters} finite forces (N), got {thrust0.tolist()}"
        raise ConfigurationError(msg)
    return tuple(
        k
        for k, curve in enumerate(plant.curves)
        if curve is not None and abs(float(thrust0[k])) < distance
    )


def deadband_note(
    vehicle: Vehicle, thrust0: Any, distance: float = DEADBAND_DISTANCE_N
) -> str | None:
    """A sentence naming the thrusters of :func:`deadband_thrusters` for a report, or None
    when there are none."""
    near = deadband_thrusters(vehicle, thrust0, distance)
    if not near:
        return None
    thrust0 = np.asarray(thrust0, dtype=float)
    listed = ", ".join(f"{k + 1} ({thrust0[k]:.3g} N)" for k in near)
    return (
        f"the hover thrust of thruster(s) {listed} lies within {distance:g} N of the "
        "deadband of its curve: the curve is far from linear there and a thrust changing "
        "sign jumps the command across the deadband, so the linear bounds do not apply to "
        "these thrusters"
    )


def _task_space_thrust(
    y: np.ndarray,
    x_d: np.ndarray,
    kp: np.ndarray,
    kv: np.ndarray,
    model: VehicleModel,
    x_d_dot: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. 12 (``Psi = I``, S = I) for a set-point ``x_d`` moving at ``x_d_dot``, with ``model``.

    ``F = mu^T (mu mu^T)^-1 [-beta + Kv (x_d_dot - x_dot) + Kp (x_d - x)]`` with
    ``mu = B M^-1 E`` and ``beta = B_dot nu - B M^-1 zeta`` of the controller's
    model, ``x_d_ddot = 0`` and ``x_d_dot = 0`` when None; angle errors wrapped
    to (-pi, pi].
    """
    eta, nu = y[:N_DOF], y[N_DOF : 2 * N_DOF]
    b = kinematics_matrix(eta)
    b_dot = kinematics_matrix_dot(eta, nu)
    b_minv = b @ model.mass_inv
    mu = b_minv @ model.thruster_config
    beta = b_dot @ nu - b_minv @ model.nonlinear_forces(eta, nu)
    error = x_d - eta
    error[3:] = wrap_angle(error[3:])
    # kv * -(b nu) is exactly -(kv * b nu): at rest the result is unchanged bit for bit.
    rate_error = -(b @ nu) if x_d_dot is None else x_d_dot - b @ nu
    accel = kp * error + kv * rate_error
    return mu.T @ np.linalg.solve(mu @ mu.T, accel - beta)


def linearize_task_space_law(
    kp: Any,
    kv: Any,
    model: VehicleModel,
    eta0: Any = None,
    step: float = DEFAULT_LINEARIZATION_STEP,
    nu0: Any = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. 12 (``Psi = I``, S = I) with the controller's ``model``, linearised at ``eta0``.

    The law ``F(y, x_d)`` of the measurement ``y = [eta, nu]`` and a constant
    set-point ``x_d`` is differentiated by :func:`linearize` about
    ``y0 = [eta0, 0]``, ``x_d = eta0``, where its thrust balances the net weight.
    With a velocity ``nu0`` the vehicle is on a straight line instead: ``y0 =
    [eta0, nu0]``, and the set-point moves with it, ``x_d_dot = B(eta0) nu0``
    (``x_d_ddot = 0``); its thrust then also balances the damping at ``nu0``.

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    model : VehicleModel
        The controller's model of the vehicle (e.g. with ``hydro_scale`` != 1),
        with any number n of thrusters.
    eta0 : array_like, shape (6,), optional
        Operating point (NED m, rad); :data:`DEFAULT_OPERATING_POINT` by default.
    step : float, optional
        Relative central-difference step.
    nu0 : array_like, shape (6,), optional
        Body velocity (m/s, rad/s) of the operating point; at rest by default.

    Returns
    -------
    thrust0 : ndarray, shape (n,)
        The command at the operating point (N).
    gain_y : ndarray, shape (n, 12)
        ``dF / dy`` (N per m, rad, m/s, rad/s).
    gain_r : ndarray, shape (n, 6)
        ``dF / dx_d`` (N per m, rad).
    """
    kp, kv = validate_gains(kp, kv)
    eta0 = checked_operating_point(eta0)
    velocity = checked_velocity(nu0)
    y0 = np.concatenate([eta0, velocity])
    x_d_dot = None if nu0 is None else kinematics_matrix(eta0) @ velocity

    def law(y: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        return _task_space_thrust(y, x_d, kp, kv, model, x_d_dot)

    thrust0 = law(y0, eta0)
    # linearize() treats its first argument as a state: here it is the
    # controller's measurement y, and the "input" is the set-point.
    gain_y, gain_r = linearize(law, y0, eta0, step)
    return thrust0, gain_y, gain_r


def task_space_acceleration_gain(model: VehicleModel, eta0: Any = None) -> np.ndarray:
    """``dF / da`` of Eq. 12 (``Psi = I``, S = I): how the thrust follows the bracket.

    Eq. 12 is linear in the commanded task acceleration ``a`` (the bracket
    ``x_ddot_d + Kv e_dot + Kp e``, and the integral term's ``Ki int(e)`` inside
    it, SPEC sec. 9): ``F = mu^T (mu mu^T)^-1 (a - beta)`` with ``mu = B(eta0)
    M^-1 E`` of the controller's ``model``, which does not depend on the
    velocity. So the gain is exact: ``mu^T (mu mu^T)^-1``.

    Parameters
    ----------
    model : VehicleModel
        The controller's model of the vehicle, n thrusters.
    eta0 : array_like, shape (6,), optional
        Pose (NED m, rad); :data:`DEFAULT_OPERATING_POINT` by default.

    Returns
    -------
    ndarray, shape (n, 6)
        N per (m/s^2, rad/s^2) of each task axis.
    """
    eta0 = checked_operating_point(eta0)
    mu = kinematics_matrix(eta0) @ model.mass_inv @ model.thruster_config
    return mu.T @ np.linalg.inv(mu @ mu.T)
