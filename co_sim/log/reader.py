"""Reading a run log back, every CRC checked: its ``run`` and ``result`` records, its steps."""

from __future__ import annotations

import json
import mmap
import os
from collections.abc import Iterable, Iterator
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Message

from co_sim.errors import LogError, ScenarioError
from co_sim.inputs import open_regular
from co_sim.log.scan import MCAP_MAGIC, LogScan, scan_log
from co_sim.log.schemas import (
    COMMAND_DELAY_KEY,
    RESULT_RECORD,
    RUN_RECORD,
    STEP_TOPIC,
)
from co_sim.log.step_layout import READABLE_LOG_VERSIONS, layout_for
from co_sim.scenario.spec import DEFAULT_VEHICLE, thruster_count

__all__ = [
    "RunLog",
    "open_log",
    "read_run_log",
    "check_mcap_file",
    "scan_file",
    "checked_scan",
    "run_log_from_scan",
    "in_time_order",
    "ROS2_BAG_VERSION",
]

ROS2_BAG_VERSION = 3
"""The first log format version written as a ROS 2 bag (header profile ``ros2``)."""

_PROBLEMS_SHOWN = 3
"""How many of a damaged log's problems its error message lists."""


@dataclass
class RunLog:
    """A run log read back: the ``run`` and ``result`` records and the steps as arrays."""

    run: dict[str, Any]
    result: dict[str, Any] | None
    steps: dict[str, np.ndarray]
    topics: dict[str, int]

    @property
    def n_steps(self) -> int:
        """Number of step records."""
        return len(self.steps["step"])

    @property
    def n_thrusters(self) -> int:
        """The logged vehicle's thruster count (the width of ``psi``, ``thrust``, ...)."""
        return int(self.steps["psi"].shape[1])

    @property
    def command_delay_steps(self) -> int:
        """Control periods between a command's sample and the interval it drove.

        0 (the native master's default) when the ``run`` record does not say: logs
        written before the record carried it all ran with no delay.
        """
        return int(self.run.get(COMMAND_DELAY_KEY, 0))


@contextmanager
def open_log(path: Path) -> Iterator[mmap.mmap]:
    """The bytes of the MCAP log at ``path``, mapped read-only, never read whole.

    The one way every reader of a log opens it. The path is opened without
    blocking (a FIFO does not wait for a writer) and refused unless, symlinks
    resolved, it is a regular file that starts with MCAP's magic: nothing else
    is read before that. The file is then mapped, not read into memory, so a
    record's declared length is checked against the file's size
    (:func:`co_sim.log.scan.scan_log`) before any of it is used.

    Yields
    ------
    mmap.mmap
        The file's bytes (valid inside the ``with`` block only).

    Raises
    ------
    LogError
        If ``path`` is missing, unreadable, a directory, FIFO, device or socket,
        or does not start with MCAP's magic.
    """
    path = Path(path)
    with open_regular(
        path, "log file", LogError, directory_hint=" (a run's log is DIR/log.mcap)"
    ) as (fd, info):
        try:
            if os.pread(fd, len(MCAP_MAGIC), 0) != MCAP_MAGIC:
                msg = f"{str(path)!r} is not an MCAP file (no MCAP magic at its start)"
                raise LogError(msg)
            data = mmap.mmap(fd, info.st_size, access=mmap.ACCESS_READ)
        except OSError as exc:
            msg = f"cannot read log file {str(path)!r}: {exc.strerror or exc}"
            raise LogError(msg) from None
    # the mapping holds the file on its own once the descriptor is closed
    try:
        yield data
    finally:
        with suppress(BufferError):  # a view still held: the mapping goes with it
            data.close()


def check_mcap_file(path: Path) -> None:
    """Raise :class:`LogError` unless ``path`` is a regular file that starts with MCAP's
    magic (:func:`open_log`)."""
    with open_log(path):
        pass


def scan_file(path: Path) -> LogScan:
    """Every record of the MCAP file at ``path``, checked (:func:`co_sim.log.scan.scan_log`).

    Damage is reported in the result, not raised: :func:`log recover
    <co_sim.log.tools.recover_log>` reads what holds.

    Raises
    ------
    LogError
        If the file is missing, unreadable, not a regular file or not MCAP
        (:func:`open_log`).
    """
    with open_log(path) as data:
        return scan_log(data)


def _problems_message(path: Path, scan: LogScan) -> str:
    """What is wrong with a log, and what to do about it."""
    if scan.damage:
        shown = scan.damage[:_PROBLEMS_SHOWN]
        more = len(scan.problems) - len(shown)
        rest = f"; and {more} more" if more else ""
        return (
            f"{str(path)!r} is damaged: {'; '.join(shown)}{rest}. 'ftc-cosim log recover' "
            "copies every chunk whose CRC holds into a new file"
        )
    return (
        f"{str(path)!r} is cut off: {scan.cut} (its run was killed, or is still writing it). "
        "'ftc-cosim log recover' rebuilds its complete chunks into a new file"
    )


def checked_scan(path: Path) -> LogScan:
    """:func:`scan_file`, raising :class:`LogError` unless the log is complete and intact."""
    scan = scan_file(path)
    if scan.problems:
        raise LogError(_problems_message(Path(path), scan))
    return scan


def _decode_metadata(path: Path, record) -> dict[str, Any]:
    out = {}
    for key, value in record.metadata.items():
        try:
            out[key] = json.loads(value)
        except ValueError:
            msg = (
                f"{str(path)!r}: the {record.name!r} record's {key!r} is not JSON: the record "
                "is damaged"
            )
            raise LogError(msg) from None
    return out


def _logged_thruster_count(path: Path, run: dict[str, Any]) -> int:
    """The thruster count of the vehicle a ``run`` record's scenario names (the default before
    vehicles existed: a record without one)."""
    scenario = run.get("scenario")
    vehicle = DEFAULT_VEHICLE
    if isinstance(scenario, dict):
        vehicle = scenario.get("vehicle", DEFAULT_VEHICLE)
    try:
        return thruster_count(vehicle)
    except ScenarioError as exc:
        msg = f"{str(path)!r}: the run record's scenario has no usable vehicle ({exc})"
        raise LogError(msg) from None


def run_log_from_scan(path: Path, scan: LogScan) -> RunLog:
    """The :class:`RunLog` of a checked scan (:func:`checked_scan`) of ``path``.

    Raises
    ------
    LogError
        If the log has no ``run`` record, is of another log format version, or
        holds a step message of another size. (The header's profile is not held
        to the version: no CRC covers it, and a log copied by a tool that drops it
        still holds its records; ``log recover`` writes it back.)
    """
    run = result = None
    for _offset, _length, record in scan.metadata:
        if record.name == RUN_RECORD:
            run = _decode_metadata(path, record)
        elif record.name == RESULT_RECORD:
            result = _decode_metadata(path, record)
    if run is None:
        msg = f"{str(path)!r} has no {RUN_RECORD!r} metadata record: not an ODIN run log"
        raise LogError(msg)
    version = run.get("log_format_version")
    if version not in READABLE_LOG_VERSIONS:
        msg = (
            f"{str(path)!r} is log format version {version!r}; this package reads "
            f"versions {', '.join(map(str, READABLE_LOG_VERSIONS))}"
        )
        raise LogError(msg)
    layout = layout_for(_logged_thruster_count(path, run), version)
    topics: dict[str, int] = {}
    payloads = []
    for channel, message in in_time_order(scan.messages()):
        topics[channel.topic] = topics.get(channel.topic, 0) + 1
        if channel.topic == STEP_TOPIC:
            if len(message.data) != layout.step_dtype.itemsize:
                layout.decode(message.data)  # raises LogError naming the mismatch
            payloads.append(message.data)
    records = np.frombuffer(b"".join(payloads), dtype=layout.step_dtype)
    steps = {}
    for name, ros_type, _ in layout.fields:
        column = records[name]
        steps[name] = column.astype(np.int64 if ros_type == "uint8" else column.dtype)
    for name, _, count in layout_for(layout.n_thrusters).fields:
        if name == "command" and name not in steps:  # before version 3 every vehicle was
            steps[name] = steps["thrust_cmd"].copy()  # ideal: its command, the thrust
        elif name not in steps:  # a field of a later version: what it means when absent, 0
            steps[name] = np.zeros((len(records), count) if count > 1 else len(records))
    return RunLog(run=run, result=result, steps=steps, topics=topics)


def in_time_order(messages: Iterable[tuple[Any, Message]]) -> list[tuple[Any, Message]]:
    """``(channel, message)`` pairs by log time, file order among equal times (as
    ``mcap``'s reader orders them)."""
    return sorted(messages, key=lambda pair: pair[1].log_time)


def read_run_log(path: Path) -> RunLog:
    """Read a finished ``log.mcap``, checking every CRC and index on the way.

    Raises
    ------
    LogError
        If the file is missing, is not MCAP, is damaged (naming where) or cut
        off, has no ``run`` record, or is of another log format version.
    """
    path = Path(path)
    return run_log_from_scan(path, checked_scan(path))
