"""The unpacked-FMU cache: each ``.fmu`` unzipped once, verified before each load, repaired."""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import shutil
import tempfile
import time
import uuid
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path, PurePosixPath

from co_sim.errors import PlantError
from co_sim.fmu.build import cache_dir
from co_sim.fmu.cache_lock import cache_lock
from co_sim.hashing import file_sha256

__all__ = [
    "UNPACKED_DIR_NAME",
    "MANIFEST_NAME",
    "IDLE_BEFORE_PRUNE_S",
    "unpacked_root",
    "unpacked_fmu",
    "prune_unpacked",
]

UNPACKED_DIR_NAME = "unpacked"
"""Subdirectory of :func:`~co_sim.fmu.build.cache_dir` holding the unpacked FMUs."""

MANIFEST_NAME = ".odin-manifest.json"
"""The file, inside an unpacked FMU, listing the size and SHA-256 of every file unpacked."""

IDLE_BEFORE_PRUNE_S = 15 * 60.0
"""An unpacked FMU that no cached ``.fmu`` holds is removed once unused this long (s).

Every verified load marks the directory as used; a process loads the library
within milliseconds of that mark, so a directory idle this long is loaded by
no one, and a later load unpacks it again.
"""

_MANIFEST_FORMAT = 1
_LOCK_NAME = ".lock"
_STAGING_PREFIX = ".unpacking-"
_DISCARD_PREFIX = ".discarded-"

_LOG = logging.getLogger(__name__)
_REPAIRED = "FMU cache: the unpacked FMU %s was damaged (%s); unpacked it again from %s"

_PRUNED: set[Path] = set()
"""Cache roots this process has pruned (once per process is enough)."""

_FMU_SHA: dict[tuple[str, int, int], str] = {}
"""SHA-256 of the cached ``.fmu`` files by (path, size, mtime), for pruning."""


def unpacked_root(cache: Path | None = None) -> Path:
    """The directory of the unpacked FMUs: ``<cache>/unpacked``.

    Parameters
    ----------
    cache : Path, optional
        The FMU cache; :func:`~co_sim.fmu.build.cache_dir` by default.
    """
    return (Path(cache) if cache is not None else cache_dir()) / UNPACKED_DIR_NAME


@contextlib.contextmanager
def _locked(root: Path) -> Iterator[None]:
    """Hold the cache's lock: verifying, repairing and pruning never interleave."""
    root.mkdir(parents=True, exist_ok=True)
    with cache_lock(root / _LOCK_NAME):
        yield


def _problem(directory: Path, fmu_sha256: str) -> str | None:
    """Why ``directory`` is not the intact unpacked FMU ``fmu_sha256``; None if it is."""
    try:
        manifest = json.loads((directory / MANIFEST_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return "its manifest is missing or unreadable"
    if not isinstance(manifest, dict):
        return "its manifest does not describe this FMU"
    files = manifest.get("files")
    if (
        manifest.get("format") != _MANIFEST_FORMAT
        or manifest.get("fmu_sha256") != fmu_sha256
        or not isinstance(files, dict)
        or not files
    ):
        return "its manifest does not describe this FMU"
    for name, entry in files.items():
        path = directory / name
        try:
            size = path.stat().st_size
            if size != entry["size"]:
                return f"{name} has {size} bytes, the FMU's has {entry['size']}"
            if file_sha256(path) != entry["sha256"]:
                return f"{name} differs from the FMU's (SHA-256 mismatch)"
        except FileNotFoundError:
            return f"{name} is missing"
        except (OSError, TypeError, KeyError) as exc:
            return f"{name} cannot be checked ({exc})"
    return None


def _member_target(staging: Path, name: str) -> Path:
    """Where the zip member ``name`` goes; refuses names leaving ``staging``."""
    parts = PurePosixPath(name).parts
    if not parts or name.startswith("/") or "\\" in name or ".." in parts or ":" in parts[0]:
        msg = f"the FMU has a member {name!r} outside its root"
        raise PlantError(msg)
    if name == MANIFEST_NAME:
        msg = f"the FMU has a member named {MANIFEST_NAME!r}, which the unpack cache reserves"
        raise PlantError(msg)
    return staging.joinpath(*parts)


def _unpack_into(fmu_path: Path, staging: Path, fmu_sha256: str) -> None:
    """Unzip ``fmu_path`` into ``staging`` and write its manifest.

    Every member is read through :mod:`zipfile`, which checks its CRC-32; the
    manifest records what was read, so a later check compares the disk with the
    FMU itself.
    """
    files: dict[str, dict[str, object]] = {}
    with zipfile.ZipFile(fmu_path) as archive:
        for info in archive.infolist():
            if info.is_dir():
                continue
            target = _member_target(staging, info.filename)
            data = archive.read(info)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
            files[info.filename] = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    manifest = {"format": _MANIFEST_FORMAT, "fmu_sha256": fmu_sha256, "files": files}
    (staging / MANIFEST_NAME).write_text(
        json.dumps(manifest, indent=1, sort_keys=True) + "\n", encoding="utf-8"
    )


def _discard(root: Path, path: Path) -> None:
    """Move ``path`` out of the way under a unique name, then delete it."""
    doomed = root / f"{_DISCARD_PREFIX}{uuid.uuid4().hex}"
    try:
        os.rename(path, doomed)
    except FileNotFoundError:
        return
    if doomed.is_dir() and not doomed.is_symlink():
        shutil.rmtree(doomed, ignore_errors=True)
    else:
        doomed.unlink(missing_ok=True)


def _unpack(fmu_path: Path, target: Path, fmu_sha256: str) -> None:
    """Unpack into a staging directory, verify it, and rename it to ``target``.

    A damaged ``target`` is first moved aside (never rewritten in place: a
    process that has its library mapped keeps the old file), so ``target`` is
    always either absent or complete.
    """
    root = target.parent
    staging = Path(tempfile.mkdtemp(prefix=_STAGING_PREFIX, dir=root))
    try:
        _unpack_into(fmu_path, staging, fmu_sha256)
        problem = _problem(staging, fmu_sha256)
        if problem is not None:
            msg = f"unpacking {str(fmu_path)!r} did not verify: {problem}"
            raise PlantError(msg)
        if target.exists() or target.is_symlink():
            _discard(root, target)
        os.rename(staging, target)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


def _mark_used(target: Path) -> None:
    """Record a load (the manifest's mtime), which keeps the directory from pruning."""
    with contextlib.suppress(OSError):
        os.utime(target / MANIFEST_NAME)


def unpacked_fmu(
    fmu_path: Path, fmu_sha256: str | None = None, *, cache: Path | None = None
) -> Path:
    """The verified unpacked copy of an FMU, unpacked or repaired as needed.

    The FMU is unpacked once into ``<cache>/unpacked/<sha256[:32]>``, with a
    manifest of the size and SHA-256 of every file. Each call checks the
    directory against its manifest before returning it; a directory that is
    damaged (a file truncated, changed, deleted, or the manifest lost) is
    replaced by a fresh copy from the ``.fmu``, and the repair is logged once
    as a warning on the ``co_sim.fmu.unpack`` logger (on stderr when logging
    is not configured). The first call of a process also prunes the cache
    (:func:`prune_unpacked`).

    Parameters
    ----------
    fmu_path : Path
        The ``.fmu`` file.
    fmu_sha256 : str, optional
        Its hex SHA-256, if already known.
    cache : Path, optional
        The FMU cache; :func:`~co_sim.fmu.build.cache_dir` by default.

    Returns
    -------
    Path
        The unpacked FMU's directory.

    Raises
    ------
    PlantError
        If the FMU cannot be read or unpacked.
    """
    fmu_path = Path(fmu_path)
    try:
        sha = fmu_sha256 or file_sha256(fmu_path)
        root = unpacked_root(cache)
        target = root / sha[:32]
        with _locked(root):
            if not (target.exists() or target.is_symlink()):
                _unpack(fmu_path, target, sha)
            elif (problem := _problem(target, sha)) is not None:
                _unpack(fmu_path, target, sha)
                _LOG.warning(_REPAIRED, target, problem, fmu_path)
            _mark_used(target)
    except PlantError as exc:
        msg = f"{str(fmu_path)!r} is not a readable FMU: {exc}"
        raise PlantError(msg) from None
    except (OSError, zipfile.BadZipFile, zlib.error, EOFError, ValueError) as exc:
        msg = f"{str(fmu_path)!r} is not a readable FMU: {exc}"
        raise PlantError(msg) from None
    if root not in _PRUNED:
        _PRUNED.add(root)
        prune_unpacked(cache)
    return target


def _cached_fmu_digests(cache: Path) -> set[str]:
    """The unpacked-directory names of the ``.fmu`` files directly in ``cache``."""
    names = set()
    for path in cache.glob("*.fmu"):
        try:
            stat = path.stat()
            key = (str(path), stat.st_size, stat.st_mtime_ns)
            if key not in _FMU_SHA:
                _FMU_SHA[key] = file_sha256(path)
        except OSError:
            continue
        names.add(_FMU_SHA[key][:32])
    return names


def prune_unpacked(
    cache: Path | None = None, *, idle_s: float = IDLE_BEFORE_PRUNE_S, now: float | None = None
) -> list[Path]:
    """Remove unpacked FMUs no cached ``.fmu`` holds, once idle for ``idle_s``.

    A directory is kept while a ``.fmu`` directly in the cache has its digest,
    or while it was loaded less than ``idle_s`` ago; left-over staging and
    discarded directories are removed after the same idle time. Runs under the
    cache's lock, so it never removes a directory another process is checking
    or unpacking.

    Parameters
    ----------
    cache : Path, optional
        The FMU cache; :func:`~co_sim.fmu.build.cache_dir` by default.
    idle_s : float
        Minimum time since the last load (s).
    now : float, optional
        The current time (s since the epoch); ``time.time()`` by default.

    Returns
    -------
    list of Path
        The directories removed.
    """
    cache = Path(cache) if cache is not None else cache_dir()
    root = unpacked_root(cache)
    if not root.is_dir():
        return []
    removed = []
    with _locked(root):
        live = _cached_fmu_digests(cache)
        now = time.time() if now is None else now
        for entry in sorted(root.iterdir()):
            if entry.name == _LOCK_NAME or entry.name in live:
                continue
            used = entry / MANIFEST_NAME
            try:
                last_use = (used if used.is_file() else entry).stat().st_mtime
            except OSError:
                continue
            if now - last_use >= idle_s:
                _discard(root, entry)
                removed.append(entry)
    return removed
