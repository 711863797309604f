"""MCAP run logs: schemas, the per-step record, the writer and a reader."""

from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from co_sim.errors import LogError
from co_sim.log.chunks import BlockChunkWriter
from ftc_component.parameters import FAULT_HEALTHY, FAULT_JAMMED, FAULT_LOST_PROPELLER

__all__ = [
    "LOG_FORMAT_VERSION",
    "STEP_TOPIC",
    "TF_TOPIC",
    "FDI_TOPIC",
    "SCENE_TOPIC",
    "thruster_positions",
    "STEP_SCHEMA_NAME",
    "STEP_SCHEMA",
    "STEP_FIELDS",
    "StepRecord",
    "STEP_DTYPE",
    "STEP_RECORD_DTYPE",
    "new_step_records",
    "step_messages",
    "RunLogWriter",
    "encode_step",
    "decode_step",
    "read_run_log",
    "check_mcap_file",
    "RunLog",
]

LOG_FORMAT_VERSION = 1
"""Version of the log layout; replay refuses logs of another version."""

STEP_TOPIC = "/odin/step"
TF_TOPIC = "/tf"
SCENE_TOPIC = "/odin/scene"
FDI_TOPIC = "/odin/fdi"
STEP_SCHEMA_NAME = "odin_msgs/msg/Step"

# The step message is a ROS 2 message (schema encoding ``ros2msg``, message
# encoding ``cdr``): Foxglove decodes and plots it natively, the bytes are a
# fixed layout that ``struct`` packs in one call (a JSON step would cost more
# than the rest of the co-simulation step), and any ROS 2 CDR reader can decode it.
# (field name, ROS type, count) -- all float64 first, so no CDR padding occurs.
STEP_FIELDS: tuple[tuple[str, str, int], ...] = (
    ("step", "uint64", 1),
    ("t", "float64", 1),
    ("eta_true", "float64", 6),
    ("nu_true", "float64", 6),
    ("eta_meas", "float64", 6),
    ("nu_meas", "float64", 6),
    ("x_d", "float64", 6),
    ("x_d_dot", "float64", 6),
    ("x_d_ddot", "float64", 6),
    ("thrust_cmd", "float64", 8),
    ("thrust", "float64", 8),
    ("current", "float64", 8),
    ("current_meas", "float64", 8),
    ("psi", "float64", 8),
    ("unallocated", "float64", 6),
    ("fault", "uint8", 8),
    ("held_dofs", "uint8", 6),
    ("saturated", "bool", 1),
)

STEP_SCHEMA = "\n".join(
    f"{ros_type}{'' if count == 1 else f'[{count}]'} {name}"
    for name, ros_type, count in STEP_FIELDS
).encode()
"""ROS 2 message definition of ``odin_msgs/msg/Step``."""

_CDR_LE_HEADER = b"\x00\x01\x00\x00"
_FORMAT_CODES = {"uint64": "Q", "float64": "d", "uint8": "B", "bool": "?"}
_STEP_STRUCT = struct.Struct(
    "<4s" + "".join(f"{count}{_FORMAT_CODES[t]}" for _, t, count in STEP_FIELDS)
)
_NUMPY_TYPES = {"uint64": "<u8", "float64": "<f8", "uint8": "u1", "bool": "?"}

STEP_DTYPE = np.dtype(
    [("cdr_header", "V4")]
    + [
        (name, _NUMPY_TYPES[t]) if count == 1 else (name, _NUMPY_TYPES[t], (count,))
        for name, t, count in STEP_FIELDS
    ]
)
"""A packed numpy record whose bytes are exactly one CDR step message.

The reader decodes all steps of a log with ``numpy.frombuffer``.
"""
assert STEP_DTYPE.itemsize == _STEP_STRUCT.size

# The loop's record: the message's fields 4 bytes in (so the float64 block starts
# on an 8-byte boundary) and the row padded to a multiple of 8 bytes. In the packed
# 739-byte layout every row but the first is misaligned, and numpy's arithmetic on
# misaligned float64 slices takes about 2.5x as long (measured: an in-place add of
# 12 values, 1.14 us against 0.45 us).
_RECORD_OFFSET = 4
STEP_RECORD_DTYPE = np.dtype(
    {
        "names": list(STEP_DTYPE.names),
        "formats": [STEP_DTYPE.fields[name][0] for name in STEP_DTYPE.names],
        "offsets": [STEP_DTYPE.fields[name][1] + _RECORD_OFFSET for name in STEP_DTYPE.names],
        "itemsize": -(-(STEP_DTYPE.itemsize + _RECORD_OFFSET) // 8) * 8,
    }
)
"""One step as the co-simulation loop fills it: the fields of :data:`STEP_DTYPE`
at 8-byte-aligned offsets; :func:`step_messages` gives the message bytes."""
assert STEP_RECORD_DTYPE.fields["t"][1] % 8 == 0 and STEP_RECORD_DTYPE.itemsize % 8 == 0


def new_step_records(n: int) -> np.ndarray:
    """``n`` zeroed step records (:data:`STEP_RECORD_DTYPE`), CDR header filled in."""
    records = np.zeros(n, dtype=STEP_RECORD_DTYPE)
    records["cdr_header"] = np.void(_CDR_LE_HEADER)
    return records


def step_messages(records: np.ndarray) -> np.ndarray:
    """The CDR message bytes of contiguous step records, a (n, 739) uint8 view."""
    rows = records.view(np.uint8).reshape(len(records), STEP_RECORD_DTYPE.itemsize)
    return rows[:, _RECORD_OFFSET : _RECORD_OFFSET + STEP_DTYPE.itemsize]


@dataclass
class StepRecord:
    """One control step as logged (arrays as numpy; see :data:`STEP_FIELDS`).

    ``eta_true``/``nu_true`` are the true state at ``t``; ``thrust_cmd`` is computed
    at ``t`` and applied over ``[t, t+h)`` (over ``[t+h, t+2h)`` in a log whose
    ``run`` record has ``command_delay_steps: 1``, the coupling of a Jacobi master
    such as libcosim); ``thrust`` and ``current`` are what the plant delivered and
    drew over ``[t, t+h)``; ``current_meas`` is the noisy current the controller
    saw at ``t`` (drawn over ``[t-h, t)``).
    """

    step: int
    t: float
    eta_true: np.ndarray
    nu_true: np.ndarray
    eta_meas: np.ndarray
    nu_meas: np.ndarray
    x_d: np.ndarray
    x_d_dot: np.ndarray
    x_d_ddot: np.ndarray
    thrust_cmd: np.ndarray
    thrust: np.ndarray
    current: np.ndarray
    current_meas: np.ndarray
    psi: np.ndarray
    unallocated: np.ndarray
    fault: np.ndarray
    held_dofs: np.ndarray
    saturated: bool


def encode_step(*values: Any) -> bytes:
    """Pack one step (values in :data:`STEP_FIELDS` order, arrays flattened) as CDR."""
    return _STEP_STRUCT.pack(_CDR_LE_HEADER, *values)


def decode_step(data: bytes) -> StepRecord:
    """Unpack one CDR ``odin_msgs/msg/Step`` message.

    Raises
    ------
    LogError
        If the message does not have the layout of this log format.
    """
    if len(data) != _STEP_STRUCT.size or data[:4] != _CDR_LE_HEADER:
        msg = f"step message of {len(data)} bytes does not match odin_msgs/msg/Step"
        raise LogError(msg)
    values = _STEP_STRUCT.unpack(data)[1:]
    fields: dict[str, Any] = {}
    i = 0
    for name, ros_type, count in STEP_FIELDS:
        chunk = values[i : i + count]
        i += count
        if count == 1:
            fields[name] = chunk[0]
        elif ros_type == "float64":
            fields[name] = np.array(chunk, dtype=float)
        else:
            fields[name] = np.array(chunk, dtype=np.int64)
    return StepRecord(**fields)


# --- Foxglove schemas (JSON Schema encoding), written from Foxglove's documented
# message fields. ---------------------------------------------------------------
_TIME = {
    "type": "object",
    "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
}
_VEC3 = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in ("x", "y", "z")},
}
_QUAT = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in ("x", "y", "z", "w")},
}
FRAME_TRANSFORM_SCHEMA = {
    "title": "foxglove.FrameTransform",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": _VEC3,
        "rotation": _QUAT,
    },
}
FDI_SCHEMA = {
    "title": "odin.FdiEvent",
    "type": "object",
    "properties": {
        "t": {"type": "number"},
        "thruster": {"type": "integer"},
        "mode": {"type": "integer"},
        "kind": {"type": "string"},
    },
}


_COLOR = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in ("r", "g", "b", "a")},
}
_POSE = {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}}
_SPHERE = {"type": "object", "properties": {"pose": _POSE, "size": _VEC3, "color": _COLOR}}
_TEXT = {
    "type": "object",
    "properties": {
        "pose": _POSE,
        "billboard": {"type": "boolean"},
        "font_size": {"type": "number"},
        "scale_invariant": {"type": "boolean"},
        "color": _COLOR,
        "text": {"type": "string"},
    },
}
SCENE_UPDATE_SCHEMA = {
    "title": "foxglove.SceneUpdate",
    "type": "object",
    "properties": {
        "deletions": {"type": "array", "items": {"type": "object"}},
        "entities": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "timestamp": _TIME,
                    "frame_id": {"type": "string"},
                    "id": {"type": "string"},
                    "lifetime": _TIME,
                    "frame_locked": {"type": "boolean"},
                    "spheres": {"type": "array", "items": _SPHERE},
                    "texts": {"type": "array", "items": _TEXT},
                },
            },
        },
    },
}
# healthy green, lost propeller red, jammed orange; a degraded (efficiency < 1)
# healthy thruster is drawn yellow
_FAULT_COLORS = {
    FAULT_HEALTHY: (0.1, 0.75, 0.2, 1.0),
    FAULT_LOST_PROPELLER: (0.9, 0.1, 0.1, 1.0),
    FAULT_JAMMED: (1.0, 0.55, 0.0, 1.0),
}
_DEGRADED_COLOR = (0.95, 0.85, 0.1, 1.0)


def thruster_positions(thruster_config: np.ndarray) -> np.ndarray:
    """Thruster positions (8, 3) in the body frame (m) recovered from ``E``.

    Each column of ``E`` is a unit force direction ``d`` and its moment
    ``m = p x d``; the position perpendicular to ``d`` is ``p = d x m``.
    """
    d = thruster_config[:3].T
    m = thruster_config[3:].T
    return np.cross(d, m)


def _quaternion_zyx(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of roll-pitch-yaw (ZYX) Euler angles (rad)."""
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


# The /tf pose's JSON, numbers as 17 significant digits: they read back as exactly
# the double written, at about half the cost of repr's shortest form (1.9 against
# 3.6 us for seven values, measured).
_POSE_TF_TEMPLATE = (
    '{"timestamp":{"sec":%d,"nsec":%d},"parent_frame_id":"ned","child_frame_id":"odin",'
    '"translation":{"x":%.17g,"y":%.17g,"z":%.17g},'
    '"rotation":{"x":%.17g,"y":%.17g,"z":%.17g,"w":%.17g}}'
)


def _stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


class RunLogWriter:
    """Writes one run's ``log.mcap``.

    Schemas and channels are registered once in :meth:`open`; every message's
    ``log_time`` is simulation time in integer nanoseconds (``k * period_ns``), so
    two runs with one seed give byte-identical files. Steps are taken as rows of
    the run's step-record array (:func:`new_step_records`) and written a
    simulated second at a time, one chunk each (a killed run loses at most
    that); within a chunk the messages are in time order: step ``k``'s scene and
    FDI events, its ``/odin/step`` message, then its ``/tf`` pose. The writer must
    be closed with :meth:`close` (call it in a ``finally``).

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

    def open(self) -> RunLogWriter:
        """Create the file, write the header, schemas, channels and ``run`` record."""
        self._file = open(self.path, "xb")  # noqa: SIM115 - closed in close()
        # LZ4: a second's chunk compresses in ~0.03 ms against zstd's ~0.2 ms (measured),
        # which is a step's worth of time per simulated second; Foxglove reads both.
        w = BlockChunkWriter(self._file)
        self._writer = w
        w.start(profile="", library="odin-ftc-cosim")
        step_schema = w.register_schema(STEP_SCHEMA_NAME, "ros2msg", STEP_SCHEMA)
        tf_schema = w.register_schema(
            "foxglove.FrameTransform", "jsonschema", json.dumps(FRAME_TRANSFORM_SCHEMA).encode()
        )
        fdi_schema = w.register_schema(
            "odin.FdiEvent", "jsonschema", json.dumps(FDI_SCHEMA).encode()
        )
        self._step_channel = w.register_channel(STEP_TOPIC, "cdr", step_schema)
        self._tf_channel = w.register_channel(TF_TOPIC, "json", tf_schema)
        self._fdi_channel = w.register_channel(FDI_TOPIC, "json", fdi_schema)
        scene_schema = w.register_schema(
            "foxglove.SceneUpdate", "jsonschema", json.dumps(SCENE_UPDATE_SCHEMA).encode()
        )
        self._scene_channel = w.register_channel(SCENE_TOPIC, "json", scene_schema)
        w.add_metadata(
            "run", {k: json.dumps(v, sort_keys=True) for k, v in self._run_record.items()}
        )
        # a fixed transform turning NED (z down) into Foxglove's z-up world view
        msg = {
            "timestamp": _stamp(0),
            "parent_frame_id": "world",
            "child_frame_id": "ned",
            "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
            "rotation": {"x": 1.0, "y": 0.0, "z": 0.0, "w": 0.0},
        }
        w.add_message(self._tf_channel, 0, json.dumps(msg, separators=(",", ":")).encode())
        return self

    def _pose_tf(self, k: int, eta_true: list[float]) -> bytes:
        x, y, z, phi, theta, psi = eta_true
        sec, nsec = divmod(k * self.period_ns, 1_000_000_000)
        # formatted directly: cheaper than json.dumps (a test checks it reads back exact)
        values = (sec, nsec, x, y, z, *_quaternion_zyx(phi, theta, psi))
        return (_POSE_TF_TEMPLATE % values).encode()

    def write_steps(self, records: np.ndarray, stop: int) -> None:
        """Log the steps ``steps_written .. stop - 1``, rows of the run's step records.

        Each simulated second of steps becomes one chunk, written as soon as it
        is complete; the rest waits for the next call or :meth:`close`. Scene
        and FDI events of those steps must have been added before.

        Parameters
        ----------
        records : numpy.ndarray of :data:`STEP_RECORD_DTYPE`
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
                (k - first + 1, self._tf_channel, k * period_ns, self._pose_tf(k, pose))
                for k, pose in zip(range(first + offset, last, tf_every), poses, strict=True)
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
        """Draw ODIN for Foxglove's 3D panel: the hull and the eight thrusters by fault state.

        Call it at the first step and whenever the fault state changes, before
        that step is logged; the entity is locked to the ``odin`` frame and lives
        until replaced.
        """
        t_ns = k * self.period_ns
        identity = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}

        def pose(xyz):
            return {
                "position": dict(zip("xyz", map(float, xyz), strict=True)),
                "orientation": identity,
            }

        d = 2.0 * hull_radius
        spheres = [
            {
                "pose": pose((0, 0, 0)),
                "size": {"x": d, "y": d, "z": d},
                "color": {"r": 0.6, "g": 0.65, "b": 0.7, "a": 0.35},
            }
        ]
        texts = []
        for i in range(len(fault)):
            rgba = _FAULT_COLORS[int(fault[i])]
            if int(fault[i]) == 0 and efficiency[i] < 1.0:
                rgba = _DEGRADED_COLOR
            spheres.append(
                {
                    "pose": pose(thruster_xyz[i]),
                    "size": {"x": 0.12, "y": 0.12, "z": 0.12},
                    "color": dict(zip("rgba", rgba, strict=True)),
                }
            )
            label_xyz = thruster_xyz[i] * 1.25
            texts.append(
                {
                    "pose": pose(label_xyz),
                    "billboard": True,
                    "font_size": 14.0,
                    "scale_invariant": True,
                    "color": {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0},
                    "text": f"T{i + 1}",
                }
            )
        entity = {
            "timestamp": _stamp(t_ns),
            "frame_id": "odin",
            "id": "odin",
            "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": True,
            "spheres": spheres,
            "texts": texts,
        }
        data = json.dumps({"deletions": [], "entities": [entity]}, separators=(",", ":")).encode()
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
        records : numpy.ndarray of :data:`STEP_RECORD_DTYPE`, optional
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
                    self._writer.add_metadata(
                        "result", {k: json.dumps(v, sort_keys=True) for k, v in result.items()}
                    )
                self._writer.finish()
            finally:
                self._writer = None
                if self._file is not None:
                    self._file.close()
                    self._file = None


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


def _decode_metadata(record) -> dict[str, Any]:
    return {k: json.loads(v) for k, v in record.metadata.items()}


_MCAP_MAGIC = b"\x89MCAP0\r\n"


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
                if record.name == "run":
                    run = _decode_metadata(record)
                elif record.name == "result":
                    result = _decode_metadata(record)
            if run is None:
                msg = f"{str(path)!r} has no 'run' metadata record: not an ODIN run log"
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
