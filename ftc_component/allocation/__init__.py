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
- :mod:`.feasibility`: rank tests on a given ``mu`` or ``E``, the description of a
  fault set (the degradation rule and the fault sets a vehicle tolerates are
  :mod:`ftc_component.vehicle`'s);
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
``|F_i| <= limit_i`` (or, given a :class:`ThrustBox`, ``lower_i <= F_i <= upper_i``:
a measured curve's asymmetric range, SPEC sec. 10), hold failed thrusters at exactly 0 and report
``unallocated = a - mu F``. They never raise for a rank-deficient task: they
return the best effort and report the rest.
"""

from __future__ import annotations

from .._lazy import lazy_exports

_EXPORTS = {
    "linalg": ("RANK_RTOL",),
    "registry": ("ALLOCATOR_NAMES", "DEFAULT_ALLOCATOR", "ALLOCATORS", "allocator_by_name"),
    "interface": ("AllocationResult", "Allocator", "ThrustBox", "validate_psi"),
    "feasibility": (
        "failed_thrusters",
        "describe_fault_set",
        "task_rank",
        "is_feasible",
        "check_feasible",
    ),
    "pinv": ("allocate_pinv", "PseudoinverseAllocator"),
    "pinv_fast": ("WeightedPseudoinverse", "ConstantEPseudoinverseAllocator"),
    "redistributed": ("allocate_redistributed", "RedistributedAllocator"),
    "box_qp": ("allocate_box_qp", "BoxQpAllocator"),
}
"""The public names by the module that defines them; each is imported on first use (PEP 562),
so that a caller pays only for the modules its names need."""

__all__, __getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
