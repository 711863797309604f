"""``ftc-cosim log import``: ArduSub dives the tests write, imported into run logs (SPEC sec. 12).

The dives are written by the writers of ``test_import_dive`` (pymavlink's own encoder and
dataflash formats): a known motor pattern on the shipped BlueROV2 Heavy, whose thrusters
1..8 are ArduSub motors 1..8 (its ``ardusub_motor`` keys).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from co_sim.cli import main
from co_sim.errors import VehicleError
from co_sim.log import read_run_log
from co_sim.log.dive_import import BATTERY_TOPIC, IMPORTED_DIVE_SOURCE
from co_sim.scenario.vehicle_file import load_vehicle, vehicle_from_dict
from tests.co_sim.log.test_import_dive import (
    ATTITUDE,
    CHANNEL_OF_MOTOR,
    DEPTH,
    KINDS,
    PATTERN,
    STEP_US,
    _dive_path,
    _write,
)

LIMIT_N = 30.4
"""The shipped Heavy's thrust limit, both ways (its vehicle file)."""


def _import(tmp_path, kind, capsys, *extra):
    dive = _write(_dive_path(tmp_path, kind), kind)
    out = tmp_path / f"{kind}.mcap"
    code = main(["log", "import", str(dive), "--vehicle", "bluerov2_heavy", "-o", str(out), *extra])
    return code, out, capsys.readouterr()


@pytest.mark.parametrize("kind", KINDS)
def test_a_known_motor_pattern_imports_to_the_known_thrusts(tmp_path, capsys, kind):
    code, out, printed = _import(tmp_path, kind, capsys)
    assert code == 0, printed.err
    assert "linear map" in printed.out
    assert printed.err == ""  # a clean log: no warning
    log = read_run_log(out)
    assert log.run["source"] == IMPORTED_DIVE_SOURCE
    assert log.run["dive"]["thrust_model"] == "linear map"
    assert log.run["dive"]["motor_channels"] == {str(m): c for m, c in CHANNEL_OF_MOTOR.items()}
    # by hand: a positive ArduSub output pushes along -d_k, every limit is 30.4 N
    assert_allclose(log.steps["thrust_cmd"], -LIMIT_N * PATTERN, rtol=0, atol=1e-12)
    assert_allclose(log.steps["thrust"], -LIMIT_N * PATTERN, rtol=0, atol=1e-12)
    # the log's own samples, t = 0 at the first: 100 ms apart
    assert_allclose(log.steps["t"], np.arange(len(PATTERN)) * STEP_US / 1e6, rtol=0, atol=1e-12)
    eta = log.steps["eta_true"]
    assert np.isnan(eta[:, :2]).all()  # no position in an ArduSub log
    assert_allclose(eta[:, 2], DEPTH, rtol=1e-6)
    assert_allclose(eta[:, 3:], ATTITUDE, rtol=1e-6, atol=1e-7)
    assert np.isnan(log.steps["nu_true"]).all()
    assert_array_equal(log.steps["saturated"], np.any(np.abs(PATTERN) >= 1.0, axis=1))
    assert log.topics["/odin/step"] == len(PATTERN)
    assert log.topics[BATTERY_TOPIC] == len(PATTERN)
    assert log.result["status"] == "imported"


T200_PWM_THRUST = (
    (1100, -39.91), (1140, -35.89), (1180, -29.32), (1220, -24.03), (1260, -19.02),
    (1300, -14.12), (1340, -10.00), (1380, -6.37), (1420, -3.14), (1460, -0.69),
    (1468, -0.39), (1472, 0.00), (1528, 0.00), (1532, 0.39), (1540, 0.78), (1580, 3.92),
    (1620, 8.04), (1660, 12.55), (1700, 17.85), (1740, 23.83), (1780, 30.50),
    (1820, 37.46), (1860, 45.60), (1900, 51.48),
)  # fmt: skip
"""SPEC sec. 10's T200 at 16 V, (PWM us, thrust N), written here for an independent check."""


@pytest.mark.parametrize("kind", KINDS)
def test_a_dive_on_t200_curves_gives_each_outputs_pwm_and_the_curves_thrust(
    tmp_path, capsys, kind
):
    """On bluerov2_heavy_t200 an output u is the PWM 1500 + 400 (-u) us along +d_k (ArduSub
    pushes along -d_k), and the thrust is the measured curve's at it: the deadband gives
    exactly 0 N, reverse is weaker than forward (np.interp on SPEC's table here)."""
    dive = _write(_dive_path(tmp_path, kind), kind)
    out = tmp_path / f"{kind}.mcap"
    args = ["log", "import", str(dive), "--vehicle", "bluerov2_heavy_t200", "-o", str(out)]
    assert main(args) == 0
    assert "thruster curve" in capsys.readouterr().out
    log = read_run_log(out)
    assert log.run["dive"]["thrust_model"] == "thruster curve"
    pwm = 1500.0 - 400.0 * np.clip(PATTERN, -1.0, 1.0)
    assert_allclose(log.steps["command"], pwm, rtol=0, atol=1e-9)
    table = np.array(T200_PWM_THRUST, dtype=float)
    expected = np.interp(pwm, table[:, 0], table[:, 1])
    assert_allclose(log.steps["thrust"], expected, rtol=1e-12, atol=1e-12)
    assert_allclose(log.steps["thrust_cmd"], expected, rtol=1e-12, atol=1e-12)
    inside = (pwm > 1472.0) & (pwm < 1528.0)
    assert inside.any() and np.all(log.steps["thrust"][inside] == 0.0)
    # the what-if takes its wrench from these thrusts: full forward is +51.48 N, not 30.4 N
    assert np.max(log.steps["thrust"]) > LIMIT_N or np.min(log.steps["thrust"]) < -LIMIT_N


@pytest.mark.parametrize("kind", KINDS)
def test_log_info_and_export_read_an_imported_dive(tmp_path, capsys, kind):
    code, out, _ = _import(tmp_path, kind, capsys)
    assert code == 0
    assert main(["log", "info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "imported ArduSub dive" in text and "not a simulation" in text
    assert main(["log", "info", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (info["source"], info["steps"], info["status"]) == (IMPORTED_DIVE_SOURCE, 7, "imported")
    assert info["duration_s"] == pytest.approx(0.6, abs=1e-12)
    assert main(["log", "export", str(out), "--csv", str(tmp_path / "csv")]) == 0
    rows = (tmp_path / "csv" / "odin_step.csv").read_text().splitlines()
    assert len(rows) == 1 + len(PATTERN)


def test_the_installed_command_imports_a_tlog(tmp_path):
    exe = shutil.which("ftc-cosim", path=os.path.dirname(sys.executable)) or shutil.which(
        "ftc-cosim"
    )
    assert exe is not None
    dive = _write(tmp_path / "dive.tlog", "tlog")
    out = tmp_path / "dive.mcap"
    argv = [exe, "log", "import", str(dive), "--vehicle", "bluerov2_heavy", "-o", str(out)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert "linear map" in done.stdout
    info = subprocess.run(
        [exe, "log", "info", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert info.returncode == 0, info.stderr
    assert json.loads(info.stdout)["steps"] == len(PATTERN)


def _six_thruster_tlog(path: Path) -> Path:
    six = {m: c for m, c in CHANNEL_OF_MOTOR.items() if m <= 6}
    return _write(path / "bluerov2.tlog", "tlog", frame=1, channel_of_motor=six, n_motors=6)


def _corrupt_tlog(path: Path) -> Path:
    target = path / "noise.tlog"
    target.write_bytes(bytes(np.random.default_rng(5).integers(0, 256, 4000, dtype=np.uint8)))
    return target


def _no_motor_bin(path: Path) -> Path:
    return _write(path / "dive.BIN", "dataflash", motors=False)


def _plain_tlog(path: Path) -> Path:
    return _write(path / "dive.tlog", "tlog")


@pytest.mark.parametrize(
    ("make", "vehicle", "match"),
    [
        (_plain_tlog, "odin", r"vehicle 'odin' gives no ArduSub motor numbers: add the key "),
        (_six_thruster_tlog, "bluerov2_heavy", r"frame 1 \(BlueROV2 \(vectored\), 6 thrusters\)"),
        (_corrupt_tlog, "bluerov2_heavy", r"holds nothing usable.*corrupt"),
        (_no_motor_bin, "bluerov2_heavy", r"no motor outputs \(RCOU\)"),
    ],
)
def test_bad_dives_and_vehicles_exit_2_with_a_clear_message(tmp_path, capsys, make, vehicle, match):
    dive = make(tmp_path)
    out = tmp_path / "out.mcap"
    assert main(["log", "import", str(dive), "--vehicle", vehicle, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith("ftc-cosim log: error: ")
    assert re.search(match, err), err
    assert not out.exists()
    assert not (tmp_path / "out.mcap.part").exists()


def test_a_vehicle_with_some_ardusub_motors_missing_is_refused(tmp_path, capsys):
    table = load_vehicle("bluerov2_heavy").as_dict()
    del table["thrusters"][6]["ardusub_motor"]
    lines = [f"name = {json.dumps(table['name'])}"]
    lines += ["[rigid_body]"] + [f"{k} = {json.dumps(v)}" for k, v in table["rigid_body"].items()]
    lines += ["[hydrodynamics]"]
    lines += [f"{k} = {json.dumps(v)}" for k, v in table["hydrodynamics"].items()]
    for t in table["thrusters"]:
        lines += ["[[thrusters]]"] + [f"{k} = {json.dumps(v)}" for k, v in t.items()]
    vehicle = tmp_path / "heavy_partial.toml"
    vehicle.write_text("\n".join(lines) + "\n")
    dive = _plain_tlog(tmp_path)
    code = main(["log", "import", str(dive), "--vehicle", str(vehicle), "-o", str(tmp_path / "o")])
    assert code == 2
    assert "thrusters [7] have no ardusub_motor key" in capsys.readouterr().err


def test_an_existing_output_is_kept_without_force(tmp_path, capsys):
    dive = _plain_tlog(tmp_path)
    out = tmp_path / "dive.mcap"
    out.write_bytes(b"mine")
    argv = ["log", "import", str(dive), "--vehicle", "bluerov2_heavy", "-o", str(out)]
    assert main(argv) == 2
    assert "exists; choose another -o or pass --force" in capsys.readouterr().err
    assert out.read_bytes() == b"mine"
    assert main([*argv, "--force"]) == 0
    assert read_run_log(out).n_steps == len(PATTERN)
    assert not (tmp_path / "dive.mcap.part").exists()
    # the dive itself is never the output, even with --force
    same = ["log", "import", str(dive), "--vehicle", "bluerov2_heavy", "-o", str(dive), "--force"]
    size = dive.stat().st_size
    assert main(same) == 2
    assert "is the dive log itself" in capsys.readouterr().err
    assert dive.stat().st_size == size


@pytest.mark.parametrize("option", [["--verify"], ["--closed-loop"], ["--allocator", "pinv"]])
def test_replay_refuses_a_dive_as_not_a_simulation(tmp_path, capsys, option):
    code, out, _ = _import(tmp_path, "tlog", capsys)
    assert code == 0
    assert main(["replay", str(out), *option, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "is an imported ArduSub dive" in err and "not a simulation" in err
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            {2: 9},
            r"thrusters.2.ardusub_motor \(thruster 3\): Input should be less than or equal to 8",
        ),
        (
            {2: 0},
            r"thrusters.2.ardusub_motor \(thruster 3\): Input should be greater than or equal",
        ),
        ({2: True}, r"thrusters.2.ardusub_motor \(thruster 3\): Input should be a valid integer"),
        ({2: 1.0}, r"thrusters.2.ardusub_motor \(thruster 3\): Input should be a valid integer"),
        (
            {7: 1},
            r"ardusub_motor must be unique within a vehicle, got motor 1 on thrusters \[1, 8\]",
        ),
    ],
)
def test_ardusub_motor_keys_are_validated(edit, match):
    table = load_vehicle("bluerov2_heavy").as_dict()
    for i, value in edit.items():
        table["thrusters"][i]["ardusub_motor"] = value
    with pytest.raises(VehicleError, match=match):
        vehicle_from_dict(table, origin="file 'x.toml'")


def test_the_shipped_heavy_gives_thruster_k_to_motor_k():
    heavy = load_vehicle("bluerov2_heavy")
    assert [t.ardusub_motor for t in heavy.thrusters] == list(range(1, 9))
    assert vehicle_from_dict(heavy.as_dict()).as_dict() == heavy.as_dict()
    assert all(t.ardusub_motor is None for t in load_vehicle("odin").thrusters)
    assert "ardusub_motor" not in load_vehicle("odin").as_dict()["thrusters"][0]
