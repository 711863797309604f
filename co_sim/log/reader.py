"""Reading a finished run log back: its ``run`` and ``result`` records and its steps."""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.errors import LogError
from co_sim.log.schemas import COMMAND_DELAY_KEY, RESULT_RECORD, RUN_RECORD, STEP_TOPIC
from co_sim.log.step_layout import LOG_FORMAT_VERSION, STEP_DTYPE, STEP_FIELDS, decode_step

__all__ = ["RunLog", "read_run_log", "check_mcap_file"]

_MCAP_MAGIC = b"\x89MCAP0\r\n"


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
    def command_delay_steps(self) -> int:
        """Control periods between a command's sample and the interval it drove.

        0 (the native master's default) when the ``run`` record does not say: logs
        written before the record carried it all ran with no delay.
        """
        return int(self.run.get(COMMAND_DELAY_KEY, 0))


def _decode_metadata(record) -> dict[str, Any]:
    return {k: json.loads(v) for k, v in record.metadata.items()}


def check_mcap_file(path: Path) -> None:
    """Raise :class:`LogError` unless ``path`` is a file that starts with MCAP's magic."""
    path = Path(path)
    if not path.is_file():
        msg = f"log file {str(path)!r} does not exist"
        raise LogError(msg)
    with open(path, "rb") as f:
        head = f.read(len(_MCAP_MAGIC))
    if head != _MCAP_MAGIC:
        msg = f"{str(path)!r} is not an MCAP file (no MCAP magic at its start)"
        raise LogError(msg)


def read_run_log(path: Path) -> RunLog:
    """Read a finished ``log.mcap`` through ``mcap``'s indexed reader.

    Raises
    ------
    LogError
        If the file is missing, is not MCAP, has no ``run`` record, or is of
        another log format version.
    """
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    path = Path(path)
    check_mcap_file(path)
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            run = result = None
            for record in reader.iter_metadata():
                if record.name == RUN_RECORD:
                    run = _decode_metadata(record)
                elif record.name == RESULT_RECORD:
                    result = _decode_metadata(record)
            if run is None:
                msg = f"{str(path)!r} has no {RUN_RECORD!r} metadata record: not an ODIN run log"
                raise LogError(msg)
            version = run.get("log_format_version")
            if version != LOG_FORMAT_VERSION:
                msg = (
                    f"{str(path)!r} is log format version {version!r}; this package reads "
                    f"version {LOG_FORMAT_VERSION}"
                )
                raise LogError(msg)
            topics: dict[str, int] = {}
            payloads = []
            for _schema, channel, message in reader.iter_messages():
                topics[channel.topic] = topics.get(channel.topic, 0) + 1
                if channel.topic == STEP_TOPIC:
                    if len(message.data) != STEP_DTYPE.itemsize:
                        decode_step(message.data)  # raises LogError naming the mismatch
                    payloads.append(message.data)
    except (McapError, struct.error, ValueError, EOFError) as exc:
        if isinstance(exc, LogError):
            raise
        msg = f"{str(path)!r} is not a readable MCAP file ({exc}); try 'ftc-cosim log recover'"
        raise LogError(msg) from None
    records = np.frombuffer(b"".join(payloads), dtype=STEP_DTYPE)
    steps = {}
    for name, ros_type, _ in STEP_FIELDS:
        column = records[name]
        steps[name] = column.astype(np.int64 if ros_type == "uint8" else column.dtype)
    return RunLog(run=run, result=result, steps=steps, topics=topics)
