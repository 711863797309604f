"""Shared fixtures: the plant FMUs, built once per test session into a temporary cache."""

from __future__ import annotations

from pathlib import Path

import pytest

from co_sim.fmu.build import ensure_fmu


@pytest.fixture(scope="session")
def fmu_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A per-session FMU cache directory, so tests never touch the user's cache."""
    return tmp_path_factory.mktemp("odin-fmu-cache")


@pytest.fixture(scope="session")
def plant_fmu2(fmu_cache: Path) -> Path:
    """The FMI 2.0 plant FMU (Co-Simulation and Model Exchange)."""
    return ensure_fmu(2, cache=fmu_cache)


@pytest.fixture(scope="session")
def plant_fmu3(fmu_cache: Path) -> Path:
    """The FMI 3.0 plant FMU (Co-Simulation and Model Exchange)."""
    return ensure_fmu(3, cache=fmu_cache)


@pytest.fixture(scope="session", params=[2, 3], ids=["fmi2", "fmi3"])
def plant_fmu(request: pytest.FixtureRequest) -> Path:
    """The plant FMU of FMI version ``request.param`` (2 and 3 by default).

    Select one version with ``@pytest.mark.parametrize("plant_fmu", [3], indirect=True)``.
    """
    return request.getfixturevalue(f"plant_fmu{request.param}")


@pytest.fixture(scope="session")
def fmu_env(fmu_cache: Path, plant_fmu2: Path, plant_fmu3: Path):
    """Point the CLI's FMU cache (``ODIN_FTC_CACHE_DIR``) at the session's built FMUs.

    Commands run in-process or as subprocesses then find the FMUs instead of
    building them again; the variable is restored when the session ends.
    """
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ODIN_FTC_CACHE_DIR", str(fmu_cache))
        yield fmu_cache
