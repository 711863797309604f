"""``box_qp``: the exact box-constrained weighted least-squares allocation, solved by daqp."""

from __future__ import annotations

import math

import numpy as np

from ..errors import AllocationError, ConfigurationError
from .interface import (
    AllocationResult,
    Allocator,
    ThrustBox,
    _as_bounds,
    _as_problem,
    _as_task_axes,
    _within_box,
)
from .linalg import _lapack, _weighted_min_norm
from .pinv import _eq15

__all__ = ["allocate_box_qp", "BoxQpAllocator"]


def allocate_box_qp(
    mu: np.ndarray,
    demand: np.ndarray,
    psi: np.ndarray,
    limit: float | np.ndarray | ThrustBox,
    *,
    axis_weights: np.ndarray | None = None,
    regularization: float = 1e-6,
    task_axes=None,
) -> AllocationResult:
    """Exact box-constrained weighted least-squares allocation.

    Solves ``min ||W_v (mu F - a)||^2 + eps F^T Psi^-1 F`` subject to
    ``lower_i <= F_i <= upper_i`` (``|F_i| <= limit_i`` for a plain limit; failed
    thrusters held at 0), as its ``eps -> 0`` limit where that matters:

    1. Eq. 15's answer when it is within the limits (returned unchanged);
    2. else, if some ``F`` in the box gives ``mu F = a`` exactly, the one of
       least weighted norm ``F^T Psi^-1 F`` (an equality- and box-constrained QP:
       ``mu F = a`` then holds to solver precision);
    3. else the regularized least-squares QP above, with
       ``eps = regularization * ||W_v mu||_F^2`` (scale-free), then polished:
       the thrusters it puts at a bound stay there and the free ones get the
       exact (``eps -> 0``) least-squares answer, kept when it passes the KKT
       check. Step 2 is skipped when Eq. 15 itself proves ``a`` unattainable
       (``sum F_i^2 / psi_i > sum b_i |F_i| / psi_i``, ``b_i`` the bound on the
       side of ``F_i``: ``upper_i`` for ``F_i >= 0``, ``-lower_i`` otherwise).

    The QPs are solved by daqp (dual active set, native simple bounds); the
    note below gives the measurements behind that choice.

    Parameters
    ----------
    mu, demand, psi
        As in :func:`allocate_pinv`.
    limit : float or ndarray, shape (n,), or ThrustBox
        Per-thruster limit (N), > 0 (the box ``[-limit_i, limit_i]``), or the
        asymmetric box ``[lower_i, upper_i]`` (N; a curve's range, intersected by
        the controller with a slew window, which need not contain 0). A failed
        thruster is held at 0 whatever its box.
    axis_weights : ndarray, shape (m,), optional
        ``diag(W_v)``, weights of the task-axis residuals (default all 1).
    regularization : float, optional
        Relative ``eps`` of step 3, > 0.
    task_axes : sequence of int, optional
        As in :func:`allocate_pinv`.

    Notes
    -----
    Solver choice, measured by :func:`co_sim.bench.control.bench_qp_solvers`
    (``python -m co_sim.bench.control``; 200 saturated ODIN problems, half of
    them attainable; x86_64, Python 3.11, numpy 2.4, a shared 2-core machine,
    medians per problem):

    ============  ==========  ==========  =====================================
    solver        step 2      step 3      robustness
    ============  ==========  ==========  =====================================
    daqp 0.11     6.2 us      5.0 us      0 failures; ``|mu F - a|`` <= 4e-15;
                                          bounds within 1e-9 N (then clipped)
    quadprog      12.5 us     9.3 us      0 failures; ``|mu F - a|`` <= 5e-15;
                                          bounds within 1e-12 N
    lsq_linear    --          141 us      0 failures (bvls, reference only)
    ============  ==========  ==========  =====================================

    Both QP solvers agree on attainability in every case and reach the same
    optimum (relative objective gap below 1e-11); daqp takes simple bounds
    natively (no ``[I, -I]`` constraint matrix to build), reports an
    infeasible equality set by an exit flag instead of an exception, and is
    about twice as fast, so it is the one used. Per call of this function
    (``bench_allocators``, same run): 23 us within limits, 64 us attainable,
    86 us unattainable (medians; up to ~1.5x more when the machine is loaded).
    """
    mu, a, weights = _as_problem(mu, demand, psi)
    axes = _as_task_axes(task_axes, mu.shape[0])
    lower, upper = _as_bounds(limit, mu.shape[1])
    if not regularization > 0.0:
        msg = f"regularization must be > 0, got {regularization!r}"
        raise ConfigurationError(msg)
    wv = None if axis_weights is None else np.asarray(axis_weights, dtype=float)
    if wv is not None and (
        wv.shape != (mu.shape[0],) or not all(0.0 < x < math.inf for x in wv.tolist())
    ):
        msg = f"axis_weights must be {mu.shape[0]} finite weights > 0, got {wv!r}"
        raise ConfigurationError(msg)
    first = _eq15(mu, a, weights)
    if first is not None and _within_box(first, lower, upper):
        return AllocationResult(first, np.zeros(mu.shape[0]), False, axes)
    thrust = np.zeros(mu.shape[1])
    work = np.flatnonzero(weights > 0.0)
    if work.size:
        attainable = first is None or not _certainly_unattainable(first, weights, lower, upper)
        thrust[work] = _box_qp_working(
            mu[:, work], a, weights[work], lower[work], upper[work], wv, regularization, attainable
        )
    return AllocationResult(thrust, a - mu @ thrust, True, axes)


def _certainly_unattainable(
    eq15: np.ndarray, psi: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> bool:
    """A cheap proof that no ``F`` in the box meets ``mu F = a``, from Eq. 15's answer.

    With ``y = (mu Psi mu^T)^-1 a``, Eq. 15 is ``F_i = psi_i mu_i^T y``, so
    ``y^T a = sum F_i^2 / psi_i``, while over the box ``y^T mu F`` is at most
    ``sum max(lower_i g_i, upper_i g_i)``, ``g_i = mu_i^T y = F_i / psi_i``: that is
    ``sum b_i |F_i| / psi_i`` with ``b_i = upper_i`` where ``F_i >= 0`` and
    ``-lower_i`` otherwise (``lim_i`` both for a symmetric box). If the first
    exceeds the second, ``a`` lies outside the attainable set ``{mu F : F in the
    box}``. False means only "not proven".
    """
    margin = 0.0
    for f, w, lo, hi in zip(
        eq15.tolist(), psi.tolist(), lower.tolist(), upper.tolist(), strict=True
    ):
        if w > 0.0:
            bound = hi if f >= 0.0 else -lo
            margin += abs(f) * (abs(f) - bound) / w
    return margin > 0.0


_QP_CACHE: dict[tuple[int, int], tuple[np.ndarray, ...]] = {}


def _qp_constants(m: int, n: int) -> tuple[np.ndarray, ...]:
    """daqp's constraint senses (bounds, then ``m`` equalities), zero cost, no rows; cached."""
    key = (m, n)
    if key not in _QP_CACHE:
        sense_eq = np.concatenate([np.zeros(n, np.int32), np.full(m, 5, np.int32)])
        _QP_CACHE[key] = (sense_eq, np.zeros(n, np.int32), np.zeros(n), np.zeros((0, n)))
    return _QP_CACHE[key]


def _box_qp_working(mu, a, psi, lower, upper, wv, regularization, attainable=True) -> np.ndarray:
    """Steps 2-3 of :func:`allocate_box_qp` over the working thrusters only (daqp).

    ``wv`` is ``diag(W_v)``, or None for all ones. ``attainable=False`` (proven
    by :func:`_certainly_unattainable`) skips step 2.
    """
    import daqp  # on first use, as scipy's LAPACK: importing the allocators stays light

    m, n = mu.shape
    sense_eq, sense_box, zero, no_rows = _qp_constants(m, n)
    inv_w = 1.0 / psi
    if attainable:
        # Step 2: min 1/2 F^T Psi^-1 F  s.t.  mu F = a (sense 5),  lower <= F <= upper.
        sol, _, flag, _ = daqp.solve(
            np.diag(inv_w),
            zero,
            mu,
            np.concatenate([upper, a]),
            np.concatenate([lower, a]),
            sense_eq,
        )
        if flag == 1:
            return np.minimum(np.maximum(sol, lower), upper)
        # flag -1: a is not attainable in the box (any other failure: fall through too).
    # Step 3: min 1/2 F^T (mu^T Wv^2 mu + eps Psi^-1) F - (mu^T Wv^2 a)^T F  in the box.
    if wv is None:
        weighted, target = mu, a
    else:
        weighted, target = mu * wv[:, None], wv * a
    hessian = weighted.T @ weighted
    eps = regularization * float(np.trace(hessian))
    hessian.flat[:: n + 1] += eps * inv_w
    sol, _, flag, _ = daqp.solve(hessian, -(target @ weighted), no_rows, upper, lower, sense_box)
    if flag != 1:
        msg = (
            f"daqp failed on the box-constrained least squares (exit flag {flag}) for "
            f"demand {a.tolist()} and bounds {lower.tolist()} .. {upper.tolist()} N"
        )
        raise AllocationError(msg)
    sol = np.minimum(np.maximum(sol, lower), upper)
    tol = _KKT_RTOL * math.sqrt(eps / regularization) * max(map(abs, target.tolist()))
    return _polish(sol, weighted, target, psi, lower, upper, tol)


def _edge(bound: float, inward: float) -> float:
    """``bound`` moved by :data:`_ACTIVE_RTOL` of its magnitude towards the box's inside
    (``inward`` -1 for an upper bound, +1 for a lower one): within it a point counts as
    at the bound. ``bound * (1 - rtol)`` when that is the inside (a positive upper, a
    negative lower bound), as for the symmetric box."""
    if bound * inward <= 0.0:
        return bound * (1.0 - _ACTIVE_RTOL)
    return bound * (1.0 + _ACTIVE_RTOL)


def _polish(sol, weighted, target, psi, lower, upper, tol) -> np.ndarray:
    """Remove the ``eps`` bias of step 3 on the active set the QP found.

    The thrusters at a bound stay there; the free ones get the minimum-weighted-
    norm least-squares answer for the demand the fixed ones leave (the
    ``eps -> 0`` limit). The polished point is kept only if it is in the box and
    satisfies the KKT sign conditions of ``min ||W_v (mu F - a)||^2`` to ``tol``
    (then it is that convex problem's optimum); otherwise the QP's point is
    returned unchanged.
    """
    at_upper, at_lower, free = [], [], []
    fixed = sol.tolist()
    lows, highs = lower.tolist(), upper.tolist()
    for i, (lo, hi) in enumerate(zip(lows, highs, strict=True)):
        if fixed[i] >= _edge(hi, -1.0):
            at_upper.append(i)
            fixed[i] = hi
        elif fixed[i] <= _edge(lo, 1.0):
            at_lower.append(i)
            fixed[i] = lo
        else:
            free.append(i)
            fixed[i] = 0.0
    if not free:
        return sol
    polished = np.array(fixed)
    rest = target - weighted @ polished if at_upper or at_lower else target
    columns = weighted[:, free]
    for exact in (False, True):
        sub = _free_least_squares(columns, rest, psi[free], exact)
        if sub is None:
            continue
        values = sub.tolist()
        if not all(lows[i] <= f <= highs[i] for f, i in zip(values, free, strict=True)):
            continue
        polished[free] = sub
        grad = ((weighted @ polished - target) @ weighted).tolist()
        if any(grad[i] > tol for i in at_upper) or any(grad[i] < -tol for i in at_lower):
            continue
        return polished
    return sol


def _free_least_squares(mu, a, psi, exact):
    """Minimum-weighted-norm least squares ``mu F ~ a`` over the polished free set.

    ``exact=False``: the normal equations by Cholesky (LAPACK ``dposv``) when
    ``mu`` has at least as many rows as columns, None otherwise or if not
    positive definite; ``exact=True``: the SVD of :func:`_weighted_min_norm`.
    """
    if exact:
        return _weighted_min_norm(mu, a, psi)[0]
    if mu.shape[1] > mu.shape[0]:
        return None
    _, sol, info = _lapack("dposv")(mu.T @ mu, a @ mu)
    return sol if info == 0 else None


_ACTIVE_RTOL = 1e-9
"""A thruster within this fraction of its limit counts as at the limit when polishing."""

_KKT_RTOL = 1e-9
"""Relative tolerance of the KKT sign check of the polished least-squares point."""


class BoxQpAllocator(Allocator):
    """``box_qp``: Eq. 16 whenever it is within the limit, else :func:`allocate_box_qp`.

    The six-axis step goes through the constant-``E`` fast path; only a step
    whose Eq. 16 answer exceeds the limit is re-allocated on ``mu``, with all
    task axes weighted alike and the default regularization.
    """

    __slots__ = ()

    name = "box_qp"
    handles_saturation = True
    uses_constant_e_fast_path = True

    def allocate(self, mu, demand, psi, limit, *, task_axes=None) -> AllocationResult:
        """:func:`allocate_box_qp` with its default axis weights and regularization."""
        return allocate_box_qp(mu, demand, psi, limit, task_axes=task_axes)
