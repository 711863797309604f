"""Whether a reference is within a vehicle's authority: the thrust it demands against the limits."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..allocation import WeightedPseudoinverse, allocator_by_name, is_feasible
from ..axes import AXIS_NAMES, FULL_TASK, N_DOF
from ..errors import ConfigurationError, InfeasibleTaskError
from ..kinematics import check_pitch
from ..vehicle import Vehicle, VehicleModel, held_task_axes
from ..vehicle.model import restoring_arms

__all__ = [
    "AUTHORITY_RTOL",
    "FaultPhase",
    "PhaseAuthority",
    "AuthorityReport",
    "reference_body_motion",
    "kinematics_along",
    "nonlinear_forces_along",
    "reference_wrench",
    "check_authority",
]

AUTHORITY_RTOL = 1e-9
"""A thrust counts as over its limit when ``|F_i| > (1 + AUTHORITY_RTOL) limit_i``; an
unallocated task acceleration counts when its norm exceeds ``AUTHORITY_RTOL`` (m/s^2, rad/s^2)."""


@dataclass(frozen=True)
class FaultPhase:
    """One allocation configuration over a part of the reference.

    Attributes
    ----------
    label : str
        What it is, for reports (``"healthy"``, ``"after 80 s (thrusters 1, 5 lost)"``).
    start_s : float
        From this instant (s) to the end of the reference.
    psi : numpy.ndarray, shape (n,)
        The fault belief the controller allocates with (0 lost, 1 healthy).
    limit : numpy.ndarray, shape (n,)
        The box ``|F_i| <= limit_i`` (N, > 0) of each thruster.
    """

    label: str
    start_s: float
    psi: np.ndarray
    limit: np.ndarray


@dataclass(frozen=True)
class PhaseAuthority:
    """The reference's demand against one :class:`FaultPhase` (every number finite or None).

    Attributes
    ----------
    label, start_s
        The phase's.
    samples : int
        Reference samples checked (``t >= start_s``).
    held_axes : list of str
        The task axes the allocation holds in this phase (all six unless the
        controller degrades); empty when the fault set leaves the task infeasible.
    feasible : bool
        The allocation has an answer for every sample (False: the fault set
        leaves the six-axis task rank-deficient and the controller does not
        degrade, or no task is holdable).
    within : bool
        Feasible and, at every sample, within the limits: Eq. 15's thrust
        ``|F_i| <= limit_i`` for an allocator that does not handle saturation;
        no unallocated task acceleration for one that does.
    worst_ratio : float or None
        The largest ``|F_i| / limit_i`` of Eq. 15's (minimum-norm) thrust over the samples.
    worst_time_s : float or None
        Where: the instant (s) ...
    worst_position_m : list of 3 floats or None
        ... and ``x_d``'s position there (NED m).
    worst_thruster : int or None
        The thruster (1-based) at that ratio, ...
    worst_thrust_N : float or None
        ... its Eq. 15 thrust (N), ...
    worst_limit_N : float or None
        ... and its limit (N).
    over_samples : int
        Samples at which the reference exceeds the phase's authority (see ``within``).
    first_over_s, last_over_s : float or None
        The first and last of them (s).
    unallocated_max : list of 6 floats or None
        For an allocator that handles saturation, over the samples where Eq. 15
        exceeds a limit: the largest ``|a - mu F|`` per task axis (m/s^2 and
        rad/s^2) the allocator's answer leaves; None for Eq. 15 alone (it never
        leaves any: it exceeds the limits instead).
    unallocated_wrench_max : list of 6 floats or None
        The same as a body wrench ``M B^-1 (a - mu F)`` (N and N m), the largest
        magnitude per component.
    reason : str
        Why the phase is not ``within`` (empty when it is).
    """

    label: str
    start_s: float
    samples: int
    held_axes: list[str]
    feasible: bool
    within: bool
    worst_ratio: float | None = None
    worst_time_s: float | None = None
    worst_position_m: list[float] | None = None
    worst_thruster: int | None = None
    worst_thrust_N: float | None = None
    worst_limit_N: float | None = None
    over_samples: int = 0
    first_over_s: float | None = None
    last_over_s: float | None = None
    unallocated_max: list[float] | None = None
    unallocated_wrench_max: list[float] | None = None
    reason: str = ""

    def to_dict(self) -> dict:
        """Plain JSON-ready data."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class AuthorityReport:
    """The authority check of a reference: one :class:`PhaseAuthority` per phase.

    Attributes
    ----------
    phases : list of PhaseAuthority
    allocator : str
        The allocator's name.
    hydro_scale : float
        The believed model's factor on ``M_A``, ``C_A``, ``D``.
    current_ned_mps : list of 3 floats
        The water's velocity the demand was computed in (NED m/s).
    period_s : float
        The sampling step (s).
    """

    phases: list[PhaseAuthority] = field(default_factory=list)
    allocator: str = ""
    hydro_scale: float = 1.0
    current_ned_mps: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    period_s: float = 0.0

    @property
    def within(self) -> bool:
        """Every phase within the authority."""
        return all(p.within for p in self.phases)

    def to_dict(self) -> dict:
        """Plain JSON-ready data."""
        return {
            "within": self.within,
            "allocator": self.allocator,
            "hydro_scale": self.hydro_scale,
            "current_ned_mps": list(self.current_ned_mps),
            "period_s": self.period_s,
            "phases": [p.to_dict() for p in self.phases],
        }


def _trig(eta: np.ndarray) -> tuple[np.ndarray, ...]:
    phi, theta, psi = eta[:, 3], eta[:, 4], eta[:, 5]
    return np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)


def _rotations(cf, sf, ct, st, cp, sp) -> np.ndarray:
    """``J1`` of every sample, (N, 3, 3) (:func:`ftc_component.kinematics.rotation_matrix`)."""
    r = np.empty((cf.size, 3, 3))
    r[:, 0, 0], r[:, 0, 1], r[:, 0, 2] = cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st
    r[:, 1, 0], r[:, 1, 1], r[:, 1, 2] = sp * ct, cp * cf + sp * st * sf, -cp * sf + sp * cf * st
    r[:, 2, 0], r[:, 2, 1], r[:, 2, 2] = -st, ct * sf, ct * cf
    return r


def _b_inverse(rot, cf, sf, ct, st, w: np.ndarray) -> np.ndarray:
    """``B(eta)^-1 w`` per sample (:func:`ftc_component.kinematics.body_rates_from_task`)."""
    out = np.empty_like(w)
    out[:, :3] = np.einsum("nji,nj->ni", rot, w[:, :3])
    out[:, 3] = w[:, 3] - st * w[:, 5]
    out[:, 4] = cf * w[:, 4] + sf * ct * w[:, 5]
    out[:, 5] = -sf * w[:, 4] + cf * ct * w[:, 5]
    return out


def _b_dot_nu(rot, cf, sf, ct, st, nu: np.ndarray) -> np.ndarray:
    """``B_dot(eta, nu) nu`` per sample (:func:`ftc_component.kinematics.kinematics_matrix_dot`)."""
    u, v, w, p, q, r = nu.T
    tt = st / ct
    omega_v = np.stack([q * w - r * v, r * u - p * w, p * v - q * u], axis=1)
    out = np.empty_like(nu)
    out[:, :3] = np.einsum("nij,nj->ni", rot, omega_v)
    sq_cr = sf * q + cf * r
    cq_sr = cf * q - sf * r
    phid = p + tt * sq_cr
    ct2 = ct * ct
    out[:, 3] = phid * tt * cq_sr + cq_sr * sq_cr / ct2
    out[:, 4] = -phid * sq_cr
    out[:, 5] = phid * cq_sr / ct + cq_sr * st * sq_cr / ct2
    return out


def _kirchhoff(mass: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """``C(nu) nu`` of Kirchhoff's form of ``mass`` per sample: ``[n2 x a; n1 x a + n2 x b]``."""
    ab = nu @ mass.T
    a, b = ab[:, :3], ab[:, 3:]
    n1, n2 = nu[:, :3], nu[:, 3:]
    return np.hstack([np.cross(n2, a), np.cross(n1, a) + np.cross(n2, b)])


def _restoring(vehicle: Vehicle, cf, sf, ct, st) -> np.ndarray:
    """Fossen's ``g(eta)`` per sample (:func:`ftc_component.vehicle.model.restoring_forces`)."""
    net, ax, ay, az = restoring_arms(vehicle)
    return np.stack(
        [
            net * st,
            -net * ct * sf,
            -net * ct * cf,
            -ay * ct * cf + az * ct * sf,
            az * st + ax * ct * cf,
            -ax * ct * sf - ay * st,
        ],
        axis=1,
    )


def _reference(x_d, x_d_dot, x_d_ddot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    arrays = []
    for name, value in (("x_d", x_d), ("x_d_dot", x_d_dot), ("x_d_ddot", x_d_ddot)):
        arr = np.asarray(value, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != N_DOF or not np.all(np.isfinite(arr)):
            msg = f"{name} must be a finite array of shape (N, {N_DOF}), got {arr.shape}"
            raise ConfigurationError(msg)
        arrays.append(arr)
    if not arrays[0].shape == arrays[1].shape == arrays[2].shape:
        msg = "x_d, x_d_dot and x_d_ddot must have the same shape"
        raise ConfigurationError(msg)
    worst = int(np.argmax(np.abs(arrays[0][:, 4]))) if arrays[0].shape[0] else None
    if worst is not None:
        check_pitch(float(arrays[0][worst, 4]))
    return arrays[0], arrays[1], arrays[2]


def reference_body_motion(x_d, x_d_dot, x_d_ddot) -> tuple[np.ndarray, np.ndarray]:
    """The body velocity and acceleration of a vehicle exactly on the reference.

    ``nu_d = B(x_d)^-1 x_d_dot`` and ``nu_dot_d = B(x_d)^-1 (x_d_ddot - B_dot(x_d, nu_d)
    nu_d)`` (Eq. 2 and 5), per sample.

    Parameters
    ----------
    x_d, x_d_dot, x_d_ddot : array_like, shape (N, 6)
        The reference (NED m, rad) and its first two derivatives.

    Returns
    -------
    nu_d, nu_dot_d : numpy.ndarray, shape (N, 6)
        Body frame (m/s, rad/s; m/s^2, rad/s^2).
    """
    eta, rate, accel = _reference(x_d, x_d_dot, x_d_ddot)
    cf, sf, ct, st, cp, sp = _trig(eta)
    rot = _rotations(cf, sf, ct, st, cp, sp)
    nu = _b_inverse(rot, cf, sf, ct, st, rate)
    nu_dot = _b_inverse(rot, cf, sf, ct, st, accel - _b_dot_nu(rot, cf, sf, ct, st, nu))
    return nu, nu_dot


def kinematics_along(eta) -> np.ndarray:
    """``B(eta)`` of every sample, (N, 6, 6) (:func:`ftc_component.kinematics.kinematics_matrix`).

    Parameters
    ----------
    eta : array_like, shape (N, 6)
        Poses (NED m, rad), ``|pitch|`` below the singularity margin.
    """
    pose = np.asarray(eta, dtype=float).reshape(-1, N_DOF)
    if pose.shape[0]:
        check_pitch(float(pose[int(np.argmax(np.abs(pose[:, 4]))), 4]))
    cf, sf, ct, st, cp, sp = _trig(pose)
    b = np.zeros((pose.shape[0], N_DOF, N_DOF))
    b[:, :3, :3] = _rotations(cf, sf, ct, st, cp, sp)
    tt = st / ct
    b[:, 3, 3], b[:, 3, 4], b[:, 3, 5] = 1.0, sf * tt, cf * tt
    b[:, 4, 4], b[:, 4, 5] = cf, -sf
    b[:, 5, 4], b[:, 5, 5] = sf / ct, cf / ct
    return b


def _current(current_ned) -> np.ndarray | None:
    if current_ned is None:
        return None
    vc = np.asarray(current_ned, dtype=float).reshape(-1)
    if vc.shape != (3,) or not np.all(np.isfinite(vc)):
        msg = f"current_ned must be 3 finite numbers (NED m/s), got {current_ned!r}"
        raise ConfigurationError(msg)
    return vc if np.any(vc != 0.0) else None


def nonlinear_forces_along(model: VehicleModel, eta, nu, current_ned=None) -> np.ndarray:
    """``C(nu) nu + D(nu) nu + g(eta)`` of ``model`` at every sample, shape (N, 6) (N, N m).

    The numbers of :meth:`VehicleModel.nonlinear_forces` (Kirchhoff's ``C``; in a
    constant current ``current_ned``, NED m/s, ``C_A`` and ``D`` on the relative
    velocity), for arrays of poses ``eta`` and body velocities ``nu`` (N, 6).
    """
    pose = np.asarray(eta, dtype=float).reshape(-1, N_DOF)
    vel = np.asarray(nu, dtype=float).reshape(-1, N_DOF)
    cf, sf, ct, st, cp, sp = _trig(pose)
    vc = _current(current_ned)
    vel_r = vel
    if vc is not None:
        vel_r = vel.copy()
        vel_r[:, :3] -= np.einsum("nji,j->ni", _rotations(cf, sf, ct, st, cp, sp), vc)
    vehicle, hs = model.vehicle, model.hydro_scale
    damping = hs * (vehicle.D_lin + vehicle.D_quad * np.abs(vel_r)) * vel_r
    return (
        _kirchhoff(model.rigid_body_mass, vel)
        + _kirchhoff(model.added_mass, vel_r)
        + damping
        + _restoring(vehicle, cf, sf, ct, st)
    )


def reference_wrench(model: VehicleModel, x_d, x_d_dot, x_d_ddot, current_ned=None) -> np.ndarray:
    """The body wrench the reference demands of ``model``, per sample (N, N m).

    ``tau_d = M nu_dot_d + C(nu_d) nu_d + D(nu_d) nu_d + g(x_d)`` with ``nu_d`` and
    ``nu_dot_d`` of :func:`reference_body_motion`; in a current ``current_ned``
    (3,, NED m/s, constant) ``C_RB(nu_d) nu_d + C_A(nu_r) nu_r + D(nu_r) nu_r``
    with ``nu_r = nu_d - [J1^T v_c; 0]`` (Fossen's relative-velocity model, as
    :meth:`VehicleModel.nonlinear_forces`).

    Parameters
    ----------
    model : VehicleModel
        The model (the controller's: ``hydro_scale`` applied).
    x_d, x_d_dot, x_d_ddot : array_like, shape (N, 6)
    current_ned : array_like, shape (3,), optional

    Returns
    -------
    numpy.ndarray, shape (N, 6)
    """
    eta, rate, accel = _reference(x_d, x_d_dot, x_d_ddot)
    nu, nu_dot = reference_body_motion(eta, rate, accel)
    return nu_dot @ model.mass.T + nonlinear_forces_along(model, eta, nu, current_ned)


def _phase_axes(vehicle: Vehicle, config: np.ndarray, psi: np.ndarray, degrade: bool):
    """The axes the controller holds under ``psi`` (None: no answer)."""
    if not degrade:
        return FULL_TASK if is_feasible(config, psi) else None
    try:
        return held_task_axes(vehicle, psi)
    except InfeasibleTaskError:
        return None


def _check_phase(phase: FaultPhase, n: int) -> tuple[np.ndarray, np.ndarray]:
    psi = np.asarray(phase.psi, dtype=float).reshape(-1)
    limit = np.asarray(phase.limit, dtype=float).reshape(-1)
    if psi.shape != (n,) or not np.all((psi >= 0.0) & (psi <= 1.0)):
        msg = f"phase {phase.label!r}: psi must be {n} weights in [0, 1], got {psi.tolist()}"
        raise ConfigurationError(msg)
    if limit.shape != (n,) or not np.all(np.isfinite(limit) & (limit > 0.0)):
        msg = f"phase {phase.label!r}: limit must be {n} finite numbers > 0 N"
        raise ConfigurationError(msg)
    if not (math.isfinite(phase.start_s) and phase.start_s >= 0.0):
        msg = f"phase {phase.label!r}: start_s must be a finite number >= 0 s"
        raise ConfigurationError(msg)
    return psi, limit


def _eq15_thrust(model, axes, psi, tau, eta, accel, nu) -> np.ndarray:
    """Eq. 15's minimum-norm thrust of every sample, shape (N, n)."""
    config = model.thruster_config
    if axes == FULL_TASK:
        # mu F = a with six axes is E F = tau (SPEC sec. 4): the constant-E pseudoinverse
        return tau @ WeightedPseudoinverse(config).pinv(psi).T
    from ..allocation import allocate_pinv

    rows = list(axes)
    mu_all, demand_all = _task_problem(model, eta, accel, nu, tau)
    return np.array(
        [
            allocate_pinv(mu[rows], a[rows], psi, task_axes=axes).thrust
            for mu, a in zip(mu_all, demand_all, strict=True)
        ]
    ).reshape(-1, config.shape[1])


def _task_problem(model, eta, accel, nu, tau) -> tuple[np.ndarray, np.ndarray]:
    """``mu = B M^-1 E`` and ``a = x_d_ddot - beta`` of every sample (Eq. 10).

    With ``beta = B_dot nu - B M^-1 zeta`` and ``zeta = tau - M nu_dot`` this is
    ``a = B M^-1 tau``: the task acceleration the demanded wrench gives.
    """
    b = kinematics_along(eta)
    minv = model.mass_inv
    mu = b @ (minv @ model.thruster_config)
    demand = np.einsum("nij,nj->ni", b, tau @ minv.T)
    return mu, demand


def _unallocated(model, allocator, axes, psi, limit, eta, accel, nu, tau, over):
    """The allocator's ``a - mu F`` at the samples ``over``, as task accelerations and wrenches."""
    rows = list(axes)
    idx = np.flatnonzero(over)
    mu_all, demand_all = _task_problem(model, eta[idx], accel[idx], nu[idx], tau[idx])
    left = np.zeros((idx.size, N_DOF))
    for j in range(idx.size):
        res = allocator.allocate(mu_all[j][rows], demand_all[j][rows], psi, limit, task_axes=axes)
        left[j, rows] = res.unallocated
    # the wrench: M B^-1 (a - mu F)
    cf, sf, ct, st, cp, sp = _trig(eta[idx])
    rot = _rotations(cf, sf, ct, st, cp, sp)
    wrench = _b_inverse(rot, cf, sf, ct, st, left) @ model.mass.T
    return left, wrench


def check_authority(
    vehicle: Vehicle,
    times,
    x_d,
    x_d_dot,
    x_d_ddot,
    phases,
    *,
    hydro_scale: float = 1.0,
    allocator: str = "pinv_fast",
    degrade: bool = False,
    current_ned=None,
) -> AuthorityReport:
    """Check the thrust a reference demands against the thrusters' limits, phase by phase.

    At every sample ``t_k`` of the reference the wrench it demands of the believed
    model (:func:`reference_wrench`: ``M nu_dot_d + C(nu_d) nu_d + D(nu_d) nu_d +
    g(x_d)``, the vehicle exactly on the reference, ``hydro_scale`` on ``M_A``,
    ``C_A``, ``D``) is allocated under each phase's fault belief from the phase's
    start on: Eq. 15's minimum-norm thrust (``F = E_Psi^+ tau`` with six held
    axes; on the held rows of ``mu`` otherwise), compared with the phase's limits
    (the ratio ``|F_i| / limit_i``); for an allocator that handles saturation
    (``box_qp``, ``redistributed``) the allocator itself is run where Eq. 15
    exceeds a limit, and the task acceleration it cannot produce is reported.
    Only the reference's feed-forward is checked: feedback on a tracking error
    and the integral term's share against a current come on top.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its ``E`` and model).
    times : array_like, shape (N,)
        The sample instants (s), non-decreasing.
    x_d, x_d_dot, x_d_ddot : array_like, shape (N, 6)
        The reference at ``times``.
    phases : sequence of FaultPhase
        The allocation configurations (the healthy one, and one from each fault's onset).
    hydro_scale : float, optional
        The believed model's factor (> 0).
    allocator : str, optional
        The allocator's name (:data:`ftc_component.allocation.ALLOCATOR_NAMES`).
    degrade : bool, optional
        Whether the controller drops axes an infeasible fault set cannot hold
        (:func:`ftc_component.vehicle.held_task_axes`).
    current_ned : array_like, shape (3,), optional
        The water's velocity (NED m/s) the demand is computed in.

    Returns
    -------
    AuthorityReport
    """
    t = np.asarray(times, dtype=float).reshape(-1)
    eta, rate, accel = _reference(x_d, x_d_dot, x_d_ddot)
    if t.shape[0] != eta.shape[0] or not np.all(np.isfinite(t)):
        msg = f"times must be {eta.shape[0]} finite instants (s)"
        raise ConfigurationError(msg)
    if not (math.isfinite(hydro_scale) and hydro_scale > 0.0):
        msg = f"hydro_scale must be a finite number > 0, got {hydro_scale!r}"
        raise ConfigurationError(msg)
    method = allocator_by_name(allocator)
    model = VehicleModel(vehicle, hydro_scale)
    n = model.thruster_config.shape[1]
    tau = reference_wrench(model, eta, rate, accel, current_ned)
    nu, _ = reference_body_motion(eta, rate, accel)
    results = []
    for phase in phases:
        psi, limit = _check_phase(phase, n)
        mine = t >= phase.start_s - 1e-9
        count = int(np.count_nonzero(mine))
        axes = _phase_axes(vehicle, model.thruster_config, psi, degrade)
        if axes is None:
            results.append(
                PhaseAuthority(
                    phase.label,
                    float(phase.start_s),
                    count,
                    [],
                    False,
                    False,
                    reason="the fault set leaves no task the allocation can hold",
                )  # fmt: skip
            )
            continue
        results.append(
            _phase_result(phase, model, method, axes, psi, limit, mine, t, eta, accel, nu, tau)
        )
    return AuthorityReport(
        phases=results,
        allocator=method.name,
        hydro_scale=float(hydro_scale),
        current_ned_mps=[0.0, 0.0, 0.0]
        if current_ned is None
        else [float(c) for c in np.asarray(current_ned, dtype=float).reshape(-1)],
        period_s=float(t[1] - t[0]) if t.size > 1 else 0.0,
    )


def _phase_result(phase, model, method, axes, psi, limit, mine, t, eta, accel, nu, tau):
    held = [AXIS_NAMES[i] for i in axes]
    count = int(np.count_nonzero(mine))
    if count == 0:
        return PhaseAuthority(phase.label, float(phase.start_s), 0, held, True, True)
    eta_m, accel_m, nu_m, tau_m, t_m = eta[mine], accel[mine], nu[mine], tau[mine], t[mine]
    thrust = _eq15_thrust(model, axes, psi, tau_m, eta_m, accel_m, nu_m)
    ratio = np.abs(thrust) / limit
    per_sample = np.max(ratio, axis=1)
    k = int(np.argmax(per_sample))
    i = int(np.argmax(ratio[k]))
    over = per_sample > 1.0 + AUTHORITY_RTOL
    left_max = wrench_max = None
    if method.handles_saturation and np.any(over):
        left, wrench = _unallocated(
            model, method, axes, psi, limit, eta_m, accel_m, nu_m, tau_m, over
        )
        left_max = np.max(np.abs(left), axis=0).tolist()
        wrench_max = np.max(np.abs(wrench), axis=0).tolist()
        still = np.linalg.norm(left, axis=1) > AUTHORITY_RTOL
        over_idx = np.flatnonzero(over)[still]
    else:
        over_idx = np.flatnonzero(over)
    within = over_idx.size == 0
    reason = ""
    if not within:
        reason = (
            f"thruster {i + 1} needs {abs(float(thrust[k, i])):.4g} N of its "
            f"{float(limit[i]):.4g} N ({float(per_sample[k]):.3g} x) at t = {float(t_m[k]):.2f} s"
        )
        if left_max is not None:
            reason += f"; the {method.name} allocation leaves {_wrench_text(wrench_max)} unmet"
    return PhaseAuthority(
        label=phase.label,
        start_s=float(phase.start_s),
        samples=count,
        held_axes=held,
        feasible=True,
        within=within,
        worst_ratio=float(per_sample[k]),
        worst_time_s=float(t_m[k]),
        worst_position_m=eta_m[k, :3].tolist(),
        worst_thruster=i + 1,
        worst_thrust_N=float(thrust[k, i]),
        worst_limit_N=float(limit[i]),
        over_samples=int(over_idx.size),
        first_over_s=float(t_m[over_idx[0]]) if over_idx.size else None,
        last_over_s=float(t_m[over_idx[-1]]) if over_idx.size else None,
        unallocated_max=left_max,
        unallocated_wrench_max=wrench_max,
        reason=reason,
    )


def _wrench_text(wrench: list[float]) -> str:
    force = math.sqrt(sum(w * w for w in wrench[:3]))
    moment = math.sqrt(sum(w * w for w in wrench[3:]))
    return f"up to {force:.3g} N and {moment:.3g} N m"
