"""A pure-Python ODIN plant with the FMU's fixed-step RK4, for cross-checks."""

from __future__ import annotations

import math

import numpy as np

from .dynamics import OdinModel
from .errors import ConfigurationError
from .kinematics import check_pitch, kinematics_matrix
from .parameters import N_THRUSTERS, OdinParameters
from .thrusters import (
    delivered_thrust,
    effort_derivative,
    motor_current,
    saturate,
    validate_efficiency,
    validate_fault_modes,
)

__all__ = ["substep_count", "plant_derivative", "ReferencePlant"]


def substep_count(step: float, internal_step: float) -> int:
    """Number of equal RK4 substeps the plant takes over a communication step.

    ``ceil(step / internal_step)`` with a relative slack of 1e-9, so a 10 ms step
    at a 1 ms internal step is exactly 10 substeps. The FMU uses the same rule.
    """
    return max(1, math.ceil(step / internal_step * (1.0 - 1e-9)))


def plant_derivative(
    state: np.ndarray,
    thrust_cmd: np.ndarray,
    fault: np.ndarray,
    efficiency: np.ndarray,
    model: OdinModel,
) -> np.ndarray:
    """Derivative of the plant state ``[eta, nu, effort (if lag)]``.

    Parameters
    ----------
    state : ndarray
        ``eta`` (6, NED m and rad), ``nu`` (6, body m/s and rad/s) and, when
        ``thrust_tau > 0``, the 8 thruster efforts (N).
    thrust_cmd, fault, efficiency : ndarray
        The plant inputs of SPEC sec. 3, held over the step.
    model : OdinModel
        The plant's (true) model.
    """
    params = model.params
    eta, nu = state[:6], state[6:12]
    lagged = params.thrust_tau > 0.0
    effort = state[12:] if lagged else saturate(thrust_cmd, params.thrust_max)
    tau = model.thruster_config @ delivered_thrust(effort, fault, efficiency)
    check_pitch(float(eta[4]))
    eta_dot = kinematics_matrix(eta) @ nu
    nu_dot = model.mass_inv @ (tau - model.nonlinear_forces(eta, nu))
    parts = [eta_dot, nu_dot]
    if params.thrust_tau > 0.0:
        parts.append(effort_derivative(effort, thrust_cmd, params))
    return np.concatenate(parts)


class ReferencePlant:
    """ODIN integrated with classical RK4 at a fixed internal step.

    Mirrors the FMU's Co-Simulation interface: set inputs, ``do_step``, read
    outputs. Time is ``t0 + n h`` as passed by the caller, never accumulated.

    Parameters
    ----------
    params : OdinParameters, optional
        The plant's physical parameters.
    internal_step : float, optional
        RK4 step (s), 1 ms by default, as the FMU's ``internal_step`` parameter.
    eta0, nu0 : array_like, optional
        Initial pose (NED m, rad) and body velocity (m/s, rad/s).
    """

    def __init__(
        self,
        params: OdinParameters | None = None,
        internal_step: float = 1e-3,
        eta0: np.ndarray | None = None,
        nu0: np.ndarray | None = None,
    ):
        if not (internal_step > 0.0 and math.isfinite(internal_step)):
            msg = f"internal_step must be a positive number of seconds, got {internal_step!r}"
            raise ConfigurationError(msg)
        self.model = OdinModel(params)
        self.params = self.model.params
        self.internal_step = float(internal_step)
        n_lag = N_THRUSTERS if self.params.thrust_tau > 0.0 else 0
        self.state = np.zeros(12 + n_lag)
        if eta0 is not None:
            self.state[:6] = eta0
        if nu0 is not None:
            self.state[6:12] = nu0
        check_pitch(float(self.state[4]))
        self.thrust_cmd = np.zeros(N_THRUSTERS)
        self.fault = np.zeros(N_THRUSTERS, dtype=np.int64)
        self.efficiency = np.ones(N_THRUSTERS)

    def set_inputs(
        self,
        thrust_cmd: np.ndarray,
        fault: np.ndarray | None = None,
        efficiency: np.ndarray | None = None,
    ) -> None:
        """Set the held inputs: commands (N), fault modes, efficiencies."""
        cmd = np.asarray(thrust_cmd, dtype=float)
        if cmd.shape != (N_THRUSTERS,) or not np.all(np.isfinite(cmd)):
            msg = f"thrust_cmd must be {N_THRUSTERS} finite forces, got {cmd!r}"
            raise ConfigurationError(msg)
        self.thrust_cmd = cmd.copy()
        if fault is not None:
            self.fault = validate_fault_modes(fault)
        if efficiency is not None:
            self.efficiency = validate_efficiency(efficiency)

    def _derivative(self, state: np.ndarray) -> np.ndarray:
        return plant_derivative(state, self.thrust_cmd, self.fault, self.efficiency, self.model)

    def do_step(self, step: float) -> None:
        """Advance the state by ``step`` seconds in equal RK4 substeps."""
        if not (step > 0.0 and math.isfinite(step)):
            msg = f"communication step must be > 0 s, got {step!r}"
            raise ConfigurationError(msg)
        n = substep_count(step, self.internal_step)
        h = step / n
        x = self.state
        for _ in range(n):
            k1 = self._derivative(x)
            k2 = self._derivative(x + 0.5 * h * k1)
            k3 = self._derivative(x + 0.5 * h * k2)
            k4 = self._derivative(x + h * k3)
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
        if self.params.thrust_tau > 0.0:
            return self.state[12:].copy()
        return saturate(self.thrust_cmd, self.params.thrust_max)

    @property
    def thrust(self) -> np.ndarray:
        """Delivered thruster forces (N) for the present state and inputs."""
        return delivered_thrust(self._effort(), self.fault, self.efficiency)

    @property
    def current(self) -> np.ndarray:
        """Motor currents (A) for the present state and inputs."""
        return motor_current(self._effort(), self.fault, self.params)
