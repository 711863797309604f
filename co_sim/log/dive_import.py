"""An ArduSub dive log imported into a run log of our schemas (``ftc-cosim log import``).

How a dive maps onto a run log (SPEC sec. 12); a dive is not a simulation, and its
``run`` record says so (``source`` = :data:`IMPORTED_DIVE_SOURCE`), so that replay refuses
it and only the fault what-if reads it:

- one ``/odin/step`` message per instant at which the log drives every thruster of the
  vehicle (its motor outputs mapped through the vehicle file's ``ardusub_motor`` keys),
  in the log's own samples, not resampled: ``log_time`` is the log's time (integer ns)
  since :attr:`DiveImport.time_origin_us`, the earliest instant written, and ``t`` the
  same in seconds;
- ``thrust_cmd``, ``command`` and ``thrust``: each thruster's force from its output by
  the stated thrust model: on a vehicle whose thrusters carry measured curves
  (:data:`CURVE_THRUST_MODEL`) the output is the ESC command it was
  (:func:`~ftc_component.thrusters.curve_output_commands`: ArduSub's ``1500 + 400 u`` us
  on the T200) and the thrust the curve's at it, the deadband and the asymmetry
  included; otherwise (:data:`THRUST_MODEL`) the linear map of
  :func:`~ftc_component.thrusters.linear_thrusts`, and the command is the thrust, as for
  an ideal vehicle;
- ``eta_true`` and ``eta_meas``: NaN for x and y (an ArduSub log has no position), the
  log's depth and attitude, each its latest sample at or before the instant (NaN
  before the first); ``psi`` 1 and ``fault`` 0 (no fault is known); ``saturated`` when
  an output is at or beyond full command; every other field (``nu``, the reference,
  per-thruster currents, ``unallocated``, ``current_ned``) is not in the log: NaN;
- ``/tf`` the pose at most every 50 ms (x, y and unknown angles as 0: the 3D view needs
  a pose), ``/odin/scene`` the vehicle once, and ``/ardusub/battery`` the battery's
  voltage and current on their own samples (CDR, ``odin_msgs/msg/Battery``).
"""

from __future__ import annotations

import os
import struct
from collections.abc import Mapping
from contextlib import suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from co_sim import __version__
from co_sim.errors import LogError, UsageError
from co_sim.log.ardusub import (
    ARDUSUB_OUTPUT_SIGN,
    DiveLog,
    DiveSeries,
    read_dive_log,
    thruster_outputs,
)
from co_sim.log.scene import hull_radius, scene_update, thruster_positions
from co_sim.log.schemas import SCENE_TOPIC
from co_sim.log.step_layout import layout_for
from co_sim.log.writer import RunLogWriter
from co_sim.outputs import os_error_text, output_error, part_path
from ftc_component.thrusters import curve_output_commands, linear_thrusts
from ftc_component.vehicle import Vehicle, thruster_config_matrix

__all__ = [
    "IMPORTED_DIVE_SOURCE",
    "SOURCE_KEY",
    "THRUST_MODEL",
    "CURVE_THRUST_MODEL",
    "THRUST_MODEL_TEXT",
    "BATTERY_TOPIC",
    "BATTERY_SCHEMA_NAME",
    "DiveImport",
    "is_imported_dive",
    "vehicle_motor_map",
    "dive_thrusts",
    "import_dive",
]

IMPORTED_DIVE_SOURCE = "ardusub_dive"
"""The ``run`` record's :data:`SOURCE_KEY` of an imported dive (a run log has none)."""

SOURCE_KEY = "source"
"""Key of the ``run`` record saying where a log's steps came from."""

THRUST_MODEL = "linear map"
"""The thrust model of a dive on ideal thrusters: ``F_i = -u_i * max_forward_i``
(``-u_i >= 0``), else ``-u_i * max_reverse_i``, ``u`` the ArduSub output in [-1, 1]."""

CURVE_THRUST_MODEL = "thruster curve"
"""The thrust model of a dive on a vehicle whose thrusters all carry measured curves: the
output is an ESC command (:func:`~ftc_component.thrusters.curve_output_commands`), the
thrust the curve's at it."""

BATTERY_TOPIC = "/ardusub/battery"
"""The dive's battery voltage (V) and current (A), on their own samples."""

BATTERY_SCHEMA_NAME = "odin_msgs/msg/Battery"
_BATTERY_SCHEMA = b"float64 voltage\nfloat64 current"
_BATTERY = struct.Struct("<4sdd")
_CDR_LE_HEADER = b"\x00\x01\x00\x00"

_TF_PERIOD_NS = 50_000_000
"""At most one ``/tf`` pose per this many ns of the dive (the 3D view's rate)."""

_CHUNK_NS = 1_000_000_000
"""One chunk per second of the dive, as a run log has one per simulated second."""

_UNKNOWN = (
    "nu_true, nu_meas, x_d, x_d_dot, x_d_ddot, current, current_meas, unallocated, "
    "current_ned and eta x, y are not in an ArduSub log: NaN"
)


@dataclass(frozen=True)
class DiveImport:
    """What :func:`import_dive` wrote.

    Attributes
    ----------
    output : Path
        The run log written.
    kind : str
        ``"tlog"`` or ``"dataflash"``.
    steps : int
        Step messages (instants with every thruster driven).
    duration_s : float
        From the first to the last instant (s).
    time_origin_us : int
        The log time (us, the log's own base) of ``t = 0``.
    thrust_model : str
        :data:`THRUST_MODEL`.
    warnings : tuple of str
        The reader's warnings, then the import's.
    """

    output: Path
    kind: str
    steps: int
    duration_s: float
    time_origin_us: int
    thrust_model: str
    warnings: tuple[str, ...]


def is_imported_dive(run: Mapping[str, Any]) -> bool:
    """Whether a log's ``run`` record is that of an imported dive (not a simulation)."""
    return run.get(SOURCE_KEY) == IMPORTED_DIVE_SOURCE


def vehicle_motor_map(vehicle: Vehicle) -> dict[int, int]:
    """``{thruster number: ArduSub motor}`` from the vehicle's ``ardusub_motor`` keys.

    Raises
    ------
    LogError
        When no thruster, or not every thruster, has the key (naming them).
    """
    given = {
        i: t.ardusub_motor
        for i, t in enumerate(vehicle.thrusters, start=1)
        if t.ardusub_motor is not None
    }
    if not given:
        msg = (
            f"vehicle {vehicle.name!r} gives no ArduSub motor numbers: add the key "
            f"ardusub_motor (1..8) to each of its [[thrusters]] tables to import a dive"
        )
        raise LogError(msg)
    absent = [i for i in range(1, vehicle.n_thrusters + 1) if i not in given]
    if absent:
        msg = (
            f"vehicle {vehicle.name!r}: thrusters {absent} have no ardusub_motor key; every "
            f"thruster needs one to import a dive"
        )
        raise LogError(msg)
    return given


def dive_thrusts(
    log: DiveLog, vehicle: Vehicle
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, str]:
    """``(time_us, u, commands, thrusts, model)`` of a dive on ``vehicle``.

    ``model`` is :data:`CURVE_THRUST_MODEL` when every thruster carries a curve (the
    commands the ESC commands, the thrusts the curves'), else :data:`THRUST_MODEL` (the
    commands the thrusts).

    Raises
    ------
    LogError
        When the vehicle has no ``ardusub_motor`` keys or the log cannot drive every
        thruster (:func:`~co_sim.log.ardusub.thruster_outputs`).
    """
    time_us, u = thruster_outputs(log, vehicle_motor_map(vehicle), vehicle.n_thrusters)
    curves = [t.curve for t in vehicle.thrusters]
    if all(c is not None for c in curves):
        commands = curve_output_commands(u, curves, ARDUSUB_OUTPUT_SIGN)
        thrusts = np.column_stack([c.thrust(commands[:, k]) for k, c in enumerate(curves)])
        return time_us, u, commands, thrusts, CURVE_THRUST_MODEL
    thrusts = linear_thrusts(u, vehicle.max_forward, vehicle.max_reverse, ARDUSUB_OUTPUT_SIGN)
    return time_us, u, thrusts, thrusts, THRUST_MODEL


def _sorted(series: DiveSeries | None) -> DiveSeries | None:
    if series is None:
        return None
    order = np.argsort(series.time_us, kind="stable")
    return DiveSeries(series.time_us[order], series.values[order], series.source)


def _held(series: DiveSeries | None, time_us: np.ndarray, width: int) -> np.ndarray:
    """Each instant's latest sample at or before it (NaN before the first, or no series)."""
    out = np.full((len(time_us), width), np.nan)
    if series is None:
        return out
    index = np.searchsorted(series.time_us, time_us, side="right") - 1
    have = index >= 0
    out[have] = np.asarray(series.values, float).reshape(len(series), width)[index[have]]
    return out


def _records(layout, t_s, u, commands, thrusts, depth, attitude):
    n = len(t_s)
    records = layout.new_records(n)
    for name, ros_type, _ in layout.fields:
        if ros_type == "float64":
            records[name] = np.nan
    records["step"] = np.arange(n, dtype=np.uint64)
    records["t"] = t_s
    eta = np.full((n, 6), np.nan)
    eta[:, 2] = depth[:, 0]
    eta[:, 3:] = attitude
    records["eta_true"] = eta
    records["eta_meas"] = eta
    records["thrust_cmd"] = thrusts
    records["command"] = commands  # the thrusts themselves on ideal thrusters
    records["thrust"] = thrusts
    records["psi"] = 1.0
    records["fault"] = 0
    records["held_dofs"] = 0
    records["saturated"] = np.any(np.abs(u) >= 1.0, axis=1)
    return records


def _battery(log: DiveLog) -> tuple[np.ndarray, np.ndarray]:
    """The battery samples ``(time_us, [[V, A], ...])``: the voltage's times, the current held."""
    volts, amps = _sorted(log.battery_voltage), _sorted(log.battery_current)
    base = volts if volts is not None else amps
    if base is None:
        return np.zeros(0, np.int64), np.zeros((0, 2))
    values = np.column_stack([_held(volts, base.time_us, 1), _held(amps, base.time_us, 1)])
    return base.time_us, values


def _check_output(out: Path, dive: Path, force: bool) -> Path:
    """The part file to write; refuses an existing ``out`` (without ``force``) or the dive."""
    with suppress(OSError):
        if out.resolve() == dive.resolve():
            msg = f"the output {str(out)!r} is the dive log itself; choose another -o"
            raise UsageError(msg)
    if out.is_dir():
        msg = f"the output {str(out)!r} is a directory; give a file name (dive.mcap)"
        raise UsageError(msg)
    if out.exists() and not force:
        msg = f"{str(out)!r} exists; choose another -o or pass --force to replace it"
        raise UsageError(msg)
    part = part_path(out)
    if part.exists():
        if not force:
            msg = (
                f"{str(part)!r} exists (an import that did not finish, or one still running); "
                f"remove it or pass --force"
            )
            raise UsageError(msg)
        try:
            part.unlink()
        except OSError as exc:
            raise output_error(part, exc, "remove") from None
    return part


def _publish(part: Path, out: Path, force: bool) -> None:
    """Rename the finished ``part`` to ``out``; never over an existing ``out`` without force."""
    try:
        if force:
            os.replace(part, out)
            return
        try:
            os.link(part, out)  # fails if out appeared meanwhile: no overwrite
        except FileExistsError:
            msg = f"{str(out)!r} appeared while importing; the import is left in {str(part)!r}"
            raise UsageError(msg) from None
        except OSError:  # no hard links on this file system
            if out.exists():
                msg = f"{str(out)!r} exists; the import is left in {str(part)!r}"
                raise UsageError(msg) from None
            os.replace(part, out)
            return
        part.unlink()
    except OSError as exc:
        raise output_error(out, exc, "rename the import into") from None


def _run_record(
    path: Path, log: DiveLog, vehicle: Vehicle, motors, origin_us, period_ns, model: str
):
    return {
        SOURCE_KEY: IMPORTED_DIVE_SOURCE,
        "scenario": {"name": f"dive {path.name}", "vehicle": vehicle.as_dict()},
        "package_version": __version__,
        "plant": None,
        "dive": {
            "file": str(path),
            "kind": log.kind,
            "time_base": log.time_base,
            "time_origin_us": int(origin_us),
            "median_sample_period_s": period_ns / 1e9,
            "frame_config": log.frame_config,
            "motor_channels": {str(m): c for m, c in log.motor_channels.items()},
            "motor_directions": {str(m): d for m, d in log.motor_directions.items()},
            "ardusub_motor_of_thruster": {str(i): m for i, m in motors.items()},
            "thrust_model": model,
            "sources": {
                name: None if s is None else s.source
                for name, s in (
                    ("outputs", log.outputs),
                    ("attitude", log.attitude),
                    ("depth", log.depth),
                    ("battery_voltage", log.battery_voltage),
                    ("battery_current", log.battery_current),
                )
            },
            "packets": log.packets,
            "bad_packets": log.bad_packets,
            "bad_bytes": log.bad_bytes,
            "truncated_bytes": log.truncated_bytes,
            "fields": (
                f"thrust_cmd and thrust: each thruster's force by the {model} of its "
                f"ArduSub output (command: {_COMMAND_IS[model]}); eta_true and eta_meas: "
                f"the log's depth and attitude; "
                f"psi 1, fault 0 (none known); {_UNKNOWN}"
            ),
        },
    }


THRUST_MODEL_TEXT = {
    THRUST_MODEL: "F = -u x limit; no thruster curve",
    CURVE_THRUST_MODEL: "each output as the ESC command it was, F = curve(command)",
}
"""How each thrust model makes a thrust of an output, in a sentence."""

_COMMAND_IS = {
    THRUST_MODEL: "the thrust, N",
    CURVE_THRUST_MODEL: "the ESC command on the curve, e.g. PWM us",
}


def import_dive(
    path: str | Path, vehicle: Vehicle, out: str | Path, *, force: bool = False
) -> DiveImport:
    """Read an ArduSub dive log and write it as a run log of our schemas at ``out``.

    The log is written to ``out`` + ``.part`` and renamed when complete.

    Parameters
    ----------
    path : str or Path
        The ``.tlog`` or ``.BIN``.
    vehicle : Vehicle
        The vehicle flown; every thruster needs its ``ardusub_motor``.
    out : str or Path
        The MCAP file to write.
    force : bool
        Replace an existing ``out`` (and a stale part file).

    Returns
    -------
    DiveImport

    Raises
    ------
    LogError
        For a log with nothing usable, no motor outputs, a frame that cannot drive
        the vehicle, or a vehicle without ``ardusub_motor`` keys.
    UsageError
        When ``out`` exists (without ``force``) or is the dive log.
    OutputError
        When ``out`` cannot be written (no part file is left).
    """
    path, out = Path(path), Path(out)
    motors = vehicle_motor_map(vehicle)  # before reading a large log
    part = _check_output(out, path, force)
    log = read_dive_log(path)
    warnings = list(log.warnings)
    time_us, u, commands, thrusts, model = dive_thrusts(log, vehicle)
    left_out = len(log.outputs) - len(time_us)
    if left_out:
        warnings.append(
            f"{left_out} of {len(log.outputs)} motor output sample(s) left out: not every "
            f"thruster's channel was driven (PWM 0) then"
        )
    order = np.argsort(time_us, kind="stable")
    if np.any(order != np.arange(len(order))):
        warnings.append("the motor outputs are not in time order in the log; they are sorted")
        time_us, u, thrusts = time_us[order], u[order], thrusts[order]
    beyond = int(np.count_nonzero(np.any(np.abs(u) > 1.0, axis=1)))
    if beyond:
        warnings.append(
            f"{beyond} instant(s) have an output beyond full command (PWM outside "
            f"1100..1900 us); their thrusts exceed the limits as read"
        )
    b_time_us, b_values = _battery(log)
    origin_us = int(min(time_us[0], b_time_us[0] if len(b_time_us) else time_us[0]))
    times_ns = (time_us - origin_us).astype(np.uint64) * np.uint64(1000)
    b_times_ns = (b_time_us - origin_us).astype(np.int64) * 1000
    keep = b_times_ns >= 0
    b_times_ns, b_values = b_times_ns[keep].astype(np.uint64), b_values[keep]
    layout = layout_for(vehicle.n_thrusters)
    depth = _held(_sorted(log.depth), time_us, 1)
    attitude = _held(_sorted(log.attitude), time_us, 3)
    records = _records(layout, times_ns / 1e9, u, commands, thrusts, depth, attitude)
    steps = np.diff(times_ns.astype(np.int64))
    period_ns = max(1, int(np.median(steps))) if len(steps) else 100_000_000
    run = _run_record(path, log, vehicle, motors, origin_us, period_ns, model)
    scene = scene_update(
        0,
        np.zeros(vehicle.n_thrusters, dtype=np.int64),
        np.ones(vehicle.n_thrusters),
        thruster_positions(thruster_config_matrix(vehicle)),
        hull_radius(vehicle),
    )
    battery = [
        (int(t), BATTERY_TOPIC, _BATTERY.pack(_CDR_LE_HEADER, *values))
        for t, values in zip(b_times_ns.tolist(), b_values.tolist(), strict=True)
    ]
    writer = RunLogWriter(
        part,
        run,
        period_ns,
        tf_period_ns=_TF_PERIOD_NS,
        layout=layout,
        extra_channels={BATTERY_TOPIC: (BATTERY_SCHEMA_NAME, _BATTERY_SCHEMA)},
    )
    writer.open()
    try:
        writer.write_timed_steps(
            records, times_ns, [(0, SCENE_TOPIC, scene), *battery], chunk_ns=_CHUNK_NS
        )
        result = {
            "status": "imported",
            "steps": len(records),
            "warnings": warnings,
        }
        writer.close(result)
    except BaseException as exc:
        writer.discard()
        if isinstance(exc, OSError):
            msg = f"cannot write {str(out)!r}: {os_error_text(exc)}"
            raise LogError(msg) from None
        raise
    _publish(part, out, force)
    duration = float(times_ns[-1] - times_ns[0]) / 1e9
    return DiveImport(
        output=out,
        kind=log.kind,
        steps=len(records),
        duration_s=duration,
        time_origin_us=origin_us,
        thrust_model=model,
        warnings=tuple(warnings),
    )
