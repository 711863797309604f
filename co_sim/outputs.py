"""Output directories that never overwrite what a user already has."""

from __future__ import annotations

from collections.abc import Callable, Iterable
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


def prepare_output_dir(
    out_dir: Path,
    files: Iterable[str],
    force: bool,
    what: str,
    *,
    finished: Callable[[Path], bool] | None = None,
) -> None:
    """Create ``out_dir``; refuse if it already holds any of ``files`` unless ``force``.

    With ``force`` those files (and only those) are removed first.

    Parameters
    ----------
    out_dir : Path
        The output directory (created with its parents).
    files : iterable of str
        Names of the files the command writes in ``out_dir``.
    force : bool
        Remove those of ``files`` that exist instead of refusing.
    what : str
        What wrote them, for the message (``"run"``, ``"campaign"``).
    finished : callable, optional
        Resume mode: earlier ``files`` are left in place for the caller to
        resume from, and only a directory for which ``finished(out_dir)`` is
        true (the earlier output is complete) is refused without ``force``.

    Raises
    ------
    UsageError
        If ``out_dir`` is a file, or holds earlier outputs (in resume mode:
        finished ones) and ``force`` is false.
    """
    if out_dir.exists() and not out_dir.is_dir():
        msg = f"output path {str(out_dir)!r} exists and is not a directory"
        raise UsageError(msg)
    existing = [name for name in files if (out_dir / name).exists()]
    if not force:
        if finished is None and existing:
            msg = (
                f"{str(out_dir)!r} already holds {', '.join(existing)} of an earlier {what}; "
                "choose another --out or pass --force to replace them"
            )
            raise UsageError(msg)
        if finished is not None and finished(out_dir):
            msg = (
                f"{str(out_dir)!r} holds a finished {what}; choose another --out, "
                "or pass --force to discard it and run afresh"
            )
            raise UsageError(msg)
    out_dir.mkdir(parents=True, exist_ok=True)
    if force:
        for name in existing:
            (out_dir / name).unlink()
