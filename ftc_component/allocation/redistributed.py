"""``redistributed``: the redistributed pseudoinverse, Eq. 15 then saturate, fix and re-solve."""

from __future__ import annotations

import numpy as np

from .interface import (
    AllocationResult,
    Allocator,
    ThrustBox,
    _as_bounds,
    _as_problem,
    _as_task_axes,
    _within_box,
)
from .linalg import _weighted_min_norm
from .pinv import _eq15

__all__ = ["allocate_redistributed", "RedistributedAllocator"]


def allocate_redistributed(
    mu: np.ndarray,
    demand: np.ndarray,
    psi: np.ndarray,
    limit: float | np.ndarray | ThrustBox,
    *,
    task_axes=None,
) -> AllocationResult:
    """Redistributed pseudoinverse: Eq. 15, then saturate, fix and re-solve.

    Returns Eq. 15's answer itself when it is within the limits. Otherwise every
    thruster beyond a bound is set to that bound (the upper one above it, the
    lower one below it: each side at its own limit) and fixed,
    the demand those fixed thrusters leave is re-allocated over the free ones
    by the same weighted minimum-norm rule (least squares if they no longer
    span the task), and this repeats until no free thruster exceeds its limit.
    At most ``n`` rounds; fast, not optimal (see :func:`allocate_box_qp`).

    Saturation-aware allocators keep every ``F_i`` in its box, hold failed
    thrusters at exactly 0 and report ``unallocated = a - mu F``. They never
    raise for a rank-deficient task: they return the best effort and report
    the rest.

    Parameters
    ----------
    mu, demand, psi
        As in :func:`allocate_pinv`.
    limit : float or ndarray, shape (n,), or ThrustBox
        Per-thruster limit (N), > 0 (the box ``[-limit_i, limit_i]``), or the
        asymmetric box ``[lower_i, upper_i]`` (N) of a curve and a slew window.
    task_axes : sequence of int, optional
        As in :func:`allocate_pinv`.
    """
    mu, a, weights = _as_problem(mu, demand, psi)
    axes = _as_task_axes(task_axes, mu.shape[0])
    lower, upper = _as_bounds(limit, mu.shape[1])
    first = _eq15(mu, a, weights)
    if first is not None and _within_box(first, lower, upper):
        return AllocationResult(first, np.zeros(mu.shape[0]), False, axes)
    thrust = np.zeros(mu.shape[1])
    free = weights > 0.0
    while np.any(free):
        rest = a - mu[:, ~free] @ thrust[~free]
        sub, _, _ = _weighted_min_norm(mu[:, free], rest, weights[free])
        above = sub > upper[free]
        over = above | (sub < lower[free])
        index = np.flatnonzero(free)
        if not np.any(over):
            thrust[index] = sub
            break
        hit = index[over]
        thrust[hit] = np.where(above[over], upper[hit], lower[hit])
        free[hit] = False
    return AllocationResult(thrust, a - mu @ thrust, True, axes)


class RedistributedAllocator(Allocator):
    """``redistributed``: Eq. 16 when within the limit, else :func:`allocate_redistributed`.

    The six-axis step goes through the constant-``E`` fast path; only a step
    whose Eq. 16 answer exceeds the limit is re-allocated on ``mu``.
    """

    __slots__ = ()

    name = "redistributed"
    handles_saturation = True
    uses_constant_e_fast_path = True

    def allocate(self, mu, demand, psi, limit, *, task_axes=None) -> AllocationResult:
        """:func:`allocate_redistributed`."""
        return allocate_redistributed(mu, demand, psi, limit, task_axes=task_axes)
