"""Campaign executors: run a campaign task inline, on a local pool, or on Dask.

Each executor has ``run(fn, tasks)``, a generator of ``(task, row, reason)``
as tasks finish (in any order), and ``describe()`` for ``campaign.json``. A
task the executor itself loses (a worker process died, the cluster went away)
comes back as ``(task, None, "lost: ...")``; an error inside the run is the
row's own business (:func:`co_sim.campaign.task.run_task` never raises for it).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from co_sim.errors import UsageError

__all__ = [
    "TaskOutcome",
    "available_cpus",
    "ram_scratch_dir",
    "InlineExecutor",
    "LocalPoolExecutor",
    "DaskExecutor",
    "campaign_executor",
    "DASK_EXTRA_HINT",
    "FORKSERVER_PRELOAD",
]

DASK_EXTRA_HINT = "pip install 'odin-ftc-cosim[dask]'"
"""How to install the optional Dask executor."""

FORKSERVER_PRELOAD = ("co_sim.run.master",)
"""Modules the local pool's fork server imports once, before it forks the workers.

A campaign task (:func:`co_sim.campaign.task.run_task`) imports the master
lazily; this is the module that holds the heavy imports of a run (numpy,
pydantic, fmpy, mcap, the control block), so each worker starts with them
loaded. The fork server skips a module it cannot import without a word, so a
test holds this name against the task's imports.
"""

TaskOutcome = tuple[dict[str, Any], "dict[str, Any] | None", "str | None"]
"""What an executor yields per task: ``(task, row, None)``, or ``(task, None, reason)``
when the executor lost the task (a worker died, the cluster went away)."""


def available_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _check_workers(workers: int | None) -> int:
    n = available_cpus() if workers is None else workers
    if not (isinstance(n, int) and n >= 1):
        msg = f"workers must be an integer >= 1, got {workers!r}"
        raise UsageError(msg)
    return n


class InlineExecutor:
    """Runs the tasks one after another in this process (debugging, tests)."""

    def describe(self) -> dict[str, Any]:
        """The executor as recorded in ``campaign.json``."""
        return {"kind": "inline", "workers": 1}

    def run(self, fn: Callable, tasks: Sequence[dict]) -> Iterator[TaskOutcome]:
        """Yield ``(task, fn(task), None)`` in task order."""
        for task in tasks:
            yield task, fn(task), None


_RAM_DIR = "/dev/shm"


def ram_scratch_dir() -> str | None:
    """A RAM-backed directory for the pool workers' temporary files, or None.

    Every run extracts the plant FMU into a fresh temporary directory and
    deletes it afterwards (:class:`co_sim.fmu.plant.FmuPlant`). On a disk-backed
    ``/tmp`` those creations and deletions are file-system journal work that
    does not scale with workers: the 184-run campaign's speed-up on 2 workers
    versus 1 was 1.44x with ``/tmp`` on ext4 and 2.11x with the files on tmpfs
    (medians of 3 paired ratios, ``python -m co_sim.bench.campaign --repeats 3``
    with ``--scratch system`` and without, 2-CPU shared VM; the CPU-only reference
    job gave 1.93x and 1.88x). ``/dev/shm`` is used when it is a writable
    directory mounted without ``noexec`` (the FMU's shared library is loaded
    from there) and the user has not chosen a ``TMPDIR``.
    """
    if os.environ.get("TMPDIR"):
        return None
    try:
        flags = os.statvfs(_RAM_DIR).f_flag
    except (OSError, AttributeError):
        return None
    blocked = os.ST_RDONLY | getattr(os, "ST_NOEXEC", 0)
    if flags & blocked or not os.access(_RAM_DIR, os.W_OK | os.X_OK):
        return None
    return _RAM_DIR


_PARENT_CHECK_S = 0.5
"""How often (s) a pool worker checks that the campaign process that started it lives."""


def _exit_when_gone(parent_pid: int) -> None:
    """End this worker once process ``parent_pid`` is gone (killed, crashed, ended)."""
    server_pid = os.getppid()  # the fork server (or the campaign itself under spawn)
    while True:
        time.sleep(_PARENT_CHECK_S)
        if os.getppid() != server_pid:
            os._exit(1)  # re-parented: whoever started this worker is gone
        try:
            os.kill(parent_pid, 0)
        except ProcessLookupError:
            os._exit(1)  # nobody is left to take the result
        except PermissionError:  # pragma: no cover - the pid was reused by another user
            os._exit(1)


def _init_worker(scratch: str | None, parent_pid: int) -> None:
    """Pool worker initializer: Ctrl-C is the parent's to handle; temporary files in ``scratch``.

    Workers are children of the fork server, not of the campaign process, so they
    would not notice its death until their next task; a daemon thread ends the
    worker within :data:`_PARENT_CHECK_S` of the campaign process's end instead.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if scratch is not None:
        tempfile.tempdir = scratch
    threading.Thread(
        target=_exit_when_gone, args=(parent_pid,), name="parent-watch", daemon=True
    ).start()


def _mp_context():
    """A fork server (workers fork from a clean, pre-imported process) or spawn."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(list(FORKSERVER_PRELOAD))
        return ctx
    return multiprocessing.get_context("spawn")  # pragma: no cover - Windows, macOS


class LocalPoolExecutor:
    """A local ``concurrent.futures.ProcessPoolExecutor`` (all CPUs by default).

    Parameters
    ----------
    workers : int, optional
        Worker processes (default :func:`available_cpus`); never more than tasks.
    scratch : str or None, optional
        Directory for the workers' temporary files (the FMU extracted per run);
        ``"auto"`` (default) picks :func:`ram_scratch_dir`, None keeps the
        system's temporary directory.
    """

    def __init__(self, workers: int | None = None, *, scratch: str | None = "auto"):
        self.workers = _check_workers(workers)
        self.scratch = ram_scratch_dir() if scratch == "auto" else scratch

    def describe(self) -> dict[str, Any]:
        """The executor as recorded in ``campaign.json``."""
        return {"kind": "local", "workers": self.workers, "scratch": self.scratch}

    def run(self, fn: Callable, tasks: Sequence[dict]) -> Iterator[TaskOutcome]:
        """Yield each task's outcome as it completes (any order)."""
        if not tasks:
            return
        pool = ProcessPoolExecutor(
            max_workers=min(self.workers, len(tasks)),
            mp_context=_mp_context(),
            initializer=_init_worker,
            initargs=(self.scratch, os.getpid()),
        )
        futures = {}
        try:
            futures = {pool.submit(fn, task): task for task in tasks}
            for future in as_completed(futures):
                task = futures[future]
                try:
                    row = future.result()
                except Exception as exc:  # the pool lost this task
                    yield task, None, f"lost: {type(exc).__name__}: {exc}"
                else:
                    yield task, row, None
        finally:
            for future in futures:
                future.cancel()
            pool.shutdown(wait=True, cancel_futures=True)


def _import_distributed():
    try:
        import distributed
    except ImportError:
        msg = f"--dask needs dask.distributed, an optional extra: {DASK_EXTRA_HINT}"
        raise UsageError(msg) from None
    return distributed


class DaskExecutor:
    """Submits the tasks to a ``dask.distributed`` scheduler.

    Parameters
    ----------
    address : str
        A scheduler address (``tcp://host:8786``), or ``"local"`` to start a
        ``LocalCluster`` of ``workers`` single-threaded worker processes for the
        campaign's duration.
    workers : int, optional
        Worker processes of the ``"local"`` cluster (default :func:`available_cpus`).
    client : distributed.Client, optional
        An already connected client to use instead of ``address`` (left open).

    Notes
    -----
    Workers import this package and open the FMU at the task's ``fmu_path``:
    on a cluster both must be installed or reachable (a shared file system).

    Raises
    ------
    UsageError
        When ``dask.distributed`` is not installed (naming the ``dask`` extra).
    """

    def __init__(self, address: str = "local", workers: int | None = None, *, client=None):
        self.distributed = _import_distributed()
        self.address = address
        self.workers = _check_workers(workers) if address == "local" else None
        self.client = client

    def describe(self) -> dict[str, Any]:
        """The executor as recorded in ``campaign.json``."""
        return {"kind": "dask", "address": self.address, "workers": self.workers}

    def _connect(self):
        """``(client, cluster)`` to use; either may need closing afterwards."""
        dd = self.distributed
        if self.client is not None:
            return self.client, None
        if self.address == "local":
            cluster = dd.LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            try:
                return dd.Client(cluster), cluster
            except BaseException:
                cluster.close()
                raise
        try:
            return dd.Client(self.address, timeout=30), None
        except (OSError, TimeoutError, ValueError) as exc:
            msg = f"cannot connect to the Dask scheduler at {self.address!r}: {exc}"
            raise UsageError(msg) from None

    def run(self, fn: Callable, tasks: Sequence[dict]) -> Iterator[TaskOutcome]:
        """Yield each task's outcome as it completes (any order)."""
        if not tasks:
            return
        client, cluster = self._connect()
        futures = {}
        try:
            futures = {client.submit(fn, task, pure=False): task for task in tasks}
            for future in self.distributed.as_completed(list(futures)):
                task = futures[future]
                try:
                    row = future.result()
                except Exception as exc:  # the cluster lost this task
                    yield task, None, f"lost: {type(exc).__name__}: {exc}"
                else:
                    yield task, row, None
        finally:
            if futures:
                client.cancel(list(futures))
            if client is not self.client:
                client.close()
            if cluster is not None:
                cluster.close()


def campaign_executor(dask: str | None = None, workers: int | None = None):
    """The executor of a campaign: a local pool, or Dask at ``dask`` (an address or ``"local"``).

    Parameters
    ----------
    dask : str, optional
        A scheduler address, ``"local"`` for a ``LocalCluster``, or None for
        the local process pool.
    workers : int, optional
        Worker processes of the local pool or of the ``"local"`` cluster
        (default :func:`available_cpus`).

    Raises
    ------
    UsageError
        For ``workers`` with a scheduler address, or when ``dask.distributed``
        is needed and not installed.
    """
    if dask is None:
        return LocalPoolExecutor(workers)
    if dask != "local" and workers is not None:
        msg = "--workers applies to the local pool and to --dask local, not to a scheduler address"
        raise UsageError(msg)
    return DaskExecutor(dask, workers)
