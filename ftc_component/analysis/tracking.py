"""Tracking error a model error leaves along a trajectory: quasi-static, and Eq. 13 driven by it."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..axes import N_DOF
from ..errors import ConfigurationError
from ..kinematics import check_pitch, kinematics_matrix, kinematics_matrix_dot
from ..trajectory import Trajectory
from ..vehicle import Vehicle
from ._validation import as_axis_vector, validate_positive
from .plant import plant_model

__all__ = ["steady_tracking_error", "trajectory_tracking_error", "error_dynamics_along"]


def _six(value: Any, name: str, unit: str) -> np.ndarray:
    """``value`` as 6 finite floats (zeros when None)."""
    array = np.zeros(N_DOF) if value is None else np.asarray(value, dtype=float)
    if array.shape != (N_DOF,) or not np.all(np.isfinite(array)):
        msg = f"{name} must be 6 finite values ({unit}), got {value!r}"
        raise ConfigurationError(msg)
    return array


def _pose(eta: Any) -> np.ndarray:
    pose = _six(eta, "eta", "m, rad")
    check_pitch(float(pose[4]))
    return pose


def steady_tracking_error(
    kp: Any,
    hydro_scale: float,
    vehicle: Vehicle,
    eta: Any = None,
    nu: Any = None,
    nu_dot: Any = None,
) -> np.ndarray:
    """Quasi-static error ``e = x_d - x`` (m, rad) of Eq. 16 under a model-error factor k.

    The controller's model has ``M_A``, ``C_A`` and ``D`` scaled by k (``M_hat``,
    ``n_hat``); the plant is exact. With full-rank allocation Eq. 16 commands
    ``E F = M_hat B^-1 (a - B_dot nu) + n_hat(eta, nu)``, ``a = x_d_ddot + Kv
    e_dot + Kp e``, so the plant ``M nu_dot = E F - n(eta, nu)`` moves with

        ``M_hat B^-1 (e_ddot + Kv e_dot + Kp e) = (M - M_hat) nu_dot_d - (n_hat - n)``.

    When the reference changes slowly against the loop (its frequencies well
    below ``sqrt(Kp)``), ``e_ddot`` and ``e_dot`` are negligible and

        ``e = Kp^-1 B(eta) M_hat^-1 [(M - M_hat) nu_dot - (n_hat - n)(eta, nu)]``

    per axis: the damping (and Coriolis) force the controller over- or
    under-estimates, absorbed by the position gain ``M Kp``. Lost thrusters do
    not change it while the allocation keeps rank 6 and nothing saturates.

    Parameters
    ----------
    kp : array_like
        Position gains (1/s^2), 6 values or one scalar, > 0.
    hydro_scale : float
        Model-error factor k (> 0; 1 gives no error).
    vehicle : Vehicle
        The plant.
    eta : array_like, shape (6,), optional
        Pose on the reference (NED m, rad); zero by default.
    nu : array_like, shape (6,), optional
        Body velocity on the reference (m/s, rad/s); at rest by default.
    nu_dot : array_like, shape (6,), optional
        Body acceleration of the reference (m/s^2, rad/s^2); zero by default.

    Returns
    -------
    ndarray, shape (6,)
        ``x_d - x`` per task axis (m, rad).
    """
    kp = as_axis_vector(kp, "Kp")
    k = validate_positive(hydro_scale, "hydro_scale", "")
    pose = _pose(eta)
    velocity = _six(nu, "nu", "m/s, rad/s")
    acceleration = _six(nu_dot, "nu_dot", "m/s^2, rad/s^2")
    models = (plant_model(vehicle), plant_model(vehicle, hydro_scale=k))
    return _quasi_static_error(kp, models, pose, velocity, acceleration)


def _quasi_static_error(
    kp: np.ndarray, models: tuple, pose: np.ndarray, nu: np.ndarray, nu_dot: np.ndarray
) -> np.ndarray:
    """The formula of :func:`steady_tracking_error` with the (true, controller's) models."""
    true_model, controller_model = models
    force_error = controller_model.nonlinear_forces(pose, nu) - true_model.nonlinear_forces(
        pose, nu
    )
    inertial = (true_model.mass - controller_model.mass) @ nu_dot
    body = np.linalg.solve(controller_model.mass, inertial - force_error)
    return kinematics_matrix(pose) @ body / kp


def trajectory_tracking_error(
    kp: Any,
    hydro_scale: float,
    trajectory: Trajectory,
    times: Any,
    vehicle: Vehicle,
) -> np.ndarray:
    """:func:`steady_tracking_error` along ``trajectory`` at each of ``times`` (s).

    The vehicle is taken on the reference: ``eta = x_d``, ``nu = B^-1 x_d_dot``,
    ``nu_dot = B^-1 (x_d_ddot - B_dot nu)``.

    Parameters
    ----------
    kp : array_like
        Position gains (1/s^2), 6 values or one scalar.
    hydro_scale : float
        Model-error factor k.
    trajectory : Trajectory
        The reference (e.g. the circle of SPEC sec. 5).
    times : array_like
        Times (s) at which to evaluate it.
    vehicle : Vehicle
        The plant.

    Returns
    -------
    ndarray, shape (len(times), 6)
        ``x_d - x`` per time and task axis (m, rad).
    """
    kp = as_axis_vector(kp, "Kp")
    k = validate_positive(hydro_scale, "hydro_scale", "")
    models = (plant_model(vehicle), plant_model(vehicle, hydro_scale=k))
    x_d, x_d_dot, x_d_ddot = trajectory.sample(times)
    rows = []
    for pose, rate, accel in zip(x_d, x_d_dot, x_d_ddot, strict=True):
        b = kinematics_matrix(_pose(pose))
        nu = np.linalg.solve(b, rate)
        nu_dot = np.linalg.solve(b, accel - kinematics_matrix_dot(pose, nu) @ nu)
        rows.append(_quasi_static_error(kp, models, pose, nu, nu_dot))
    return np.array(rows).reshape(-1, N_DOF)


_JACOBIAN_STEP = 1e-6  # m/s, rad/s: central differences of the model error in nu


def _model_error_forces(true_model, controller_model, eta, nu, current_ned) -> np.ndarray:
    """``n_hat(eta, nu) - n(eta, nu)``: the controller's forces (still water) minus the plant's."""
    from ..mission.authority import nonlinear_forces_along

    return nonlinear_forces_along(controller_model, eta, nu) - nonlinear_forces_along(
        true_model, eta, nu, current_ned
    )


def _step_rk4(state, k, coefficients, h):
    """One RK4 step of ``s' = A_k s + c_k`` with ``A_k``, ``c_k`` held over the step."""
    a_k, c_k = coefficients[0][k], coefficients[1][k]
    k1 = a_k @ state + c_k
    k2 = a_k @ (state + 0.5 * h * k1) + c_k
    k3 = a_k @ (state + 0.5 * h * k2) + c_k
    k4 = a_k @ (state + h * k3) + c_k
    return state + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def error_dynamics_along(
    kp: Any,
    kv: Any,
    hydro_scale: float,
    vehicle: Vehicle,
    times: Any,
    x_d: Any,
    x_d_dot: Any,
    x_d_ddot: Any,
    *,
    ki: Any = None,
    current_ned: Any = None,
    e0: Any = None,
) -> np.ndarray:
    """The tracking error ``e = x_d - x`` the model error drives along a sampled reference.

    Linearised about the reference (the vehicle on it: ``eta = x_d``, ``nu_d =
    B^-1 x_d_dot``, ``nu_dot_d = B^-1 (x_d_ddot - B_dot nu_d)``), Eq. 16 on a plant
    ``M nu_dot = E F - n(eta, nu)`` whose controller believes ``M_hat``, ``n_hat``
    (``M_A``, ``C_A``, ``D`` times ``hydro_scale``; no current) leaves per task axis
    Eq. 13 with the controller's gains, driven by the model error:

        ``e_ddot = B M^-1 [f + J B^-1 e_dot - M_hat B^-1 (Kv e_dot + Kp e + Ki z)]``,
        ``z_dot = e``,

    with ``f = (M - M_hat) nu_dot_d - (n_hat - n)(x_d, nu_d)`` (N, N m) the force the
    model error leaves unexplained on the reference and ``J = d(n_hat - n)/d nu``
    there (an over-estimated damping subtracts from ``Kv``, SPEC sec. 6). With an
    exact model, no current and ``Ki = 0`` this is Eq. 13 exactly
    (``e_ddot + Kv e_dot + Kp e = 0``); its quasi-static limit is
    :func:`trajectory_tracking_error`. The current ``current_ned`` (constant, NED
    m/s) is in the plant's ``n`` only (the controller does not know it). The
    coefficients are taken at each sample and held over the step; RK4 integrates
    over the samples. Not in it: noise, saturation (and the anti-windup it
    triggers), the thrusters' lag, faults that leave the allocation's rank (with
    six held axes a fault does not change it).

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    hydro_scale : float
        Model-error factor k (> 0).
    vehicle : Vehicle
        The plant.
    times : array_like, shape (N,)
        Evenly spaced sample instants (s).
    x_d, x_d_dot, x_d_ddot : array_like, shape (N, 6)
        The reference at ``times``.
    ki : array_like, optional
        Integral gains (1/s^3); 0 by default.
    current_ned : array_like, shape (3,), optional
        The plant's water velocity (NED m/s).
    e0 : array_like, shape (6,), optional
        The error at ``times[0]`` (m, rad); 0 by default (a start on the reference).

    Returns
    -------
    numpy.ndarray, shape (N, 6)
        ``x_d - x`` per sample and task axis (m, rad).
    """
    from ..mission.authority import reference_body_motion

    kp = as_axis_vector(kp, "Kp")
    kv = as_axis_vector(kv, "Kv")
    ki_vec = np.zeros(N_DOF) if ki is None else np.broadcast_to(np.asarray(ki, float), (N_DOF,))
    k = validate_positive(hydro_scale, "hydro_scale", "")
    t = np.asarray(times, dtype=float).reshape(-1)
    steps = np.diff(t)
    if t.size < 2 or not np.all(np.isfinite(t)) or not np.allclose(steps, steps[0], rtol=1e-6):
        msg = "times must be at least 2 evenly spaced finite instants (s)"
        raise ConfigurationError(msg)
    h = float(steps[0])
    eta = np.asarray(x_d, dtype=float)
    nu, nu_dot = reference_body_motion(eta, x_d_dot, x_d_ddot)
    models = (plant_model(vehicle), plant_model(vehicle, hydro_scale=k))
    state = np.zeros(3 * N_DOF)
    if e0 is not None:
        state[:N_DOF] = _six(e0, "e0", "m, rad")
    out = np.empty((t.size, N_DOF))
    out[0] = state[:N_DOF]
    gains = (kp, kv, ki_vec)
    for lo in range(0, t.size - 1, _CHUNK):
        hi = min(lo + _CHUNK, t.size - 1)
        rows = slice(lo, hi)
        coefficients = _coefficients(models, gains, eta[rows], nu[rows], nu_dot[rows], current_ned)
        for i in range(hi - lo):
            state = _step_rk4(state, i, coefficients, h)
            out[lo + i + 1] = state[:N_DOF]
    return out


_CHUNK = 4096  # samples whose coefficients are held in memory at once (18 x 18 each)


def _coefficients(models, gains, eta, nu, nu_dot, current_ned):
    """``A_k`` (K, 18, 18) and ``c_k`` (K, 18) of the error dynamics at K samples.

    The state is ``(e, e_dot, z)``; see :func:`error_dynamics_along`.
    """
    from ..mission.authority import kinematics_along

    true_model, controller_model = models
    kp, kv, ki = gains
    force = (nu_dot @ (true_model.mass - controller_model.mass).T) - _model_error_forces(
        true_model, controller_model, eta, nu, current_ned
    )
    jac = np.empty((eta.shape[0], N_DOF, N_DOF))
    for j in range(N_DOF):
        d = np.zeros(N_DOF)
        d[j] = _JACOBIAN_STEP
        up = _model_error_forces(true_model, controller_model, eta, nu + d, current_ned)
        down = _model_error_forces(true_model, controller_model, eta, nu - d, current_ned)
        jac[:, :, j] = (up - down) / (2.0 * _JACOBIAN_STEP)
    b = kinematics_along(eta)
    b_inv = np.linalg.inv(b)
    g = b @ true_model.mass_inv  # B M^-1
    h_mat = controller_model.mass @ b_inv  # M_hat B^-1
    n, m = 3 * N_DOF, N_DOF
    a = np.zeros((eta.shape[0], n, n))
    a[:, :m, m : 2 * m] = np.eye(m)
    a[:, 2 * m :, :m] = np.eye(m)
    a[:, m : 2 * m, :m] = -g @ (h_mat * kp)
    a[:, m : 2 * m, m : 2 * m] = g @ (jac @ b_inv - h_mat * kv)
    a[:, m : 2 * m, 2 * m :] = -g @ (h_mat * ki)
    c = np.zeros((eta.shape[0], n))
    c[:, m : 2 * m] = np.einsum("nij,nj->ni", g, force)
    return a, c
