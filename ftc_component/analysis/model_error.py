"""Model error: the loop with the controller's M_A, C_A, D scaled by k, and the critical k."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import control
import numpy as np

from ..errors import ConfigurationError
from ..kinematics import kinematics_matrix
from ..parameters import N_DOF, OdinParameters
from ..vehicle import Vehicle
from ..vehicle.model import added_mass_matrix, mass_matrix
from ._validation import validate_gains, validate_positive
from .boundary import bisect_stability_boundary
from .linearization import (
    DEFAULT_LINEARIZATION_STEP,
    checked_operating_point,
    checked_velocity,
    linearize,
    linearize_python_plant,
    linearize_task_space_law,
)
from .plant import PlantDescription, ideal_thrusters, plant_description, plant_model

__all__ = [
    "DEFAULT_MODEL_FACTOR_CAP",
    "validate_model_factor_cap",
    "first_unstable_factor",
    "model_error_closed_loop",
    "model_error_eigenvalues",
    "model_error_axis_coefficients",
    "model_error_axis_poles",
    "critical_model_factor",
    "critical_model_factor_coupled",
    "critical_model_factor_closed_form",
    "decoupled_axis_terms",
]

DEFAULT_MODEL_FACTOR_CAP = 100.0
"""Largest model-error factor ``k`` searched; a loop still stable there counts as +inf."""

_FACTOR_RTOL = 1e-6
_FACTOR_START = 1e-3  # first ``k - 1`` of the geometric scan for the critical factor
_FACTOR_SCAN_POINTS = 40


def model_error_closed_loop(
    kp: Any,
    kv: Any,
    hydro_scale: float,
    params: PlantDescription | None = None,
    eta0: Any = None,
    step: float = DEFAULT_LINEARIZATION_STEP,
    nu0: Any = None,
) -> control.StateSpace:
    """Linearised closed loop of the true plant under Eq. 12 with a scaled model.

    The controller's model has ``M_A``, ``C_A`` and ``D`` multiplied by
    ``hydro_scale`` (k); the plant is exact. Both are linearised numerically
    (central differences of relative step ``step``) about the vehicle at rest
    on a constant reference ``x_d = eta0``, where the controller's thrust
    balances the net weight; or, with ``nu0``, about the vehicle moving at
    ``nu0`` on a straight line with its reference (``x_d_dot = B(eta0) nu0``),
    where the quadratic damping and ``C_A`` act (the dynamics do not depend on
    the position, so this loop does not change along the line). The plant comes from
    :func:`~.linearization.linearize_python_plant`, the controller's output
    ``F(y, x_d)`` is linearised into static gains by
    :func:`~.linearization.linearize_task_space_law` and the loop is closed with
    :func:`control.feedback` (positive sign: the gains already carry theirs).
    Thrusters are ideal (no lag, no deadband: :func:`~.plant.ideal_thrusters`),
    as in the paper.

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    hydro_scale : float
        Model-error factor k (> 0; 1 is the exact model, 1.25 Case 2).
    params : OdinParameters or Vehicle, optional
        The plant (true model): ODIN's parameters (the paper's by default) or
        any vehicle; the controller's model is the same with the factor k.
    eta0 : array_like, optional
        Operating point (NED m, rad); :data:`DEFAULT_OPERATING_POINT` by default.
    step : float, optional
        Relative central-difference step.
    nu0 : array_like, shape (6,), optional
        Body velocity (m/s, rad/s) of the operating point; at rest by default.

    Returns
    -------
    control.StateSpace
        12 states ``[eta, nu]``, inputs: the set-point deviation (6, m and
        rad), outputs ``[eta, nu]``.
    """
    kp, kv = validate_gains(kp, kv)
    k = validate_positive(hydro_scale, "hydro_scale", "")
    eta0 = checked_operating_point(eta0)
    velocity = checked_velocity(nu0)
    params = ideal_thrusters(params)
    ctrl_model = plant_model(params, hydro_scale=k)
    thrust0, gain_y, gain_r = linearize_task_space_law(kp, kv, ctrl_model, eta0, step, nu0)
    plant = linearize_python_plant(eta0, velocity, thrust0, params, step)
    closed = control.feedback(plant, control.ss([], [], [], gain_y), sign=1)
    return control.series(control.ss([], [], [], gain_r), closed)


def model_error_eigenvalues(
    kp: Any,
    kv: Any,
    factors: Any,
    params: PlantDescription | None = None,
    eta0: Any = None,
    nu0: Any = None,
) -> np.ndarray:
    """Eigenvalues (1/s) of :func:`model_error_closed_loop` for each factor k.

    Returns
    -------
    ndarray of complex, shape (len(factors), 12)
        Each row sorted by real part (most stable first) then imaginary part.
    """
    factors = np.atleast_1d(np.asarray(factors, dtype=float))

    def poles(k: float) -> np.ndarray:
        loop = model_error_closed_loop(kp, kv, k, params, eta0, nu0=nu0)
        return np.sort_complex(loop.poles())

    return np.array([poles(k) for k in factors])


def _axis_blocks(a_cl: np.ndarray, eta0: np.ndarray, nu0: Any = None) -> np.ndarray:
    """Per-axis 2x2 blocks of the closed loop in task coordinates ``[x - x0, x_dot]``.

    ``x_dot = B(eta0) nu`` at rest, so ``T = blockdiag(I, B(eta0))`` maps
    ``[deta, dnu]`` to ``[dx, dx_dot]``; block i is rows and columns
    ``(i, 6 + i)`` of ``T A T^-1``. Moving at ``nu0``, ``T`` has
    ``d(B(eta) nu0)/deta`` at ``eta0`` below its diagonal too.
    """
    t = np.eye(2 * N_DOF)
    t[N_DOF:, N_DOF:] = kinematics_matrix(eta0)
    if nu0 is not None:
        velocity = checked_velocity(nu0)
        rate, _ = linearize(lambda e, _u: kinematics_matrix(e) @ velocity, eta0, np.zeros(0))
        t[N_DOF:, :N_DOF] = rate
    a_task = t @ a_cl[: 2 * N_DOF, : 2 * N_DOF] @ np.linalg.inv(t)
    blocks = np.empty((N_DOF, 2, 2))
    for i in range(N_DOF):
        rows = [i, N_DOF + i]
        blocks[i] = a_task[np.ix_(rows, rows)]
    return blocks


def model_error_axis_coefficients(
    kp: Any,
    kv: Any,
    hydro_scale: float,
    params: PlantDescription | None = None,
    eta0: Any = None,
    nu0: Any = None,
) -> np.ndarray:
    """Per-axis characteristic polynomial ``s^2 + a1 s + a0`` of the linearised loop.

    Numerically from :func:`model_error_closed_loop`: the diagonal 2x2 block
    of each task axis in coordinates ``[x - x0, x_dot]`` (the cross-axis
    couplings, which for ODIN come from ``zG`` between sway and roll and between
    surge and pitch, are left out; :func:`critical_model_factor_coupled` keeps
    them).

    Returns
    -------
    ndarray, shape (6, 2)
        ``[a1, a0]`` per axis: the effective ``Kv`` (1/s) and ``Kp`` (1/s^2).
    """
    eta0 = checked_operating_point(eta0)
    closed = model_error_closed_loop(kp, kv, hydro_scale, params, eta0, nu0=nu0)
    blocks = _axis_blocks(np.asarray(closed.A), eta0, nu0)
    # block = [[0, 1], [-a0, -a1]]: trace = -a1, det = a0.
    return np.column_stack([-np.trace(blocks, axis1=1, axis2=2), np.linalg.det(blocks)])


def _closed_form_coefficients(
    kp: np.ndarray, kv: np.ndarray, k: float, params: OdinParameters
) -> np.ndarray:
    """``[a1, a0]`` per axis of ODIN's decoupled closed form (see the module's functions)."""
    mt = params.m + params.added_mass
    gain = (params.m + k * params.added_mass) / mt
    coeff = np.empty((N_DOF, 2))
    coeff[:3, 0] = gain * kv[:3] - (k - 1.0) * params.dt2 / mt
    coeff[:3, 1] = gain * kp[:3]
    coeff[3:, 0] = kv[3:] - (k - 1.0) * params.d2 / params.inertia
    coeff[3:, 1] = kp[3:]
    return coeff


def _diagonal_terms(plant: PlantDescription) -> tuple[np.ndarray, ...]:
    """Per body axis: ``diag(M)``, ``diag(M_A)``, ``D_lin``, ``D_quad`` (6 each, SI)."""
    if isinstance(plant, Vehicle):
        return (
            np.diag(mass_matrix(plant)),
            np.diag(added_mass_matrix(plant)),
            plant.D_lin,
            plant.D_quad,
        )
    from ..dynamics import mass_matrix as odin_mass_matrix

    added = np.array([plant.added_mass] * 3 + [0.0] * 3)
    return (
        np.diag(odin_mass_matrix(plant)),
        added,
        np.array([plant.dt2] * 3 + [plant.d2] * 3),
        np.array([plant.dt1] * 3 + [plant.d1] * 3),
    )


def decoupled_axis_terms(
    params: PlantDescription | None = None, eta0: Any = None, nu0: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """The decoupled model-error terms ``alpha`` and ``beta`` of each task axis.

    Each body axis j on its own (the mass matrix's off-diagonal couplings left
    out): ``M_jj nu_dot_j = (M_RB_jj + k M_A_jj) a_j + (k - 1) d_j nu_j``, with
    ``d_j = D_lin_j + 2 D_quad_j |nu0_j|`` the slope of ``D(nu) nu`` at the
    velocity ``nu0`` (``D_lin_j`` at rest). So ``alpha_j = M_A_jj / M_jj`` and
    ``beta_j = d_j / M_jj`` (1/s); they are carried to the task axes by
    ``B(eta0)``: ``alpha = diag(B diag(alpha_j) B^-1)``, likewise ``beta``.
    Task axis i then has ``s^2 + a1 s + a0`` with ``a1 = (1 + (k - 1) alpha_i)
    Kv_i - (k - 1) beta_i`` and ``a0 = (1 + (k - 1) alpha_i) Kp_i``.

    For ODIN (``M_A`` and ``D`` the same on the three axes of a group) this is
    the closed form of SPEC sec. 5 at any ``eta0``: ``alpha = m_a / (m + m_a)``,
    ``beta = dt2 / (m + m_a)`` in translation, ``alpha = 0``, ``beta = d2 / I``
    in rotation.

    Parameters
    ----------
    params : OdinParameters or Vehicle, optional
        The plant; ODIN's paper parameters by default.
    eta0 : array_like, shape (6,), optional
        Pose (NED m, rad) whose ``B(eta0)`` maps body to task axes;
        :data:`~.linearization.DEFAULT_OPERATING_POINT` by default.
    nu0 : array_like, shape (6,), optional
        Body velocity (m/s, rad/s) at which the quadratic damping is linearised;
        at rest by default.

    Returns
    -------
    alpha, beta : ndarray, shape (6,)
        Dimensionless, and 1/s.
    """
    plant = plant_description(params)
    eta0 = checked_operating_point(eta0)
    nu0 = checked_velocity(nu0)
    mass, added, d_lin, d_quad = _diagonal_terms(plant)
    damping = d_lin + 2.0 * d_quad * np.abs(nu0)
    b = kinematics_matrix(eta0)
    b_inv = np.linalg.inv(b)
    alpha = np.diag(b @ np.diag(added / mass) @ b_inv).copy()
    beta = np.diag(b @ np.diag(damping / mass) @ b_inv).copy()
    return alpha, beta


def _decoupled_coefficients(
    kp: np.ndarray, kv: np.ndarray, k: float, alpha: np.ndarray, beta: np.ndarray
) -> np.ndarray:
    gain = 1.0 + (k - 1.0) * alpha
    return np.column_stack([gain * kv - (k - 1.0) * beta, gain * kp])


def _uses_odin_closed_form(plant: PlantDescription, nu0: Any) -> bool:
    return isinstance(plant, OdinParameters) and nu0 is None


def model_error_axis_poles(
    kp: Any,
    kv: Any,
    hydro_scale: float,
    params: PlantDescription | None = None,
    eta0: Any = None,
    nu0: Any = None,
) -> np.ndarray:
    """Closed-form poles (1/s) of each axis with a model-error factor k.

    Decoupled axes at rest: translation
    ``(m + m_a) x_ddot = (m + k m_a) a + (k - 1) dt2 x_dot``, rotation
    ``I x_ddot = I a + (k - 1) d2 x_dot`` with ``a = -Kp x - Kv x_dot``
    (``M_RB``'s ``zG`` couplings and the quadratic terms, zero at rest, left
    out). For a vehicle, or at a velocity ``nu0``, the same decoupled form on
    the diagonal of its matrices (:func:`decoupled_axis_terms`).

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    hydro_scale : float
        Model-error factor k (> 0).
    params : OdinParameters or Vehicle, optional
        The plant; ODIN's paper parameters by default.
    eta0, nu0 : array_like, optional
        See :func:`decoupled_axis_terms` (ODIN's closed form needs neither).

    Returns
    -------
    ndarray of complex, shape (6, 2)
    """
    kp, kv = validate_gains(kp, kv)
    k = validate_positive(hydro_scale, "hydro_scale", "")
    plant = plant_description(params)
    if _uses_odin_closed_form(plant, nu0):
        coeff = _closed_form_coefficients(kp, kv, k, plant)
    else:
        coeff = _decoupled_coefficients(kp, kv, k, *decoupled_axis_terms(plant, eta0, nu0))
    return np.array([np.sort_complex(np.roots([1.0, a1, a0])) for a1, a0 in coeff])


def critical_model_factor_closed_form(
    kp: Any,
    kv: Any,
    params: PlantDescription | None = None,
    eta0: Any = None,
    nu0: Any = None,
) -> np.ndarray:
    """Closed-form critical factor k per axis (SPEC sec. 5).

    ODIN at rest: rotation ``1 + I Kv / d2``; translation
    ``(m Kv + dt2) / (dt2 - m_a Kv)`` when ``dt2 > m_a Kv``, else +inf (the
    over-estimated added mass raises the feedback gain faster than the
    over-estimated damping eats it). For a vehicle, or at a velocity ``nu0``,
    the same from the diagonal of its matrices (:func:`decoupled_axis_terms`):
    ``k = 1 + Kv / (beta - alpha Kv)`` when ``beta > alpha Kv``, else +inf;
    per body axis ``(M_RB_jj Kv + d_j) / (d_j - M_A_jj Kv)``.

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    params : OdinParameters or Vehicle, optional
        The plant; ODIN's paper parameters by default.
    eta0, nu0 : array_like, optional
        See :func:`decoupled_axis_terms` (ODIN's closed form needs neither).

    Returns
    -------
    ndarray, shape (6,)
    """
    kp, kv = validate_gains(kp, kv)
    p = plant_description(params)
    out = np.empty(N_DOF)
    if _uses_odin_closed_form(p, nu0):
        for i in range(3):
            denom = p.dt2 - p.added_mass * kv[i]
            out[i] = (p.m * kv[i] + p.dt2) / denom if denom > 0.0 else math.inf
        out[3:] = 1.0 + p.inertia * kv[3:] / p.d2 if p.d2 > 0.0 else math.inf
        return out
    alpha, beta = decoupled_axis_terms(p, eta0, nu0)
    for i in range(N_DOF):
        denom = beta[i] - alpha[i] * kv[i]
        out[i] = 1.0 + kv[i] / denom if denom > 0.0 else math.inf
    return out


def first_unstable_factor(is_stable: Callable[[float], bool], cap: float) -> float:
    """Smallest k in (1, cap] with ``is_stable(k)`` false; +inf if none on the scan.

    A geometric scan of ``k - 1`` from 1e-3 to ``cap - 1`` (40 points)
    brackets the first loss of stability, then bisection narrows it to a
    relative 1e-6.
    """
    if not is_stable(1.0):
        msg = "the closed loop is unstable with an exact model (k = 1): check the gains"
        raise ConfigurationError(msg)
    lo = 1.0
    hi = math.nan
    for dk in np.geomspace(_FACTOR_START, cap - 1.0, _FACTOR_SCAN_POINTS):
        k = 1.0 + float(dk)
        if not is_stable(k):
            hi = k
            break
        lo = k
    if math.isnan(hi):
        return math.inf
    return bisect_stability_boundary(is_stable, lo, hi, _FACTOR_RTOL)


def validate_model_factor_cap(cap: Any) -> float:
    """The largest model-error factor to search, checked: finite and above the scan's start.

    Raises
    ------
    ConfigurationError
        If ``cap`` is not a finite number > ``1 + 1e-3``.
    """
    cap = validate_positive(cap, "model-factor cap", "")
    if cap <= 1.0 + _FACTOR_START:
        msg = f"model-factor cap must exceed {1.0 + _FACTOR_START}, got {cap!r}"
        raise ConfigurationError(msg)
    return cap


def critical_model_factor(
    kp: Any,
    kv: Any,
    params: PlantDescription | None = None,
    eta0: Any = None,
    cap: float = DEFAULT_MODEL_FACTOR_CAP,
    nu0: Any = None,
) -> np.ndarray:
    """Critical model-error factor k per axis, from the numerical linearisation.

    For each axis, the smallest ``k >= 1`` at which the axis's block of the
    linearised closed loop (:func:`model_error_axis_coefficients`: the
    effective ``Kv`` or ``Kp``) stops being positive, by scan and bisection
    (relative 1e-6). +inf when the axis is still stable at ``cap``.

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    params : OdinParameters or Vehicle, optional
        The plant: ODIN's parameters (the paper's by default) or any vehicle.
    eta0 : array_like, optional
        Operating point; :data:`DEFAULT_OPERATING_POINT` by default.
    cap : float, optional
        Largest factor searched.
    nu0 : array_like, shape (6,), optional
        Body velocity (m/s, rad/s) of the operating point (see
        :func:`model_error_closed_loop`); at rest by default.

    Returns
    -------
    ndarray, shape (6,)
    """
    kp, kv = validate_gains(kp, kv)
    eta0 = checked_operating_point(eta0)
    cap = validate_model_factor_cap(cap)

    @functools.cache
    def coefficients(k: float) -> np.ndarray:
        return model_error_axis_coefficients(kp, kv, k, params, eta0, nu0=nu0)

    return np.array(
        [
            first_unstable_factor(lambda k, i=i: bool(np.all(coefficients(k)[i] > 0.0)), cap)
            for i in range(N_DOF)
        ]
    )


def critical_model_factor_coupled(
    kp: Any,
    kv: Any,
    params: PlantDescription | None = None,
    eta0: Any = None,
    cap: float = DEFAULT_MODEL_FACTOR_CAP,
    nu0: Any = None,
) -> float:
    """Smallest ``k >= 1`` at which the full 12-state linearised loop loses stability.

    Like :func:`critical_model_factor` but on every eigenvalue of
    :func:`model_error_closed_loop` (at rest, or moving at ``nu0``), cross-axis
    couplings included. +inf when still stable at ``cap``.
    """
    kp, kv = validate_gains(kp, kv)
    eta0 = checked_operating_point(eta0)
    cap = validate_model_factor_cap(cap)

    def is_stable(k: float) -> bool:
        poles = model_error_closed_loop(kp, kv, k, params, eta0, nu0=nu0).poles()
        return bool(np.max(poles.real) < 0.0)

    return first_unstable_factor(is_stable, cap)
