"""File endings of the OSP room's formats, import-light for the command line."""

from __future__ import annotations

__all__ = ["SSP_SUFFIX"]

SSP_SUFFIX = ".ssp"
"""The file ending of an SSP package (a zip of ``SystemStructure.ssd`` and resources)."""
