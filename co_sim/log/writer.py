"""The run log writer: one ``log.mcap`` per run, written a simulated second at a time."""

from __future__ import annotations

import json
from pathlib import Path
from typing import IO, Any

import numpy as np

from co_sim.errors import LogError
from co_sim.log.chunks import BlockChunkWriter
from co_sim.log.scene import pose_transform, scene_update, world_to_ned_transform
from co_sim.log.schemas import (
    FDI_SCHEMA,
    FDI_SCHEMA_NAME,
    FDI_TOPIC,
    FRAME_TRANSFORM_SCHEMA,
    FRAME_TRANSFORM_SCHEMA_NAME,
    RESULT_RECORD,
    RUN_RECORD,
    SCENE_TOPIC,
    SCENE_UPDATE_SCHEMA,
    SCENE_UPDATE_SCHEMA_NAME,
    STEP_SCHEMA,
    STEP_SCHEMA_NAME,
    STEP_TOPIC,
    TF_TOPIC,
    json_schema_bytes,
)
from co_sim.log.step_layout import step_messages

__all__ = ["RunLogWriter", "LIBRARY_NAME"]

LIBRARY_NAME = "odin-ftc-cosim"
"""The ``library`` field of the log's MCAP header."""


def _metadata(values: dict[str, Any]) -> dict[str, str]:
    """A dict as MCAP's string map: each value JSON-encoded with sorted keys."""
    return {k: json.dumps(v, sort_keys=True) for k, v in values.items()}


class RunLogWriter:
    """Writes one run's ``log.mcap``.

    Schemas and channels are registered once in :meth:`open`; every message's
    ``log_time`` is simulation time in integer nanoseconds (``k * period_ns``), so
    two runs with one seed give byte-identical files. Steps are taken as rows of
    the run's step-record array (:func:`co_sim.log.step_layout.new_step_records`)
    and written a simulated second at a time, one LZ4 chunk each (a killed run
    loses at most that); within a chunk the messages are in time order: step
    ``k``'s scene and FDI events, its ``/odin/step`` message, then its ``/tf``
    pose. The writer must be closed with :meth:`close` (call it in a ``finally``).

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
    """

    def __init__(
        self,
        path: Path,
        run_record: dict[str, Any],
        period_ns: int,
        tf_period_ns: int = 50_000_000,
    ):
        self.path = Path(path)
        self.period_ns = int(period_ns)
        self.flush_every = max(1, round(1_000_000_000 / self.period_ns))
        self.tf_every = max(1, round(tf_period_ns / self.period_ns))
        self._file: IO[bytes] | None = None
        self._writer: BlockChunkWriter | None = None
        self._run_record = run_record
        self._events: list[tuple[int, int, bytes]] = []  # (step, channel, data)
        self.steps_written = 0

    @property
    def is_open(self) -> bool:
        """True between :meth:`open` and :meth:`close`."""
        return self._writer is not None

    def open(self) -> RunLogWriter:
        """Create the file, write the header, schemas, channels and ``run`` record."""
        self._file = open(self.path, "xb")  # noqa: SIM115 - closed in close()
        # BlockChunkWriter compresses every chunk with LZ4: a second's chunk takes
        # ~0.03 ms against zstd's ~0.2 ms (measured), a step's worth of time per
        # simulated second; Foxglove reads both.
        w = BlockChunkWriter(self._file)
        self._writer = w
        w.start(profile="", library=LIBRARY_NAME)
        step_schema = w.register_schema(STEP_SCHEMA_NAME, "ros2msg", STEP_SCHEMA)
        tf_schema = w.register_schema(
            FRAME_TRANSFORM_SCHEMA_NAME, "jsonschema", json_schema_bytes(FRAME_TRANSFORM_SCHEMA)
        )
        fdi_schema = w.register_schema(FDI_SCHEMA_NAME, "jsonschema", json_schema_bytes(FDI_SCHEMA))
        self._step_channel = w.register_channel(STEP_TOPIC, "cdr", step_schema)
        self._tf_channel = w.register_channel(TF_TOPIC, "json", tf_schema)
        self._fdi_channel = w.register_channel(FDI_TOPIC, "json", fdi_schema)
        scene_schema = w.register_schema(
            SCENE_UPDATE_SCHEMA_NAME, "jsonschema", json_schema_bytes(SCENE_UPDATE_SCHEMA)
        )
        self._scene_channel = w.register_channel(SCENE_TOPIC, "json", scene_schema)
        w.add_metadata(RUN_RECORD, _metadata(self._run_record))
        w.add_message(self._tf_channel, 0, world_to_ned_transform())
        return self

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
                self._step_channel, steps * period_ns, steps, step_messages(rows), inserts
            )
            self.steps_written = last
            if last % self.flush_every == 0:
                w.flush()

    def _with_events(self, inserts: list, first: int, last: int) -> list:
        """Merge the queued events of steps ``first .. last - 1`` into ``inserts``:
        step k's events go before its message, after step k - 1's ``/tf``."""
        events = []
        while self._events and self._events[0][0] < last:
            k, ch, data = self._events.pop(0)
            events.append((k - first, 1, len(events), (k - first, ch, k * self.period_ns, data)))
        tf = [(pos, 0, j, insert) for j, insert in enumerate(inserts) for pos in [insert[0]]]
        return [insert for *_, insert in sorted(tf + events)]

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

    def write_fdi_event(self, k: int, thruster: int, mode: int, kind: str) -> None:
        """Log a fault-detection event (declared fault, or observability change)
        of step ``k``, before that step is logged."""
        t_ns = k * self.period_ns
        msg = {"t": t_ns / 1e9, "thruster": int(thruster), "mode": int(mode), "kind": kind}
        data = json.dumps(msg, separators=(",", ":"), sort_keys=True).encode()
        self._add_event(k, self._fdi_channel, data)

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
        """
        if self._writer is not None:
            try:
                if records is not None:
                    self.write_steps(records, stop)
                if result is not None:
                    self._writer.add_metadata(RESULT_RECORD, _metadata(result))
                self._writer.finish()
            finally:
                self._writer = None
                if self._file is not None:
                    self._file.close()
                    self._file = None
