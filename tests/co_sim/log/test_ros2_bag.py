"""Run logs are ROS 2 bags (issue 25, SPEC sec. 12), read by ROS 2's own tools.

A log of format version 3 has the MCAP header profile ``ros2`` and every channel ``cdr``
with a ``ros2msg`` schema. ``rosbags`` (``AnyReader``, which registers each channel's
types from the log's own schema text) and mcap-ros2-support's decoder read every message
of a Case 2 log; the values are those the step layout holds. Logs of the older layouts
(JSON ``/tf``, ``/odin/scene``, ``/odin/fdi``, an empty profile) are written here by hand
and still read. A mission's path and waypoints are in the scene, its block in the
``result`` record; the ``command`` field is logged.

No log digest is pinned here: no test pins a whole log's digest any more (retired at
``1a7a66e``, tests/co_sim/log/test_log_digests.py), and the step-content digests there are
over the fields of format 1, which the ROS 2 bag changes none of.
"""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from numpy.testing import assert_allclose, assert_array_equal

from co_sim.cli import main
from co_sim.errors import LogError
from co_sim.log import FDI_TOPIC, SCENE_TOPIC, STEP_TOPIC, TF_TOPIC, RunLogWriter, read_run_log
from co_sim.log.reader import in_time_order, scan_file
from co_sim.log.ros2 import decode_message
from co_sim.log.scene import MAX_PATH_POINTS, _quaternion_zyx
from co_sim.log.step_layout import layout_for
from co_sim.log.tools import export_csv
from co_sim.run.master import simulate
from co_sim.run.mission_report import mission_report
from co_sim.scenario.build import build_trajectory
from co_sim.scenario.spec import builtin_scenario

PERIOD_NS = 10_000_000


def _detector_case2():
    """Case 2 with the current-based detector (FDI events), cut after the fault."""
    scenario = builtin_scenario("case2")
    controller = scenario.controller.model_dump(mode="json") | {"fault_belief": "detector"}
    return scenario.with_overrides(controller=controller, duration_s=16.0)


@pytest.fixture(scope="module")
def case2_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("bag") / "log.mcap"
    result = simulate(_detector_case2(), plant="python", log_path=path)
    assert result.completed
    return path


def _rosbags_messages(path):
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        assert reader.is2  # a ROS 2 bag
        types = {c.topic: c.msgtype for c in reader.connections}
        decoded = [
            (conn.topic, t, reader.deserialize(raw, conn.msgtype))
            for conn, t, raw in reader.messages()
        ]
    return types, decoded


def test_the_log_is_a_ros2_bag(case2_log):
    scan = scan_file(case2_log)
    assert scan.header.profile == "ros2"
    channels = {c.topic: c for c in scan.channels.values()}
    assert set(channels) == {STEP_TOPIC, TF_TOPIC, SCENE_TOPIC, FDI_TOPIC}
    for channel in channels.values():
        schema = scan.schemas[channel.schema_id]
        assert (channel.message_encoding, schema.encoding) == ("cdr", "ros2msg"), channel.topic
    names = {topic: scan.schemas[c.schema_id].name for topic, c in channels.items()}
    assert names == {
        STEP_TOPIC: "odin_msgs/msg/Step",
        TF_TOPIC: "tf2_msgs/msg/TFMessage",
        SCENE_TOPIC: "foxglove_msgs/msg/SceneUpdate",
        FDI_TOPIC: "odin_msgs/msg/FdiEvent",
    }


def test_rosbags_reads_every_message_as_the_step_layout_holds_it(case2_log):
    log = read_run_log(case2_log)
    types, decoded = _rosbags_messages(case2_log)
    assert types[TF_TOPIC] == "tf2_msgs/msg/TFMessage"
    counts: dict[str, int] = {}
    for topic, _, _ in decoded:
        counts[topic] = counts.get(topic, 0) + 1
    assert counts == log.topics
    steps = [(t, m) for topic, t, m in decoded if topic == STEP_TOPIC]
    assert [t for t, _ in steps] == [k * PERIOD_NS for k in range(log.n_steps)]
    layout = layout_for(log.n_thrusters)
    for name, ros_type, _ in layout.fields:
        got = np.array([getattr(m, name) for _, m in steps])
        want = log.steps[name]
        if ros_type == "float64":  # bit for bit: NaN, signed zeros and all
            assert_array_equal(got.view(np.uint64), want.view(np.uint64), err_msg=name)
        else:
            assert_array_equal(got.astype(np.int64), want.astype(np.int64), err_msg=name)
    # /tf: world -> ned once at t = 0, then the true pose every 50 ms
    tf = [(t, m.transforms) for topic, t, m in decoded if topic == TF_TOPIC]
    (world,) = tf[0][1]
    assert (world.header.frame_id, world.child_frame_id) == ("world", "ned")
    assert (world.transform.rotation.x, world.transform.rotation.w) == (1.0, 0.0)
    for t, (pose,) in tf[1:]:
        k = t // PERIOD_NS
        assert k % 5 == 0
        assert (pose.header.stamp.sec * 10**9 + pose.header.stamp.nanosec) == t
        eta = log.steps["eta_true"][k]
        translation = [pose.transform.translation.x, pose.transform.translation.y]
        translation.append(pose.transform.translation.z)
        assert translation == list(eta[:3])
        r = pose.transform.rotation
        assert [r.x, r.y, r.z, r.w] == list(_quaternion_zyx(*eta[3:]))
    # the scene: the vehicle at t = 0 and at the fault, thrusters 1 and 8 red after it
    scenes = [(t, m) for topic, t, m in decoded if topic == SCENE_TOPIC]
    assert [t for t, _ in scenes] == [0, 12_000_000_000]
    red = [s.color.r == 0.9 for s in scenes[1][1].entities[0].spheres[1:]]
    assert red == [True] + [False] * 6 + [True]
    assert [t.text for t in scenes[0][1].entities[0].texts] == [f"T{i}" for i in range(1, 9)]
    # the detector's events, our own odin_msgs/msg/FdiEvent
    events = [m for topic, _, m in decoded if topic == FDI_TOPIC]
    assert sorted(e.thruster for e in events) == [1, 8]
    assert {(e.mode, e.kind) for e in events} == {(1, "fault_declared")}
    detected = log.result["fault_detected_at_s"]
    for e in events:
        assert_allclose(e.t, detected[e.thruster - 1], rtol=0, atol=1e-9)


def test_mcap_ros2_support_decodes_every_channel(case2_log):
    from mcap_ros2.decoder import DecoderFactory

    log = read_run_log(case2_log)
    with open(case2_log, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages(log_time_order=True))
    assert len(decoded) == sum(log.topics.values())
    steps = [m for _, c, _, m in decoded if c.topic == STEP_TOPIC]
    assert_array_equal([m.step for m in steps], log.steps["step"])
    assert_array_equal(np.array([m.command for m in steps]), log.steps["command"])
    assert_array_equal(np.array([m.thrust_cmd for m in steps]), log.steps["thrust_cmd"])
    topics = {c.topic for _, c, _, _ in decoded}
    assert topics == {STEP_TOPIC, TF_TOPIC, SCENE_TOPIC, FDI_TOPIC}


def test_an_ideal_vehicles_command_is_its_thrust(case2_log):
    log = read_run_log(case2_log)
    assert log.run["log_format_version"] == 3
    assert np.abs(log.steps["thrust_cmd"]).max() > 1.0  # the field is really filled
    assert_array_equal(log.steps["command"], log.steps["thrust_cmd"])


def test_replay_verify_passes_on_the_bag(case2_log, capsys):
    assert main(["replay", str(case2_log), "--verify"]) == 0
    assert "reproduced bit for bit" in capsys.readouterr().out


def test_recover_keeps_the_bag_a_bag(case2_log, tmp_path):
    from rosbags.highlevel import AnyReader

    data = case2_log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    out = tmp_path / "recovered.mcap"
    assert main(["log", "recover", str(cut), "-o", str(out)]) == 0
    assert scan_file(out).header.profile == "ros2"
    with AnyReader([out]) as reader:
        n = sum(1 for _ in reader.messages())
    assert n == sum(read_run_log(out).topics.values())


def test_export_flattens_the_cdr_channels_by_their_fields(case2_log, tmp_path):
    written = {p.name for p in export_csv(case2_log, tmp_path / "csv")}
    assert written == {"odin_step.csv", "tf.csv", "odin_scene.csv", "odin_fdi.csv"}
    step_header = (tmp_path / "csv" / "odin_step.csv").read_text().splitlines()[0].split(",")
    assert [c for c in step_header if c.startswith("command_")] == [
        f"command_{i}" for i in range(1, 9)
    ]
    tf_rows = (tmp_path / "csv" / "tf.csv").read_text().splitlines()
    header = tf_rows[0].split(",")
    assert "transforms.0.transform.translation.x" in header
    assert "transforms.0.header.stamp.nanosec" in header
    log = read_run_log(case2_log)
    x = header.index("transforms.0.transform.translation.x")
    assert float(tf_rows[2].split(",")[x]) == log.steps["eta_true"][0, 0]  # exactly
    fdi = (tmp_path / "csv" / "odin_fdi.csv").read_text().splitlines()
    assert fdi[0] == "log_time_ns,t,thruster,mode,kind"
    assert sorted(row.split(",")[2] for row in fdi[1:]) == ["1", "8"]


# --- a mission in the log -------------------------------------------------------------------
@pytest.fixture(scope="module")
def mission_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("mission") / "log.mcap"
    scenario = builtin_scenario("odin_waypoints").with_overrides(duration_s=6.0)
    result = simulate(scenario, plant="python", log_path=path)
    assert result.completed
    return scenario, result, path


def test_the_scene_draws_the_missions_path_and_waypoints_once(mission_log):
    scenario, result, path = mission_log
    _, decoded = _rosbags_messages(path)
    scenes = [(t, m) for topic, t, m in decoded if topic == SCENE_TOPIC]
    missions = [(t, e) for t, m in scenes for e in m.entities if e.id == "mission"]
    assert len(missions) == 1  # once,
    t, entity = missions[0]
    assert t == 0  # at the start,
    assert entity.frame_id == "ned"  # in the NED frame of eta
    (line,) = entity.lines
    assert line.type == 0  # a line strip
    points = np.array([[p.x, p.y, p.z] for p in line.points])
    # through the sampled reference x_d (the whole run: 600 steps, fewer than the cap)
    trajectory = build_trajectory(scenario)
    assert len(points) == min(scenario.steps, MAX_PATH_POINTS)
    x_d = trajectory.sample(np.arange(scenario.steps) * scenario.control_period_s)[0]
    assert_array_equal(points, x_d[:, :3])
    assert_array_equal(points, result.arrays["x_d"][:, :3])  # the logged reference
    cubes = np.array(
        [[c.pose.position.x, c.pose.position.y, c.pose.position.z] for c in entity.cubes]
    )
    assert_array_equal(cubes, np.asarray(trajectory.waypoints, dtype=float))
    assert len(cubes) == 5


def test_a_long_missions_path_is_thinned_to_the_cap(tmp_path):
    from co_sim.log.scene import mission_scene
    from co_sim.log.schemas import SCENE_UPDATE_SCHEMA, SCENE_UPDATE_SCHEMA_NAME

    path = np.column_stack([np.arange(5001.0), np.zeros(5001), np.ones(5001)])
    schema = type("S", (), {"name": SCENE_UPDATE_SCHEMA_NAME, "encoding": "ros2msg"})()
    schema.data = SCENE_UPDATE_SCHEMA
    channel = type("C", (), {"topic": SCENE_TOPIC, "message_encoding": "cdr"})()
    message = decode_message(schema, channel, mission_scene(0, path, None))
    (line,) = message["entities"][0]["lines"]
    xs = [p["x"] for p in line["points"]]
    assert len(xs) == MAX_PATH_POINTS
    assert (xs[0], xs[-1]) == (0.0, 5000.0)
    assert xs == sorted(xs)
    assert message["entities"][0]["cubes"] == []


def test_the_result_record_carries_the_mission_block(mission_log):
    scenario, result, path = mission_log
    log = read_run_log(path)
    expected = mission_report(scenario, result.arrays, result.steps, build_trajectory(scenario))
    assert log.result["mission"] == json.loads(json.dumps(expected))
    assert log.result["mission"]["kind"] == "waypoints"
    assert result.summary["mission"] == log.result["mission"]


def test_a_run_without_a_mission_draws_none_and_records_none(case2_log):
    log = read_run_log(case2_log)
    assert "mission" not in log.result
    _, decoded = _rosbags_messages(case2_log)
    ids = {e.id for topic, _, m in decoded if topic == SCENE_TOPIC for e in m.entities}
    assert ids == {"odin"}


# --- logs of the older layouts ---------------------------------------------------------------
def _old_layout_log(path, version: int):
    """A log as format 1 or 2 wrote it, with mcap's own Writer: empty profile, the step
    CDR, JSON /tf, /odin/scene and /odin/fdi with JSON schemas."""
    layout = layout_for(8, version)
    records = layout.new_records(4)
    records["step"] = np.arange(4)
    records["t"] = np.arange(4) * 0.01
    records["eta_true"] = np.arange(24.0).reshape(4, 6) / 7.0
    records["thrust_cmd"] = np.arange(32.0).reshape(4, 8) - 3.5
    records["psi"] = 1.0
    step_schema = "\n".join(
        f"{t}{'' if n == 1 else f'[{n}]'} {name}" for name, t, n in layout.fields
    ).encode()
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.LZ4)
        w.start(profile="", library="odin-ftc-cosim")
        sid = w.register_schema("odin_msgs/msg/Step", "ros2msg", step_schema)
        tf_sid = w.register_schema("foxglove.FrameTransform", "jsonschema", b"{}")
        fdi_sid = w.register_schema("odin.FdiEvent", "jsonschema", b"{}")
        scene_sid = w.register_schema("foxglove.SceneUpdate", "jsonschema", b"{}")
        step = w.register_channel(STEP_TOPIC, "cdr", sid)
        tf = w.register_channel(TF_TOPIC, "json", tf_sid)
        fdi = w.register_channel(FDI_TOPIC, "json", fdi_sid)
        scene = w.register_channel(SCENE_TOPIC, "json", scene_sid)
        run = {"scenario": {"name": "old"}, "log_format_version": version}
        w.add_metadata("run", {k: json.dumps(v) for k, v in run.items()})
        pose = {"parent_frame_id": "ned", "translation": {"x": 0.5, "y": 0.0, "z": 1.0}}
        w.add_message(tf, 0, json.dumps(pose).encode(), 0)
        w.add_message(scene, 0, json.dumps({"deletions": [], "entities": []}).encode(), 0)
        event = {"kind": "fault_declared", "mode": 1, "t": 0.01, "thruster": 3}
        w.add_message(fdi, PERIOD_NS, json.dumps(event).encode(), PERIOD_NS)
        for k, message in enumerate(layout.messages(records)):
            w.add_message(step, k * PERIOD_NS, message.tobytes(), k * PERIOD_NS, k)
        w.add_metadata("result", {"status": json.dumps("completed")})
        w.finish()
    return records


@pytest.mark.parametrize("version", [1, 2])
def test_a_log_of_an_older_layout_still_reads(tmp_path, version, capsys):
    path = tmp_path / f"v{version}.mcap"
    records = _old_layout_log(path, version)
    log = read_run_log(path)
    assert log.run["log_format_version"] == version
    assert_array_equal(log.steps["eta_true"], records["eta_true"])
    # before format 3 every vehicle was ideal: its command is its thrust
    assert_array_equal(log.steps["command"], records["thrust_cmd"])
    assert log.topics == {STEP_TOPIC: 4, TF_TOPIC: 1, SCENE_TOPIC: 1, FDI_TOPIC: 1}
    assert main(["log", "info", str(path)]) == 0
    out = tmp_path / "csv"
    assert main(["log", "export", str(path), "--csv", str(out)]) == 0
    tf = (out / "tf.csv").read_text().splitlines()
    assert tf == ["log_time_ns,parent_frame_id,translation.x,translation.y,translation.z",
                  "0,ned,0.5,0.0,1.0"]  # fmt: skip
    fdi = (out / "odin_fdi.csv").read_text().splitlines()
    assert fdi[1] == f"{PERIOD_NS},fault_declared,1,0.01,3"
    step_header = (out / "odin_step.csv").read_text().splitlines()[0]
    assert "command_1" not in step_header  # the columns the log has
    capsys.readouterr()


def test_recover_writes_the_ros2_profile_back(tmp_path):
    """No CRC covers the header: a copy whose profile was lost still reads, and ``log
    recover`` gives it back its ``ros2`` profile (from the run record's version)."""
    path = tmp_path / "log.mcap"
    writer = RunLogWriter(path, {"scenario": {"name": "x"}}, PERIOD_NS).open()
    records = layout_for(8).new_records(2)
    writer.close({"status": "completed"}, records=records, stop=2)
    data = path.read_bytes()
    at = data.index(b"\x04\x00\x00\x00ros2")
    path.write_bytes(data[:at] + b"\x04\x00\x00\x00rps2" + data[at + 8 :])
    assert read_run_log(path).n_steps == 2
    out = tmp_path / "recovered.mcap"
    assert main(["log", "recover", str(path), "-o", str(out)]) == 0
    assert scan_file(out).header.profile == "ros2"


# --- an imported dive is a bag too; its battery is exported ---------------------------------
def test_an_imported_dive_is_a_bag_and_exports_its_battery(tmp_path, capsys):
    from tests.co_sim.log.test_import_dive import PATTERN, _dive_path, _write

    dive = _write(_dive_path(tmp_path, "tlog"), "tlog")
    out = tmp_path / "dive.mcap"
    argv = ["log", "import", str(dive), "--vehicle", "bluerov2_heavy", "-o", str(out)]
    assert main(argv) == 0
    types, decoded = _rosbags_messages(out)
    assert types["/ardusub/battery"] == "odin_msgs/msg/Battery"
    battery = [m for topic, _, m in decoded if topic == "/ardusub/battery"]
    assert len(battery) == len(PATTERN)
    log = read_run_log(out)
    assert_array_equal(log.steps["command"], log.steps["thrust_cmd"])
    # in time order, every message, as rosbags gives them
    scan = scan_file(out)
    times = [m.log_time for _, m in in_time_order(scan.messages())]
    assert [t for _, t, _ in decoded] == times
    csv_dir = tmp_path / "csv"
    assert main(["log", "export", str(out), "--csv", str(csv_dir)]) == 0
    rows = (csv_dir / "ardusub_battery.csv").read_text().splitlines()
    assert rows[0] == "log_time_ns,voltage,current"
    assert len(rows) == 1 + len(PATTERN)
    values = [(float(r.split(",")[1]), float(r.split(",")[2])) for r in rows[1:]]
    assert values == [(m.voltage, m.current) for m in battery]
    capsys.readouterr()


def test_write_timed_steps_places_messages_by_time(tmp_path):
    """The public writer method for steps from outside a run: steps on their own times, a
    message before the steps at or after its time, one chunk per second of the steps."""
    layout = layout_for(8)
    records = layout.new_records(5)
    records["step"] = np.arange(5)
    times = np.array([0, 400, 900, 1_200, 2_500], dtype=np.uint64) * 1_000_000
    path = tmp_path / "timed.mcap"
    schema = b"float64 value"
    writer = RunLogWriter(
        path, {"scenario": {"name": "t"}}, 100_000_000, extra_channels={"/x": ("a/msg/X", schema)}
    )
    writer.open()
    extra = [
        (t, "/x", b"\x00\x01\x00\x00" + struct.pack("<d", t))
        for t in (900_000_000, 1_000_000_000, 3_000_000_000)
    ]
    writer.write_timed_steps(records, times, extra)
    writer.close({"status": "imported"})
    scan = scan_file(path)
    order = [(c.topic, m.log_time) for chunk in scan.chunks for m in chunk.messages for c in
             [scan.channels[m.channel_id]] if c.topic in (STEP_TOPIC, "/x")]  # fmt: skip
    assert order == [
        (STEP_TOPIC, 0),
        (STEP_TOPIC, 400_000_000),
        ("/x", 900_000_000),
        (STEP_TOPIC, 900_000_000),
        ("/x", 1_000_000_000),
        (STEP_TOPIC, 1_200_000_000),
        (STEP_TOPIC, 2_500_000_000),
        ("/x", 3_000_000_000),
    ]
    assert len(scan.chunks) == 3  # seconds 0, 1 and 2 of the steps
    with pytest.raises(LogError, match="no channel is registered for topics"):
        RunLogWriter(tmp_path / "y.mcap", {}, 100_000_000).open().write_timed_steps(
            records, times, [(0, "/nope", b"")]
        )


# --- the command of the Jacobi masters' runs ------------------------------------------------
@pytest.mark.parametrize("master", ["libcosim", "fmpy"])
def test_a_jacobi_masters_log_holds_the_command(fmu_env, tmp_path, master):
    """libcosim's and the SSP master's plant FMU takes the thrust as its command: the log's
    ``command`` is the controller FMU's ``thrust_cmd``, in a ROS 2 bag like the native's."""
    from masters import master_problem

    problem = master_problem(master)
    if problem is not None:
        pytest.skip(problem)
    out = tmp_path / master
    if master == "libcosim":
        argv = ["run", "case1", "--master", "libcosim", "--duration", "0.5"]
    else:  # a package's parameter set is fixed: the whole of Case 1
        package = tmp_path / "case1.ssp"
        assert main(["export-system", "--format", "ssp", "case1", "-o", str(package)]) == 0
        argv = ["run", str(package), "--parameter-set", "case1", "--master", "fmpy"]
    assert main([*argv, "--no-figures", "--out", str(out)]) == 0
    log_path = next(out.rglob("log.mcap"))
    log = read_run_log(log_path)
    assert np.abs(log.steps["thrust_cmd"]).max() > 0.0
    assert_array_equal(log.steps["command"], log.steps["thrust_cmd"])
    types, decoded = _rosbags_messages(log_path)
    assert len(decoded) == sum(log.topics.values())
