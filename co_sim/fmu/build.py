"""Build a vehicle's plant FMU from ``fmu_src`` and cache it (``ftc-cosim build-fmu``)."""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
import zlib
from pathlib import Path

from co_sim.errors import FmuBuildError, UsageError
from co_sim.fmu.cache_lock import cache_lock
from co_sim.fmu.variables import MODEL_IDENTIFIER
from co_sim.hashing import file_sha256

__all__ = [
    "FMI_VERSIONS",
    "CACHE_ENV_VAR",
    "DIGEST_SUFFIX",
    "BUILD_LOCK_SUFFIX",
    "source_dir",
    "source_files",
    "source_path",
    "include_dirs",
    "description_path",
    "cache_dir",
    "build_fmu",
    "ensure_fmu",
    "scenario_fmu",
]

FMI_VERSIONS = (2, 3)
"""The FMI versions the plant is exported as."""

CACHE_ENV_VAR = "ODIN_FTC_CACHE_DIR"
"""Environment variable naming the FMU cache directory (overrides the default)."""

_HEADERS = ("config.h", "model.h", "thruster_curve.h", "variables.h", "fmu.h")
_COMMON_SOURCES = ("model.c", "thruster_curve.c", "variables.c", "fmu.c")

# Where each file lives in fmu_src/: the vehicle model's equations and its variable
# table in model/ (with the model descriptions), the model-agnostic FMI 2/3 layer in
# fmi/. Inside the FMU, sources/ is flat, so every #include is a plain file name.
_MODEL_DIR = "model"
_FMI_LAYER_DIR = "fmi"
_FMI_LAYER_FILES = frozenset({"fmu.h", "fmu.c", "fmi2.c", "fmi3.c"})

# Compiler settings, written into the CMake cache by fmpy. The build type is
# Release (-O3). -ffp-contract=off keeps a*b+c from being fused, so that the
# binary computes what the source says on every machine; -fno-math-errno lets
# the compiler pair sin/cos (errno is never read). Only the FMI entry points are
# visible: the FMI headers mark them with visibility("default").
_CMAKE_OPTIONS = {
    "CMAKE_C_FLAGS:STRING": (
        "-Wall -Wextra -Werror -fvisibility=hidden -ffp-contract=off -fno-math-errno"
    ),
    "CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm",
    "CMAKE_C_STANDARD": "99",
}

# fmpy.build.build_platform_binary runs CMake with check_call, so its output
# would go to our stdout; it runs in a child interpreter to capture the output.
_BUILD_SCRIPT = """\
import json, sys
from fmpy.build import build_platform_binary
args = json.loads(sys.argv[1])
build_platform_binary(args["unzipdir"], build_dir=args["build_dir"],
                      cmake_options=args["cmake_options"])
"""

_BUILD_TIMEOUT_S = 600.0

# A reproducible FMU: the same sources, compiler and options give the same bytes
# wherever and whenever they are built (so its SHA-256, which logs and campaign
# rows record, survives a rebuild of the cache). Members are stored in name
# order with this timestamp (the earliest a zip can hold) and fixed permissions;
# the build directories are mapped out of anything the compiler records.
_ZIP_DATE_TIME = (1980, 1, 1, 0, 0, 0)
_ZIP_FILE_MODE = 0o644
_ZIP_BINARY_MODE = 0o755  # members under binaries/, as CMake installs the library
_ZIP_SYSTEM_UNIX = 3
# characters a path may hold to be passed in CMAKE_C_FLAGS, which the generated
# build splits at spaces and hands to a shell (and GCC splits old=new at '=')
_CACHE_NAME_UNSAFE = re.compile(r"[^A-Za-z0-9_.+-]")
"""Characters of a vehicle's name not kept in its cached FMU's file name."""

_SHELL_SAFE_PATH = re.compile(r"[A-Za-z0-9_./+-]+")

_LOG = logging.getLogger(__name__)

_PACKAGING = "reproducible-zip-1"
"""Names how an FMU is assembled from its inputs; part of the cache key, so that a
change of the packaging (not only of the sources) builds a new FMU."""


def _check_version(fmi_version: int) -> int:
    if fmi_version not in FMI_VERSIONS:
        msg = f"fmi_version must be 2 or 3, got {fmi_version!r}"
        raise UsageError(msg)
    return int(fmi_version)


def source_dir() -> Path:
    """The directory holding the FMU's C sources and model descriptions.

    An installed package carries them as ``co_sim/_fmu_src``; a source tree
    has them in ``<repo>/fmu_src``. The installed copy is preferred.

    Raises
    ------
    FmuBuildError
        If neither directory holds ``model/config.h``.
    """
    here = Path(__file__).resolve().parents[1]  # the co_sim package
    candidates = (here / "_fmu_src", here.parent / "fmu_src")
    for candidate in candidates:
        if (candidate / _MODEL_DIR / "config.h").is_file():
            return candidate
    msg = f"the FMU sources were not found in {' or '.join(str(c) for c in candidates)}"
    raise FmuBuildError(msg)


def source_files(fmi_version: int = 2) -> tuple[str, ...]:
    """The C files compiled into the FMI ``fmi_version`` binary (names in ``sources/``)."""
    version = _check_version(fmi_version)
    return (*_COMMON_SOURCES, f"fmi{version}.c")


def source_path(src: Path, name: str) -> Path:
    """Where the C file ``name`` (its name in the FMU's ``sources/``) lives under ``src``."""
    folder = _FMI_LAYER_DIR if name in _FMI_LAYER_FILES else _MODEL_DIR
    return src / folder / name


def include_dirs(src: Path) -> tuple[Path, Path]:
    """The two directories of ``src`` that a compiler of the sources needs on its path."""
    return src / _MODEL_DIR, src / _FMI_LAYER_DIR


def description_path(src: Path, version: int, name: str = "modelDescription.xml") -> Path:
    """The FMI ``version`` model (or build) description under ``src``."""
    return src / _MODEL_DIR / f"fmi{version}" / name


def _fmu_inputs(src: Path, version: int, vehicle) -> list[tuple[bytes, str]]:
    """(content, name inside the FMU) for everything the FMU is assembled from.

    ``modelDescription.xml`` and ``sources/config.h`` are rendered from the variable
    table (``co_sim.fmu.render``) with ``vehicle``'s numbers as start values; every
    other member is a file of ``src``.
    """
    from co_sim.fmu.render import render_config_header, render_model_description

    files = []
    if version == 3:
        build_description = description_path(src, 3, "buildDescription.xml")
        files.append((build_description, "sources/buildDescription.xml"))
    for name in (*_HEADERS, *source_files(version)):
        if name != "config.h":
            files.append((source_path(src, name), f"sources/{name}"))
    files.append((src / "README.md", "documentation/README.md"))
    for path, _ in files:
        if not path.is_file():
            msg = f"FMU source file {path} is missing"
            raise FmuBuildError(msg)
    rendered = [
        (render_model_description(vehicle, version).encode(), "modelDescription.xml"),
        (render_config_header(vehicle).encode(), "sources/config.h"),
    ]
    return rendered + [(path.read_bytes(), name) for path, name in files]


def _binary_dir(version: int) -> str:
    import fmpy

    return fmpy.platform if version == 2 else fmpy.platform_tuple


def _build_env() -> dict[str, str]:
    """The environment of the build: CMake from the interpreter's bin dir if not on PATH."""
    env = dict(os.environ)
    if shutil.which("cmake") is None:
        bin_dir = Path(sys.executable).parent
        if (bin_dir / "cmake").exists():
            env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    return env


def _prefix_map_flags(*directories: Path) -> str:
    """``-ffile-prefix-map`` flags mapping each build directory to ``.``.

    The Release build has no debug information and the sources use no
    ``__FILE__``, so the binary holds no path today; the flags keep it so if
    either changes. A directory whose path could not pass through the flags
    unquoted is left out.
    """
    flags = []
    for directory in directories:
        path = str(directory)
        if _SHELL_SAFE_PATH.fullmatch(path):
            flags.append(f"-ffile-prefix-map={path}=.")
    return " ".join(flags)


def _compile(unzipdir: Path, build_dir: Path) -> None:
    options = dict(_CMAKE_OPTIONS)
    prefix_map = _prefix_map_flags(unzipdir, build_dir)
    if prefix_map:
        options["CMAKE_C_FLAGS:STRING"] = f"{options['CMAKE_C_FLAGS:STRING']} {prefix_map}"
    args = json.dumps(
        {
            "unzipdir": str(unzipdir),
            "build_dir": str(build_dir),
            "cmake_options": options,
        }
    )
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _BUILD_SCRIPT, args],
            capture_output=True,
            text=True,
            env=_build_env(),
            timeout=_BUILD_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        msg = f"could not run the FMU build: {exc}"
        raise FmuBuildError(msg) from exc
    if proc.returncode != 0:
        msg = (
            f"building the FMU failed (exit code {proc.returncode}).\n"
            f"--- stdout ---\n{proc.stdout}\n--- stderr ---\n{proc.stderr}"
        )
        raise FmuBuildError(msg)


def _zip_dir(root: Path, target: Path) -> None:
    """Zip the files under ``root`` reproducibly: name order, fixed time and mode."""
    members = sorted(
        (path.relative_to(root).as_posix(), path) for path in root.rglob("*") if path.is_file()
    )
    with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, path in members:
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = _ZIP_SYSTEM_UNIX
            mode = _ZIP_BINARY_MODE if name.startswith("binaries/") else _ZIP_FILE_MODE
            info.external_attr = (0o100000 | mode) << 16  # a regular file
            zf.writestr(info, path.read_bytes())


def build_fmu(
    fmi_version: int = 2,
    output: Path | None = None,
    *,
    vehicle,
    overwrite: bool = False,
    sources: Path | None = None,
) -> Path:
    """Assemble, compile and zip the plant FMU.

    The FMU (``modelDescription.xml``, ``sources/``, ``binaries/<platform>/odin.so``
    and, for FMI 3.0, ``sources/buildDescription.xml``) is assembled in a
    temporary directory and compiled with ``fmpy.build.build_platform_binary``
    (CMake and the system C compiler, warnings as errors).

    Parameters
    ----------
    fmi_version : {2, 3}
        FMI version of the FMU; each FMU has both Co-Simulation and Model Exchange.
    output : Path, optional
        Where to write the ``.fmu``; by default a new temporary directory.
    overwrite : bool, optional
        Replace an existing file at ``output`` (refused by default).
    sources : Path, optional
        Directory of the C sources and XML files; :func:`source_dir` by default.
    vehicle : ftc_component.vehicle.Vehicle
        Whose numbers are the parameters' start values in the rendered model
        descriptions and ``config.h`` (any number of thrusters: the count is
        compiled in).

    Returns
    -------
    Path
        The written FMU.

    Raises
    ------
    UsageError
        If ``fmi_version`` is not 2 or 3, or ``output`` exists and ``overwrite`` is false.
    FmuBuildError
        If a source is missing or the compilation fails (the message holds the
        compiler output).
    """
    version = _check_version(fmi_version)
    if output is not None:
        output = Path(output)
        if output.exists() and not overwrite:
            msg = f"{output} already exists; refusing to overwrite it (use --force)"
            raise UsageError(msg)
    src = Path(sources) if sources is not None else source_dir()
    inputs = _fmu_inputs(src, version, vehicle)
    with tempfile.TemporaryDirectory(prefix="odin-fmu-build-") as tmp:
        unzipdir = Path(tmp) / "fmu"
        build_dir = Path(tmp) / "build"
        build_dir.mkdir()
        for content, name in inputs:
            target = unzipdir / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(content)
        _compile(unzipdir, build_dir)
        library = unzipdir / "binaries" / _binary_dir(version) / f"{MODEL_IDENTIFIER}.so"
        if not library.is_file():
            msg = f"the build finished but {library.name} was not installed in {library.parent}"
            raise FmuBuildError(msg)
        if output is None:
            output = Path(tempfile.mkdtemp(prefix="odin-fmu-")) / f"odin-fmi{version}.fmu"
        output.parent.mkdir(parents=True, exist_ok=True)
        partial = output.with_name(f".{output.name}.{uuid.uuid4().hex}.part")
        try:
            _zip_dir(unzipdir, partial)
            os.replace(partial, output)
        finally:
            partial.unlink(missing_ok=True)
    return output


def cache_dir() -> Path:
    """The FMU cache: ``$ODIN_FTC_CACHE_DIR``, else ``$XDG_CACHE_HOME/odin-ftc-cosim``
    (``~/.cache/odin-ftc-cosim`` when ``XDG_CACHE_HOME`` is unset)."""
    override = os.environ.get(CACHE_ENV_VAR)
    if override:
        return Path(override).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "odin-ftc-cosim"


def _cache_key(src: Path, version: int, vehicle) -> str:
    import fmpy

    digest = hashlib.sha256()
    digest.update(f"fmi{version};{_binary_dir(version)};fmpy {fmpy.__version__};".encode())
    digest.update(f"{_PACKAGING};".encode())
    digest.update(json.dumps(_CMAKE_OPTIONS, sort_keys=True).encode())
    for content, name in _fmu_inputs(src, version, vehicle):
        digest.update(f";{name};{len(content)};".encode())
        digest.update(content)
    return digest.hexdigest()


DIGEST_SUFFIX = ".sha256"
"""Beside each cached FMU, the SHA-256 of the bytes its build wrote (hex, one line)."""

BUILD_LOCK_SUFFIX = ".lock"
"""``.<fmu name>.lock`` in the cache: held while that FMU is built, so that processes
asking for it at once build it once (:func:`~co_sim.fmu.cache_lock.cache_lock`)."""


def _digest_path(path: Path) -> Path:
    return path.with_name(path.name + DIGEST_SUFFIX)


def _record_digest(path: Path, digest: str) -> None:
    """Write ``path``'s digest file by a rename, so that it is whole or absent."""
    final = _digest_path(path)
    partial = final.with_name(f".{final.name}.{os.getpid()}.{uuid.uuid4().hex}")
    try:
        partial.write_text(digest + "\n", encoding="ascii")
        os.replace(partial, final)
    finally:
        partial.unlink(missing_ok=True)


def _fmu_problem(path: Path, version: int) -> str | None:
    """Why the cached FMU at ``path`` cannot be used; None if it is intact.

    Every member is read and its CRC-32 checked (a few milliseconds), the model
    description and the binary must be present, and the whole file's SHA-256 must be
    the one its build recorded (:data:`DIGEST_SUFFIX`): a zip's CRCs cover the members'
    data only, not the headers' other fields, and the build is reproducible.
    """
    required = ("modelDescription.xml", f"binaries/{_binary_dir(version)}/{MODEL_IDENTIFIER}.so")
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
            names = set(archive.namelist())
    except (OSError, zipfile.BadZipFile, EOFError, ValueError, NotImplementedError) as exc:
        return f"not a readable zip file: {exc}"
    except zlib.error as exc:
        return f"a member cannot be decompressed: {exc}"
    if bad is not None:
        return f"member {bad} fails its CRC-32 check"
    missing = [name for name in required if name not in names]
    if missing:
        return f"{', '.join(missing)} missing"
    try:
        recorded = _digest_path(path).read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return f"no SHA-256 recorded at its build ({_digest_path(path).name})"
    if file_sha256(path) != recorded:
        return "its SHA-256 is not the one recorded at its build"
    return None


def ensure_fmu(fmi_version: int = 2, *, vehicle, cache: Path | None = None) -> Path:
    """The cached plant FMU, built on first use.

    The FMU is stored as ``<vehicle>-fmi<version>-<hash>.fmu`` in :func:`cache_dir`
    (or ``cache``), the hash covering the C sources, the rendered model
    descriptions and ``config.h`` (so the vehicle's numbers and thruster count),
    the FMI version, the platform and the compiler options; an edited source or
    vehicle therefore builds a new FMU. A build is written under a unique name and renamed into
    place, so concurrent builds never leave a partial file behind, and it holds a lock
    on the FMU's name (:data:`BUILD_LOCK_SUFFIX`), so processes or threads asking for
    one FMU at once build it once. The build is
    reproducible: the same inputs give the same bytes, so a rebuilt cache holds
    the same FMU (same SHA-256).

    A cached FMU is checked on every call (each member's CRC-32, the model
    description and the binary present, the whole file's SHA-256 against the one
    recorded beside it at its build); a damaged one is rebuilt, and the
    rebuild is logged once as a warning on the ``co_sim.fmu.build`` logger
    (on stderr when logging is not configured).

    Parameters
    ----------
    fmi_version : {2, 3}
        FMI version of the FMU.
    cache : Path, optional
        Cache directory; :func:`cache_dir` by default.
    vehicle : ftc_component.vehicle.Vehicle
        The vehicle whose plant it is.

    Returns
    -------
    Path
        The FMU in the cache.
    """
    version = _check_version(fmi_version)
    src = source_dir()
    directory = Path(cache) if cache is not None else cache_dir()
    stem = _CACHE_NAME_UNSAFE.sub("_", vehicle.name)[:40]
    target = directory / f"{stem}-fmi{version}-{_cache_key(src, version, vehicle)[:24]}.fmu"
    if target.is_file() or target.is_symlink():
        problem = _fmu_problem(target, version)
        if problem is None:
            return target
        _LOG.warning("FMU cache: the cached FMU %s is damaged (%s); rebuilding it", target, problem)
    directory.mkdir(parents=True, exist_ok=True)
    with cache_lock(directory / f".{target.name}{BUILD_LOCK_SUFFIX}"):
        # a process that held the lock before this one may have built it meanwhile
        if target.is_file() and _fmu_problem(target, version) is None:
            return target
        partial = directory / f".{target.name}.{os.getpid()}.{uuid.uuid4().hex}.build"
        try:
            build_fmu(version, partial, sources=src, vehicle=vehicle)
            # the digest first: an FMU in place always has its digest beside it (a
            # rebuild gives the same bytes, so an older copy's digest is the same one)
            _record_digest(target, file_sha256(partial))
            os.replace(partial, target)
        finally:
            partial.unlink(missing_ok=True)
    return target


def scenario_fmu(scenario, fmi_version: int = 2, *, cache: Path | None = None) -> Path:
    """The cached plant FMU of a scenario's vehicle (:func:`ensure_fmu`): rendered with
    the vehicle's numbers as start values (which the masters also set at instantiation)."""
    return ensure_fmu(fmi_version, cache=cache, vehicle=scenario.vehicle_description())
