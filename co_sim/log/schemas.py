"""What a run log holds: metadata record names, topics, schema names and schemas."""

from __future__ import annotations

import re

from co_sim.log.step_layout import STEP_FIELDS, step_fields

__all__ = [
    "RUN_RECORD",
    "RESULT_RECORD",
    "COMMAND_DELAY_KEY",
    "LINEAR_ALGEBRA_KEY",
    "STEP_TOPIC",
    "TF_TOPIC",
    "FDI_TOPIC",
    "SCENE_TOPIC",
    "STEP_SCHEMA_NAME",
    "STEP_SCHEMA",
    "step_schema",
    "step_schema_of",
    "ROS2_PROFILE",
    "ROS2_SCHEMA_ENCODING",
    "CDR_ENCODING",
    "ros2_schema_text",
    "TF_SCHEMA_NAME",
    "TF_SCHEMA",
    "FDI_SCHEMA_NAME",
    "FDI_SCHEMA",
    "SCENE_UPDATE_SCHEMA_NAME",
    "SCENE_UPDATE_SCHEMA",
]

RUN_RECORD = "run"
"""Metadata record with everything needed to reproduce the run, written first."""
RESULT_RECORD = "result"
"""Metadata record with the run's outcome, written when the log is closed."""
COMMAND_DELAY_KEY = "command_delay_steps"
"""Key of the ``run`` record giving the control periods between a command's sample
and the interval it drives; absent in a log run without delay."""
LINEAR_ALGEBRA_KEY = "linear_algebra"
"""Key of the ``run`` record naming numpy's linear-algebra build and BLAS kernel
(``co_sim.run.provenance``); absent in logs written before it."""

STEP_TOPIC = "/odin/step"
"""Every control step, one ``odin_msgs/msg/Step`` CDR message each."""
TF_TOPIC = "/tf"
"""Frame transforms (``tf2_msgs/msg/TFMessage``): ``world -> ned`` once, ``ned -> odin`` poses."""
SCENE_TOPIC = "/odin/scene"
"""Foxglove scene updates: the hull and thrusters coloured by fault state, a mission's path."""
FDI_TOPIC = "/odin/fdi"
"""Fault-detection events (``odin_msgs/msg/FdiEvent``)."""

STEP_SCHEMA_NAME = "odin_msgs/msg/Step"


def step_schema_of(fields) -> bytes:
    """ROS 2 message definition of a step message with ``fields`` (name, type, count)."""
    return "\n".join(
        f"{ros_type}{'' if count == 1 else f'[{count}]'} {name}" for name, ros_type, count in fields
    ).encode()


def step_schema(n_thrusters: int) -> bytes:
    """ROS 2 message definition of ``odin_msgs/msg/Step`` for ``n_thrusters``."""
    return step_schema_of(step_fields(n_thrusters))


STEP_SCHEMA = step_schema_of(STEP_FIELDS)
"""ROS 2 message definition of ``odin_msgs/msg/Step`` (ODIN: 8 thrusters)."""

# --- The other channels' ROS 2 message definitions (schema encoding ``ros2msg``, message
# encoding ``cdr``), each with the definitions it uses after it as rosbag2 writes them.
# tf2_msgs, geometry_msgs, std_msgs and builtin_interfaces are ROS 2's own messages;
# foxglove_msgs those of Foxglove's ros_foxglove_msgs package (foxglove/schemas,
# ros_foxglove_msgs/ros2), which Foxglove's 3D panel renders.

ROS2_SCHEMA_ENCODING = "ros2msg"
"""The schema encoding of every channel of a run log (a ROS 2 bag, SPEC sec. 12)."""
CDR_ENCODING = "cdr"
"""The message encoding of every channel of a run log."""
ROS2_PROFILE = "ros2"
"""The MCAP header profile of a run log: rosbag2's MCAP storage."""

_SEPARATOR = "=" * 80

_DEFINITIONS = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    "geometry_msgs/Transform": (
        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation"
    ),
    "geometry_msgs/TransformStamped": (
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform"
    ),
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms",
    "foxglove_msgs/Color": "float64 r\nfloat64 g\nfloat64 b\nfloat64 a",
    "foxglove_msgs/KeyValuePair": "string key\nstring value",
    "foxglove_msgs/SceneEntityDeletion": (
        "builtin_interfaces/Time timestamp\nuint8 MATCHING_ID=0\nuint8 ALL=1\nuint8 type\nstring id"
    ),
    "foxglove_msgs/ArrowPrimitive": (
        "geometry_msgs/Pose pose\nfloat64 shaft_length\nfloat64 shaft_diameter\n"
        "float64 head_length\nfloat64 head_diameter\nfoxglove_msgs/Color color"
    ),
    "foxglove_msgs/CubePrimitive": (
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfoxglove_msgs/Color color"
    ),
    "foxglove_msgs/SpherePrimitive": (
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfoxglove_msgs/Color color"
    ),
    "foxglove_msgs/CylinderPrimitive": (
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfloat64 bottom_scale\n"
        "float64 top_scale\nfoxglove_msgs/Color color"
    ),
    "foxglove_msgs/LinePrimitive": (
        "uint8 LINE_STRIP=0\nuint8 LINE_LOOP=1\nuint8 LINE_LIST=2\nuint8 type\n"
        "geometry_msgs/Pose pose\nfloat64 thickness\nbool scale_invariant\n"
        "geometry_msgs/Point[] points\nfoxglove_msgs/Color color\nfoxglove_msgs/Color[] colors\n"
        "uint32[] indices"
    ),
    "foxglove_msgs/TriangleListPrimitive": (
        "geometry_msgs/Pose pose\ngeometry_msgs/Point[] points\nfoxglove_msgs/Color color\n"
        "foxglove_msgs/Color[] colors\nuint32[] indices"
    ),
    "foxglove_msgs/TextPrimitive": (
        "geometry_msgs/Pose pose\nbool billboard\nfloat64 font_size\nbool scale_invariant\n"
        "foxglove_msgs/Color color\nstring text"
    ),
    "foxglove_msgs/ModelPrimitive": (
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nfoxglove_msgs/Color color\n"
        "bool override_color\nstring url\nstring media_type\nuint8[] data"
    ),
    "foxglove_msgs/SceneEntity": (
        "builtin_interfaces/Time timestamp\nstring frame_id\nstring id\n"
        "builtin_interfaces/Duration lifetime\nbool frame_locked\n"
        "foxglove_msgs/KeyValuePair[] metadata\nfoxglove_msgs/ArrowPrimitive[] arrows\n"
        "foxglove_msgs/CubePrimitive[] cubes\nfoxglove_msgs/SpherePrimitive[] spheres\n"
        "foxglove_msgs/CylinderPrimitive[] cylinders\nfoxglove_msgs/LinePrimitive[] lines\n"
        "foxglove_msgs/TriangleListPrimitive[] triangles\nfoxglove_msgs/TextPrimitive[] texts\n"
        "foxglove_msgs/ModelPrimitive[] models"
    ),
    "foxglove_msgs/SceneUpdate": (
        "foxglove_msgs/SceneEntityDeletion[] deletions\nfoxglove_msgs/SceneEntity[] entities"
    ),
    "odin_msgs/FdiEvent": (
        "# A fault-detection event of the controller's detector.\n"
        "float64 t  # simulation time of the step that declared it (s)\n"
        "int32 thruster  # 1-based thruster number\n"
        "int32 mode  # fault mode: 0 healthy, 1 lost propeller, 2 jammed\n"
        "string kind  # fault_declared"
    ),
}
"""Each message definition used, by its short name (``pkg/Type``)."""

_FIELD_TYPE = re.compile(r"^([A-Za-z]\w*/[A-Za-z]\w*)(?:\[\d*\])?\s")


def _used(name: str, seen: list[str]) -> list[str]:
    """``name``'s nested message types, depth first, each once (rosbag2's order)."""
    for line in _DEFINITIONS[name].splitlines():
        match = _FIELD_TYPE.match(line)
        if match and match[1] not in seen:
            seen.append(match[1])
            _used(match[1], seen)
    return seen


def ros2_schema_text(name: str) -> bytes:
    """The concatenated ROS 2 message definition of ``name`` (``pkg/msg/Type``): its own
    definition, then each one it uses after a ``MSG: pkg/Type`` separator line."""
    short = name.replace("/msg/", "/")
    parts = [_DEFINITIONS[short]]
    parts += [f"{_SEPARATOR}\nMSG: {used}\n{_DEFINITIONS[used]}" for used in _used(short, [])]
    return "\n".join(parts).encode()


TF_SCHEMA_NAME = "tf2_msgs/msg/TFMessage"
TF_SCHEMA = ros2_schema_text(TF_SCHEMA_NAME)
"""``/tf``: ROS 2's transform message, as ``tf2_ros`` publishes it."""
FDI_SCHEMA_NAME = "odin_msgs/msg/FdiEvent"
FDI_SCHEMA = ros2_schema_text(FDI_SCHEMA_NAME)
"""``/odin/fdi``: our fault-detection event (time, thruster, mode, kind)."""
SCENE_UPDATE_SCHEMA_NAME = "foxglove_msgs/msg/SceneUpdate"
SCENE_UPDATE_SCHEMA = ros2_schema_text(SCENE_UPDATE_SCHEMA_NAME)
"""``/odin/scene``: Foxglove's scene update in its ROS 2 form."""
