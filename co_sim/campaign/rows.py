"""The campaign's rows file (JSONL: a header, then one row per finished run) and its CSV table.

The rows file ``campaign.jsonl`` is append-only: its first line is
``{"header": identity}`` (what makes two campaigns' rows comparable, see
:class:`co_sim.campaign.plan.CampaignPlan`), every further line ``{"row": row}``
(:func:`co_sim.campaign.task.run_task`), each a JSON object with sorted keys. A
campaign killed while writing leaves at most one unterminated last line, which
reading ignores and appending cuts off, so an interrupted campaign resumes.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

from co_sim.errors import UsageError
from co_sim.outputs import OutputError, json_text, os_error_text, output_error, write_file

__all__ = [
    "CAMPAIGN_FORMAT_VERSION",
    "ROWS_FILE",
    "CSV_COLUMNS",
    "read_rows",
    "resume_rows",
    "appending_rows",
    "write_csv",
]

CAMPAIGN_FORMAT_VERSION = 2
"""Version of the row and file layout (stored in the rows file and ``campaign.json``)."""

ROWS_FILE = "campaign.jsonl"
"""The append-only rows file: a header line, then one JSON row per finished run."""

CSV_COLUMNS = (
    "faults",
    "method",
    "seed",
    "fault_time_s",
    "survived",
    "status",
    "reason",
    "position_error_max_m",
    "attitude_error_max_deg",
    "yaw_error_max_deg",
    "thrust_cmd_peak_N",
    "saturated_steps",
    "held_dofs",
    "declared_held",
    "declared_holdable",
    "detected_at_s",
    "false_alarms",
    "cross_track_rms_m",
    "cross_track_max_m",
    "waypoints_reached",
    "waypoints",
)
"""Columns of ``campaign.csv``; the error maxima are over ``t >= fault onset``
(``fault_time_s``); the cross-track error and the waypoints are a mission's (empty otherwise)."""


def _line(record: Mapping[str, Any]) -> str:
    """One line of the rows file: a JSON object with sorted keys, finite numbers only
    (a non-finite one, which a row's status explains, is written as null)."""
    return json_text(record, sort_keys=True) + "\n"


def read_rows(path: Path) -> tuple[dict[str, Any] | None, dict[str, dict[str, Any]]]:
    """The header and the rows (by key) of a rows file; ``(None, {})`` if there is none.

    A last line cut short (the campaign was killed while writing it) is ignored;
    any other malformed line raises ``UsageError``.
    """
    path = Path(path)
    if not path.exists():
        return None, {}
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    header: dict[str, Any] | None = None
    rows: dict[str, dict[str, Any]] = {}
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            if number == len(lines):  # the unterminated last line: a killed write
                break
            msg = f"{str(path)!r} line {number} is not JSON; the rows file is damaged"
            raise UsageError(msg) from None
        if number == 1:
            header = record.get("header") if isinstance(record, dict) else None
            if header is None:
                msg = f"{str(path)!r} does not start with a campaign header"
                raise UsageError(msg)
            continue
        row = record.get("row") if isinstance(record, dict) else None
        if not isinstance(row, dict) or "key" not in row:
            msg = f"{str(path)!r} line {number} is not a campaign row"
            raise UsageError(msg)
        rows[row["key"]] = row
    return header, rows


def _identity_differences(old: Mapping, new: Mapping) -> list[str]:
    """The top-level identity fields in which two headers differ, sorted."""
    return sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))


def resume_rows(path: Path, identity: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The rows (by key) to resume from: those of ``path`` if its header is ``identity``.

    Raises
    ------
    UsageError
        If the rows file holds rows of a campaign of another identity (naming
        the fields that differ), or is damaged (:func:`read_rows`).
    """
    header, rows = read_rows(path)
    if header is not None and header != identity:
        differs = _identity_differences(header, identity)
        msg = (
            f"{str(path)!r} holds rows of a different campaign (it differs in "
            f"{', '.join(differs)}); choose another --out, or pass --force to discard them"
        )
        raise UsageError(msg)
    return rows


@contextmanager
def appending_rows(
    path: Path, identity: Mapping[str, Any]
) -> Iterator[Callable[[Mapping[str, Any]], None]]:
    """The rows file opened for appending; yields ``append(row)``.

    A new file starts with the ``identity`` header; an existing one first loses
    a partial last line (a killed write). ``append`` writes one row and flushes
    it, so a finished run is on disk before the next one is reported.

    Raises
    ------
    OutputError
        If the file cannot be written (a new one is then removed, so no empty
        rows file is left); the rows already in it stay for a rerun to resume.
    """
    path = Path(path)
    try:
        if path.exists():
            with open(path, "rb+") as f:
                data = f.read()
                end = data.rfind(b"\n") + 1
                if end < len(data):
                    f.truncate(end)
        else:
            write_file(path, _line({"header": identity}))
        f = open(path, "a", encoding="utf-8")  # noqa: SIM115 - closed below
    except OSError as exc:
        raise output_error(path, exc) from None
    count = [0]

    def append(row: Mapping[str, Any]) -> None:
        try:
            f.write(_line({"row": row}))
            f.flush()
        except OSError as exc:
            msg = (
                f"cannot append a row to {str(path)!r}: {os_error_text(exc)}; the rows "
                f"finished before ({count[0]} this time) are in it: run the same command "
                "again to resume"
            )
            raise OutputError(msg) from None
        count[0] += 1

    try:
        yield append
    finally:
        with suppress(OSError):  # a full disk: what is in the file is what was flushed
            f.close()


def _csv_value(column: str, row: Mapping[str, Any]) -> str:
    """One cell of ``campaign.csv`` (see :func:`write_csv` for the list formats)."""
    value = row.get(column)
    if column == "faults":
        return " ".join(str(i) for i in value)
    if column in ("held_dofs", "false_alarms"):
        return " ".join(str(x) for x in value)
    if column == "declared_held":
        if "declared_holdable" not in row or row.get("declared_holdable") is None:
            return ""  # a method without degradation: the rule declares nothing for it
        return "none" if value is None else " ".join(str(x) for x in value)
    if column == "detected_at_s":
        if value is None:
            return ""
        pairs = zip(row["faults"], value, strict=True)
        return " ".join(f"{i}:{'-' if t is None else repr(t)}" for i, t in pairs)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def write_csv(rows: Iterable[Mapping[str, Any]], path: Path) -> Path:
    """``campaign.csv``: :data:`CSV_COLUMNS`, one line per row.

    Lists are space-separated (``faults`` ``"1 8"``, ``held_dofs`` ``"x y z yaw"``);
    ``detected_at_s`` pairs each faulty thruster with its detection time
    (``"1:12.03 8:12.15"``, ``-`` if undetected, empty for oracle methods).
    A run the executor lost has an empty ``survived`` and its ``lost: ...`` status.
    The file is written whole or not at all (:func:`co_sim.outputs.write_file`).
    """
    text = io.StringIO(newline="")
    writer = csv.writer(text)
    writer.writerow(CSV_COLUMNS)
    for row in rows:
        writer.writerow([_csv_value(column, row) for column in CSV_COLUMNS])
    return write_file(Path(path), text.getvalue())
