"""The FMU cache: verified unpacked FMUs, repaired when damaged, pruned; reproducible builds."""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
import textwrap
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import fmpy
import pytest

import co_sim
from co_sim.errors import PlantError
from co_sim.fmu import build as fmu_build
from co_sim.fmu import unpack
from co_sim.fmu.build import ensure_fmu
from co_sim.fmu.unpack import IDLE_BEFORE_PRUNE_S, MANIFEST_NAME, prune_unpacked, unpacked_fmu
from co_sim.hashing import file_sha256
from co_sim.scenario.vehicle_file import load_vehicle

_REPO = Path(co_sim.__file__).resolve().parents[1]
_CACHE_LINE = "FMU cache:"
"""How the cache's one-line reports on stderr begin."""

# Loads the plant from the cache and prints three steps of outputs bit for bit.
# It runs in a child process: a damaged library can kill its process (SIGBUS,
# SIGSEGV), which must not take the test session with it.
_RUN_PLANT = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    import numpy as np
    from co_sim.fmu.plant import FmuPlant
    from co_sim.scenario.vehicle_file import load_vehicle
    plant = FmuPlant(Path(sys.argv[1]), load_vehicle("odin"), np.zeros(6), np.zeros(6))
    for k in range(3):
        plant.exchange(np.linspace(-20.0, 20.0, 8), 0.01 * k, 0.01)
    print(plant.sample().tobytes().hex())
    plant.close()
    """
)
_RUN_CLI = "import sys; from co_sim.cli import main; sys.exit(main(sys.argv[1:]))"


def _child(code: str, args: list[str], cache: Path, cwd: Path) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter with ``ODIN_FTC_CACHE_DIR=cache``."""
    env = dict(os.environ)
    env["ODIN_FTC_CACHE_DIR"] = str(cache)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_REPO), env.get("PYTHONPATH")) if p)
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        env=env,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def _cache_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith(_CACHE_LINE)]


def _private_cache(root: Path, fmu: Path) -> tuple[Path, Path]:
    """A new cache holding a copy of the session's ``fmu`` under its cache name, with the
    SHA-256 its build recorded beside it."""
    cache = root / "cache"
    cache.mkdir(parents=True)
    copy = cache / fmu.name
    shutil.copyfile(fmu, copy)
    digest = fmu.with_name(fmu.name + fmu_build.DIGEST_SUFFIX)
    shutil.copyfile(digest, copy.with_name(digest.name))
    return cache, copy


def _platform(version: int) -> str:
    return fmpy.platform if version == 2 else fmpy.platform_tuple


def _library(directory: Path, version: int) -> Path:
    return directory / "binaries" / _platform(version) / "odin.so"


def _truncate_library(directory: Path, version: int) -> None:
    with open(_library(directory, version), "r+b") as f:
        f.truncate(2000)


def _flip_library_byte(directory: Path, version: int) -> None:
    library = _library(directory, version)
    data = bytearray(library.read_bytes())
    data[len(data) // 2] ^= 0xFF
    library.write_bytes(bytes(data))


def _empty_library(directory: Path, version: int) -> None:
    _library(directory, version).write_bytes(b"")


def _delete_library(directory: Path, version: int) -> None:
    _library(directory, version).unlink()


def _delete_model_description(directory: Path, version: int) -> None:
    (directory / "modelDescription.xml").unlink()


def _delete_manifest(directory: Path, version: int) -> None:
    (directory / MANIFEST_NAME).unlink()


def _garble_manifest(directory: Path, version: int) -> None:
    (directory / MANIFEST_NAME).write_text('{"format": 1, "files": {}}')


_DAMAGE = {
    "truncated-library": _truncate_library,
    "flipped-library-byte": _flip_library_byte,
    "empty-library": _empty_library,
    "deleted-library": _delete_library,
    "deleted-model-description": _delete_model_description,
    "deleted-manifest": _delete_manifest,
    "garbled-manifest": _garble_manifest,
}


@pytest.fixture(scope="module")
def pristine_outputs(tmp_path_factory, plant_fmu2: Path, plant_fmu3: Path) -> dict[int, str]:
    """The plant's outputs (hex of the doubles) from an undamaged cache, per FMI version."""
    outputs = {}
    for version, fmu in ((2, plant_fmu2), (3, plant_fmu3)):
        root = tmp_path_factory.mktemp(f"pristine-fmi{version}")
        cache, copy = _private_cache(root, fmu)
        proc = _child(_RUN_PLANT, [str(copy)], cache, root)
        assert proc.returncode == 0, proc.stderr
        assert _cache_lines(proc.stderr) == []
        outputs[version] = proc.stdout.strip()
    return outputs


# ---------------------------------------------------------------------------- unpacked FMUs


@pytest.mark.parametrize(
    ("damage", "version"),
    [*((name, 2) for name in _DAMAGE), ("truncated-library", 3)],
)
def test_a_damaged_unpacked_fmu_is_repaired_and_reported_once(
    tmp_path: Path,
    plant_fmu2: Path,
    plant_fmu3: Path,
    pristine_outputs: dict[int, str],
    caplog: pytest.LogCaptureFixture,
    damage: str,
    version: int,
) -> None:
    cache, fmu = _private_cache(tmp_path, plant_fmu2 if version == 2 else plant_fmu3)
    directory = unpacked_fmu(fmu, cache=cache)
    _DAMAGE[damage](directory, version)
    proc = _child(_RUN_PLANT, [str(fmu)], cache, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == pristine_outputs[version]  # the same trajectory, bit for bit
    (line,) = _cache_lines(proc.stderr)
    assert f"the unpacked FMU {directory} was damaged" in line
    assert line.endswith(f"; unpacked it again from {fmu}")
    # repaired for good: the next load finds nothing to say
    with caplog.at_level(logging.WARNING, logger="co_sim.fmu"):
        assert unpacked_fmu(fmu, cache=cache) == directory
    assert caplog.records == []
    assert sorted(p.name for p in directory.parent.iterdir()) == [".lock", directory.name]


def test_cli_run_survives_a_truncated_cached_library(
    tmp_path: Path, plant_fmu2: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """``ftc-cosim run`` repairs the cache (it died of SIGBUS, rc 135, before)."""
    cache, fmu = _private_cache(tmp_path, plant_fmu2)
    directory = unpacked_fmu(fmu, cache=cache)
    _truncate_library(directory, 2)
    args = ["run", "case1", "--duration", "1", "--no-figures", "--out", str(tmp_path / "out")]
    proc = _child(_RUN_CLI, args, cache, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "case1: completed" in proc.stdout
    (line,) = _cache_lines(proc.stderr)
    assert f"binaries/{_platform(2)}/odin.so has 2000 bytes" in line
    with caplog.at_level(logging.WARNING, logger="co_sim.fmu"):
        assert unpacked_fmu(fmu, cache=cache) == directory
    assert caplog.records == []


def test_concurrent_loads_repair_once(
    tmp_path: Path, plant_fmu2: Path, caplog: pytest.LogCaptureFixture
) -> None:
    cache, fmu = _private_cache(tmp_path, plant_fmu2)
    directory = unpacked_fmu(fmu, cache=cache)
    _truncate_library(directory, 2)
    with (
        caplog.at_level(logging.WARNING, logger="co_sim.fmu"),
        ThreadPoolExecutor(max_workers=4) as pool,
    ):
        paths = list(pool.map(lambda _: unpacked_fmu(fmu, cache=cache), range(8)))
    assert paths == [directory] * 8
    assert [r.getMessage().split(" (")[0] for r in caplog.records] == [
        f"FMU cache: the unpacked FMU {directory} was damaged"
    ]
    assert sorted(p.name for p in directory.parent.iterdir()) == [".lock", directory.name]


def test_an_unreadable_fmu_is_refused_and_leaves_nothing(tmp_path: Path, plant_fmu2: Path) -> None:
    broken = tmp_path / "broken.fmu"
    data = bytearray(plant_fmu2.read_bytes())
    data[len(data) // 3] ^= 0xFF
    broken.write_bytes(bytes(data))
    cache = tmp_path / "cache"
    with pytest.raises(PlantError, match="is not a readable FMU"):
        unpacked_fmu(broken, cache=cache)
    assert [p.name for p in (cache / "unpacked").iterdir()] == [".lock"]


@pytest.mark.parametrize("name", ["../escape.txt", "/absolute.txt", MANIFEST_NAME])
def test_members_outside_the_fmu_root_are_refused(tmp_path: Path, name: str) -> None:
    fmu = tmp_path / "crafted.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.writestr("modelDescription.xml", "<fmiModelDescription/>")
        archive.writestr(name, "x")
    cache = tmp_path / "cache"
    with pytest.raises(PlantError, match="is not a readable FMU"):
        unpacked_fmu(fmu, cache=cache)
    assert not (tmp_path / "escape.txt").exists()
    assert [p.name for p in (cache / "unpacked").iterdir()] == [".lock"]


# ---------------------------------------------------------------------------- pruning


def _age(path: Path, seconds: float) -> None:
    stamp = time.time() - seconds
    os.utime(path, (stamp, stamp))


def _fake_unpacked(root: Path, name: str) -> Path:
    directory = root / name
    directory.mkdir()
    (directory / MANIFEST_NAME).write_text("{}")
    return directory


def test_prune_removes_only_idle_directories_of_no_cached_fmu(
    tmp_path: Path, plant_fmu2: Path
) -> None:
    cache, fmu = _private_cache(tmp_path, plant_fmu2)
    live = unpacked_fmu(fmu, cache=cache)
    root = live.parent
    old = IDLE_BEFORE_PRUNE_S + 60.0
    stale = _fake_unpacked(root, "0" * 32)
    recent = _fake_unpacked(root, "1" * 32)
    staging = root / ".unpacking-left-by-a-crash"
    staging.mkdir()
    discarded = root / ".discarded-left-by-a-crash"
    discarded.mkdir()
    for path in (live / MANIFEST_NAME, stale / MANIFEST_NAME, staging, discarded):
        _age(path, old)
    removed = prune_unpacked(cache)
    assert sorted(removed) == sorted([stale, staging, discarded])
    assert sorted(p.name for p in root.iterdir()) == sorted([".lock", live.name, recent.name])
    # a removed directory comes back on its next load
    other = _private_cache(tmp_path / "elsewhere", plant_fmu2)[1]
    shutil.rmtree(live)
    assert unpacked_fmu(other, cache=cache) == live


def test_the_first_load_of_a_process_prunes(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, plant_fmu2: Path
) -> None:
    cache, fmu = _private_cache(tmp_path, plant_fmu2)
    root = cache / "unpacked"
    root.mkdir()
    stale = _fake_unpacked(root, "2" * 32)
    _age(stale / MANIFEST_NAME, IDLE_BEFORE_PRUNE_S + 60.0)
    monkeypatch.setattr(unpack, "_PRUNED", set())
    unpacked_fmu(fmu, cache=cache)
    assert not stale.exists()


# ---------------------------------------------------------------------------- cached .fmu


def _flip_middle_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def _truncate_fmu(path: Path) -> None:
    with open(path, "r+b") as f:
        f.truncate(2000)


def _drop_library(path: Path) -> None:
    with zipfile.ZipFile(path) as archive:
        kept = [i for i in archive.infolist() if not i.filename.startswith("binaries/")]
        members = [(info, archive.read(info)) for info in kept]
    with zipfile.ZipFile(path, "w") as archive:
        for info, data in members:
            archive.writestr(info, data)


def _copying_build(monkeypatch: pytest.MonkeyPatch, original: Path) -> list[int]:
    """Stand a copy of ``original`` in for the compiler (which gives the same bytes: see the
    reproducibility test); the list returned records the FMI version of every build."""
    builds: list[int] = []

    def build_fmu(fmi_version, output, *, sources, vehicle):
        builds.append(fmi_version)
        shutil.copyfile(original, output)
        return output

    monkeypatch.setattr(fmu_build, "build_fmu", build_fmu)
    return builds


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize(
    "damage",
    [_flip_middle_byte, _truncate_fmu, _drop_library],
    ids=["flipped-byte", "truncated", "no-library"],
)
def test_ensure_fmu_rebuilds_a_damaged_cached_fmu(
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    plant_fmu2: Path,
    plant_fmu3: Path,
    caplog: pytest.LogCaptureFixture,
    damage,
    version: int,
) -> None:
    """The damage is found and the FMU rebuilt in place (the compiler's part, which
    gives the same bytes, is stood in for by a copy: see the reproducibility test)."""
    original = plant_fmu2 if version == 2 else plant_fmu3
    cache, copy = _private_cache(tmp_path, original)
    damage(copy)
    builds = _copying_build(monkeypatch, original)
    with caplog.at_level(logging.WARNING, logger="co_sim.fmu"):
        rebuilt = ensure_fmu(version, cache=cache, vehicle=load_vehicle("odin"))
    assert builds == [version]
    assert rebuilt == copy
    assert file_sha256(rebuilt) == file_sha256(original)
    (record,) = caplog.records
    assert record.getMessage().startswith(f"FMU cache: the cached FMU {copy} is damaged")
    assert record.getMessage().endswith("; rebuilding it")
    # no partial file left: the FMU, the digest its rebuild recorded and its build lock
    assert sorted(p.name for p in cache.iterdir()) == sorted(
        [copy.name, copy.name + ".sha256", f".{copy.name}{fmu_build.BUILD_LOCK_SUFFIX}"]
    )
    assert (cache / (copy.name + ".sha256")).read_text() == file_sha256(original) + "\n"


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("field", ["mod-time", "local-crc", "digest-missing"])
def test_a_byte_no_crc_covers_is_found_by_the_recorded_digest(
    monkeypatch, tmp_path, plant_fmu2, plant_fmu3, caplog, field, version
):
    """A zip's CRC-32s cover its members' data only: a flipped modification time, or a
    flipped copy of the CRC, in a local header (or a lost digest file) still reads as a
    valid zip, so only the whole
    file's SHA-256, recorded at the build, finds it; the FMU is rebuilt."""
    original = plant_fmu2 if version == 2 else plant_fmu3
    cache, copy = _private_cache(tmp_path, original)
    data = bytearray(copy.read_bytes())
    if field == "digest-missing":
        copy.with_name(copy.name + fmu_build.DIGEST_SUFFIX).unlink()
    else:
        offset = 10 if field == "mod-time" else 14  # the first local header's own fields
        data[offset] ^= 0x01
        copy.write_bytes(bytes(data))
        with zipfile.ZipFile(copy) as archive:
            assert archive.testzip() is None  # the damage the CRCs cannot see
    builds = _copying_build(monkeypatch, original)
    with caplog.at_level(logging.WARNING, logger="co_sim.fmu"):
        rebuilt = fmu_build.ensure_fmu(version, cache=cache, vehicle=load_vehicle("odin"))
    assert builds == [version]
    assert file_sha256(rebuilt) == file_sha256(original)
    (record,) = caplog.records
    expected = "no SHA-256 recorded" if field == "digest-missing" else "its SHA-256 is not"
    assert expected in record.getMessage()


# ---------------------------------------------------------------------------- reproducible build


@pytest.mark.parametrize("version", [2, 3])
def test_the_build_is_reproducible(
    tmp_path: Path, plant_fmu2: Path, plant_fmu3: Path, version: int
) -> None:
    """A build in another directory, at another time, gives the same bytes."""
    first = plant_fmu2 if version == 2 else plant_fmu3
    second = ensure_fmu(version, cache=tmp_path / "another" / "cache", vehicle=load_vehicle("odin"))
    assert second.parent != first.parent and second.name == first.name
    assert file_sha256(second) == file_sha256(first)
    with zipfile.ZipFile(second) as archive:
        infos = archive.infolist()
        names = [info.filename for info in infos]
        assert names == sorted(names)
        assert {info.date_time for info in infos} == {(1980, 1, 1, 0, 0, 0)}
        library = archive.read(f"binaries/{_platform(version)}/odin.so")
    assert b"odin-fmu-build-" not in library  # no path of the build directory
    assert str(tmp_path).encode() not in library
