"""Errors of the OSP layer (controller FMU, system structure, libcosim) and the extra check."""

from __future__ import annotations

import importlib.util

from co_sim.errors import UsageError

__all__ = ["OSP_EXTRA", "OspError", "MissingExtraError", "require_extra"]

OSP_EXTRA = "osp"
"""The optional dependency group with pythonfmu and libcosimpy."""


class OspError(UsageError):
    """libcosim or pythonfmu rejected a system, an FMU or a parameter (exit code 2)."""


class MissingExtraError(OspError, ImportError):
    """An optional dependency of the ``osp`` extra is not installed."""


def require_extra(module: str, purpose: str) -> None:
    """Raise :class:`MissingExtraError` naming the extra if ``module`` cannot be imported.

    Parameters
    ----------
    module : str
        Top-level module name (``pythonfmu``, ``libcosimpy``).
    purpose : str
        What needs it, for the message ("run the system in libcosim").
    """
    if importlib.util.find_spec(module) is None:
        msg = (
            f"{module} is needed to {purpose} but is not installed; install the "
            f"'{OSP_EXTRA}' extra: pip install 'odin-ftc-cosim[{OSP_EXTRA}]'"
        )
        raise MissingExtraError(msg)
