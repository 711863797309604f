"""The allocation problem and its answer: the :class:`Allocator` interface, its inputs checked.

The task-space map ``mu`` (m x n, Eq. 10) takes thruster forces ``F`` (N) to
task accelerations (m/s^2, rad/s^2); the demand ``a = x_ddot_cmd - beta`` has
the same units; ``psi`` is the diagonal of the thruster fault matrix ``Psi`` of
Eq. 15 (0 failed, 1 healthy, a fraction weights a degraded thruster).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from ..axes import N_DOF
from ..errors import ConfigurationError

__all__ = ["AllocationResult", "Allocator", "ThrustBox", "validate_psi"]


class ThrustBox(NamedTuple):
    """An asymmetric box ``lower_i <= F_i <= upper_i`` (N) for the allocators.

    A thruster with a measured curve (SPEC sec. 10) pushes harder one way than the
    other: its box is ``[F(min command), F(max command)]``, not the smaller side
    both ways; with a slew limit the controller intersects it with
    ``[F_prev - slew h, F_prev + slew h]``, so a box need not contain 0. A plain
    ``limit`` (a number or one per thruster) is the symmetric box ``[-limit, limit]``.

    Attributes
    ----------
    lower, upper : ndarray, shape (n,)
        Finite bounds (N), ``lower_i <= upper_i``.
    """

    lower: np.ndarray
    upper: np.ndarray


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


class Allocator(abc.ABC):
    """A thrust allocation method, as the controller sees it.

    An allocator is stateless: one instance serves every controller. Its class
    attributes tell the controller how to use it, so that the controller never
    compares allocator names.

    Attributes
    ----------
    name : str
        The public name (``controller.allocator`` in a scenario, ``--allocator``).
    handles_saturation : bool
        True when the allocator handles saturation itself: once Eq. 15's answer
        exceeds a limit it departs from it, keeps every ``|F_i| <= limit_i`` (every
        ``F_i`` in its :class:`ThrustBox`) and reports the wrench it could not
        produce. False when it returns Eq. 15 unchanged and only flags that the
        plant will clip.
    uses_constant_e_fast_path : bool
        True when the controller may compute a six-axis step through the
        weighted pseudoinverse of the constant ``E`` (SPEC sec. 4; recomputed
        only when ``Psi`` changes), calling :meth:`allocate` only when that
        answer exceeds a limit and :attr:`handles_saturation` is set. False
        when every step goes through :meth:`allocate` on ``mu``.
    """

    __slots__ = ()

    name: ClassVar[str]
    handles_saturation: ClassVar[bool]
    uses_constant_e_fast_path: ClassVar[bool]

    @abc.abstractmethod
    def allocate(
        self,
        mu: np.ndarray,
        demand: np.ndarray,
        psi: np.ndarray,
        limit: float | np.ndarray,
        *,
        task_axes=None,
    ) -> AllocationResult:
        """Thruster forces for the task demand ``a = x_ddot_cmd - beta``.

        Parameters
        ----------
        mu : ndarray, shape (m, n)
            Task-space thrust map of Eq. 10 ((m/s^2, rad/s^2) per N).
        demand : ndarray, shape (m,)
            ``a = x_ddot_cmd - beta`` (m/s^2, rad/s^2).
        psi : ndarray, shape (n,)
            Diagonal of the thruster fault matrix, in [0, 1].
        limit : float or ndarray, shape (n,), or ThrustBox
            Per-thruster limit (N), > 0: the box ``|F_i| <= limit_i``; or a
            :class:`ThrustBox` ``lower_i <= F_i <= upper_i`` (a curve's asymmetric
            range, a slew limit's window).
        task_axes : sequence of int, optional
            Axes the rows of ``mu`` stand for (default ``0..m-1``).

        Returns
        -------
        AllocationResult
        """

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def validate_psi(psi: np.ndarray, n: int) -> np.ndarray:
    """Return ``psi`` as ``n`` floats in [0, 1] (one weight per thruster), or raise
    ``ConfigurationError``."""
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


def _as_bounds(limit, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` (n each, N) of a limit or a :class:`ThrustBox`.

    A number or one value per thruster (> 0) is ``(-limit, limit)`` (checked by
    :func:`_as_limits`); a box must hold finite ``lower_i <= upper_i``.
    """
    if not isinstance(limit, ThrustBox):
        lim = _as_limits(limit, n)
        return -lim, lim
    lower = np.broadcast_to(np.asarray(limit.lower, dtype=float), (n,)).copy()
    upper = np.broadcast_to(np.asarray(limit.upper, dtype=float), (n,)).copy()
    bad = [
        i + 1
        for i, (lo, hi) in enumerate(zip(lower.tolist(), upper.tolist(), strict=True))
        if not (-math.inf < lo <= hi < math.inf)
    ]
    if bad:
        msg = (
            f"thrust box of thruster(s) {bad} must be finite with lower <= upper (N), got "
            f"lower {lower.tolist()}, upper {upper.tolist()}"
        )
        raise ConfigurationError(msg)
    return lower, upper


def _within(thrust: np.ndarray, lim: np.ndarray) -> bool:
    """Every ``|thrust_i| <= lim_i``."""
    return all(abs(f) <= x for f, x in zip(thrust.tolist(), lim.tolist(), strict=True))


def _within_box(thrust: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Every ``lower_i <= thrust_i <= upper_i`` (for ``lower = -lim``, ``upper = lim``
    exactly :func:`_within`)."""
    return all(
        lo <= f <= hi
        for f, lo, hi in zip(thrust.tolist(), lower.tolist(), upper.tolist(), strict=True)
    )
