"""The FMU cache's build lock: it keeps builders apart and dies with its holder."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
from pathlib import Path

from co_sim.fmu.cache_lock import cache_lock

_HOLD = """
import sys, time
from co_sim.fmu.cache_lock import cache_lock
with cache_lock(__import__("pathlib").Path(sys.argv[1])):
    print("held", flush=True)
    time.sleep(120)
"""


def _acquire_in_thread(lock_file: Path) -> tuple[threading.Thread, threading.Event]:
    acquired = threading.Event()

    def take():
        with cache_lock(lock_file):
            acquired.set()

    thread = threading.Thread(target=take, daemon=True)
    thread.start()
    return thread, acquired


def test_a_holder_keeps_others_out_until_it_is_killed(tmp_path: Path) -> None:
    lock_file = tmp_path / ".odin-fmi2-0.fmu.lock"
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(lock_file)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        thread, acquired = _acquire_in_thread(lock_file)
        assert not acquired.wait(1.0)  # the other process holds it: this one waits
        holder.send_signal(signal.SIGKILL)  # killed mid-build: the kernel drops its lock
        holder.wait(timeout=30)
        assert acquired.wait(30.0)
        thread.join(timeout=30)
    finally:
        holder.kill()
        holder.wait(timeout=30)
        holder.stdout.close()
    assert lock_file.is_file()  # left for the next build; it holds no data


def test_a_cache_that_cannot_be_written_is_used_without_a_lock(tmp_path: Path) -> None:
    missing = tmp_path / "no-such-directory" / ".odin-fmi2-0.fmu.lock"
    with cache_lock(missing):
        pass
    assert not missing.parent.exists()
