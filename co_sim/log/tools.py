"""Log utilities: summary info, recovery of a cut-off log, CSV export, message comparison."""

from __future__ import annotations

import csv
import json
from itertools import zip_longest
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from co_sim.errors import LogError
from co_sim.log.reader import check_mcap_file, read_run_log
from co_sim.log.schemas import STEP_TOPIC
from co_sim.log.step_layout import STEP_FIELDS, decode_step

__all__ = ["log_info", "recover_log", "export_csv", "topic_file_name", "first_message_difference"]


def log_info(path: Path) -> dict[str, Any]:
    """Topics with message counts, duration, scenario and status of a run log."""
    log = read_run_log(Path(path))
    t = log.steps["t"]
    scenario = log.run.get("scenario", {})
    return {
        "file": str(Path(path)),
        "scenario": scenario.get("name"),
        "seed": log.run.get("seed"),
        "plant": log.run.get("plant"),
        "fmi_version": log.run.get("fmi_version"),
        "package_version": log.run.get("package_version"),
        "topics": dict(sorted(log.topics.items())),
        "steps": log.n_steps,
        "duration_s": float(t[-1] - t[0] + scenario.get("control_period_s", 0.0))
        if log.n_steps
        else 0.0,
        "status": (log.result or {}).get("status", "unfinished (no result record)"),
    }


def recover_log(path: Path, out: Path) -> dict[str, Any]:
    """Copy every complete record of a cut-off log into a new, fully indexed file.

    The source is scanned linearly from its start; the scan stops at the first
    incomplete or corrupt record (the tail a crash or ``kill -9`` left). Schemas,
    channels, metadata and the messages of every complete chunk are rewritten
    with a summary and index, plus a ``recovery`` metadata record.

    Returns
    -------
    dict
        Counts of what was recovered and why the scan stopped.
    """
    path, out = Path(path), Path(out)
    check_mcap_file(path)
    if out.exists():
        msg = f"output {str(out)!r} exists; recover never overwrites a file"
        raise LogError(msg)
    if out.resolve() == path.resolve():
        msg = "the recovered log must be written to a new file"
        raise LogError(msg)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    metadata: list[Metadata] = []
    messages: list[Message] = []
    stopped = "end of file"
    with open(path, "rb") as f:
        reader = StreamReader(f, skip_magic=False)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Metadata):
                    metadata.append(record)
                elif isinstance(record, Message):
                    messages.append(record)
        except (McapError, EOFError, ValueError, OSError) as exc:
            stopped = f"incomplete record ({type(exc).__name__}: {exc})"
    names = [m.name for m in metadata]
    if "run" not in names:
        msg = f"{str(path)!r} holds no complete 'run' record: nothing to recover"
        raise LogError(msg)
    with open(out, "xb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile="", library="odin-ftc-cosim")
        schema_ids = {
            sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in schemas.items()
        }
        channel_ids = {
            cid: writer.register_channel(
                c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), c.metadata
            )
            for cid, c in channels.items()
        }
        for record in metadata:
            writer.add_metadata(record.name, dict(record.metadata))
        kept = 0
        for m in messages:
            if m.channel_id in channel_ids:
                writer.add_message(
                    channel_ids[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence
                )
                kept += 1
        step_channels = {cid for cid, c in channels.items() if c.topic == STEP_TOPIC}
        steps = sum(1 for m in messages if m.channel_id in step_channels)
        last_t = max((m.log_time for m in messages if m.channel_id in step_channels), default=None)
        info = {
            "source": str(path),
            "messages": kept,
            "steps": steps,
            "last_step_time_s": None if last_t is None else last_t / 1e9,
            "scan_stopped_at": stopped,
        }
        writer.add_metadata("recovery", {k: json.dumps(v) for k, v in info.items()})
        writer.finish()
    return info


def topic_file_name(topic: str) -> str:
    """CSV file name of a topic: ``/odin/step`` -> ``odin_step.csv``."""
    return topic.strip("/").replace("/", "_") + ".csv"


def _flatten(prefix: str, value: Any, row: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for key, sub in value.items():
            _flatten(f"{prefix}.{key}" if prefix else key, sub, row)
    else:
        row[prefix] = value


def export_csv(path: Path, out_dir: Path) -> list[Path]:
    """Write one CSV per topic into ``out_dir``; columns named after the fields.

    Array fields become one column per element, 1-based like the FMU's names
    (``eta_true_1`` .. ``eta_true_6``); JSON messages are flattened with dots
    (``translation.x``). Floats are written with ``repr`` so they read back
    exactly. Existing CSV files are never overwritten.
    """
    from mcap.reader import make_reader

    path, out_dir = Path(path), Path(out_dir)
    read_run_log(path)  # validates the file, its run record and format version
    out_dir.mkdir(parents=True, exist_ok=True)
    step_columns = []
    for name, _, count in STEP_FIELDS:
        step_columns += [name] if count == 1 else [f"{name}_{i}" for i in range(1, count + 1)]
    rows: dict[str, list[dict[str, Any]]] = {}
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            row: dict[str, Any] = {"log_time_ns": message.log_time}
            if channel.topic == STEP_TOPIC:
                record = decode_step(message.data)
                for name, _, count in STEP_FIELDS:
                    value = getattr(record, name)
                    if count == 1:
                        row[name] = value
                    else:
                        for i, v in enumerate(value, start=1):
                            row[f"{name}_{i}"] = v.item()
            elif channel.message_encoding == "json":
                _flatten("", json.loads(message.data), row)
            else:
                continue
            rows.setdefault(channel.topic, []).append(row)
    targets = {topic: out_dir / topic_file_name(topic) for topic in rows}
    existing = [str(p) for p in targets.values() if p.exists()]
    if existing:
        msg = f"refusing to overwrite existing CSV file(s): {', '.join(existing)}"
        raise LogError(msg)
    written = []
    for topic, topic_rows in rows.items():
        if topic == STEP_TOPIC:
            columns = ["log_time_ns", *step_columns]
        else:
            columns = list(dict.fromkeys(k for r in topic_rows for k in r))
        with open(targets[topic], "x", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=columns)
            w.writeheader()
            for r in topic_rows:
                w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in r.items()})
        written.append(targets[topic])
    return written


def _message_key(entry) -> tuple:
    _schema, channel, message = entry
    return (channel.topic, message.log_time, message.publish_time, message.sequence, message.data)


def first_message_difference(path_a: Path, path_b: Path) -> str | None:
    """The first message two MCAP files do not share, described; None if all are equal.

    Messages are compared in file order by topic, log and publish time,
    sequence number and data: the metadata records (the ``run`` record names
    the master and the FMUs' hashes) and the indexes are not compared.
    """
    from mcap.reader import make_reader

    with open(path_a, "rb") as fa, open(path_b, "rb") as fb:
        pairs = zip_longest(
            make_reader(fa).iter_messages(log_time_order=False),
            make_reader(fb).iter_messages(log_time_order=False),
        )
        for i, (a, b) in enumerate(pairs):
            if a is None or b is None:
                longer = path_a if b is None else path_b
                return f"{str(longer)!r} has more messages (the first {i} are equal)"
            key_a, key_b = _message_key(a), _message_key(b)
            if key_a != key_b:
                what = "other data" if key_a[:2] == key_b[:2] else f"{key_b[0]} at {key_b[1]} ns"
                return f"message {i}: {key_a[0]} at {key_a[1]} ns against {what}"
    return None
