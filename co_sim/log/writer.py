"""The run log writer: one ``log.mcap`` per run, written a simulated second at a time."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from contextlib import suppress
from pathlib import Path
from typing import IO, Any

import numpy as np

from co_sim.errors import LogError
from co_sim.log.chunks import BlockChunkWriter
from co_sim.log.ros2 import encode
from co_sim.log.scene import mission_scene, pose_transform, scene_update, world_to_ned_transform
from co_sim.log.schemas import (
    CDR_ENCODING,
    FDI_SCHEMA,
    FDI_SCHEMA_NAME,
    FDI_TOPIC,
    RESULT_RECORD,
    ROS2_PROFILE,
    ROS2_SCHEMA_ENCODING,
    RUN_RECORD,
    SCENE_TOPIC,
    SCENE_UPDATE_SCHEMA,
    SCENE_UPDATE_SCHEMA_NAME,
    STEP_SCHEMA_NAME,
    STEP_TOPIC,
    TF_SCHEMA,
    TF_SCHEMA_NAME,
    TF_TOPIC,
    step_schema_of,
)
from co_sim.log.step_layout import DEFAULT_LAYOUT, StepLayout
from co_sim.outputs import OutputError, os_error_text, output_error

__all__ = ["RunLogWriter", "LIBRARY_NAME"]

LIBRARY_NAME = "odin-ftc-cosim"
"""The ``library`` field of the log's MCAP header."""


def _metadata(values: dict[str, Any]) -> dict[str, str]:
    """A dict as MCAP's string map: each value JSON-encoded with sorted keys (finite
    numbers only: NaN and infinity are not JSON). A number that is not finite is
    refused (``ValueError``), not written as null as :func:`co_sim.outputs.json_text`
    writes it: the ``run`` and ``result`` records are validated before they get
    here, so one is a bug, and a log never records a value it lost."""
    return {k: json.dumps(v, sort_keys=True, allow_nan=False) for k, v in values.items()}


class RunLogWriter:
    """Writes one run's ``log.mcap``, a ROS 2 bag (SPEC sec. 12).

    The header's profile is ``ros2`` and every channel is ``cdr`` with a ``ros2msg``
    schema: ``/odin/step`` (``odin_msgs/msg/Step``), ``/tf``
    (``tf2_msgs/msg/TFMessage``), ``/odin/scene`` (``foxglove_msgs/msg/SceneUpdate``),
    ``/odin/fdi`` (``odin_msgs/msg/FdiEvent``) and any ``extra_channels``; the ``run``
    and ``result`` records are MCAP metadata records (which rosbag2 readers skip).
    Schemas and channels are registered once in :meth:`open`; every message's
    ``log_time`` is simulation time in integer nanoseconds (``k * period_ns``), so
    two runs with one seed give byte-identical files. Steps are taken as rows of
    the run's step-record array (:func:`co_sim.log.step_layout.new_step_records`)
    and written a simulated second at a time, one LZ4 chunk each (a killed run
    loses at most that); within a chunk the messages are in time order: step
    ``k``'s scene and FDI events, its ``/odin/step`` message, then its ``/tf``
    pose. The writer must be closed with :meth:`close` (call it in a ``finally``).

    When the file cannot be written (a full disk, ...), the writer closes it and
    raises :class:`~co_sim.outputs.OutputError` saying how much of the log is on
    disk for ``ftc-cosim log recover``; a file that holds no complete second is
    removed. A writer whose :meth:`open` fails leaves no file.

    Parameters
    ----------
    path : Path
        File to create; it must not exist.
    run_record : dict
        The ``run`` metadata (values are JSON-encoded into MCAP's string map).
    period_ns : int
        Control period (ns).
    tf_period_ns : int, optional
        Period of the ``/tf`` pose messages (ns), 50 ms by default (a rate for the
        3D view; every step's pose is in ``/odin/step``).
    layout : StepLayout, optional
        The step message's layout (``co_sim.log.step_layout.layout_for``): the
        vehicle's thruster count and the log format version; ODIN's by default.
        The ``run`` record's ``log_format_version`` is set to the layout's.
    extra_channels : mapping of str to (str, bytes), optional
        More channels, ``topic: (ROS 2 type name, ros2msg schema text)``, registered
        after the run's own (an imported dive's ``/ardusub/battery``); their messages
        go in with :meth:`write_timed_steps`.
    """

    def __init__(
        self,
        path: Path,
        run_record: dict[str, Any],
        period_ns: int,
        tf_period_ns: int = 50_000_000,
        layout: StepLayout = DEFAULT_LAYOUT,
        extra_channels: Mapping[str, tuple[str, bytes]] | None = None,
    ):
        self.path = Path(path)
        self.layout = layout
        self.period_ns = int(period_ns)
        self.flush_every = max(1, round(1_000_000_000 / self.period_ns))
        self.tf_every = max(1, round(tf_period_ns / self.period_ns))
        self.tf_period_ns = int(tf_period_ns)
        self._file: IO[bytes] | None = None
        self._writer: BlockChunkWriter | None = None
        self._run_record = {**run_record, "log_format_version": layout.version}
        self._events: list[tuple[int, int, bytes]] = []  # (step, channel, data)
        self._extra_channels = dict(extra_channels or {})
        self.channels: dict[str, int] = {}  # topic -> channel id, filled by open()
        self.steps_written = 0
        self.steps_on_disk = 0  # steps of the chunks written out whole

    @property
    def is_open(self) -> bool:
        """True between :meth:`open` and :meth:`close`."""
        return self._writer is not None

    def open(self) -> RunLogWriter:
        """Create the file, write the header, schemas, channels and ``run`` record.

        Raises
        ------
        OutputError
            If the file cannot be created (it exists, the directory is read-only, ...).
        """
        try:
            self._file = open(self.path, "xb")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise output_error(self.path, exc, "create the log") from None
        try:
            self._start()
        except BaseException as exc:  # an interrupt or an error before any step: no log
            self._abandon()
            if isinstance(exc, OSError):
                raise output_error(self.path, exc, "write the log") from None
            raise
        return self

    def _channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        w = self._writer
        schema_id = w.register_schema(schema_name, ROS2_SCHEMA_ENCODING, schema)
        self.channels[topic] = w.register_channel(topic, CDR_ENCODING, schema_id)
        return self.channels[topic]

    def _start(self) -> None:
        """Write the header, schemas, channels, ``run`` record and the world frame."""
        # BlockChunkWriter compresses every chunk with LZ4: a second's chunk takes
        # ~0.03 ms against zstd's ~0.2 ms (measured), a step's worth of time per
        # simulated second; Foxglove and rosbag2 read both.
        w = BlockChunkWriter(self._file)
        self._writer = w
        w.start(profile=ROS2_PROFILE, library=LIBRARY_NAME)
        self._step_channel = self._channel(
            STEP_TOPIC, STEP_SCHEMA_NAME, step_schema_of(self.layout.fields)
        )
        self._tf_channel = self._channel(TF_TOPIC, TF_SCHEMA_NAME, TF_SCHEMA)
        self._fdi_channel = self._channel(FDI_TOPIC, FDI_SCHEMA_NAME, FDI_SCHEMA)
        self._scene_channel = self._channel(
            SCENE_TOPIC, SCENE_UPDATE_SCHEMA_NAME, SCENE_UPDATE_SCHEMA
        )
        for topic, (schema_name, schema) in self._extra_channels.items():
            self._channel(topic, schema_name, schema)
        w.add_metadata(RUN_RECORD, _metadata(self._run_record))
        w.add_message(self._tf_channel, 0, world_to_ned_transform())

    def __del__(self) -> None:
        # dropped open (an interrupt between opening the log and the master's loop):
        # close the file as a failed write would, so no unfinished stub is left
        if getattr(self, "_file", None) is not None:
            self._abandon()

    def _abandon(self) -> None:
        """Close the file without writing more, and remove it if no chunk reached it."""
        self._writer = None
        if self._file is not None:
            with suppress(OSError):  # flushing what is buffered may fail again
                self._file.close()
            self._file = None
        if self.steps_on_disk == 0:
            with suppress(OSError):
                self.path.unlink()

    def discard(self) -> None:
        """Close the file unfinished and remove it, whatever reached it (a log written
        from outside a run, such as an import, that failed part-way)."""
        self._abandon()
        with suppress(OSError):
            self.path.unlink()

    def _failed(self, exc: OSError) -> OutputError:
        """Abandon the file after a failed write; the error saying what is left of it."""
        self._abandon()
        if self.steps_on_disk:
            kept = (
                f"its first {self.steps_on_disk} steps (t < "
                f"{self.steps_on_disk * self.period_ns / 1e9:g} s) are in it: "
                f"'ftc-cosim log recover {self.path} -o FILE' rebuilds them into a new log"
            )
        else:
            kept = "no step had reached it, so it is removed"
        msg = f"cannot write the log {str(self.path)!r}: {os_error_text(exc)}; {kept}"
        return OutputError(msg)

    def _flush(self) -> None:
        """End the chunk in progress and write it out."""
        try:
            self._writer.flush()
        except OSError as exc:
            raise self._failed(exc) from None
        self.steps_on_disk = self.steps_written

    def write_steps(self, records: np.ndarray, stop: int) -> None:
        """Log the steps ``steps_written .. stop - 1``, rows of the run's step records.

        Each simulated second of steps becomes one chunk, written as soon as it
        is complete; the rest waits for the next call or :meth:`close`. Scene
        and FDI events of those steps must have been added before.

        Parameters
        ----------
        records : numpy.ndarray of :data:`co_sim.log.step_layout.STEP_RECORD_DTYPE`
            The run's step records, row ``k`` holding step ``k`` (rows before
            ``steps_written`` are not read again).
        stop : int
            One past the last step to log; rows up to it must be final.
        """
        w, period_ns, tf_every = self._writer, self.period_ns, self.tf_every
        while self.steps_written < stop:
            first = self.steps_written
            last = min(stop, first + self.flush_every - first % self.flush_every)
            rows = records[first:last]
            # /tf after its step's message: position (k - first + 1) in the block
            offset = -first % tf_every
            poses = rows["eta_true"][offset::tf_every].tolist()
            inserts = [
                (k - first + 1, self._tf_channel, t_ns, pose_transform(t_ns, pose))
                for k, pose in zip(range(first + offset, last, tf_every), poses, strict=True)
                for t_ns in (k * period_ns,)
            ]
            if self._events and self._events[0][0] < last:
                inserts = self._with_events(inserts, first, last)
            steps = np.arange(first, last, dtype=np.uint64)
            w.add_message_block(
                self._step_channel, steps * period_ns, steps, self.layout.messages(rows), inserts
            )
            self.steps_written = last
            if last % self.flush_every == 0:
                self._flush()

    def _with_events(self, inserts: list, first: int, last: int) -> list:
        """Merge the queued events of steps ``first .. last - 1`` into ``inserts``:
        step k's events go before its message, after step k - 1's ``/tf``."""
        events = []
        while self._events and self._events[0][0] < last:
            k, ch, data = self._events.pop(0)
            events.append((k - first, 1, len(events), (k - first, ch, k * self.period_ns, data)))
        tf = [(pos, 0, j, insert) for j, insert in enumerate(inserts) for pos in [insert[0]]]
        return [insert for *_, insert in sorted(tf + events)]

    def queued(self, topic: str) -> list[tuple[int, bytes]]:
        """The messages of ``topic`` queued for steps not logged yet: ``(step, data)``
        in step order (a live view serves the scene drawn before it attached)."""
        channel = self.channels[topic]
        return [(k, data) for k, ch, data in self._events if ch == channel]

    def _add_event(self, k: int, channel: int, data: bytes) -> None:
        if k < self.steps_written:
            msg = f"an event at step {k} comes after step {self.steps_written - 1} was logged"
            raise LogError(msg)
        self._events.append((k, channel, data))
        self._events.sort(key=lambda e: e[0])

    def write_scene(
        self,
        k: int,
        fault: np.ndarray,
        efficiency: np.ndarray,
        thruster_xyz: np.ndarray,
        hull_radius: float,
    ) -> None:
        """Draw ODIN for Foxglove's 3D panel: the hull and the thrusters by fault state.

        Call it at the first step and whenever the fault state changes, before
        that step is logged; see :func:`co_sim.log.scene.scene_update` for the
        arguments.
        """
        data = scene_update(k * self.period_ns, fault, efficiency, thruster_xyz, hull_radius)
        self._add_event(k, self._scene_channel, data)

    def write_mission(
        self, k: int, path_xyz: np.ndarray, waypoints_xyz: np.ndarray | None = None
    ) -> None:
        """Draw a mission for Foxglove's 3D panel: its path (the sampled reference
        position, m, NED) as a line strip and its waypoints as cubes, in the ``ned``
        frame (:func:`co_sim.log.scene.mission_scene`); call it once, before step ``k``
        (the first) is logged."""
        data = mission_scene(k * self.period_ns, path_xyz, waypoints_xyz)
        self._add_event(k, self._scene_channel, data)

    def write_fdi_event(self, k: int, thruster: int, mode: int, kind: str) -> None:
        """Log a fault-detection event (declared fault, or observability change)
        of step ``k``, before that step is logged (an ``odin_msgs/msg/FdiEvent``)."""
        t_ns = k * self.period_ns
        msg = {"t": t_ns / 1e9, "thruster": int(thruster), "mode": int(mode), "kind": kind}
        self._add_event(k, self._fdi_channel, encode(FDI_SCHEMA_NAME, FDI_SCHEMA, msg))

    def write_timed_steps(
        self,
        records: np.ndarray,
        times_ns: np.ndarray,
        messages: Sequence[tuple[int, str, bytes]] = (),
        *,
        chunk_ns: int = 1_000_000_000,
    ) -> None:
        """Log steps that come from outside a run, each at a time of its own.

        For a log whose steps are not ``k * period_ns`` (an imported dive, on its
        own samples). Writes all ``records`` with their ``/tf`` pose at most every
        ``tf_period_ns`` (NaN coordinates drawn as 0: the 3D view needs a pose), and
        ``messages`` on the other channels, one chunk per ``chunk_ns`` of the steps'
        times. A message goes after every step earlier than it and before the steps
        at its time or later (a run's events go before their step); within a chunk
        the messages are in time order. Call it once, on a writer that has logged
        nothing, then :meth:`close` without ``records``.

        Parameters
        ----------
        records : numpy.ndarray of the layout's ``record_dtype``
            The steps, row ``k`` logged with sequence number ``k``.
        times_ns : array of int, shape (n,)
            Each step's log time (ns), non-decreasing.
        messages : sequence of (int, str, bytes)
            ``(log_time_ns, topic, CDR data)`` of other registered channels (the
            scene, an extra channel); those before the first step go before it.

        Raises
        ------
        LogError
            When steps were already logged, the times decrease, or a topic is not
            registered.
        OSError
            If the file cannot be written: the caller removes it (:meth:`discard`),
            no ``log recover`` being meant for a log that is not a run's.
        """
        times = np.asarray(times_ns, dtype=np.uint64)
        n = len(records)
        if self.steps_written or len(times) != n or np.any(np.diff(times.astype(np.int64)) < 0):
            msg = (
                "write_timed_steps takes every step once, on a fresh log, with one "
                "non-decreasing time each"
            )
            raise LogError(msg)
        unknown = sorted({topic for _, topic, _ in messages} - set(self.channels))
        if unknown:
            msg = f"no channel is registered for topics {unknown}"
            raise LogError(msg)
        if n == 0:
            return
        w = self._writer
        group = times // np.uint64(chunk_ns)
        starts = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
        bounds = list(zip(starts.tolist(), [*starts[1:].tolist(), n], strict=True))
        # each message's chunk and place: before the first step at or after its time
        placed = sorted(
            (int(np.searchsorted(times, np.uint64(t), side="left")), int(t), i, topic, data)
            for i, (t, topic, data) in enumerate(messages)
        )
        tf_period = self.tf_period_ns
        poses = np.nan_to_num(records["eta_true"], nan=0.0).tolist()
        payloads = self.layout.messages(records)
        last_tf = None
        j = 0
        for a, b in bounds:
            inserts = []  # (position, order, channel, time, data)
            while j < len(placed) and (placed[j][0] < b or b == n):
                k, t, i, topic, data = placed[j]
                inserts.append((max(k, a) - a, 0, i, self.channels[topic], t, data))
                j += 1
            for k in range(a, b):
                t = int(times[k])
                if last_tf is None or t - last_tf >= tf_period:
                    inserts.append(
                        (k - a + 1, -1, k, self._tf_channel, t, pose_transform(t, poses[k]))
                    )
                    last_tf = t
            inserts.sort(key=lambda e: e[:3])
            w.add_message_block(
                self._step_channel,
                times[a:b],
                np.arange(a, b, dtype=np.uint64),
                payloads[a:b],
                [(p, ch, t, data) for p, _, _, ch, t, data in inserts],
            )
            w.flush()
            self.steps_written = self.steps_on_disk = b

    def close(
        self,
        result: dict[str, Any] | None = None,
        *,
        records: np.ndarray | None = None,
        stop: int = 0,
    ) -> None:
        """Log the remaining steps, write the ``result`` metadata, the summary and
        index, and close the file.

        Parameters
        ----------
        result : dict, optional
            The ``result`` metadata.
        records : numpy.ndarray of :data:`co_sim.log.step_layout.STEP_RECORD_DTYPE`, optional
            The run's step records: steps ``steps_written .. stop - 1`` are
            logged first (as :meth:`write_steps`). Events of steps that are not
            logged are dropped.
        stop : int
            One past the run's last step.

        Raises
        ------
        OutputError
            If the file cannot be written (see the class).
        """
        if self._writer is None:
            return
        try:
            if records is not None:
                self.write_steps(records, stop)
            if result is not None:
                self._writer.add_metadata(RESULT_RECORD, _metadata(result))
            self._writer.finish()
            self._writer = None
            self._file.close()
            self._file = None
        except OSError as exc:
            raise self._failed(exc) from None
        finally:
            if self._writer is not None:  # interrupted: close what is there, unfinished
                self._writer = None
                with suppress(OSError):
                    self._file.close()
                self._file = None
