"""Replay and log tools: bit-exact verification, what-if, recovery, export, bad input."""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from numpy.testing import assert_allclose

from co_sim.cli import main
from co_sim.log import STEP_FIELDS, STEP_TOPIC, decode_step, encode_step, read_run_log
from co_sim.log.ros2 import decode_message
from co_sim.log.tools import first_message_difference
from co_sim.run.master import simulate
from co_sim.run.provenance import linear_algebra_build
from co_sim.run.replay import replay_commands
from co_sim.scenario.build import build_controller
from co_sim.scenario.spec import builtin_scenario, scenario_from_dict


@pytest.fixture(scope="module")
def logs(fmu_env, tmp_path_factory):
    out = tmp_path_factory.mktemp("logs")
    paths = {}
    for name in ("case1", "case2"):
        assert main(["run", name, "--out", str(out / name), "--no-figures"]) == 0
        paths[name] = out / name / "log.mcap"
    return paths


def _rewrite(src, dst, edit):
    """Copy a log record by record, passing each step payload through ``edit(k, data)``."""
    with open(src, "rb") as f, open(dst, "wb") as g:
        reader = make_reader(f)
        summary = reader.get_summary()
        w = Writer(g, compression=CompressionType.ZSTD)
        w.start()
        schema_ids = {
            sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()
        }
        channel_ids = {
            cid: w.register_channel(c.topic, c.message_encoding, schema_ids[c.schema_id])
            for cid, c in summary.channels.items()
        }
        for record in reader.iter_metadata():
            w.add_metadata(record.name, dict(record.metadata))
        for _, channel, m in reader.iter_messages():
            data = m.data
            if channel.topic == STEP_TOPIC:
                data = edit(m.sequence, data)
            w.add_message(channel_ids[channel.id], m.log_time, data, m.publish_time, m.sequence)
        w.finish()


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_verify_passes_on_fresh_logs(logs, capsys, name):
    assert main(["replay", str(logs[name]), "--verify"]) == 0
    assert "all 3000 commands reproduced bit for bit" in capsys.readouterr().out


@pytest.mark.parametrize("step", [0, 777, 1500])
def test_verify_fails_at_exactly_the_edited_step(logs, tmp_path, capsys, step):
    def edit(k, data):
        if k != step:
            return data
        record = decode_step(data, 8)
        record.eta_meas[1] += 1e-4  # one measured coordinate, 0.1 mm
        values = []
        for field, _, count in STEP_FIELDS:
            v = getattr(record, field)
            values.extend([v] if count == 1 else list(v))
        return encode_step(*values)

    edited = tmp_path / "edited.mcap"
    _rewrite(logs["case2"], edited, edit)
    assert main(["replay", str(edited), "--verify"]) == 1
    err = capsys.readouterr().err
    assert f"MISMATCH at step {step} " in err
    assert "thrust_cmd[" in err


def test_what_if_allocator_matches_recomputation_from_csv(logs, tmp_path):
    out = tmp_path / "whatif"
    assert main(["replay", str(logs["case2"]), "--allocator", "box_qp", "--out", str(out)]) == 0
    comparison = json.loads((out / "comparison.json").read_text())
    csv_dir = tmp_path / "csv"
    assert main(["log", "export", str(logs["case2"]), "--csv", str(csv_dir)]) == 0
    with open(csv_dir / "odin_step.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3000

    def col(base, n):
        return np.array([[float(r[f"{base}_{i}"]) for i in range(1, n + 1)] for r in rows])

    logged = col("thrust_cmd", 8)
    assert_allclose(
        comparison["original"]["thrust_peak_N"], np.max(np.abs(logged), axis=0), rtol=1e-12
    )
    assert_allclose(
        comparison["original"]["thrust_rms_N"], np.sqrt(np.mean(logged**2, axis=0)), rtol=1e-12
    )
    # the what-if: a fresh controller with box_qp on the CSV's measurement stream
    scenario = scenario_from_dict(read_run_log(logs["case2"]).run["scenario"])
    controller_spec = scenario.controller.model_dump(mode="json") | {"allocator": "box_qp"}
    controller = build_controller(scenario.with_overrides(controller=controller_spec))
    eta, nu = col("eta_meas", 6), col("nu_meas", 6)
    x_d, x_d_dot, x_d_ddot = col("x_d", 6), col("x_d_dot", 6), col("x_d_ddot", 6)
    psi = col("psi", 8)
    cmds = np.array(
        [
            controller.step(
                float(r["t"]), eta[k], nu[k], x_d[k], x_d_dot[k], x_d_ddot[k], psi[k]
            ).thrust_cmd
            for k, r in enumerate(rows)
        ]
    )
    assert_allclose(
        comparison["what_if"]["thrust_peak_N"], np.max(np.abs(cmds), axis=0), rtol=1e-12
    )
    assert_allclose(
        comparison["what_if"]["thrust_rms_N"], np.sqrt(np.mean(cmds**2, axis=0)), rtol=1e-12
    )
    assert np.max(np.abs(cmds)) <= 40.0 + 1e-9
    assert (out / "comparison_thrust.png").stat().st_size > 10_000


def test_log_info(logs, capsys):
    assert main(["log", "info", str(logs["case2"]), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["scenario"] == "case2"
    assert info["status"] == "completed"
    assert info["topics"]["/odin/step"] == 3000
    assert info["linear_algebra"] == linear_algebra_build()
    assert info["duration_s"] == pytest.approx(30.0, abs=1e-9)
    assert main(["log", "info", str(logs["case2"])]) == 0
    text = capsys.readouterr().out
    build = linear_algebra_build()
    assert f"with numpy {build['numpy']} on {build['blas']}" in text


def test_export_columns_and_exact_values(logs, tmp_path):
    out = tmp_path / "csv"
    assert main(["log", "export", str(logs["case1"]), "--csv", str(out)]) == 0
    with open(out / "odin_step.csv", newline="") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames
        first = next(reader)
    assert header[:4] == ["log_time_ns", "step", "t", "eta_true_1"]
    assert "thrust_cmd_8" in header and "held_dofs_6" in header
    log = read_run_log(logs["case1"])
    assert float(first["eta_meas_3"]) == log.steps["eta_meas"][0, 2]  # repr round-trips
    assert (out / "tf.csv").exists()
    # a second export refuses to overwrite
    assert main(["log", "export", str(logs["case1"]), "--csv", str(out)]) == 2


def test_sigkill_run_is_recovered(fmu_env, tmp_path):
    """A run killed mid-way loses at most the second that was not yet flushed."""
    out = tmp_path / "killed"
    env = dict(os.environ)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "co_sim.cli",
            "run",
            "case2",
            "--plant",
            "python",
            "--out",
            str(out),
            "--no-figures",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    log = out / "log.mcap.part"  # a running log's name, kept by a killed run
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            if log.exists() and log.stat().st_size > 60_000:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    size_at_kill = log.stat().st_size
    # the cut-off log is refused by the indexed reader, with advice
    assert main(["log", "info", str(log)]) == 2
    recovered = tmp_path / "recovered.mcap"
    assert main(["log", "recover", str(log), "-o", str(recovered)]) == 0
    assert log.stat().st_size == size_at_kill  # the source is left as it was
    with open(recovered, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None  # fully indexed
        steps = [m.sequence for _, _, m in reader.iter_messages(topics=[STEP_TOPIC])]
    assert len(steps) >= 200
    assert steps == list(range(len(steps)))
    # everything flushed was recovered: whole seconds of 100 steps
    assert len(steps) % 100 == 0
    # what was lost is at most the chunk in progress: less than one second's bytes on disk
    per_second = size_at_kill / (len(steps) / 100 + 1)
    assert size_at_kill - recovered.stat().st_size < 2 * per_second
    assert read_run_log(recovered).run["scenario"]["name"] == "case2"


@pytest.mark.parametrize("kind", ["not_mcap", "no_run", "other_version", "truncated", "missing"])
def test_bad_logs_exit_2_with_a_clear_message(logs, tmp_path, capsys, kind):
    path = tmp_path / "bad.mcap"
    if kind == "not_mcap":
        path.write_text("hello")
        expected = "is not an MCAP file (no MCAP magic at its start)"
    elif kind == "truncated":
        data = logs["case1"].read_bytes()
        path.write_bytes(data[: len(data) // 2])
        expected = "log recover"
    elif kind == "missing":
        expected = "does not exist"
    else:
        with open(path, "wb") as f:
            w = Writer(f)
            w.start()
            if kind == "other_version":
                w.add_metadata("run", {"log_format_version": "99"})
            w.finish()
        expected = "no 'run' metadata" if kind == "no_run" else "log format version 99"
    before = path.read_bytes() if path.exists() else None
    assert main(["replay", str(path), "--verify"]) == 2
    err = capsys.readouterr().err
    assert expected in err
    assert "Traceback" not in err
    if before is not None:
        assert path.read_bytes() == before


def test_scene_update_marks_faulty_thrusters(logs):
    with open(logs["case2"], "rb") as f:
        reader = make_reader(f)
        scenes = [
            (m.log_time, decode_message(s, c, m.data))
            for s, c, m in reader.iter_messages(topics=["/odin/scene"])
        ]
    assert [t for t, _ in scenes] == [0, 12_000_000_000]
    red = {"r": 0.9, "g": 0.1, "b": 0.1, "a": 1.0}
    before, after = (scene["entities"][0]["spheres"][1:] for _, scene in scenes)
    assert [s["color"] == red for s in before] == [False] * 8
    assert [s["color"] == red for s in after] == [True] + [False] * 6 + [True]
    assert scenes[0][1]["entities"][0]["frame_id"] == "odin"


def test_foxglove_layout_refers_to_logged_fields(logs, tmp_path):

    out = tmp_path / "layout.json"
    assert main(["log", "layout", "-o", str(out)]) == 0
    layout = json.loads(out.read_text())
    counts = {name: count for name, _, count in STEP_FIELDS}
    topics = set(read_run_log(logs["case1"]).topics)
    paths = [p["value"] for cfg in layout["configById"].values() for p in cfg.get("paths", [])]
    assert len(paths) >= 20
    for value in paths:
        topic, field, index = re.fullmatch(r"(/[\w/]+)\.(\w+)\[(\d+)\]", value).groups()
        assert topic in topics
        assert int(index) < counts[field]
    assert "/odin/scene" in layout["configById"]["3D!odin"]["topics"]
    assert main(["log", "layout", "-o", str(out)]) == 2  # never overwrites


def test_closed_loop_rerun_reproduces_the_log(logs, tmp_path, capsys):
    out = tmp_path / "again"
    assert main(["replay", str(logs["case1"]), "--closed-loop", "--out", str(out)]) == 0
    report = json.loads((out / "closed_loop.json").read_text())
    assert report["identical"] is True
    assert report["bytes_identical"] is True


# --- the coupling a log was run with ---------------------------------------------------


def _libcosim_problem() -> str | None:
    try:
        from co_sim.run.libcosim import load_libcosim

        load_libcosim()
    except Exception as exc:  # noqa: BLE001 - any failure means the master is unavailable here
        return str(exc)
    return None


def _detector_case2(duration_s: float = 14.0):
    """Case 2 with the current-based detector, cut after the fault and its detection."""
    scenario = builtin_scenario("case2")
    controller = scenario.controller.model_dump(mode="json") | {"fault_belief": "detector"}
    return scenario.with_overrides(controller=controller, duration_s=duration_s)


@pytest.fixture(scope="module")
def delayed_logs(plant_fmu2, tmp_path_factory):
    """Native logs of detector Case 2 with each command delay, and their delays."""
    out = tmp_path_factory.mktemp("delayed")
    paths = {}
    for delay in (0, 1):
        paths[delay] = out / f"delay{delay}.mcap"
        result = simulate(
            _detector_case2(), fmu_path=plant_fmu2, log_path=paths[delay], command_delay_steps=delay
        )
        assert result.completed
    return paths


@pytest.mark.parametrize("delay", [0, 1])
def test_detector_replay_pairs_each_current_with_the_logged_delay(delayed_logs, delay):
    log = read_run_log(delayed_logs[delay])
    assert log.command_delay_steps == delay
    assert ("command_delay_steps" in log.run) == (delay == 1)  # absent: no delay (older logs)
    result = replay_commands(log, use_logged_psi=False, verify=True)
    assert result.mismatch is None and result.error is None
    assert result.steps == log.n_steps == 1400
    # the other pairing is wrong: the detector declares a healthy thruster failed
    log.run["command_delay_steps"] = 1 - delay
    wrong = replay_commands(log, use_logged_psi=False, verify=True)
    assert wrong.mismatch is not None and wrong.mismatch.field == "psi"
    assert wrong.mismatch.t < 12.0  # before the real fault: a false declaration


def test_closed_loop_rerun_honours_a_native_log_delay(fmu_env, delayed_logs, tmp_path, capsys):
    out = tmp_path / "again"
    assert main(["replay", str(delayed_logs[1]), "--closed-loop", "--out", str(out)]) == 0
    report = json.loads((out / "closed_loop.json").read_text())
    assert report["command_delay_steps"] == 1 and report["master"] == "native"
    assert report["identical"] is True and report["bytes_identical"] is True


@pytest.fixture(scope="module")
def libcosim_case2(fmu_env, tmp_path_factory):
    """``ftc-cosim run case2 --master libcosim`` and the closed-loop re-run of its log."""
    problem = _libcosim_problem()
    if problem is not None:
        pytest.skip(f"libcosimpy cannot be used on this platform: {problem}")
    out = tmp_path_factory.mktemp("libcosim")
    argv = ["run", "case2", "--master", "libcosim", "--no-figures", "--out", str(out / "run")]
    assert main(argv) == 0
    log = out / "run" / "log.mcap"
    code = main(["replay", str(log), "--closed-loop", "--out", str(out / "again")])
    return log, code, out / "again"


def test_closed_loop_rerun_of_a_libcosim_log_gives_its_messages(libcosim_case2):
    from log_digests import masked_log_digest

    log, code, again = libcosim_case2
    assert code == 0
    report = json.loads((again / "closed_loop.json").read_text())
    assert report["master"] == "libcosim" and report["command_delay_steps"] == 1
    assert report["identical"] is True and report["messages_identical"] is True
    assert report["steps_new"] == report["steps_old"] == 3000
    # every byte but the FMUs' build-dependent hashes in the run record
    assert masked_log_digest(again / "log.mcap") == masked_log_digest(log)


def test_verify_passes_on_a_libcosim_log(libcosim_case2, capsys):
    log, _, _ = libcosim_case2
    capsys.readouterr()
    assert main(["replay", str(log), "--verify"]) == 0
    assert "all 3000 commands reproduced bit for bit" in capsys.readouterr().out


def test_message_comparison_names_the_first_difference(logs, tmp_path):
    def edit(k, data):
        return data if k != 123 else data[:-1] + bytes([data[-1] ^ 1])

    edited = tmp_path / "edited.mcap"
    _rewrite(logs["case1"], edited, edit)
    assert first_message_difference(logs["case1"], logs["case1"]) is None
    difference = first_message_difference(logs["case1"], edited)
    assert difference is not None
    assert re.fullmatch(r"message \d+: /odin/step at 1230000000 ns against other data", difference)


# --- what-if gains: --gains and --zeta as --ki, one value or six ---------------------------
@pytest.fixture(scope="module")
def short_log(fmu_env, tmp_path_factory):
    """A 2 s Case 2 log (200 steps): enough commands for a what-if to differ."""
    out = tmp_path_factory.mktemp("short") / "case2"
    assert main(["run", "case2", "--duration", "2", "--out", str(out), "--no-figures"]) == 0
    return out / "log.mcap"


def _what_if(log, tmp_path, *options) -> dict:
    out = tmp_path / "what_if"
    assert main(["replay", str(log), *options, "--out", str(out)]) == 0
    return json.loads((out / "comparison.json").read_text())


@pytest.mark.parametrize(
    ("words", "wn"),
    [
        (["3"], [3.0] * 6),
        (["3", "3", "3", "1", "1", "1"], [3.0, 3.0, 3.0, 1.0, 1.0, 1.0]),
        (["3,3,3,1,1,1"], [3.0, 3.0, 3.0, 1.0, 1.0, 1.0]),  # the older spelling
        (["3,3", "3", "1,1,1"], [3.0, 3.0, 3.0, 1.0, 1.0, 1.0]),
    ],
    ids=["one", "six", "commas", "mixed"],
)
def test_what_if_gains_take_one_value_or_six(short_log, tmp_path, words, wn):
    comparison = _what_if(short_log, tmp_path, "--gains", *words)
    assert comparison["original"]["controller"]["wn"] == [2.0, 2.0, 2.0, 10.0, 10.0, 10.0]
    assert comparison["what_if"]["controller"]["wn"] == wn
    assert comparison["what_if"]["controller"]["zeta"] == [1.0] * 6
    # the what-if ran with those gains: its commands are not the logged ones
    assert not np.allclose(
        comparison["what_if"]["thrust_rms_N"], comparison["original"]["thrust_rms_N"], rtol=1e-6
    )


def test_what_if_gains_spelled_with_spaces_or_commas_give_one_comparison(short_log, tmp_path):
    spaced = _what_if(short_log, tmp_path / "a", "--gains", "3", "3", "3", "1", "1", "1")
    commas = _what_if(short_log, tmp_path / "b", "--gains", "3,3,3,1,1,1")
    assert spaced["what_if"] == commas["what_if"]


@pytest.mark.parametrize(
    ("words", "differs"),
    [(["0.9"], True), (["1"], False), (["1", "1", "1", "1", "1", "1"], False)],
    ids=["0.9", "logged-1", "logged-six"],
)
def test_what_if_damping_changes_the_commands(short_log, tmp_path, words, differs):
    comparison = _what_if(short_log, tmp_path, "--zeta", *words)
    assert comparison["what_if"]["controller"]["zeta"] == [float(words[0])] * 6
    what_if, logged = comparison["what_if"], comparison["original"]
    for key in ("thrust_peak_N", "thrust_rms_N"):
        # the logged zeta reproduces the logged commands; 0.9 does not
        assert np.allclose(what_if[key], logged[key], rtol=1e-12, atol=0) is not differs


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--gains", "0"], "argument --gains: --gains must be finite and > 0, got 0"),
        (["--gains", "x"], "argument --gains: 'x' is not a number"),
        (["--gains", "2,x"], "argument --gains: 'x' is not a number"),
        (["--gains", "2,,2"], "argument --gains: '2,,2' has an empty value between commas"),
        (["--zeta", "inf"], "argument --zeta: --zeta must be finite and > 0, got inf"),
        (["--zeta", "-1"], "argument --zeta: --zeta must be finite and > 0, got -1"),
        (
            ["--gains", "1", "2"],
            "replay: error: --gains takes one value or six (x, y, z, roll, pitch, yaw), got 2",
        ),
        (
            ["--zeta", "1,1,1", "1"],
            "replay: error: --zeta takes one value or six (x, y, z, roll, pitch, yaw), got 4",
        ),
    ],
)
def test_bad_what_if_gains_exit_2_naming_the_option(short_log, tmp_path, capsys, options, message):
    out = tmp_path / "what_if"
    capsys.readouterr()
    try:
        code = main(["replay", str(short_log), *options, "--out", str(out)])
    except SystemExit as exc:  # refused while parsing
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    "options",
    [["--gains", "3", "3", "3", "10", "10", "10"], ["--allocator", "box_qp"]],
    ids=["gains", "allocator"],
)
def test_closed_loop_what_if_re_simulates_the_changed_scenario(short_log, tmp_path, options):
    out = tmp_path / "closed"
    # a what-if differs by design: exit 0 once it ran every step
    assert main(["replay", str(short_log), "--closed-loop", *options, "--out", str(out)]) == 0
    report = json.loads((out / "closed_loop.json").read_text())
    assert report["what_if"] is True and report["steps_new"] == report["steps_old"] == 200
    rerun = read_run_log(out / "log.mcap").run["scenario"]["controller"]
    if options[0] == "--gains":
        assert rerun["wn"] == [3.0, 3.0, 3.0, 10.0, 10.0, 10.0]
        assert report["position_error"]["new"] != report["position_error"]["old"]
    else:
        assert rerun["allocator"] == "box_qp"


def test_what_if_statistics_use_the_controllers_own_limit(fmu_env, tmp_path):
    # Case 2 on the box-constrained allocator held to 12 N: the logged commands stay
    # within it and reach it; against ODIN's 40 N they would never be "at the limit".
    scenario = builtin_scenario("case2")
    controller = {
        **scenario.controller.model_dump(mode="json"),
        "allocator": "box_qp",
        "thrust_limit_N": 12.0,
    }
    scenario = scenario.with_overrides(controller=controller, duration_s=3.0)
    log = tmp_path / "log.mcap"
    simulate(scenario, fmu_path=None, plant="python", log_path=log)
    comparison = _what_if(log, tmp_path, "--zeta", "1")
    logged = comparison["original"]
    assert max(logged["thrust_peak_N"]) == pytest.approx(12.0, rel=1e-9)
    assert logged["saturation_time_s"] > 0.0
    assert comparison["what_if"]["saturation_time_s"] == logged["saturation_time_s"]


def test_what_if_on_a_log_without_steps_reports_none(fmu_env, tmp_path, capsys):
    log = tmp_path / "log.mcap"
    simulate(builtin_scenario("case1"), plant="python", fmu_path=None, log_path=log,
             stop=lambda k, t: True)  # fmt: skip
    assert read_run_log(log).n_steps == 0
    comparison = _what_if(log, tmp_path, "--gains", "3")
    assert comparison["steps"] == 0
    for side in ("original", "what_if"):
        assert comparison[side]["thrust_peak_N"] is None
        assert comparison[side]["saturation_time_s"] == 0.0
    assert "Traceback" not in capsys.readouterr().err
