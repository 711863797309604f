"""Log utilities: info, recovery of a cut-off log, CSV export, message and byte comparison."""

from __future__ import annotations

import csv
import json
from contextlib import suppress
from itertools import zip_longest
from pathlib import Path
from typing import Any

from co_sim.errors import LogError
from co_sim.log.chunks import BlockChunkWriter
from co_sim.log.reader import (
    ROS2_BAG_VERSION,
    checked_scan,
    in_time_order,
    open_log,
    run_log_from_scan,
    scan_file,
)
from co_sim.log.ros2 import decode_message
from co_sim.log.scan import LogScan
from co_sim.log.schemas import LINEAR_ALGEBRA_KEY, ROS2_PROFILE, RUN_RECORD, STEP_TOPIC
from co_sim.log.step_layout import layout_for
from co_sim.log.writer import LIBRARY_NAME
from co_sim.outputs import json_text, output_error

__all__ = [
    "RECOVERY_RECORD",
    "log_info",
    "recover_log",
    "export_csv",
    "topic_file_name",
    "first_message_difference",
    "same_bytes",
]


_COMPARED_BLOCK = 1 << 20
"""How many bytes of two logs :func:`same_bytes` compares at a time."""

RECOVERY_RECORD = "recovery"
"""Metadata record ``log recover`` adds: the source, what was kept and what was dropped."""


def log_info(path: Path) -> dict[str, Any]:
    """Topics with message counts, duration, scenario and status of a run log.

    ``recovery`` is the record ``log recover`` left in a recovered log (None
    otherwise): its source, and the damage it dropped.
    """
    path = Path(path)
    scan = checked_scan(path)
    log = run_log_from_scan(path, scan)
    t = log.steps["t"]
    scenario = log.run.get("scenario", {})
    recovery = next((m for _, _, m in scan.metadata if m.name == RECOVERY_RECORD), None)
    return {
        "file": str(path),
        "scenario": scenario.get("name"),
        "seed": log.run.get("seed"),
        "plant": log.run.get("plant"),
        "fmi_version": log.run.get("fmi_version"),
        "package_version": log.run.get("package_version"),
        "linear_algebra": log.run.get(LINEAR_ALGEBRA_KEY),
        "topics": dict(sorted(log.topics.items())),
        "steps": log.n_steps,
        "duration_s": float(t[-1] - t[0] + scenario.get("control_period_s", 0.0))
        if log.n_steps
        else 0.0,
        "status": (log.result or {}).get("status", "unfinished (no result record)"),
        "recovery": None
        if recovery is None
        else {k: json.loads(v) for k, v in recovery.metadata.items()},
    }


def recover_log(path: Path, out: Path) -> dict[str, Any]:
    """Copy every record of a cut-off or damaged log that holds into a new, indexed file.

    The source is read as :func:`co_sim.log.scan.scan_log` reads it: every
    chunk whose CRC holds is kept, every other one is dropped, and a file that
    ends early (the tail a crash or ``kill -9`` left) loses only that tail.
    The header's profile (``ros2`` for a log of format version 3 on), schemas, channels, the
    metadata records and the kept chunks' messages are rewritten, one LZ4 chunk
    per kept chunk, with a summary and index, plus a :data:`RECOVERY_RECORD` record.
    The source is never changed.

    Returns
    -------
    dict
        ``source``; ``messages`` and ``steps`` kept; ``last_step_time_s``;
        ``scan_stopped_at`` (``"end of file"``, or where the source is cut off);
        ``damage`` (every problem found, with where it is); ``dropped_chunks``
        (the chunks not copied, with their byte and time ranges).

    Raises
    ------
    LogError
        If the source is not MCAP or holds no complete ``run`` record, or
        ``out`` exists or is the source.
    OutputError
        If ``out`` cannot be written (nothing is left of it then).
    """
    path, out = Path(path), Path(out)
    if out.exists():
        msg = f"output {str(out)!r} exists; recover never overwrites a file"
        raise LogError(msg)
    if out.resolve() == path.resolve():
        msg = "the recovered log must be written to a new file"
        raise LogError(msg)
    scan = scan_file(path)  # a missing or foreign file is refused here
    metadata = [record for _, _, record in scan.metadata]
    if RUN_RECORD not in [m.name for m in metadata]:
        problems = "; ".join(scan.problems[:3])
        msg = f"{str(path)!r} holds no complete {RUN_RECORD!r} record: nothing to recover"
        raise LogError(msg + (f" ({problems})" if problems else ""))
    messages = list(scan.messages())
    step_times = [m.log_time for channel, m in messages if channel.topic == STEP_TOPIC]
    info = {
        "source": str(path),
        "messages": len(messages),
        "steps": len(step_times),
        "last_step_time_s": max(step_times) / 1e9 if step_times else None,
        "scan_stopped_at": scan.cut or "end of file",
        "damage": scan.damage,
        "dropped_chunks": scan.dropped_chunks(),
    }
    try:
        with open(out, "xb") as f:
            _write_recovered(f, scan, metadata, info)
    except BaseException as exc:
        with suppress(OSError):
            out.unlink()
        if isinstance(exc, OSError):
            raise output_error(out, exc) from None
        raise
    return info


def _profile_of(metadata: list) -> str:
    """The header profile of a log with these metadata records: ``ros2`` from format
    version 3 on (a ROS 2 bag), else none; the source's own header is not trusted (no
    CRC covers it)."""
    run = next(m for m in metadata if m.name == RUN_RECORD)
    try:
        version = json.loads(run.metadata.get("log_format_version", "null"))
    except ValueError:
        version = None
    bag = isinstance(version, int) and version >= ROS2_BAG_VERSION
    return ROS2_PROFILE if bag else ""


def _write_recovered(f, scan: LogScan, metadata: list, info: dict[str, Any]) -> None:
    """Write the recovered log into the open file ``f``: one chunk per intact source chunk."""
    writer = BlockChunkWriter(f)
    writer.start(profile=_profile_of(metadata), library=LIBRARY_NAME)
    schema_ids = {
        sid: writer.register_schema(s.name, s.encoding, s.data)
        for sid, s in sorted(scan.schemas.items())
    }
    channel_ids = {
        cid: writer.register_channel(
            c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), c.metadata
        )
        for cid, c in sorted(scan.channels.items())
    }
    for record in metadata:
        writer.add_metadata(record.name, dict(record.metadata))
    for chunk in scan.chunks:
        if not chunk.intact:
            continue
        for m in chunk.messages:
            if m.channel_id in channel_ids:
                writer.add_message(
                    channel_ids[m.channel_id], m.log_time, m.data, m.sequence, m.publish_time
                )
        writer.flush()
    writer.add_metadata(RECOVERY_RECORD, {k: json_text(v) for k, v in info.items()})
    writer.finish()


def topic_file_name(topic: str) -> str:
    """CSV file name of a topic: ``/odin/step`` -> ``odin_step.csv``."""
    return topic.strip("/").replace("/", "_") + ".csv"


def _flatten(prefix: str, value: Any, row: dict[str, Any], sequences: bool = False) -> None:
    """``value``'s fields into ``row``, nested names joined by dots; with ``sequences``
    a list's elements too, by their index from 0 (``transforms.0.header.frame_id``)."""
    if isinstance(value, dict) or (sequences and isinstance(value, list)):
        items = value.items() if isinstance(value, dict) else enumerate(value)
        for key, sub in items:
            _flatten(f"{prefix}.{key}" if prefix else str(key), sub, row, sequences)
    else:
        row[prefix] = value


def export_csv(path: Path, out_dir: Path) -> list[Path]:
    """Write one CSV per topic into ``out_dir``; columns named after the fields.

    The step's array fields become one column per element, 1-based like the
    FMU's names (``eta_true_1`` .. ``eta_true_6``). Every other channel's
    messages (``/tf``, ``/odin/scene``, ``/odin/fdi``, an imported dive's
    ``/ardusub/battery``) are decoded by their schema and flattened with dots,
    a sequence's elements by their index from 0
    (``transforms.0.transform.translation.x``); the JSON channels of a log
    before format version 3 as they were (``translation.x``, a list in one
    cell). Floats are written with ``repr`` so they read back exactly. Existing
    CSV files are never overwritten; a CSV that cannot be written whole is
    removed.

    Raises
    ------
    LogError
        If the log is damaged or not a run log, or a CSV file exists.
    OutputError
        If ``out_dir`` or a CSV file cannot be written.
    """
    path, out_dir = Path(path), Path(out_dir)
    scan = checked_scan(path)
    log = run_log_from_scan(path, scan)  # checks the run record and the version
    layout = layout_for(log.n_thrusters, log.run["log_format_version"])  # the log's fields
    step_columns = []
    for name, _, count in layout.fields:
        step_columns += [name] if count == 1 else [f"{name}_{i}" for i in range(1, count + 1)]
    rows: dict[str, list[dict[str, Any]]] = {}
    for channel, message in in_time_order(scan.messages()):
        row: dict[str, Any] = {"log_time_ns": message.log_time}
        if channel.topic == STEP_TOPIC:
            record = layout.decode(message.data)
            for name, _, count in layout.fields:
                value = getattr(record, name)
                if count == 1:
                    row[name] = value
                else:
                    for i, v in enumerate(value, start=1):
                        row[f"{name}_{i}"] = v.item()
        else:
            schema = scan.schemas.get(channel.schema_id)
            cdr = channel.message_encoding != "json"
            _flatten("", decode_message(schema, channel, message.data), row, sequences=cdr)
        rows.setdefault(channel.topic, []).append(row)
    targets = {topic: out_dir / topic_file_name(topic) for topic in rows}
    existing = [str(p) for p in targets.values() if p.exists()]
    if existing:
        msg = f"refusing to overwrite existing CSV file(s): {', '.join(existing)}"
        raise LogError(msg)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise output_error(out_dir, exc, "create the directory") from None
    written = []
    for topic, topic_rows in rows.items():
        if topic == STEP_TOPIC:
            columns = ["log_time_ns", *step_columns]
        else:
            columns = list(dict.fromkeys(k for r in topic_rows for k in r))
        _write_csv(targets[topic], columns, topic_rows)
        written.append(targets[topic])
    return written


def _write_csv(target: Path, columns: list[str], rows: list[dict[str, Any]]) -> None:
    """One topic's CSV file, created new; removed again if it cannot be written whole."""
    try:
        f = open(target, "x", newline="", encoding="utf-8")  # noqa: SIM115 - closed below
    except OSError as exc:
        raise output_error(target, exc) from None
    try:
        with f:
            w = csv.DictWriter(f, fieldnames=columns)
            w.writeheader()
            for r in rows:
                w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in r.items()})
    except BaseException as exc:
        with suppress(OSError):
            target.unlink()
        if isinstance(exc, OSError):
            raise output_error(target, exc) from None
        raise


def _message_key(channel, message) -> tuple:
    return (channel.topic, message.log_time, message.publish_time, message.sequence, message.data)


def first_message_difference(path_a: Path, path_b: Path) -> str | None:
    """The first message two MCAP files do not share, described; None if all are equal.

    Messages are compared in file order by topic, log and publish time,
    sequence number and data: the metadata records (the ``run`` record names
    the master and the FMUs' hashes) and the indexes are not compared. Both
    files are checked as :func:`co_sim.log.reader.read_run_log` checks a log.

    Raises
    ------
    LogError
        If either file is damaged or cut off.
    """
    pairs = zip_longest(checked_scan(path_a).messages(), checked_scan(path_b).messages())
    for i, (a, b) in enumerate(pairs):
        if a is None or b is None:
            longer = path_a if b is None else path_b
            return f"{str(longer)!r} has more messages (the first {i} are equal)"
        key_a, key_b = _message_key(*a), _message_key(*b)
        if key_a != key_b:
            what = "other data" if key_a[:2] == key_b[:2] else f"{key_b[0]} at {key_b[1]} ns"
            return f"message {i}: {key_a[0]} at {key_a[1]} ns against {what}"
    return None


def same_bytes(path_a: Path, path_b: Path) -> bool:
    """Whether two logs are the same bytes, compared a block at a time.

    Both are opened as every log is (:func:`co_sim.log.reader.open_log`).

    Raises
    ------
    LogError
        If either is missing, not a regular file or not MCAP.
    """
    with open_log(path_a) as a, open_log(path_b) as b:
        if len(a) != len(b):
            return False
        return all(
            a[i : i + _COMPARED_BLOCK] == b[i : i + _COMPARED_BLOCK]
            for i in range(0, len(a), _COMPARED_BLOCK)
        )
