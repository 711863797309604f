"""The MCAP step record: its CDR layout, Foxglove-readable schemas, the writer."""

import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Schema
from numpy.testing import assert_array_equal

from co_sim.errors import LogError
from co_sim.log.mcap_log import (
    STEP_DTYPE,
    STEP_FIELDS,
    STEP_SCHEMA,
    STEP_SCHEMA_NAME,
    STEP_TOPIC,
    TF_TOPIC,
    RunLogWriter,
    _quaternion_zyx,
    decode_step,
    encode_step,
    new_step_records,
    read_run_log,
    step_messages,
)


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
    record = decode_step(encode_step(*values))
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
    ours = decode_step(data)
    for name, _, count in STEP_FIELDS:
        theirs = getattr(decoded, name)
        if count == 1:
            assert theirs == getattr(ours, name)
        else:
            assert_array_equal(np.asarray(list(theirs)), getattr(ours, name))


def test_decode_rejects_foreign_bytes():
    with pytest.raises(LogError, match=r"does not match odin_msgs/msg/Step"):
        decode_step(b"\x00\x01\x00\x00" + b"\x00" * 10)


def _records(rng, n):
    """``n`` step records of random values (row ``k`` holds step ``k``)."""
    payload = b"".join(encode_step(*_values(rng, k)) for k in range(n))
    messages = np.frombuffer(payload, dtype=STEP_DTYPE)
    records = new_step_records(n)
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
    log = RunLogWriter(path, {"log_format_version": 1, "scenario": {"name": "t"}}, period_ns)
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
    with pytest.raises(FileExistsError):
        RunLogWriter(path, {}, 10_000_000).open()
    assert path.read_text() == "precious"


def test_tf_messages_are_valid_json_frame_transforms(tmp_path):
    path = tmp_path / "log.mcap"
    _write_log(path, n=20)
    with open(path, "rb") as f:
        reader = make_reader(f)
        msgs = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=[TF_TOPIC])]
    assert msgs[0]["parent_frame_id"] == "world"
    assert msgs[1]["child_frame_id"] == "odin"
    q = msgs[1]["rotation"]
    assert abs(sum(v * v for v in q.values()) - 1.0) < 1e-12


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
def test_formatted_tf_reads_back_as_exactly_the_pose(tmp_path, eta):
    """The hand-formatted /tf pose is a foxglove.FrameTransform in JSON (the fields
    json.dumps would write, in its order) whose numbers are exactly the pose (an
    integral value such as 0.0 is written as the JSON number 0)."""
    path = tmp_path / "log.mcap"
    log = RunLogWriter(path, {"log_format_version": 1}, 10_000_000).open()
    records = _records(np.random.default_rng(0), 6)
    records["eta_true"][5] = eta
    try:
        log.write_steps(records, 6)
    finally:
        log.close()
    with open(path, "rb") as f:
        msgs = [m.data for _, _, m in make_reader(f).iter_messages(topics=[TF_TOPIC])]
    decoded = json.loads(msgs[2])  # world -> ned, then the poses of steps 0 and 5
    expected = {
        "timestamp": {"sec": 0, "nsec": 50_000_000},
        "parent_frame_id": "ned",
        "child_frame_id": "odin",
        "translation": dict(zip("xyz", eta[:3], strict=True)),
        "rotation": dict(zip("xyzw", _quaternion_zyx(*eta[3:]), strict=True)),
    }
    assert decoded == expected  # exactly the pose: 17 significant digits read back exact
    # the fields in json.dumps's order
    assert list(decoded) == list(expected)
    for key in ("timestamp", "translation", "rotation"):
        assert list(decoded[key]) == list(expected[key])
