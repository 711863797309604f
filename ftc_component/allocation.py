"""Thrust allocation: Eq. 11/15, its constant-E fast path, saturation-aware and degrading variants.

Every allocator here is a function of arrays. The task-space map ``mu`` (m x n,
Eq. 10) takes thruster forces ``F`` (N) to task accelerations (m/s^2, rad/s^2);
the demand ``a = x_ddot_cmd - beta`` has the same units; ``psi`` is the diagonal
of the thruster fault matrix ``Psi`` of Eq. 15 (0 failed, 1 healthy, a fraction
weights a degraded thruster).

Readings fixed here (SPEC sec. 4):

- Rank test: the task is feasible when the smallest singular value of
  ``mu Psi^(1/2)`` exceeds :data:`RANK_RTOL` times its largest. Eq. 15 is then
  evaluated through that SVD, ``F = Psi^(1/2) (mu Psi^(1/2))^+ a``, which is
  Eq. 15 exactly in exact arithmetic and conditions like ``mu`` rather than like
  ``mu Psi mu^T``.
- Saturation-aware allocators return Eq. 15's answer unchanged whenever it is
  within the limits; otherwise they keep every ``|F_i| <= limit_i``, hold failed
  thrusters at exactly 0 and report ``unallocated = a - mu F``. They never raise
  for a rank-deficient task: they return the best effort and report the rest.
- Graceful degradation (:data:`DEGRADATION_ORDER`): keep all six axes; else
  drop roll and pitch (ODIN's ``zG`` keeps them passively stable); else drop
  depth (ODIN is only 2 N heavy, it sinks slowly), then yaw, keeping the
  horizontal position longest; when no horizontal position can be held, depth
  and yaw, then either alone.
- Which thrusters a fault set leaves able to hold a task is decided on the
  thruster configuration matrix ``E``: the task axes are held when the rows of
  ``E`` that produce them (x, y, z, roll, pitch, yaw -> the body wrench
  components X, Y, Z, K, M, N at level attitude) keep full rank over the
  working thrusters (see :func:`wrench_task_matrix`). For all six axes this is
  the rank of ``mu Psi mu^T`` itself (``mu = T E``, ``T`` invertible). For fewer
  axes the rows of ``mu`` keep full rank for every set of 1-3 faults, because
  ``M^-1`` couples surge with pitch and sway with roll (``m zG``): a vertical
  thruster's moment accelerates the vehicle sideways for an instant, but it
  cannot sustain a horizontal force. Allocating on that reading loses the
  vehicle (thrusters 1 and 2 lost: above 100 N and 0.2 m off within seconds,
  ``tests/test_closed_loop_python.py``), so the wrench rank decides.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import daqp
import numpy as np

from .dynamics import thruster_config_matrix
from .errors import AllocationError, ConfigurationError, InfeasibleTaskError
from .parameters import AXIS_NAMES, N_DOF, N_THRUSTERS, OdinParameters

__all__ = [
    "RANK_RTOL",
    "ALLOCATOR_NAMES",
    "DEFAULT_ALLOCATOR",
    "FULL_TASK",
    "DEGRADATION_ORDER",
    "AllocationResult",
    "validate_psi",
    "failed_thrusters",
    "describe_fault_set",
    "task_rank",
    "is_feasible",
    "check_feasible",
    "allocate_pinv",
    "WeightedPseudoinverse",
    "allocate_redistributed",
    "allocate_box_qp",
    "wrench_task_matrix",
    "held_task_axes",
    "tolerable_fault_sets",
]

RANK_RTOL = 1e-8
"""Relative singular-value threshold of the rank test on ``mu Psi^(1/2)``.

A task is infeasible when ``sigma_min <= RANK_RTOL * sigma_max``. ODIN's
structurally infeasible fault sets give ratios near 1e-17, its feasible ones
above 1e-2, so the threshold separates them by six orders of magnitude either way.
"""

ALLOCATOR_NAMES = ("pinv", "pinv_fast", "redistributed", "box_qp")
"""Allocator names: the direct Eq. 16, its constant-E fast path, and the two
saturation-aware allocators (redistributed pseudoinverse, box-constrained QP)."""

DEFAULT_ALLOCATOR = "pinv_fast"
"""The allocator a controller and a scenario use unless told otherwise."""

FULL_TASK = (0, 1, 2, 3, 4, 5)
"""All six task axes."""

DEGRADATION_ORDER = (
    (0, 1, 2, 3, 4, 5),
    (0, 1, 2, 5),
    (0, 1, 5),
    (0, 1, 2),
    (0, 1),
    (2, 5),
    (2,),
    (5,),
)
"""Task axes tried in turn by graceful degradation; the first feasible set wins.

Roll and pitch go first (``zG`` keeps them passively stable), then depth (ODIN
is only about 2 N heavy), then yaw: horizontal position, then yaw, are kept
longest. When no horizontal position can be held, depth and yaw, then either
alone, are the last resorts.
"""


@dataclass(frozen=True)
class AllocationResult:
    """The outcome of one allocation.

    Attributes
    ----------
    thrust : ndarray, shape (n,)
        Thruster forces (N); exactly 0 for failed thrusters.
    unallocated : ndarray, shape (m,)
        ``a - mu F``: the task acceleration (m/s^2, rad/s^2) the forces do not
        produce, in the order of ``held_dofs``.
    saturated : bool
        True when Eq. 15's answer exceeds a limit (or, for the saturation-aware
        allocators, does not exist because the task is rank-deficient): they
        then depart from it; for :func:`allocate_pinv` it only flags that the
        plant will clip.
    held_dofs : tuple of int
        The task axes (0..5: x, y, z, phi, theta, psi) the allocation was made for.
    """

    thrust: np.ndarray
    unallocated: np.ndarray
    saturated: bool
    held_dofs: tuple[int, ...]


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


def failed_thrusters(psi: np.ndarray) -> tuple[int, ...]:
    """1-based numbers of the thrusters with ``psi == 0``."""
    return tuple(int(i) + 1 for i in np.flatnonzero(np.asarray(psi) == 0.0))


def describe_fault_set(psi: np.ndarray) -> str:
    """A short human description of ``psi``: failed and degraded thrusters."""
    weights = np.asarray(psi, dtype=float)
    failed = failed_thrusters(weights)
    degraded = [
        f"{i + 1}:{w:g}" for i, w in enumerate(weights) if 0.0 < w < 1.0
    ]
    parts = [f"failed thrusters {list(failed)}" if failed else "no failed thruster"]
    if degraded:
        parts.append(f"degraded (weight) {degraded}")
    return ", ".join(parts)


def _axes_label(task_axes: tuple[int, ...]) -> str:
    return "(" + ", ".join(AXIS_NAMES[i] for i in task_axes) + ")"


def _as_task_axes(task_axes, m: int) -> tuple[int, ...]:
    axes = tuple(range(m)) if task_axes is None else tuple(int(i) for i in task_axes)
    if len(axes) != m or any(i < 0 or i >= N_DOF for i in axes) or len(set(axes)) != m:
        msg = f"task_axes {axes} must name {m} distinct axes in 0..{N_DOF - 1}"
        raise ConfigurationError(msg)
    return axes


def _as_problem(mu, demand, psi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


_LAPACK: dict = {}


def _lapack(name: str):
    """A scipy LAPACK routine, imported on first use (scipy.linalg costs ~0.2 s to import)."""
    if name not in _LAPACK:
        from scipy.linalg import lapack

        _LAPACK[name] = getattr(lapack, name)
    return _LAPACK[name]


def _scaled_svd(mu: np.ndarray, psi: np.ndarray):
    """Thin SVD of ``mu Psi^(1/2)``, with the square roots of the weights.

    LAPACK's ``dgesdd`` through scipy: the same factorization as
    ``numpy.linalg.svd``, with a fraction of its per-call overhead on a 6x8.
    """
    root = np.sqrt(psi)
    u, s, vt, info = _lapack("dgesdd")(mu * root, full_matrices=0)
    if info != 0:
        msg = f"the SVD of mu Psi^(1/2) did not converge (LAPACK dgesdd info {info})"
        raise AllocationError(msg)
    return root, u, s, vt


def _rank_from_singular_values(s: np.ndarray) -> int:
    values = s.tolist()
    if not values or values[0] == 0.0:
        return 0
    floor = RANK_RTOL * values[0]
    return sum(1 for v in values if v > floor)


def task_rank(mu: np.ndarray, psi: np.ndarray) -> int:
    """Numerical rank of ``mu Psi mu^T`` (the rank of ``mu Psi^(1/2)``, :data:`RANK_RTOL`)."""
    mu = np.asarray(mu, dtype=float)
    weights = validate_psi(psi, mu.shape[1])
    _, _, s, _ = _scaled_svd(mu, weights)
    return _rank_from_singular_values(s)


def is_feasible(mu: np.ndarray, psi: np.ndarray) -> bool:
    """True when the working thrusters span all ``m`` task directions of ``mu``."""
    return task_rank(mu, psi) == np.asarray(mu).shape[0]


def _infeasible_message(psi, task_axes, rank: int, ratio: float) -> str:
    return (
        f"{describe_fault_set(psi)}: the working thrusters span only {rank} of the "
        f"{len(task_axes)} task directions {_axes_label(task_axes)}, so Eq. 15 has no "
        f"solution (mu Psi mu^T is rank-deficient: sigma_min/sigma_max = {ratio:.1e} "
        f"<= {RANK_RTOL:.0e})"
    )


def check_feasible(mu: np.ndarray, psi: np.ndarray, task_axes=None) -> None:
    """Raise ``InfeasibleTaskError`` unless ``mu Psi mu^T`` has full rank ``m``."""
    mu = np.asarray(mu, dtype=float)
    weights = validate_psi(psi, mu.shape[1])
    axes = _as_task_axes(task_axes, mu.shape[0])
    _, _, s, _ = _scaled_svd(mu, weights)
    rank = _rank_from_singular_values(s)
    if rank < mu.shape[0]:
        ratio = float(s[-1] / s[0]) if s[0] > 0.0 else 0.0
        msg = _infeasible_message(weights, axes, rank, ratio)
        raise InfeasibleTaskError(msg)


def _weighted_min_norm(mu: np.ndarray, a: np.ndarray, psi: np.ndarray):
    """``Psi^(1/2) (mu Psi^(1/2))^+ a`` and the numerical rank used.

    With full rank this is Eq. 15; otherwise the minimum-weighted-norm
    least-squares solution (singular values below :data:`RANK_RTOL` dropped).
    """
    root, u, s, vt = _scaled_svd(mu, psi)
    rank = _rank_from_singular_values(s)
    if rank == s.size:
        return root * (((a @ u) / s) @ vt), rank, s
    coeff = (a @ u[:, :rank]) / s[:rank]
    return root * (coeff @ vt[:rank]), rank, s


def _eq15(mu, a, psi):
    """Eq. 15's thrust, or None when ``mu Psi mu^T`` is rank-deficient."""
    thrust, rank, _ = _weighted_min_norm(mu, a, psi)
    return thrust if rank == mu.shape[0] else None


def allocate_pinv(
    mu: np.ndarray,
    demand: np.ndarray,
    psi: np.ndarray,
    *,
    limit: float | np.ndarray | None = None,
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
    limit : float or ndarray, optional
        Thrust limit (N), only to set ``saturated``; the forces are never clipped.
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
        ratio = float(s[-1] / s[0]) if s[0] > 0.0 else 0.0
        msg = _infeasible_message(weights, axes, rank, ratio)
        raise InfeasibleTaskError(msg)
    saturated = False
    if limit is not None:
        saturated = not _within(thrust, _as_limits(limit, mu.shape[1]))
    return AllocationResult(thrust, np.zeros(mu.shape[0]), saturated, axes)


class WeightedPseudoinverse:
    """The weighted pseudoinverse ``Psi A^T (A Psi A^T)^-1`` of a constant matrix.

    The m = 6 fast path of Eq. 15 (SPEC sec. 4): with ``mu = T E``, ``T = S B M^-1``
    invertible, the minimum-norm ``F`` with ``mu F = a`` is the minimum-norm ``F``
    with ``E F = tau``, ``tau = T^-1 a``. The pseudoinverse of the constant ``E``
    depends on ``psi`` only, so it is computed once per fault matrix and cached,
    keyed on the bytes of ``psi``.

    Parameters
    ----------
    matrix : ndarray, shape (m, n), optional
        The constant map, ``E`` (6x8, wrench per N) by default.
    """

    def __init__(self, matrix: np.ndarray | None = None):
        a = thruster_config_matrix(OdinParameters()) if matrix is None else matrix
        self.matrix = np.array(a, dtype=float)
        if self.matrix.ndim != 2 or self.matrix.shape[0] > self.matrix.shape[1]:
            msg = f"matrix must be m x n with m <= n, got shape {self.matrix.shape}"
            raise ConfigurationError(msg)
        self._key: bytes | None = None
        self._pinv: np.ndarray | None = None
        self.recomputations = 0
        """How many times the pseudoinverse was computed (a psi change each)."""

    def pinv(self, psi: np.ndarray) -> np.ndarray:
        """``Psi A^T (A Psi A^T)^-1`` (n x m, read-only) for fault weights ``psi``, cached.

        Raises
        ------
        InfeasibleTaskError
            When ``A Psi A^T`` is rank-deficient.
        """
        weights = np.asarray(psi, dtype=float)
        key = weights.tobytes()
        if key != self._key:
            weights = validate_psi(weights, self.matrix.shape[1])
            root, u, s, vt = _scaled_svd(self.matrix, weights)
            rank = _rank_from_singular_values(s)
            if rank < self.matrix.shape[0]:
                ratio = float(s[-1] / s[0]) if s[0] > 0.0 else 0.0
                axes = tuple(range(self.matrix.shape[0]))
                msg = _infeasible_message(weights, axes, rank, ratio)
                raise InfeasibleTaskError(msg)
            self._pinv = np.ascontiguousarray(root[:, None] * (vt.T / s) @ u.T)
            self._pinv.flags.writeable = False
            self._key = key
            self.recomputations += 1
        return self._pinv

    def solve(self, rhs: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """The minimum-weighted-norm ``F`` with ``A F = rhs`` (N)."""
        return self.pinv(psi) @ rhs


def allocate_redistributed(
    mu: np.ndarray,
    demand: np.ndarray,
    psi: np.ndarray,
    limit: float | np.ndarray,
    *,
    task_axes=None,
) -> AllocationResult:
    """Redistributed pseudoinverse: Eq. 15, then saturate, fix and re-solve.

    Returns Eq. 15's answer itself when it is within the limits. Otherwise every
    thruster beyond its limit is set to the limit (keeping its sign) and fixed,
    the demand those fixed thrusters leave is re-allocated over the free ones
    by the same weighted minimum-norm rule (least squares if they no longer
    span the task), and this repeats until no free thruster exceeds its limit.
    At most ``n`` rounds; fast, not optimal (see :func:`allocate_box_qp`).

    Parameters
    ----------
    mu, demand, psi
        As in :func:`allocate_pinv`.
    limit : float or ndarray, shape (n,)
        Per-thruster limit (N), > 0.
    task_axes : sequence of int, optional
        As in :func:`allocate_pinv`.
    """
    mu, a, weights = _as_problem(mu, demand, psi)
    axes = _as_task_axes(task_axes, mu.shape[0])
    lim = _as_limits(limit, mu.shape[1])
    first = _eq15(mu, a, weights)
    if first is not None and _within(first, lim):
        return AllocationResult(first, np.zeros(mu.shape[0]), False, axes)
    thrust = np.zeros(mu.shape[1])
    free = weights > 0.0
    while np.any(free):
        rest = a - mu[:, ~free] @ thrust[~free]
        sub, _, _ = _weighted_min_norm(mu[:, free], rest, weights[free])
        over = np.abs(sub) > lim[free]
        index = np.flatnonzero(free)
        if not np.any(over):
            thrust[index] = sub
            break
        hit = index[over]
        thrust[hit] = np.copysign(lim[hit], sub[over])
        free[hit] = False
    return AllocationResult(thrust, a - mu @ thrust, True, axes)


def allocate_box_qp(
    mu: np.ndarray,
    demand: np.ndarray,
    psi: np.ndarray,
    limit: float | np.ndarray,
    *,
    axis_weights: np.ndarray | None = None,
    regularization: float = 1e-6,
    task_axes=None,
) -> AllocationResult:
    """Exact box-constrained weighted least-squares allocation.

    Solves ``min ||W_v (mu F - a)||^2 + eps F^T Psi^-1 F`` subject to
    ``|F_i| <= limit_i`` (failed thrusters held at 0), as its ``eps -> 0``
    limit where that matters:

    1. Eq. 15's answer when it is within the limits (returned unchanged);
    2. else, if some ``F`` in the box gives ``mu F = a`` exactly, the one of
       least weighted norm ``F^T Psi^-1 F`` (an equality- and box-constrained QP:
       ``mu F = a`` then holds to solver precision);
    3. else the regularized least-squares QP above, with
       ``eps = regularization * ||W_v mu||_F^2`` (scale-free), then polished:
       the thrusters it puts at a bound stay there and the free ones get the
       exact (``eps -> 0``) least-squares answer, kept when it passes the KKT
       check. Step 2 is skipped when Eq. 15 itself proves ``a`` unattainable
       (``sum F_i^2 / psi_i > sum limit_i |F_i| / psi_i``).

    The QPs are solved by daqp (dual active set, native simple bounds); the
    note below gives the measurements behind that choice.

    Parameters
    ----------
    mu, demand, psi
        As in :func:`allocate_pinv`.
    limit : float or ndarray, shape (n,)
        Per-thruster limit (N), > 0.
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
    lim = _as_limits(limit, mu.shape[1])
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
    if first is not None and _within(first, lim):
        return AllocationResult(first, np.zeros(mu.shape[0]), False, axes)
    thrust = np.zeros(mu.shape[1])
    work = np.flatnonzero(weights > 0.0)
    if work.size:
        attainable = first is None or not _certainly_unattainable(first, weights, lim)
        thrust[work] = _box_qp_working(mu[:, work], a, weights[work], lim[work], wv,
                                       regularization, attainable)
    return AllocationResult(thrust, a - mu @ thrust, True, axes)


def _certainly_unattainable(eq15: np.ndarray, psi: np.ndarray, lim: np.ndarray) -> bool:
    """A cheap proof that no ``F`` in the box meets ``mu F = a``, from Eq. 15's answer.

    With ``y = (mu Psi mu^T)^-1 a``, Eq. 15 is ``F_i = psi_i mu_i^T y``, so
    ``y^T a = sum F_i^2 / psi_i``, while over the box ``y^T mu F`` is at most
    ``sum lim_i |mu_i^T y| = sum lim_i |F_i| / psi_i``. If the first exceeds the
    second, ``a`` lies outside the attainable set ``{mu F : |F_i| <= lim_i}``.
    False means only "not proven".
    """
    margin = 0.0
    for f, w, bound in zip(eq15.tolist(), psi.tolist(), lim.tolist(), strict=True):
        if w > 0.0:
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


def _box_qp_working(mu, a, psi, lim, wv, regularization, attainable=True) -> np.ndarray:
    """Steps 2-3 of :func:`allocate_box_qp` over the working thrusters only (daqp).

    ``wv`` is ``diag(W_v)``, or None for all ones. ``attainable=False`` (proven
    by :func:`_certainly_unattainable`) skips step 2.
    """
    m, n = mu.shape
    sense_eq, sense_box, zero, no_rows = _qp_constants(m, n)
    inv_w = 1.0 / psi
    if attainable:
        # Step 2: min 1/2 F^T Psi^-1 F  s.t.  mu F = a (sense 5),  -lim <= F <= lim.
        sol, _, flag, _ = daqp.solve(np.diag(inv_w), zero, mu, np.concatenate([lim, a]),
                                     np.concatenate([-lim, a]), sense_eq)
        if flag == 1:
            return np.minimum(np.maximum(sol, -lim), lim)
        # flag -1: a is not attainable in the box (any other failure: fall through too).
    # Step 3: min 1/2 F^T (mu^T Wv^2 mu + eps Psi^-1) F - (mu^T Wv^2 a)^T F  in the box.
    if wv is None:
        weighted, target = mu, a
    else:
        weighted, target = mu * wv[:, None], wv * a
    hessian = weighted.T @ weighted
    eps = regularization * float(np.trace(hessian))
    hessian.flat[:: n + 1] += eps * inv_w
    sol, _, flag, _ = daqp.solve(hessian, -(target @ weighted), no_rows, lim, -lim, sense_box)
    if flag != 1:
        msg = (
            f"daqp failed on the box-constrained least squares (exit flag {flag}) for "
            f"demand {a.tolist()} and limits {lim.tolist()}"
        )
        raise AllocationError(msg)
    sol = np.minimum(np.maximum(sol, -lim), lim)
    tol = _KKT_RTOL * math.sqrt(eps / regularization) * max(map(abs, target.tolist()))
    return _polish(sol, weighted, target, psi, lim, tol)


def _polish(sol, weighted, target, psi, lim, tol) -> np.ndarray:
    """Remove the ``eps`` bias of step 3 on the active set the QP found.

    The thrusters at a bound stay there; the free ones get the minimum-weighted-
    norm least-squares answer for the demand the fixed ones leave (the
    ``eps -> 0`` limit). The polished point is kept only if it is in the box and
    satisfies the KKT sign conditions of ``min ||W_v (mu F - a)||^2`` to ``tol``
    (then it is that convex problem's optimum); otherwise the QP's point is
    returned unchanged.
    """
    upper, lower, free = [], [], []
    fixed = sol.tolist()
    bounds = lim.tolist()
    for i, bound in enumerate(bounds):
        edge = bound * (1.0 - _ACTIVE_RTOL)
        if fixed[i] >= edge:
            upper.append(i)
            fixed[i] = bound
        elif fixed[i] <= -edge:
            lower.append(i)
            fixed[i] = -bound
        else:
            free.append(i)
            fixed[i] = 0.0
    if not free:
        return sol
    polished = np.array(fixed)
    rest = target - weighted @ polished if upper or lower else target
    columns = weighted[:, free]
    for exact in (False, True):
        sub = _free_least_squares(columns, rest, psi[free], exact)
        if sub is None:
            continue
        values = sub.tolist()
        if not all(abs(f) <= bounds[i] for f, i in zip(values, free, strict=True)):
            continue
        polished[free] = sub
        grad = ((weighted @ polished - target) @ weighted).tolist()
        if any(grad[i] > tol for i in upper) or any(grad[i] < -tol for i in lower):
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


def wrench_task_matrix(task_axes, params: OdinParameters | None = None) -> np.ndarray:
    """Rows of ``E`` that produce the task axes at level attitude (len(task_axes) x 8).

    At ``phi = theta = 0`` the task axes x, y, z, phi, theta, psi are driven by
    the body wrench components X, Y, Z, K, M, N up to a rotation about z (which
    mixes only x and y), so a fault set holds a task exactly when these rows keep
    full rank over the working thrusters.
    """
    axes = _as_task_axes(task_axes, len(tuple(task_axes)))
    return thruster_config_matrix(params)[list(axes)]


def held_task_axes(
    psi: np.ndarray,
    order=DEGRADATION_ORDER,
    params: OdinParameters | None = None,
) -> tuple[int, ...]:
    """The first task-axis set of ``order`` the working thrusters can hold.

    Raises
    ------
    InfeasibleTaskError
        When no set of ``order`` is feasible.
    """
    weights = validate_psi(psi)
    for axes in order:
        if is_feasible(wrench_task_matrix(axes, params), weights):
            return tuple(axes)
    msg = (
        f"{describe_fault_set(weights)}: no task in the degradation order "
        f"{[_axes_label(tuple(o)) for o in order]} can be held"
    )
    raise InfeasibleTaskError(msg)


def tolerable_fault_sets(
    max_faults: int,
    task_axes=FULL_TASK,
    params: OdinParameters | None = None,
    *,
    min_faults: int = 1,
) -> list[tuple[int, ...]]:
    """Fault sets (1-based thruster numbers) that keep ``task_axes`` feasible.

    Every set of ``min_faults..max_faults`` failed thrusters is tried with
    ``psi = 0`` on it and 1 elsewhere, on :func:`wrench_task_matrix`.

    Returns
    -------
    list of tuple of int
        The tolerable sets, by size then lexicographically.
    """
    if not (0 <= min_faults <= max_faults <= N_THRUSTERS):
        msg = f"need 0 <= min_faults <= max_faults <= {N_THRUSTERS}, got {min_faults}, {max_faults}"
        raise ConfigurationError(msg)
    matrix = wrench_task_matrix(task_axes, params)
    found = []
    for k in range(min_faults, max_faults + 1):
        for combo in itertools.combinations(range(N_THRUSTERS), k):
            psi = np.ones(N_THRUSTERS)
            psi[list(combo)] = 0.0
            if is_feasible(matrix, psi):
                found.append(tuple(i + 1 for i in combo))
    return found

