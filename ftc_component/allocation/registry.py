"""The allocators by public name: the one place that lists them, their names and the default."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from ..errors import ConfigurationError
from .box_qp import BoxQpAllocator
from .interface import Allocator
from .pinv import PseudoinverseAllocator
from .pinv_fast import ConstantEPseudoinverseAllocator
from .redistributed import RedistributedAllocator

__all__ = ["ALLOCATORS", "ALLOCATOR_NAMES", "DEFAULT_ALLOCATOR", "allocator_by_name"]

ALLOCATORS: Mapping[str, Allocator] = MappingProxyType(
    {
        allocator.name: allocator
        for allocator in (
            PseudoinverseAllocator(),
            ConstantEPseudoinverseAllocator(),
            RedistributedAllocator(),
            BoxQpAllocator(),
        )
    }
)
"""Every allocator by its public name (read-only): the direct Eq. 16, its
constant-E fast path, and the two saturation-aware allocators (redistributed
pseudoinverse, box-constrained QP). Allocators are stateless; one instance each."""

ALLOCATOR_NAMES = tuple(ALLOCATORS)
"""The public allocator names, in the registry's order (scenario values, ``--allocator``)."""

DEFAULT_ALLOCATOR = ConstantEPseudoinverseAllocator.name
"""The allocator a controller and a scenario use unless told otherwise (``pinv_fast``)."""


def allocator_by_name(name: str) -> Allocator:
    """The registered allocator called ``name``.

    Raises
    ------
    ConfigurationError
        When no allocator has that name; the message lists :data:`ALLOCATOR_NAMES`.
    """
    allocator = ALLOCATORS.get(name) if isinstance(name, str) else None
    if allocator is None:
        msg = f"allocator must be one of {ALLOCATOR_NAMES}, got {name!r}"
        raise ConfigurationError(msg)
    return allocator
