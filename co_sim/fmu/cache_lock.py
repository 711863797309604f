"""An advisory lock on a file of the FMU cache, so that builds and repairs never interleave."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

try:  # POSIX; elsewhere the cache relies on its renames alone
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

__all__ = ["cache_lock"]


@contextlib.contextmanager
def cache_lock(lock_file: Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``lock_file`` (created if absent) for the block.

    Processes and threads that each open the file wait for one another; the lock is
    released when the file is closed, also when the holder dies. A cache the process
    cannot write (the file cannot be opened) is used without a lock: nothing can be
    built or repaired in it, so there is nothing to keep apart.
    """
    try:
        handle = open(lock_file, "a+b")  # noqa: SIM115 - closed below
    except OSError:
        handle = None
    if handle is None:
        yield
        return
    with handle:  # closing the file releases the lock
        if fcntl is not None:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        yield
