"""What every allocator provides: the :class:`Allocator` interface and its result."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

__all__ = ["AllocationResult", "Allocator"]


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
        exceeds a limit it departs from it, keeps every ``|F_i| <= limit_i`` and
        reports the wrench it could not produce. False when it returns Eq. 15
        unchanged and only flags that the plant will clip.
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
        limit : float or ndarray, shape (n,)
            Per-thruster limit (N), > 0.
        task_axes : sequence of int, optional
            Axes the rows of ``mu`` stand for (default ``0..m-1``).

        Returns
        -------
        AllocationResult
        """

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
