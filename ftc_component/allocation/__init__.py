"""Thrust allocation: Eq. 11/15, its constant-E fast path, saturation-aware and degrading variants.

One module per method behind one interface (:class:`Allocator`), and a registry
by public name:

- :mod:`.interface`: :class:`Allocator`, :class:`AllocationResult` and the
  checks of an allocation problem's inputs (:func:`validate_psi`);
- :mod:`.pinv`: ``pinv``, Eq. 15 evaluated directly on ``mu``;
- :mod:`.pinv_fast`: ``pinv_fast``, through the weighted pseudoinverse of the
  constant ``E`` (:class:`WeightedPseudoinverse`);
- :mod:`.redistributed`: ``redistributed``, the redistributed pseudoinverse;
- :mod:`.box_qp`: ``box_qp``, the box-constrained weighted least squares (daqp);
- :mod:`.feasibility`: rank tests, graceful degradation, tolerable fault sets;
- :mod:`.registry`: :data:`ALLOCATORS`, :data:`ALLOCATOR_NAMES`,
  :data:`DEFAULT_ALLOCATOR`;
- :mod:`.linalg`: the SVD of ``mu Psi^(1/2)``, its rank (:data:`RANK_RTOL`)
  and weighted minimum-norm solutions.

Every allocator is a function of arrays. The task-space map ``mu`` (m x n,
Eq. 10) takes thruster forces ``F`` (N) to task accelerations (m/s^2, rad/s^2);
the demand ``a = x_ddot_cmd - beta`` has the same units; ``psi`` is the diagonal
of the thruster fault matrix ``Psi`` of Eq. 15 (0 failed, 1 healthy, a fraction
weights a degraded thruster). Saturation-aware allocators return Eq. 15's
answer unchanged whenever it is within the limits; otherwise they keep every
``|F_i| <= limit_i``, hold failed thrusters at exactly 0 and report
``unallocated = a - mu F``. They never raise for a rank-deficient task: they
return the best effort and report the rest.
"""

from __future__ import annotations

from .box_qp import BoxQpAllocator, allocate_box_qp
from .feasibility import (
    DEGRADATION_ORDER,
    FULL_TASK,
    check_feasible,
    describe_fault_set,
    failed_thrusters,
    held_task_axes,
    is_feasible,
    task_rank,
    tolerable_fault_sets,
    wrench_task_matrix,
)
from .interface import AllocationResult, Allocator, validate_psi
from .linalg import RANK_RTOL
from .pinv import PseudoinverseAllocator, allocate_pinv
from .pinv_fast import ConstantEPseudoinverseAllocator, WeightedPseudoinverse
from .redistributed import RedistributedAllocator, allocate_redistributed
from .registry import ALLOCATOR_NAMES, ALLOCATORS, DEFAULT_ALLOCATOR, allocator_by_name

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
    "Allocator",
    "ALLOCATORS",
    "allocator_by_name",
    "PseudoinverseAllocator",
    "ConstantEPseudoinverseAllocator",
    "RedistributedAllocator",
    "BoxQpAllocator",
]
