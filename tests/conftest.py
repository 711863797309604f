"""Shared fixtures: the plant FMUs, built once per test session into a temporary cache."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from co_sim.campaign.executors import available_cpus
from co_sim.fmu.build import ensure_fmu
from co_sim.scenario.vehicle_file import DEFAULT_VEHICLE, load_vehicle

MAX_TEST_WORKERS = 8
"""The most pytest-xdist workers ``-n auto`` starts: each holds a few hundred MB, so a
large machine gains little from more."""


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """``-n auto``: the CPUs this process may run on (logical ones, its affinity mask),
    at most :data:`MAX_TEST_WORKERS`. xdist's own rule counts physical cores when
    psutil is installed (dask brings it), which gives one worker on a VM whose two
    CPUs are the threads of one core."""
    return min(available_cpus(), MAX_TEST_WORKERS)


LONGEST_FILES = ("test_memcheck.py",)
"""Test files that take minutes on one worker (memcheck: valgrind runs, about 4.5 min),
started before every other file so that no worker is left with them at the end."""


def pytest_configure(config: pytest.Config) -> None:
    """Keep the order of files that :func:`pytest_collection_modifyitems` makes: xdist
    (3.6 and later) otherwise hands ``--dist loadfile``'s files out largest first by their
    number of tests, which starts the few but long memcheck runs last."""
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Start the long files first: :data:`LONGEST_FILES`, then the files holding a test
    marked ``slow``, then the rest, each group in collection order and every file's tests
    in their own order.

    ``--dist loadfile`` hands files to the xdist workers in the order they are collected,
    and a file's tests stay on one worker; a long file collected late makes the suite's
    tail. The order of files is all that changes: each file still runs whole and in order.
    """
    slow_files = {item.path for item in items if item.get_closest_marker("slow") is not None}

    def rank(item: pytest.Item) -> int:
        if item.path.name in LONGEST_FILES:
            return 0
        return 1 if item.path in slow_files else 2

    items.sort(key=rank)  # stable: the order within each group and each file is kept


@pytest.fixture(scope="session", autouse=True)
def fmu_cache(tmp_path_factory: pytest.TempPathFactory):
    """A per-session FMU cache directory, so tests never touch the user's cache.

    ``ODIN_FTC_CACHE_DIR`` points at it for the whole session: FMUs built or
    unpacked by any test, in-process or in a child process, land there. The xdist
    workers of one session share it (beside their own temporary directories), so an
    FMU is built once for all of them: the cache's build lock makes a worker asking
    for an FMU another one is building wait for it (:func:`co_sim.fmu.build.ensure_fmu`).
    Tests that damage a cache make their own.
    """
    if os.environ.get("PYTEST_XDIST_WORKER") is None:  # not an xdist worker
        cache = tmp_path_factory.mktemp("odin-fmu-cache")
    else:
        cache = tmp_path_factory.getbasetemp().parent / "odin-fmu-cache"
        cache.mkdir(exist_ok=True)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ODIN_FTC_CACHE_DIR", str(cache))
        yield cache


@pytest.fixture(scope="session")
def plant_fmu2(fmu_cache: Path) -> Path:
    """The FMI 2.0 plant FMU of the default vehicle, ODIN (Co-Simulation and Model Exchange)."""
    return ensure_fmu(2, cache=fmu_cache, vehicle=load_vehicle(DEFAULT_VEHICLE))


@pytest.fixture(scope="session")
def plant_fmu3(fmu_cache: Path) -> Path:
    """The FMI 3.0 plant FMU of the default vehicle, ODIN (Co-Simulation and Model Exchange)."""
    return ensure_fmu(3, cache=fmu_cache, vehicle=load_vehicle(DEFAULT_VEHICLE))


@pytest.fixture(scope="session", params=[2, 3], ids=["fmi2", "fmi3"])
def plant_fmu(request: pytest.FixtureRequest) -> Path:
    """The plant FMU of FMI version ``request.param`` (2 and 3 by default).

    Select one version with ``@pytest.mark.parametrize("plant_fmu", [3], indirect=True)``.
    """
    return request.getfixturevalue(f"plant_fmu{request.param}")


@pytest.fixture(scope="session")
def fmu_env(fmu_cache: Path, plant_fmu2: Path, plant_fmu3: Path):
    """The session's FMU cache with both plant FMUs built in it.

    ``ODIN_FTC_CACHE_DIR`` already points there (:func:`fmu_cache`), so commands
    run in-process or as subprocesses find the FMUs instead of building them again.
    """
    return fmu_cache


@pytest.fixture
def sigint_raises_keyboard_interrupt():
    """SIGINT raises ``KeyboardInterrupt`` in this process, and child processes start with
    SIGINT at its default, for the test's duration, however pytest itself was started.

    A shell without job control (a script, ``bash -c '... &'``) starts a background
    job with SIGINT ignored; Python then installs no ``KeyboardInterrupt`` handler,
    and a child inherits the ignored signal through ``exec``. With Python's handler
    installed here, ``signal.raise_signal(SIGINT)`` is Ctrl-C again, and ``exec``
    resets a handled signal to its default, so a child Python installs its own
    handler as it does when started from a terminal.
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        if previous is not None:  # None: a handler not installed from Python
            signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="session", autouse=True)
def _pythonfmu_exit_guard():
    """Tests that drive the controller FMU through fmpy directly load its pythonfmu
    binary into this process too: release its state before the process exits
    (:mod:`co_sim.osp.pythonfmu_exit`), as every master does."""
    from co_sim.osp.pythonfmu_exit import guard_pythonfmu_exit

    guard_pythonfmu_exit()
