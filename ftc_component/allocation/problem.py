"""The inputs of an allocation problem, checked: task map, demand, fault weights, limits, task axes.

The task-space map ``mu`` (m x n, Eq. 10) takes thruster forces ``F`` (N) to
task accelerations (m/s^2, rad/s^2); the demand ``a = x_ddot_cmd - beta`` has
the same units; ``psi`` is the diagonal of the thruster fault matrix ``Psi`` of
Eq. 15 (0 failed, 1 healthy, a fraction weights a degraded thruster).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigurationError
from ..parameters import N_DOF, N_THRUSTERS

__all__ = ["validate_psi"]


def validate_psi(psi: np.ndarray, n: int = N_THRUSTERS) -> np.ndarray:
    """Return ``psi`` as ``n`` floats in [0, 1], or raise ``ConfigurationError``."""
    weights = np.asarray(psi, dtype=float)
    if weights.shape != (n,):
        msg = f"psi must hold {n} thruster weights, got shape {weights.shape}"
        raise ConfigurationError(msg)
    # Python comparisons on the floats: a NaN fails them; much faster than np.any here.
    if not all(0.0 <= w <= 1.0 for w in weights.tolist()):
        msg = f"psi weights must lie in [0, 1], got {weights.tolist()}"
        raise ConfigurationError(msg)
    return weights


def _as_task_axes(task_axes, m: int) -> tuple[int, ...]:
    """``task_axes`` as ``m`` distinct axes in 0..5 (default ``0..m-1``)."""
    axes = tuple(range(m)) if task_axes is None else tuple(int(i) for i in task_axes)
    if len(axes) != m or any(i < 0 or i >= N_DOF for i in axes) or len(set(axes)) != m:
        msg = f"task_axes {axes} must name {m} distinct axes in 0..{N_DOF - 1}"
        raise ConfigurationError(msg)
    return axes


def _as_problem(mu, demand, psi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(mu, a, psi)`` as float arrays: a finite m x n map, m finite demands, n weights."""
    mu = np.asarray(mu, dtype=float)
    # A sum is finite exactly when every entry is (for entries far below 1e308).
    if mu.ndim != 2 or mu.shape[0] > mu.shape[1] or not math.isfinite(mu.sum()):
        msg = f"mu must be a finite m x n matrix with m <= n, got shape {mu.shape}"
        raise ConfigurationError(msg)
    a = np.asarray(demand, dtype=float)
    if a.shape != (mu.shape[0],) or not math.isfinite(a.sum()):
        msg = f"demand must hold {mu.shape[0]} finite task accelerations, got {a!r}"
        raise ConfigurationError(msg)
    return mu, a, validate_psi(psi, mu.shape[1])


def _as_limits(limit, n: int) -> np.ndarray:
    """Per-thruster limits (N), ``n`` finite values > 0, from a scalar or an array."""
    if isinstance(limit, (int, float)):
        lim = np.full(n, float(limit))
    else:
        lim = np.broadcast_to(np.asarray(limit, dtype=float), (n,)).copy()
    if not all(0.0 < x < math.inf for x in lim.tolist()):
        msg = f"thrust limits must be finite and > 0 N, got {np.asarray(limit).tolist()}"
        raise ConfigurationError(msg)
    return lim


def _within(thrust: np.ndarray, lim: np.ndarray) -> bool:
    """Every ``|thrust_i| <= lim_i``."""
    return all(abs(f) <= x for f, x in zip(thrust.tolist(), lim.tolist(), strict=True))
