"""Package exports resolved on first use (PEP 562): a name imports only its own module."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, namespace: dict, exports: Mapping[str, tuple[str, ...]]
) -> tuple[list[str], Callable[[str], object], Callable[[], list[str]]]:
    """``__all__``, ``__getattr__`` and ``__dir__`` for ``package``'s ``__init__``.

    ``exports`` maps each submodule (relative to ``package``) to the public names it
    defines; the first access to a name imports its submodule and caches the value
    in ``namespace`` (the package's ``globals()``).
    """
    module_of = {name: module for module, names in exports.items() for name in names}
    public = list(module_of)

    def __getattr__(name: str):
        module = module_of.get(name)
        if module is None:
            msg = f"module {package!r} has no attribute {name!r}"
            raise AttributeError(msg)
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(public))

    return public, __getattr__, __dir__
