"""What Foxglove's 3D panel shows of a run: the ``/tf`` frames, the vehicle, a mission's path."""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np

from co_sim.log.ros2 import encode
from co_sim.log.schemas import (
    SCENE_UPDATE_SCHEMA,
    SCENE_UPDATE_SCHEMA_NAME,
    TF_SCHEMA,
    TF_SCHEMA_NAME,
)
from ftc_component.faults import FAULT_HEALTHY, FAULT_JAMMED, FAULT_LOST_PROPELLER

__all__ = [
    "WORLD_FRAME",
    "NED_FRAME",
    "BODY_FRAME",
    "thruster_positions",
    "hull_radius",
    "world_to_ned_transform",
    "pose_transform",
    "scene_update",
    "MISSION_ENTITY_ID",
    "MAX_PATH_POINTS",
    "mission_scene",
]

WORLD_FRAME = "world"
"""Foxglove's z-up world frame."""
NED_FRAME = "ned"
"""The inertial NED frame (z down) of ``eta``."""
BODY_FRAME = "odin"
"""The vehicle's body frame (x forward, y starboard, z down)."""

# healthy green, lost propeller red, jammed orange; a degraded (efficiency < 1)
# healthy thruster is drawn yellow
_FAULT_COLORS = {
    FAULT_HEALTHY: (0.1, 0.75, 0.2, 1.0),
    FAULT_LOST_PROPELLER: (0.9, 0.1, 0.1, 1.0),
    FAULT_JAMMED: (1.0, 0.55, 0.0, 1.0),
}
_DEGRADED_COLOR = (0.95, 0.85, 0.1, 1.0)
_HULL_COLOR = {"r": 0.6, "g": 0.65, "b": 0.7, "a": 0.35}
_LABEL_COLOR = {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0}
_THRUSTER_DIAMETER_M = 0.12
_LABEL_RADIUS_FACTOR = 1.25  # labels just outside their thruster, seen from the centre
_LABEL_FONT_SIZE = 14.0
_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
_ENTITY_ID = "odin"

_MISSION_ID = "mission"
_PATH_COLOR = {"r": 0.2, "g": 0.6, "b": 1.0, "a": 1.0}
_WAYPOINT_COLOR = {"r": 1.0, "g": 0.85, "b": 0.1, "a": 0.9}
_PATH_THICKNESS_PX = 2.0
_WAYPOINT_SIZE_M = 0.25
_LINE_STRIP = 0

MISSION_ENTITY_ID = _MISSION_ID
"""The scene entity of a mission's path and waypoints (frame ``ned``)."""
MAX_PATH_POINTS = 1000
"""Most points of the drawn path: the sampled reference, thinned evenly (the last kept)."""


def _cdr_string(text: str) -> bytes:
    """A CDR string: its length with the NUL, its bytes, the NUL."""
    data = text.encode() + b"\x00"
    return struct.pack("<I", len(data)) + data


def _pose_tf_layout() -> tuple[struct.Struct, bytes, bytes]:
    """The ``ned -> odin`` ``tf2_msgs/msg/TFMessage`` of one transform as a fixed layout.

    Returns the struct of the whole message (CDR header, one transform, the stamp, the
    frame names, the alignment padding before the seven float64) and the bytes before
    and between the stamp and the floats. Only the stamp and the pose vary; a test
    holds the bytes to mcap-ros2-support's encoder of :data:`TF_SCHEMA`.
    """
    head = b"\x00\x01\x00\x00" + struct.pack("<I", 1)  # little-endian CDR, 1 transform
    names = _cdr_string(NED_FRAME) + _cdr_string(BODY_FRAME)
    used = 4 + 8 + len(names)  # the count, the stamp, the names (after the CDR header)
    pad = -used % 8
    layout = struct.Struct(f"<{len(head)}siI{len(names) + pad}s7d")
    return layout, head, names + b"\x00" * pad


_POSE_TF, _POSE_TF_HEAD, _POSE_TF_NAMES = _pose_tf_layout()
"""The /tf pose packed in one call: about 1 us against the generic encoder's 14 us,
at every fifth step (measured)."""


def hull_radius(vehicle) -> float:
    """Radius (m) of the sphere drawn for the hull: the sphere of the vehicle's
    displaced volume ``V``, ``(3 V / (4 pi))^(1/3)`` (ODIN's sphere exactly)."""
    return (3.0 * vehicle.V / (4.0 * math.pi)) ** (1.0 / 3.0)


def thruster_positions(thruster_config: np.ndarray) -> np.ndarray:
    """Thruster positions (n, 3) in the body frame (m) recovered from ``E`` (6, n).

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


def _stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}


def _tf(t_ns: int, parent: str, child: str, xyz, quaternion) -> dict[str, Any]:
    return {
        "header": {"stamp": _stamp(t_ns), "frame_id": parent},
        "child_frame_id": child,
        "transform": {
            "translation": dict(zip("xyz", map(float, xyz), strict=True)),
            "rotation": dict(zip("xyzw", map(float, quaternion), strict=True)),
        },
    }


def world_to_ned_transform() -> bytes:
    """The fixed ``world -> ned`` transform at t = 0 (a ``tf2_msgs/msg/TFMessage``, CDR):
    NED (z down) in Foxglove's z-up view."""
    message = {"transforms": [_tf(0, WORLD_FRAME, NED_FRAME, (0, 0, 0), (1, 0, 0, 0))]}
    return encode(TF_SCHEMA_NAME, TF_SCHEMA, message)


def pose_transform(t_ns: int, eta: list[float]) -> bytes:
    """The ``ned -> odin`` transform of pose ``eta`` (m, rad; NED) at ``t_ns`` (ns), a
    ``tf2_msgs/msg/TFMessage`` in CDR.

    Packed directly in its fixed layout, which is cheaper than the generic encoder (a
    test holds the bytes to it).
    """
    x, y, z, phi, theta, psi = eta
    sec, nsec = divmod(t_ns, 1_000_000_000)
    return _POSE_TF.pack(
        _POSE_TF_HEAD, sec, nsec, _POSE_TF_NAMES, x, y, z, *_quaternion_zyx(phi, theta, psi)
    )


def _pose(xyz) -> dict[str, Any]:
    return {"position": dict(zip("xyz", map(float, xyz), strict=True)), "orientation": _IDENTITY}


def scene_update(
    t_ns: int,
    fault: np.ndarray,
    efficiency: np.ndarray,
    thruster_xyz: np.ndarray,
    hull_radius: float,
) -> bytes:
    """A ``foxglove.SceneUpdate`` drawing the hull and each thruster by its fault state.

    Parameters
    ----------
    t_ns : int
        Time stamp (ns).
    fault : array of int, shape (n,)
        Fault mode per thruster (0 healthy, 1 lost propeller, 2 jammed).
    efficiency : array, shape (n,)
        Delivered fraction per thruster; a healthy one below 1 is drawn degraded.
    thruster_xyz : array, shape (n, 3)
        Thruster positions in the body frame (m), see :func:`thruster_positions`.
    hull_radius : float
        Radius of the hull sphere (m).

    Returns
    -------
    bytes
        The ``foxglove_msgs/msg/SceneUpdate`` in CDR; the entity is locked to the body
        frame and lives until replaced.
    """
    d = 2.0 * hull_radius
    spheres = [{"pose": _pose((0, 0, 0)), "size": {"x": d, "y": d, "z": d}, "color": _HULL_COLOR}]
    texts = []
    size = _THRUSTER_DIAMETER_M
    for i in range(len(fault)):
        rgba = _FAULT_COLORS[int(fault[i])]
        if int(fault[i]) == FAULT_HEALTHY and efficiency[i] < 1.0:
            rgba = _DEGRADED_COLOR
        spheres.append(
            {
                "pose": _pose(thruster_xyz[i]),
                "size": {"x": size, "y": size, "z": size},
                "color": dict(zip("rgba", rgba, strict=True)),
            }
        )
        texts.append(
            {
                "pose": _pose(thruster_xyz[i] * _LABEL_RADIUS_FACTOR),
                "billboard": True,
                "font_size": _LABEL_FONT_SIZE,
                "scale_invariant": True,
                "color": _LABEL_COLOR,
                "text": f"T{i + 1}",
            }
        )
    entity = {
        "timestamp": _stamp(t_ns),
        "frame_id": BODY_FRAME,
        "id": _ENTITY_ID,
        "lifetime": {"sec": 0, "nanosec": 0},
        "frame_locked": True,
        "spheres": spheres,
        "texts": texts,
    }
    return encode(SCENE_UPDATE_SCHEMA_NAME, SCENE_UPDATE_SCHEMA, {"entities": [entity]})


def mission_scene(t_ns: int, path_xyz: np.ndarray, waypoints_xyz: np.ndarray | None) -> bytes:
    """A ``foxglove_msgs/msg/SceneUpdate`` drawing a mission in the ``ned`` frame.

    Parameters
    ----------
    t_ns : int
        Time stamp (ns).
    path_xyz : array, shape (m, 3)
        The path: the sampled reference position ``x_d[:3]`` (m, NED), drawn as one
        line strip; thinned evenly to :data:`MAX_PATH_POINTS` (the last point kept).
    waypoints_xyz : array, shape (w, 3), optional
        The mission's waypoints (m, NED), drawn as cubes.

    Returns
    -------
    bytes
        The message in CDR: one entity, :data:`MISSION_ENTITY_ID`, fixed in the
        ``ned`` frame, that lives until replaced.
    """
    path = np.asarray(path_xyz, dtype=float).reshape(-1, 3)
    if len(path) > MAX_PATH_POINTS:
        keep = np.unique(np.linspace(0, len(path) - 1, MAX_PATH_POINTS).round().astype(int))
        path = path[keep]
    origin = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": _IDENTITY}
    line = {
        "type": _LINE_STRIP,
        "pose": origin,
        "thickness": _PATH_THICKNESS_PX,
        "scale_invariant": True,
        "points": [dict(zip("xyz", p, strict=True)) for p in path.tolist()],
        "color": _PATH_COLOR,
    }
    s = _WAYPOINT_SIZE_M
    cubes = [
        {"pose": _pose(p), "size": {"x": s, "y": s, "z": s}, "color": _WAYPOINT_COLOR}
        for p in np.asarray(waypoints_xyz if waypoints_xyz is not None else [], float)
        .reshape(-1, 3)
        .tolist()
    ]
    entity = {
        "timestamp": _stamp(t_ns),
        "frame_id": NED_FRAME,
        "id": _MISSION_ID,
        "lifetime": {"sec": 0, "nanosec": 0},
        "frame_locked": False,
        "cubes": cubes,
        "lines": [line],
    }
    return encode(SCENE_UPDATE_SCHEMA_NAME, SCENE_UPDATE_SCHEMA, {"entities": [entity]})
