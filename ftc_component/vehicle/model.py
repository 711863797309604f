"""Fossen's 6-DOF model of a vehicle: mass, Coriolis, damping, restoring (SPEC sec. 8).

In an ocean current ``v_c`` (NED, m/s; SPEC sec. 9) the relative velocity
``nu_r = nu - [J1(eta)^T v_c; 0]`` enters ``C_A`` and ``D`` (Fossen's
relative-velocity model): ``M nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r
+ g(eta) = tau`` with ``M = M_RB + M_A`` multiplying ``nu_dot``. That is the
reading of SPEC sec. 9, which names ``C_A`` and ``D`` only. Fossen's Handbook
(sec. 8.3, as SPEC sec. 9 cites it) writes ``M_A nu_r_dot``, which for a current
constant in NED differs from ``M_A nu_dot`` by ``M_A [S(omega) J1^T v_c; 0]`` while
the vehicle turns; that term is not modelled (nor in the plant FMU's C model, which
this one checks). Without a current (None, or all three components exactly 0)
every function computes what it computed before currents existed, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from ..kinematics import kinematics_matrix, rotation_matrix
from .configuration import thruster_config_matrix
from .description import Vehicle
from .validation import rigid_body_mass

__all__ = [
    "skew",
    "rigid_body_mass_matrix",
    "added_mass_matrix",
    "mass_matrix",
    "kirchhoff_coriolis_matrix",
    "rigid_body_coriolis_matrix",
    "added_mass_coriolis_matrix",
    "coriolis_matrix",
    "damping_matrix",
    "restoring_arms",
    "restoring_forces",
    "relative_velocity",
    "nonlinear_forces",
    "body_acceleration",
    "VehicleModel",
]


def skew(a: np.ndarray) -> np.ndarray:
    """The cross-product matrix ``S(a)`` (3x3): ``S(a) b = a x b``."""
    x, y, z = (float(v) for v in a)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rigid_body_mass_matrix(vehicle: Vehicle) -> np.ndarray:
    """``M_RB = [[m I3, -m S(r_G)], [m S(r_G), I_O]]`` (6x6), about CO."""
    return rigid_body_mass(vehicle.m, vehicle.r_G, vehicle.I_O)


def added_mass_matrix(vehicle: Vehicle, hydro_scale: float = 1.0) -> np.ndarray:
    """``M_A`` (6x6) scaled by ``hydro_scale``."""
    return hydro_scale * vehicle.M_A


def mass_matrix(vehicle: Vehicle, hydro_scale: float = 1.0) -> np.ndarray:
    """``M = M_RB + hydro_scale * M_A`` (6x6), symmetric positive definite."""
    return rigid_body_mass_matrix(vehicle) + added_mass_matrix(vehicle, hydro_scale)


def kirchhoff_coriolis_matrix(mass: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """The Coriolis-centripetal matrix of a symmetric 6x6 mass matrix, Kirchhoff's form.

    ``C = [[0, -S(M11 n1 + M12 n2)], [-S(M11 n1 + M12 n2), -S(M21 n1 + M22 n2)]]``
    with ``n1 = (u, v, w)``, ``n2 = (p, q, r)`` (Fossen 2011, Thm. 3.2). ``C`` is
    skew-symmetric, so ``nu^T C(nu) nu = 0``: it moves energy, never makes it. The
    two arguments of ``S`` are the halves of the generalised momentum ``M nu``.
    """
    momentum = (np.asarray(mass, dtype=float) @ np.asarray(nu, dtype=float)).tolist()
    a1, a2, a3, b1, b2, b3 = momentum  # (M11 n1 + M12 n2, M21 n1 + M22 n2)
    return np.array(
        [
            [0.0, 0.0, 0.0, 0.0, a3, -a2],
            [0.0, 0.0, 0.0, -a3, 0.0, a1],
            [0.0, 0.0, 0.0, a2, -a1, 0.0],
            [0.0, a3, -a2, 0.0, b3, -b2],
            [-a3, 0.0, a1, -b3, 0.0, b1],
            [a2, -a1, 0.0, b2, -b1, 0.0],
        ]
    )


def rigid_body_coriolis_matrix(nu: np.ndarray, vehicle: Vehicle) -> np.ndarray:
    """``C_RB(nu)`` (6x6), Kirchhoff's form of ``M_RB``."""
    return kirchhoff_coriolis_matrix(rigid_body_mass_matrix(vehicle), nu)


def added_mass_coriolis_matrix(
    nu: np.ndarray, vehicle: Vehicle, hydro_scale: float = 1.0
) -> np.ndarray:
    """``C_A(nu)`` (6x6), Kirchhoff's form of ``hydro_scale * M_A``."""
    return kirchhoff_coriolis_matrix(added_mass_matrix(vehicle, hydro_scale), nu)


def coriolis_matrix(nu: np.ndarray, vehicle: Vehicle, hydro_scale: float = 1.0) -> np.ndarray:
    """``C(nu) = C_RB(nu) + C_A(nu)`` (6x6), with ``nu`` body-frame."""
    return rigid_body_coriolis_matrix(nu, vehicle) + added_mass_coriolis_matrix(
        nu, vehicle, hydro_scale
    )


def damping_matrix(nu: np.ndarray, vehicle: Vehicle, hydro_scale: float = 1.0) -> np.ndarray:
    """``D(nu) = hydro_scale * (diag(D_lin) + diag(D_quad * |nu|))`` (6x6 diagonal)."""
    a = np.abs(np.asarray(nu, dtype=float))
    return np.diag(hydro_scale * (vehicle.D_quad * a + vehicle.D_lin))


def restoring_arms(vehicle: Vehicle) -> tuple[float, float, float, float]:
    """The constants of Fossen's ``g(eta)``: ``W - B`` (N) and the arms ``x_G W - x_B B``,
    ``y_G W - y_B B``, ``z_G W - z_B B`` (N m), in this order of operations.

    The one home of these numbers: :func:`restoring_forces`, the controller's and the Python
    plant's compiled terms and the authority check's per-sample ``g`` all take them here.
    """
    weight, buoyancy = vehicle.weight, vehicle.buoyancy
    arm_x, arm_y, arm_z = (
        float(g) * weight - float(b) * buoyancy
        for g, b in zip(vehicle.r_G, vehicle.r_B, strict=True)
    )
    return weight - buoyancy, arm_x, arm_y, arm_z


def restoring_forces(eta: np.ndarray, vehicle: Vehicle) -> np.ndarray:
    """Fossen's restoring vector ``g(eta)`` (6,): gravity and buoyancy, body frame (N, N m).

    ``W = m g`` acts at ``r_G`` and ``B = rho g V`` at ``r_B``
    (Fossen 2011, eq. 4.6); only roll and pitch enter.
    """
    phi, theta = float(eta[3]), float(eta[4])
    net, arm_x, arm_y, arm_z = restoring_arms(vehicle)
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array(
        [
            net * st,
            -net * ct * sf,
            -net * ct * cf,
            -arm_y * ct * cf + arm_z * ct * sf,
            arm_z * st + arm_x * ct * cf,
            -arm_x * ct * sf - arm_y * st,
        ]
    )


def _in_current(current_ned: np.ndarray | None) -> bool:
    """Whether ``current_ned`` is a current: not None and some component not exactly 0."""
    return current_ned is not None and bool(np.any(np.asarray(current_ned, dtype=float) != 0.0))


def relative_velocity(eta: np.ndarray, nu: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
    """``nu_r = nu - [J1(eta)^T v_c; 0]`` (6,): the body velocity relative to the water.

    Parameters
    ----------
    eta : array_like
        Pose ``[x, y, z, phi, theta, psi]`` (NED m, rad); only the angles enter.
    nu : array_like
        Body velocity ``[u, v, w, p, q, r]`` (m/s, rad/s).
    current_ned : array_like
        Ocean current velocity ``v_c`` (3,), NED frame (m/s), irrotational.
    """
    current_body = rotation_matrix(eta).T @ np.asarray(current_ned, dtype=float)
    nu_r = np.array(nu, dtype=float)
    nu_r[:3] -= current_body
    return nu_r


def nonlinear_forces(
    eta: np.ndarray,
    nu: np.ndarray,
    vehicle: Vehicle,
    hydro_scale: float = 1.0,
    current_ned: np.ndarray | None = None,
) -> np.ndarray:
    """``C(nu) nu + D(nu) nu + g(eta)`` (6,; N, N m).

    In a current ``current_ned`` (3,, NED m/s; see the module docstring)
    ``C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)``; None or zero: no current.
    """
    nu = np.asarray(nu, dtype=float)
    if _in_current(current_ned):
        nu_r = relative_velocity(eta, nu, current_ned)
        return (
            rigid_body_coriolis_matrix(nu, vehicle) @ nu
            + added_mass_coriolis_matrix(nu_r, vehicle, hydro_scale) @ nu_r
            + damping_matrix(nu_r, vehicle, hydro_scale) @ nu_r
            + restoring_forces(eta, vehicle)
        )
    return (
        coriolis_matrix(nu, vehicle, hydro_scale) @ nu
        + damping_matrix(nu, vehicle, hydro_scale) @ nu
        + restoring_forces(eta, vehicle)
    )


def body_acceleration(
    eta: np.ndarray,
    nu: np.ndarray,
    tau: np.ndarray,
    vehicle: Vehicle,
    hydro_scale: float = 1.0,
    current_ned: np.ndarray | None = None,
) -> np.ndarray:
    """``nu_dot = M^-1 (tau - C nu - D nu - g)``, body frame (m/s^2, rad/s^2).

    ``current_ned`` (3,, NED m/s) as in :func:`nonlinear_forces`.
    """
    forces = nonlinear_forces(eta, nu, vehicle, hydro_scale, current_ned)
    return np.linalg.solve(mass_matrix(vehicle, hydro_scale), np.asarray(tau) - forces)


class VehicleModel:
    """A vehicle's model with a fixed hydrodynamic scale: ``M``, ``E``, the state derivative.

    ``thruster_config``, ``mass``, ``mass_inv``, ``nonlinear_forces``,
    ``state_derivative``, for any vehicle (ODIN is ``odin.toml``); the matrices that do not change
    (``E``, ``M_RB``, ``M_A``, ``M``, ``M^-1``) are built once.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle described.
    hydro_scale : float, optional
        Factor on ``M_A``, ``C_A`` and ``D`` (a controller's model error).
    """

    def __init__(self, vehicle: Vehicle, hydro_scale: float = 1.0):
        self.vehicle = vehicle
        self.hydro_scale = float(hydro_scale)
        self.thruster_config = thruster_config_matrix(vehicle)
        self.rigid_body_mass = rigid_body_mass_matrix(vehicle)
        self.added_mass = added_mass_matrix(vehicle, self.hydro_scale)
        self.mass = self.rigid_body_mass + self.added_mass
        self.mass_inv = np.linalg.inv(self.mass)

    def wrench(self, thrust: np.ndarray) -> np.ndarray:
        """``tau = E F`` (6,; N, N m) of thruster forces ``F`` (n, N)."""
        return self.thruster_config @ np.asarray(thrust, dtype=float)

    def coriolis_matrix(self, nu: np.ndarray) -> np.ndarray:
        """``C(nu) = C_RB(nu) + C_A(nu)`` (6x6) of this model, from its stored mass matrices."""
        return kirchhoff_coriolis_matrix(self.rigid_body_mass, nu) + kirchhoff_coriolis_matrix(
            self.added_mass, nu
        )

    def nonlinear_forces(
        self, eta: np.ndarray, nu: np.ndarray, current_ned: np.ndarray | None = None
    ) -> np.ndarray:
        """``C(nu) nu + D(nu) nu + g(eta)`` (6,; N, N m) of this model.

        The same numbers as :func:`nonlinear_forces`, without rebuilding the mass
        matrices. In a current ``current_ned`` (3,, NED m/s) ``C_RB(nu) nu +
        C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)`` with ``nu_r`` from
        :func:`relative_velocity`; None or all three exactly 0: no current.
        """
        nu = np.asarray(nu, dtype=float)
        if _in_current(current_ned):
            nu_r = relative_velocity(eta, nu, current_ned)
            return (
                kirchhoff_coriolis_matrix(self.rigid_body_mass, nu) @ nu
                + kirchhoff_coriolis_matrix(self.added_mass, nu_r) @ nu_r
                + damping_matrix(nu_r, self.vehicle, self.hydro_scale) @ nu_r
                + restoring_forces(eta, self.vehicle)
            )
        return (
            self.coriolis_matrix(nu) @ nu
            + damping_matrix(nu, self.vehicle, self.hydro_scale) @ nu
            + restoring_forces(eta, self.vehicle)
        )

    def state_derivative(
        self,
        eta: np.ndarray,
        nu: np.ndarray,
        tau: np.ndarray,
        current_ned: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(eta_dot, nu_dot)`` for body wrench ``tau`` (N, N m): ``eta_dot = B(eta) nu``.

        ``nu_dot = M^-1 (tau - C(nu) nu - D(nu) nu - g(eta))``; with thruster
        forces ``F`` pass ``tau = self.wrench(F)``. In an ocean current
        ``current_ned`` (3,, NED m/s) the forces are those of
        :meth:`nonlinear_forces` in it; ``eta_dot`` is the velocity over ground.
        """
        eta_dot = kinematics_matrix(eta) @ np.asarray(nu, dtype=float)
        forces = self.nonlinear_forces(eta, nu, current_ned)
        nu_dot = self.mass_inv @ (np.asarray(tau, dtype=float) - forces)
        return eta_dot, nu_dot
