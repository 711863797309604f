"""The per-step record: its fields, CDR bytes, numpy layouts and the float block's slices."""

from __future__ import annotations

import functools
import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from co_sim.errors import LogError
from co_sim.scenario.vehicle_file import DEFAULT_VEHICLE, load_vehicle

__all__ = [
    "LOG_FORMAT_VERSION",
    "READABLE_LOG_VERSIONS",
    "step_fields",
    "StepLayout",
    "layout_for",
    "DEFAULT_LAYOUT",
    "STEP_FIELDS",
    "CONTROLLER_INPUT_FIELDS",
    "StepRecord",
    "STEP_DTYPE",
    "STEP_RECORD_DTYPE",
    "FLOAT_BLOCK_OFFSET",
    "FLOAT_SLICES",
    "N_FLOATS",
    "ETA_TRUE",
    "ETA_NU_TRUE",
    "ETA_NU_MEAS",
    "CONTROLLER_INPUTS",
    "THRUST_CMD",
    "COMMAND",
    "THRUST_CURRENT",
    "CURRENT",
    "CURRENT_MEAS",
    "UNALLOCATED",
    "check_step_layout",
    "new_step_records",
    "step_messages",
    "encode_step",
    "decode_step",
]

LOG_FORMAT_VERSION = 3
"""Version of the log layout. 2 adds ``current_ned`` (the ocean current the plant saw)
to the step message; 3 adds ``command`` (the controller's per-thruster command) and
writes the log as a ROS 2 bag (header profile ``ros2``, every channel CDR; 1 and 2 have
JSON ``/tf``, ``/odin/scene`` and ``/odin/fdi``). Logs of :data:`READABLE_LOG_VERSIONS`
are read."""

READABLE_LOG_VERSIONS = (1, 2, 3)
"""Log format versions this package reads (a version-1 log had no current: 0; a log
before version 3 has no ``command``: its vehicles were all ideal, so ``thrust_cmd``)."""

_ADDED_IN = {"current_ned": 2, "command": 3}
"""Step fields by the log format version that added them."""

# The step message is a ROS 2 message (schema encoding ``ros2msg``, message
# encoding ``cdr``): Foxglove decodes and plots it natively, the bytes are a
# fixed layout that ``struct`` packs in one call (a JSON step would cost more
# than the rest of the co-simulation step), and any ROS 2 CDR reader can decode it.
# (field name, ROS type, count) -- the 8-byte fields (uint64, float64) first and the
# 1-byte ones after them, so no CDR padding occurs (check_step_layout holds this).
def step_fields(
    n_thrusters: int, version: int = LOG_FORMAT_VERSION
) -> tuple[tuple[str, str, int], ...]:
    """The step message's fields for a vehicle of ``n_thrusters`` (ODIN: 8, :data:`STEP_FIELDS`).

    The per-thruster fields (``thrust_cmd``, ``command``, ``thrust``, ``current``,
    ``current_meas``, ``psi``, ``fault``) hold ``n_thrusters`` values each;
    ``version`` (one of :data:`READABLE_LOG_VERSIONS`) leaves out the fields added
    after it.
    """
    if version not in READABLE_LOG_VERSIONS:
        msg = f"log format version {version!r} is not one of {READABLE_LOG_VERSIONS}"
        raise LogError(msg)
    n = int(n_thrusters)
    if n < 2:
        # a count of 1 would make the per-thruster fields scalars in the dtype; no
        # vehicle of one thruster is over-actuated, nor can it run the task controller
        msg = f"a step record holds 2 or more thrusters, got {n_thrusters!r}"
        raise LogError(msg)
    return tuple(
        (name, ros_type, n if count == _PER_THRUSTER else count)
        for name, ros_type, count in _FIELD_TEMPLATE
        if _ADDED_IN.get(name, 1) <= version
    )


_PER_THRUSTER = -1
"""The count of a per-thruster field in :data:`_FIELD_TEMPLATE`."""

_FIELD_TEMPLATE: tuple[tuple[str, str, int], ...] = (
    ("step", "uint64", 1),
    ("t", "float64", 1),
    ("eta_true", "float64", 6),
    ("nu_true", "float64", 6),
    ("eta_meas", "float64", 6),
    ("nu_meas", "float64", 6),
    ("x_d", "float64", 6),
    ("x_d_dot", "float64", 6),
    ("x_d_ddot", "float64", 6),
    ("thrust_cmd", "float64", _PER_THRUSTER),
    ("command", "float64", _PER_THRUSTER),
    ("thrust", "float64", _PER_THRUSTER),
    ("current", "float64", _PER_THRUSTER),
    ("current_meas", "float64", _PER_THRUSTER),
    ("psi", "float64", _PER_THRUSTER),
    ("unallocated", "float64", 6),
    ("current_ned", "float64", 3),
    ("fault", "uint8", _PER_THRUSTER),
    ("held_dofs", "uint8", 6),
    ("saturated", "bool", 1),
)

_DEFAULT_N = load_vehicle(DEFAULT_VEHICLE).n_thrusters

STEP_FIELDS = step_fields(_DEFAULT_N)
"""The default vehicle's step message fields: (name, ROS type, count), in message order."""

CONTROLLER_INPUT_FIELDS = ("eta_meas", "nu_meas", "x_d", "x_d_dot", "x_d_ddot")
"""The vector inputs of ``ftc_component.controller.Controller.step_packed``, in the
order it reads them from one (30,) array; the native master hands it a slice of
the step record, so these fields must be consecutive float64 fields of 6 values."""

# Runs of consecutive float64 fields the native master reads or writes with one
# slice of a record's float block: (name, fields, why).
_FLOAT_SPANS = (
    ("eta_nu_true", ("eta_true", "nu_true"), "the plant's eta and nu outputs copied at once"),
    ("eta_nu_meas", ("eta_meas", "nu_meas"), "the pose and velocity noise drawn at once"),
    ("thrust_current", ("thrust", "current"), "the plant's thrust and current copied at once"),
    ("controller_inputs", CONTROLLER_INPUT_FIELDS, "the controller's packed fast path"),
)
_CONTROLLER_INPUT_COUNT = 6

_CDR_LE_HEADER = b"\x00\x01\x00\x00"
_FORMAT_CODES = {"uint64": "Q", "float64": "d", "uint8": "B", "bool": "?"}
_NUMPY_TYPES = {"uint64": "<u8", "float64": "<f8", "uint8": "u1", "bool": "?"}
_SIZES = {"uint64": 8, "float64": 8, "uint8": 1, "bool": 1}

# The loop's record: the message's fields 4 bytes in (so the float64 block starts
# on an 8-byte boundary) and the row padded to a multiple of 8 bytes. In the packed
# layout (827 bytes for ODIN) every row but the first is misaligned, and numpy's
# arithmetic on misaligned float64 slices takes about 2.5x as long (measured: an in-place add of
# 12 values, 1.14 us against 0.45 us).
_RECORD_OFFSET = 4


def _step_struct(fields: Sequence[tuple[str, str, int]]) -> struct.Struct:
    return struct.Struct("<4s" + "".join(f"{count}{_FORMAT_CODES[t]}" for _, t, count in fields))


def _step_dtype(fields: Sequence[tuple[str, str, int]]) -> np.dtype:
    return np.dtype(
        [("cdr_header", "V4")]
        + [
            (name, _NUMPY_TYPES[t]) if count == 1 else (name, _NUMPY_TYPES[t], (count,))
            for name, t, count in fields
        ]
    )


def _record_dtype(step_dtype: np.dtype) -> np.dtype:
    names = list(step_dtype.names)
    return np.dtype(
        {
            "names": names,
            "formats": [step_dtype.fields[name][0] for name in names],
            "offsets": [step_dtype.fields[name][1] + _RECORD_OFFSET for name in names],
            "itemsize": -(-(step_dtype.itemsize + _RECORD_OFFSET) // 8) * 8,
        }
    )


def _float_slices(fields: Iterable[tuple[str, str, int]]) -> dict[str, slice]:
    """Slice of each float64 field within the float block (the float64 values in order)."""
    slices, offset = {}, 0
    for name, ros_type, count in fields:
        if ros_type == "float64":
            slices[name] = slice(offset, offset + count)
            offset += count
    return slices


def check_step_layout(fields: Sequence[tuple[str, str, int]]) -> dict[str, slice]:
    """Check a step field list against what the CDR bytes and the master rely on.

    The module checks :data:`STEP_FIELDS` with it at import, so a field list
    that breaks an assumption fails there, whatever the interpreter's flags.

    Parameters
    ----------
    fields : sequence of (name, ROS type, count)
        A step layout as :data:`STEP_FIELDS`.

    Returns
    -------
    dict of str to slice
        Slice of each float64 field and of each run of fields the master uses
        together (``eta_nu_true``, ``eta_nu_meas``, ``thrust_current``,
        ``controller_inputs``) within a record's float block.

    Raises
    ------
    LogError
        If a field would need CDR padding (the struct packs none), the float64
        fields are not one block (the master views them as one array), the
        record's float block or row is not 8-byte aligned, or a run of fields
        the master slices at once is not consecutive and in order (among them
        :data:`CONTROLLER_INPUT_FIELDS`, 6 values each).
    """
    offset = 0
    for name, ros_type, count in fields:
        if ros_type not in _SIZES:
            msg = f"step field {name!r} has type {ros_type!r}, not one of {sorted(_SIZES)}"
            raise LogError(msg)
        if offset % _SIZES[ros_type]:
            msg = (
                f"step field {name!r} ({ros_type}) would start at CDR offset {offset}, "
                f"which needs padding: put the 8-byte fields first"
            )
            raise LogError(msg)
        offset += _SIZES[ros_type] * count
    floats = [i for i, (_, ros_type, _) in enumerate(fields) if ros_type == "float64"]
    if not floats or floats != list(range(floats[0], floats[-1] + 1)):
        names = [name for name, _, _ in fields]
        msg = f"the float64 step fields are not one block (the master views them so): {names}"
        raise LogError(msg)
    step_dtype = _step_dtype(fields)
    record_dtype = _record_dtype(step_dtype)
    if step_dtype.itemsize != _step_struct(fields).size:
        msg = f"the step dtype ({step_dtype.itemsize} bytes) and CDR struct sizes differ"
        raise LogError(msg)
    float_start = record_dtype.fields[fields[floats[0]][0]][1]
    if float_start % 8 or record_dtype.itemsize % 8:
        msg = (
            f"the step record's float block starts at byte {float_start} of a "
            f"{record_dtype.itemsize}-byte row: both must be multiples of 8"
        )
        raise LogError(msg)
    slices = _float_slices(fields)
    for span, names, why in _FLOAT_SPANS:
        missing = [name for name in names if name not in slices]
        if missing:
            msg = f"step fields {missing} are missing or not float64 ({why})"
            raise LogError(msg)
        consecutive = all(
            slices[a].stop == slices[b].start for a, b in zip(names, names[1:], strict=False)
        )
        if not consecutive:
            msg = f"step fields {list(names)} must be consecutive and in this order: {why}"
            raise LogError(msg)
        slices[span] = slice(slices[names[0]].start, slices[names[-1]].stop)
    wrong = {
        name: slices[name].stop - slices[name].start
        for name in CONTROLLER_INPUT_FIELDS
        if slices[name].stop - slices[name].start != _CONTROLLER_INPUT_COUNT
    }
    if wrong:
        msg = (
            f"the controller's packed inputs need {_CONTROLLER_INPUT_COUNT} values per field, "
            f"got {wrong}"
        )
        raise LogError(msg)
    return slices


class StepLayout:
    """The step record of a vehicle with ``n_thrusters``: fields, dtypes, float-block slices.

    Built once per thruster count (:func:`layout_for`); the default vehicle's is
    :data:`DEFAULT_LAYOUT`,
    whose attributes the module's constants (:data:`STEP_DTYPE`, :data:`THRUST_CMD`,
    ...) are.

    Attributes
    ----------
    n_thrusters : int
    fields : tuple of (name, ROS type, count)
    step_dtype : numpy.dtype
        A packed record whose bytes are exactly one CDR step message (the reader
        decodes all steps of a log with ``numpy.frombuffer``).
    record_dtype : numpy.dtype
        One step as the loop fills it: the fields at 8-byte-aligned offsets.
    float_block_offset : int
        Byte offset of the float block (the float64 fields, in order) in a record.
    float_slices : dict of str to slice
        Slice of each float64 field within the float block (``t`` first).
    n_floats : int
        Length of the float block.
    eta_true, eta_nu_true, eta_nu_meas, controller_inputs, thrust_cmd,
    thrust_current, current, current_meas, unallocated : slice
        The float-block slices the masters read and write.
    command : slice or None
        The controller's command per thruster (None before version 3).
    """

    def __init__(self, n_thrusters: int, version: int = LOG_FORMAT_VERSION):
        fields = step_fields(n_thrusters, version)
        self.version = int(version)
        spans = check_step_layout(fields)
        self.n_thrusters = int(n_thrusters)
        self.fields = fields
        self._struct = _step_struct(fields)
        self.step_dtype = _step_dtype(fields)
        self.record_dtype = _record_dtype(self.step_dtype)
        self.float_slices = _float_slices(fields)
        self.float_block_offset = self.record_dtype.fields[next(iter(self.float_slices))][1]
        self.n_floats = sum(count for _, ros_type, count in fields if ros_type == "float64")
        self.eta_true = self.float_slices["eta_true"]
        self.eta_nu_true = spans["eta_nu_true"]
        self.eta_nu_meas = spans["eta_nu_meas"]
        self.controller_inputs = spans["controller_inputs"]
        self.thrust_cmd = self.float_slices["thrust_cmd"]
        self.command = self.float_slices.get("command")  # None before version 3
        self.thrust_current = spans["thrust_current"]
        self.current = self.float_slices["current"]
        self.current_meas = self.float_slices["current_meas"]
        self.unallocated = self.float_slices["unallocated"]
        self.current_ned = self.float_slices.get("current_ned")  # None before version 2

    def new_records(self, n: int) -> np.ndarray:
        """``n`` zeroed step records (:attr:`record_dtype`), CDR header filled in."""
        records = np.zeros(n, dtype=self.record_dtype)
        records["cdr_header"] = np.void(_CDR_LE_HEADER)
        return records

    def messages(self, records: np.ndarray) -> np.ndarray:
        """The CDR message bytes of contiguous step records, a (n, message size) uint8 view."""
        rows = records.view(np.uint8).reshape(len(records), self.record_dtype.itemsize)
        return rows[:, _RECORD_OFFSET : _RECORD_OFFSET + self.step_dtype.itemsize]

    def encode(self, *values: Any) -> bytes:
        """Pack one step (values in :attr:`fields` order, arrays flattened) as CDR."""
        return self._struct.pack(_CDR_LE_HEADER, *values)

    def decode(self, data: bytes) -> StepRecord:
        """Unpack one CDR ``odin_msgs/msg/Step`` message of this layout.

        Raises
        ------
        LogError
            If the message does not have this layout.
        """
        if len(data) != self._struct.size or data[:4] != _CDR_LE_HEADER:
            msg = (
                f"step message of {len(data)} bytes does not match odin_msgs/msg/Step "
                f"with {self.n_thrusters} thrusters ({self._struct.size} bytes)"
            )
            raise LogError(msg)
        values = self._struct.unpack(data)[1:]
        fields: dict[str, Any] = {}
        i = 0
        for name, ros_type, count in self.fields:
            chunk = values[i : i + count]
            i += count
            if count == 1:
                fields[name] = chunk[0]
            elif ros_type == "float64":
                fields[name] = np.array(chunk, dtype=float)
            else:
                fields[name] = np.array(chunk, dtype=np.int64)
        if "command" not in fields:  # before version 3: every vehicle was ideal
            fields["command"] = fields["thrust_cmd"].copy()
        return StepRecord(**fields)


@functools.cache
def layout_for(n_thrusters: int, version: int = LOG_FORMAT_VERSION) -> StepLayout:
    """The :class:`StepLayout` of a vehicle with ``n_thrusters`` in log format ``version``
    (built once per count and version)."""
    return StepLayout(int(n_thrusters), int(version))


DEFAULT_LAYOUT = layout_for(_DEFAULT_N)
"""The default vehicle's step layout (``DEFAULT_VEHICLE``'s thruster count, read from
its file); the module's constants are its attributes."""

STEP_DTYPE = DEFAULT_LAYOUT.step_dtype
"""The default vehicle's packed numpy record whose bytes are exactly one CDR step message."""

STEP_RECORD_DTYPE = DEFAULT_LAYOUT.record_dtype
"""One step of the default vehicle as the co-simulation loop fills it (8-byte-aligned fields)."""

FLOAT_BLOCK_OFFSET = DEFAULT_LAYOUT.float_block_offset
"""Byte offset of the float block (the float64 fields, in order) in a step record
(the same for every thruster count: the float block starts after ``step``)."""

FLOAT_SLICES: dict[str, slice] = DEFAULT_LAYOUT.float_slices
"""Slice of each float64 field within the default vehicle's float block (``t`` first)."""

N_FLOATS = DEFAULT_LAYOUT.n_floats
"""Number of float64 values in the default vehicle's step record, its float block's length."""

ETA_TRUE = DEFAULT_LAYOUT.eta_true
"""True pose ``eta`` (m, rad; NED) in the float block."""
ETA_NU_TRUE = DEFAULT_LAYOUT.eta_nu_true
"""True ``eta`` then ``nu`` (body frame, m/s, rad/s) in the float block."""
ETA_NU_MEAS = DEFAULT_LAYOUT.eta_nu_meas
"""Measured ``eta`` then ``nu`` in the float block."""
CONTROLLER_INPUTS = DEFAULT_LAYOUT.controller_inputs
""":data:`CONTROLLER_INPUT_FIELDS` in the float block: ``step_packed``'s (30,) input."""
THRUST_CMD = DEFAULT_LAYOUT.thrust_cmd
"""Commanded thrust (N) in the default vehicle's float block."""
COMMAND = DEFAULT_LAYOUT.command
"""The controller's command per thruster in the default vehicle's float block."""
THRUST_CURRENT = DEFAULT_LAYOUT.thrust_current
"""Delivered thrust (N) then drawn motor current (A) in the default vehicle's float block."""
CURRENT = DEFAULT_LAYOUT.current
"""Drawn motor current (A) in the default vehicle's float block."""
CURRENT_MEAS = DEFAULT_LAYOUT.current_meas
"""Measured motor current (A) in the default vehicle's float block."""
UNALLOCATED = DEFAULT_LAYOUT.unallocated
"""Unallocated task-space wrench in the default vehicle's float block."""


def new_step_records(n: int, n_thrusters: int) -> np.ndarray:
    """``n`` zeroed step records for a vehicle of ``n_thrusters``, header filled in."""
    return layout_for(n_thrusters).new_records(n)


def step_messages(records: np.ndarray) -> np.ndarray:
    """The CDR message bytes of contiguous step records (any thruster count), a uint8 view."""
    return layout_for(records.dtype["psi"].shape[0]).messages(records)


@dataclass
class StepRecord:
    """One control step as logged (arrays as numpy; see :data:`STEP_FIELDS`).

    ``eta_true``/``nu_true`` are the true state at ``t``; ``thrust_cmd`` (N) is computed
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
    current_ned: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """The ocean current the plant saw (NED, m/s); 0 in a version-1 log, which has none."""
    command: np.ndarray | None = None
    """The controller's command per thruster, what the plant's input receives: the
    believed curve's command (``us`` for a T200) for a vehicle whose thrusters have
    curves, ``thrust_cmd`` itself (N) for an ideal one; a log before version 3 has
    none, and reads as ``thrust_cmd``."""


def encode_step(*values: Any) -> bytes:
    """Pack one step of the default vehicle (values in :data:`STEP_FIELDS` order, arrays
    flattened) as CDR."""
    return DEFAULT_LAYOUT.encode(*values)


def decode_step(data: bytes, n_thrusters: int) -> StepRecord:
    """Unpack one CDR ``odin_msgs/msg/Step`` message of a vehicle with ``n_thrusters``.

    Raises
    ------
    LogError
        If the message does not have that layout.
    """
    return layout_for(n_thrusters).decode(data)
