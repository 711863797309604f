"""The MCAP step record: its CDR layout, Foxglove-readable schemas, the writer."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Schema
from numpy.testing import assert_array_equal
from repo_paths import HEXA

from co_sim.cli import main
from co_sim.errors import LogError
from co_sim.log import (
    STEP_DTYPE,
    STEP_FIELDS,
    STEP_SCHEMA,
    STEP_SCHEMA_NAME,
    STEP_TOPIC,
    TF_TOPIC,
    RunLogWriter,
    check_step_layout,
    decode_step,
    encode_step,
    new_step_records,
    read_run_log,
    step_messages,
)
from co_sim.log.foxglove_layout import FOXGLOVE_LAYOUT, PLAN_3D_PANEL, PLAN_PLOT_PANEL
from co_sim.log.scene import _quaternion_zyx
from co_sim.log.step_layout import CONTROLLER_INPUTS, FLOAT_BLOCK_OFFSET, FLOAT_SLICES
from co_sim.outputs import OutputError


def _values(rng, k):
    values = []
    for name, ros_type, count in STEP_FIELDS:
        if name == "step":
            values.append(k)
        elif ros_type == "float64":
            values.extend(rng.standard_normal(count).tolist())
        elif ros_type == "bool":
            values.append(bool(k % 2))
        else:
            values.extend(rng.integers(0, 3, count).tolist())
    return values


def test_encode_decode_round_trip_is_bit_exact():
    rng = np.random.default_rng(3)
    values = _values(rng, 41)
    record = decode_step(encode_step(*values), 8)
    flat = []
    for name, _, count in STEP_FIELDS:
        v = getattr(record, name)
        flat.extend([v] if count == 1 else list(v))
    assert flat == values


def test_cdr_matches_an_independent_ros2_decoder():
    """Our struct layout decodes identically with mcap_ros2's generic CDR decoder."""
    from mcap_ros2.decoder import DecoderFactory

    rng = np.random.default_rng(4)
    values = _values(rng, 7)
    data = encode_step(*values)
    schema = Schema(id=1, name=STEP_SCHEMA_NAME, encoding="ros2msg", data=STEP_SCHEMA)
    decoded = DecoderFactory().decoder_for("cdr", schema)(data)
    ours = decode_step(data, 8)
    for name, _, count in STEP_FIELDS:
        theirs = getattr(decoded, name)
        if count == 1:
            assert theirs == getattr(ours, name)
        else:
            assert_array_equal(np.asarray(list(theirs)), getattr(ours, name))


def test_decode_rejects_foreign_bytes():
    with pytest.raises(LogError, match=r"does not match odin_msgs/msg/Step"):
        decode_step(b"\x00\x01\x00\x00" + b"\x00" * 10, 8)


def _records(rng, n):
    """``n`` step records of random values (row ``k`` holds step ``k``)."""
    payload = b"".join(encode_step(*_values(rng, k)) for k in range(n))
    messages = np.frombuffer(payload, dtype=STEP_DTYPE)
    records = new_step_records(n, 8)
    for name in STEP_DTYPE.names:
        records[name] = messages[name]
    return records


def test_step_records_hold_the_message_bytes_on_aligned_floats():
    """The loop's aligned record gives back exactly the packed CDR message."""
    rng = np.random.default_rng(8)
    payloads = [encode_step(*_values(rng, k)) for k in range(5)]
    records = _records(np.random.default_rng(8), 5)
    assert [row.tobytes() for row in step_messages(records)] == payloads
    assert [row.tobytes() for row in step_messages(records[2:4])] == payloads[2:4]
    floats = records.view(np.uint8).reshape(5, -1)[:, records.dtype.fields["t"][1] :]
    assert floats.view(np.uint8)[1:].ctypes.data % 8 == 0
    assert records.dtype.itemsize % 8 == 0


def _write_log(path, n=250, period_ns=10_000_000):
    records = _records(np.random.default_rng(5), n)
    log = RunLogWriter(path, {"scenario": {"name": "t"}}, period_ns)
    log.open()
    try:
        log.write_steps(records, n)
    finally:
        log.close({"status": "completed", "steps": n})


def test_writer_output_reads_back_with_mcap_reader(tmp_path):
    path = tmp_path / "log.mcap"
    _write_log(path)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        counts = {
            summary.channels[cid].topic: n
            for cid, n in summary.statistics.channel_message_counts.items()
        }
        times = [m.log_time for _, c, m in reader.iter_messages(topics=[STEP_TOPIC])]
    assert counts[STEP_TOPIC] == 250
    # /tf every 50 ms plus the fixed world -> ned transform
    assert counts[TF_TOPIC] == 50 + 1
    assert times == [k * 10_000_000 for k in range(250)]
    # flushed once per simulated second -> at least two chunks for 2.5 s
    assert summary.statistics.chunk_count >= 3
    log = read_run_log(path)
    assert log.n_steps == 250
    assert log.result["status"] == "completed"


def test_identical_input_gives_identical_bytes(tmp_path):
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    _write_log(a)
    _write_log(b)
    assert a.read_bytes() == b.read_bytes()


def test_writer_never_overwrites(tmp_path):
    path = tmp_path / "log.mcap"
    path.write_text("precious")
    with pytest.raises(OutputError, match=r"cannot create the log .*log\.mcap': File exists"):
        RunLogWriter(path, {}, 10_000_000).open()
    assert path.read_text() == "precious"


def _tf_messages(path):
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(m.data, d) for _, _, m, d in reader.iter_decoded_messages(topics=[TF_TOPIC])]


def test_tf_messages_are_ros2_transforms(tmp_path):
    path = tmp_path / "log.mcap"
    _write_log(path, n=20)
    msgs = [decoded for _, decoded in _tf_messages(path)]
    (first,), (second,) = msgs[0].transforms, msgs[1].transforms
    assert (first.header.frame_id, first.child_frame_id) == ("world", "ned")
    assert (second.header.frame_id, second.child_frame_id) == ("ned", "odin")
    q = second.transform.rotation
    assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1.0) < 1e-12


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (b"not an mcap file at all", r"is not an MCAP file \(no MCAP magic"),
        (None, r"does not exist"),
    ],
)
def test_reader_rejects_bad_files(tmp_path, content, match):
    path = tmp_path / "bad.mcap"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(LogError, match=match):
        read_run_log(path)


@pytest.mark.parametrize(
    "eta",
    [
        [1.5, -0.25, 3e-7, 0.01, -0.02, 1.5707963267948966],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-123.456789012345, 1e-300, -0.0, -3.0, 1.5, -2.5],
    ],
)
def test_packed_tf_is_the_encoders_bytes_and_exactly_the_pose(tmp_path, eta):
    """The /tf pose packed in its fixed layout is, byte for byte, what
    mcap-ros2-support's encoder writes for tf2_msgs/msg/TFMessage from the log's own
    schema text, and decodes to exactly the pose written."""
    from mcap_ros2._dynamic import serialize_dynamic

    from co_sim.log.schemas import TF_SCHEMA, TF_SCHEMA_NAME

    path = tmp_path / "log.mcap"
    log = RunLogWriter(path, {}, 10_000_000).open()
    records = _records(np.random.default_rng(0), 6)
    records["eta_true"][5] = eta
    try:
        log.write_steps(records, 6)
    finally:
        log.close()
    data, decoded = _tf_messages(path)[2]  # world -> ned, then the poses of steps 0 and 5
    quaternion = _quaternion_zyx(*eta[3:])
    expected = {
        "transforms": [
            {
                "header": {"stamp": {"sec": 0, "nanosec": 50_000_000}, "frame_id": "ned"},
                "child_frame_id": "odin",
                "transform": {
                    "translation": dict(zip("xyz", eta[:3], strict=True)),
                    "rotation": dict(zip("xyzw", quaternion, strict=True)),
                },
            }
        ]
    }
    encode = serialize_dynamic(TF_SCHEMA_NAME, TF_SCHEMA.decode())[TF_SCHEMA_NAME]
    assert data == encode(expected)
    (tf,) = decoded.transforms
    got = [getattr(tf.transform.translation, a) for a in "xyz"]
    got += [getattr(tf.transform.rotation, a) for a in "xyzw"]
    assert got == [*eta[:3], *quaternion]  # bit for bit, the signed zero included
    assert [np.signbit(v) for v in got] == [np.signbit(v) for v in [*eta[:3], *quaternion]]
    assert (tf.header.stamp.sec, tf.header.stamp.nanosec) == (0, 50_000_000)


def _swap(fields, a, b):
    names = [name for name, _, _ in fields]
    i, j = names.index(a), names.index(b)
    out = list(fields)
    out[i], out[j] = out[j], out[i]
    return tuple(out)


def _without(fields, name):
    return tuple(f for f in fields if f[0] != name)


def _retyped(fields, name, ros_type):
    return tuple((n, ros_type if n == name else t, c) for n, t, c in fields)


def _resized(fields, name, count):
    return tuple((n, t, count if n == name else c) for n, t, c in fields)


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        # the controller's packed fast path reads eta, nu, x_d, x_d_dot, x_d_ddot in order
        (_swap(STEP_FIELDS, "x_d", "x_d_dot"), r"\['eta_meas', .*'x_d_ddot'\] must be .*packed"),
        (_swap(STEP_FIELDS, "nu_meas", "eta_meas"), r"\['eta_meas', 'nu_meas'\] must be"),
        (_resized(STEP_FIELDS, "x_d_ddot", 3), r"need 6 values per field, got \{'x_d_ddot': 3\}"),
        (_swap(STEP_FIELDS, "eta_true", "nu_true"), r"\['eta_true', 'nu_true'\] must be"),
        (_swap(STEP_FIELDS, "thrust", "current"), r"\['thrust', 'current'\] must be"),
        (_without(STEP_FIELDS, "x_d"), r"step fields \['x_d'\] are missing or not float64"),
        (_retyped(STEP_FIELDS, "psi", "uint64"), r"float64 step fields are not one block"),
        (_swap(STEP_FIELDS, "step", "saturated"), r"'t' \(float64\) would start at CDR offset 1,"),
        ((("step", "uint32", 1), *STEP_FIELDS[1:]), r"type 'uint32'"),
    ],
)
def test_step_layout_check_refuses_what_the_master_cannot_use(fields, match):
    with pytest.raises(LogError, match=match):
        check_step_layout(fields)


def test_step_layout_check_gives_the_slices_the_master_uses():
    spans = check_step_layout(STEP_FIELDS)
    assert spans["controller_inputs"] == CONTROLLER_INPUTS == slice(13, 43)
    assert spans["eta_nu_true"] == slice(1, 13)
    # format 3 puts the command (8 values) between thrust_cmd and thrust: 51..67 before
    assert spans["thrust_current"] == slice(59, 75)
    assert spans["command"] == slice(51, 59)
    # the slices address the fields in a record's float block
    rec = new_step_records(2, 8)
    rec["x_d"] = np.arange(6.0)
    rec["current"] = -np.arange(8.0)
    rec["command"] = 1500.0 + np.arange(8.0)
    row = rec.view(np.uint8).reshape(2, -1)[1, FLOAT_BLOCK_OFFSET:].view("<f8")
    assert_array_equal(row[FLOAT_SLICES["x_d"]], np.arange(6.0))
    assert_array_equal(row[CONTROLLER_INPUTS][12:18], np.arange(6.0))
    assert_array_equal(row[spans["thrust_current"]][8:], -np.arange(8.0))
    assert_array_equal(row[spans["command"]], 1500.0 + np.arange(8.0))


def test_a_bad_layout_fails_at_import_even_under_python_O(tmp_path):
    """The check is a call, not an ``assert``: ``python -O`` keeps it."""
    from co_sim.log import step_layout

    source = Path(step_layout.__file__).read_text(encoding="utf-8")
    in_order = '    ("x_d", "float64", 6),\n    ("x_d_dot", "float64", 6),\n'
    swapped = '    ("x_d_dot", "float64", 6),\n    ("x_d", "float64", 6),\n'
    assert source.count(in_order) == 1
    module = tmp_path / "swapped_layout.py"
    module.write_text(source.replace(in_order, swapped), encoding="utf-8")
    root = str(Path(step_layout.__file__).resolve().parents[2])
    env = {**os.environ, "PYTHONPATH": root}
    for flags in ([], ["-O"]):
        done = subprocess.run(
            [sys.executable, *flags, str(module)],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        assert done.returncode == 1, done.stderr
        assert "co_sim.errors.LogError" in done.stderr and "packed fast path" in done.stderr
    assert subprocess.run([sys.executable, "-O", step_layout.__file__], env=env).returncode == 0


# --- the Foxglove layout of any vehicle --------------------------------------------------
@pytest.mark.parametrize(
    ("source", "series"),
    [([], 8), (["--vehicle", "bluerov2_heavy"], 8), (["--vehicle", str(HEXA)], 6)],
)
def test_the_foxglove_layout_has_a_series_per_thruster(tmp_path, source, series):
    out = tmp_path / "layout.json"
    assert main(["log", "layout", "-o", str(out), *source]) == 0
    panels = json.loads(out.read_text())["configById"]
    for panel in ("Plot!thrust", "Plot!command", "Plot!current", "Plot!psi"):
        paths = [p["value"] for p in panels[panel]["paths"]]
        assert len(paths) == series and paths[-1].endswith(f"[{series - 1}]")
    assert panels["Plot!thrust"]["paths"][-1]["label"] == f"F{series}"
    # each thruster's command (the plant's input: PWM us on a curve) beside its thrust
    assert panels["Plot!command"]["paths"][-1] == {
        **panels["Plot!thrust"]["paths"][-1],
        "value": f"/odin/step.command[{series - 1}]",
        "label": f"u{series}",
    }
    shipped = json.loads(FOXGLOVE_LAYOUT.read_text())["configById"]
    if series == 8:  # ODIN's count: the shipped file's panels as they are, the plan added
        assert {k: v for k, v in panels.items() if k in shipped} == shipped
    assert set(panels) == set(shipped) | {PLAN_3D_PANEL, PLAN_PLOT_PANEL}


def _panels_in(tree) -> list[str]:
    if isinstance(tree, str):
        return [tree]
    return _panels_in(tree["first"]) + _panels_in(tree["second"])


@pytest.mark.parametrize("source", [[], ["--vehicle", str(HEXA)]])
def test_the_foxglove_layout_has_a_plan_view(tmp_path, source):
    """A 3D panel looking straight down (orthographic) at the world frame with the scene
    (a mission's path and waypoints), and the track as north against east, both placed
    in the layout's tree beside every panel it had."""
    out = tmp_path / "layout.json"
    assert main(["log", "layout", "-o", str(out), *source]) == 0
    layout = json.loads(out.read_text())
    placed = _panels_in(layout["layout"])
    assert sorted(placed) == sorted(layout["configById"])
    assert {PLAN_3D_PANEL, PLAN_PLOT_PANEL} <= set(placed)
    plan = layout["configById"][PLAN_3D_PANEL]
    assert plan["cameraState"]["phi"] == 0 and plan["cameraState"]["perspective"] is False
    assert plan["followTf"] == "world" and plan["followMode"] == "follow-none"
    assert plan["topics"]["/odin/scene"]["visible"] is True
    track = layout["configById"][PLAN_PLOT_PANEL]
    assert track["xAxisVal"] == "custom"
    assert track["xAxisPath"]["value"] == "/odin/step.eta_true[1]"  # east across
    assert [p["value"] for p in track["paths"]] == ["/odin/step.eta_true[0]"]  # north up
