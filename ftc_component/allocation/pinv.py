"""``pinv``: the paper's allocation, Eq. 11/15, evaluated directly on the task-space map ``mu``."""

from __future__ import annotations

import numpy as np

from ..errors import InfeasibleTaskError
from .feasibility import _infeasible_message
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

__all__ = ["allocate_pinv", "PseudoinverseAllocator"]


def _eq15(mu, a, psi):
    """Eq. 15's thrust, or None when ``mu Psi mu^T`` is rank-deficient."""
    thrust, rank, _ = _weighted_min_norm(mu, a, psi)
    return thrust if rank == mu.shape[0] else None


def allocate_pinv(
    mu: np.ndarray,
    demand: np.ndarray,
    psi: np.ndarray,
    *,
    limit: float | np.ndarray | ThrustBox | None = None,
    task_axes=None,
) -> AllocationResult:
    """Eq. 11/15: ``F = Psi mu^T (mu Psi mu^T)^-1 a``, the paper's allocation.

    Parameters
    ----------
    mu : ndarray, shape (m, n)
        Task-space thrust map of Eq. 10 ((m/s^2, rad/s^2) per N).
    demand : ndarray, shape (m,)
        ``a = x_ddot_cmd - beta`` (m/s^2, rad/s^2).
    psi : ndarray, shape (n,)
        Diagonal of the thruster fault matrix, in [0, 1].
    limit : float or ndarray or ThrustBox, optional
        Thrust limit (N) or box, only to set ``saturated``; the forces are never
        clipped.
    task_axes : sequence of int, optional
        Axes the rows of ``mu`` stand for (default ``0..m-1``), for reports.

    Returns
    -------
    AllocationResult
        ``unallocated`` is exactly zero: Eq. 15 solves ``mu F = a``.

    Raises
    ------
    InfeasibleTaskError
        When ``mu Psi mu^T`` is rank-deficient (test: :data:`RANK_RTOL`); the
        message names the fault set and the task axes.
    """
    mu, a, weights = _as_problem(mu, demand, psi)
    axes = _as_task_axes(task_axes, mu.shape[0])
    thrust, rank, s = _weighted_min_norm(mu, a, weights)
    if rank < mu.shape[0]:
        msg = _infeasible_message(weights, axes, rank, s)
        raise InfeasibleTaskError(msg)
    saturated = False
    if limit is not None:
        saturated = not _within_box(thrust, *_as_bounds(limit, mu.shape[1]))
    return AllocationResult(thrust, np.zeros(mu.shape[0]), saturated, axes)


class PseudoinverseAllocator(Allocator):
    """``pinv``: Eq. 16 evaluated directly in task space at every step (:func:`allocate_pinv`).

    The reference the constant-``E`` fast path (``pinv_fast``) is tested against;
    the limit only sets ``saturated``.
    """

    __slots__ = ()

    name = "pinv"
    handles_saturation = False
    uses_constant_e_fast_path = False

    def allocate(self, mu, demand, psi, limit, *, task_axes=None) -> AllocationResult:
        """:func:`allocate_pinv` with ``limit`` (N) for the ``saturated`` flag."""
        return allocate_pinv(mu, demand, psi, limit=limit, task_axes=task_axes)
