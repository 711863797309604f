"""Output directories that never overwrite what a user already has."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from co_sim.errors import UsageError

__all__ = ["fresh_dir", "prepare_output_dir"]


def fresh_dir(base: Path) -> Path:
    """``base`` if it is missing or empty, else the first free ``base-2``, ``base-3``, ..."""
    if not base.exists() or not any(base.iterdir()):
        return base
    n = 2
    while True:
        candidate = base.with_name(f"{base.name}-{n}")
        if not candidate.exists():
            return candidate
        n += 1


def prepare_output_dir(out_dir: Path, files: Iterable[str], force: bool, what: str) -> None:
    """Create ``out_dir``; refuse if it already holds any of ``files`` unless ``force``.

    With ``force`` those files (and only those) are removed first.

    Raises
    ------
    UsageError
        If ``out_dir`` is a file, or holds earlier outputs and ``force`` is false.
    """
    if out_dir.exists() and not out_dir.is_dir():
        msg = f"output path {str(out_dir)!r} exists and is not a directory"
        raise UsageError(msg)
    existing = [name for name in files if (out_dir / name).exists()]
    if existing and not force:
        msg = (
            f"{str(out_dir)!r} already holds {', '.join(existing)} of an earlier {what}; "
            "choose another --out or pass --force to replace them"
        )
        raise UsageError(msg)
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in existing:
        (out_dir / name).unlink()
