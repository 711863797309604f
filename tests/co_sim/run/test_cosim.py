"""The co-simulation master end to end: the paper's Cases 1 and 2 against the FMU, for ODIN and
the BlueROV2 Heavy (its ``bluerov2_case1`` and ``bluerov2_case2``)."""

from __future__ import annotations

import json
import re
import textwrap

import numpy as np
import pytest
from mcap.reader import make_reader
from numpy.testing import assert_allclose
from repo_paths import HEXA
from scipy.integrate import solve_ivp

from co_sim.cli import main
from co_sim.log import STEP_TOPIC, read_run_log
from co_sim.log.ros2 import decode_message
from co_sim.log.schemas import SCENE_TOPIC
from co_sim.run.master import simulate
from co_sim.scenario.spec import builtin_scenario
from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.reference_plant import plant_derivative
from ftc_component.thrusters import motor_current
from ftc_component.vehicle import VehicleModel

RUNS = {
    "case1": ("odin", ()),
    "case2": ("odin", (0, 7)),
    "bluerov2_case1": ("bluerov2_heavy", ()),
    "bluerov2_case2": ("bluerov2_heavy", (0, 4)),
}
"""Each built-in case: its vehicle, and its thrusters (0-based) lost from 12 s."""


@pytest.fixture(scope="module")
def case_runs(fmu_env, tmp_path_factory):
    """``ftc-cosim run`` of each of :data:`RUNS` through the CLI, as a user runs them."""
    out = tmp_path_factory.mktemp("cases")
    results = {}
    for name in RUNS:
        code = main(["run", name, "--out", str(out / name)])
        summary = json.loads((out / name / "summary.json").read_text())
        results[name] = (code, summary, out / name)
    return results


@pytest.mark.parametrize(
    ("name", "rms_max", "max_max", "att_rms_max"),
    [
        ("case1", 3e-3, 4e-3, 0.5),
        ("case2", 12e-3, 20e-3, 0.5),
        # the BlueROV2's cases stay within ODIN's Case 2 bounds (SPEC sec. 5)
        ("bluerov2_case1", 12e-3, 20e-3, 0.5),
        ("bluerov2_case2", 12e-3, 20e-3, 0.5),
    ],
)
def test_cases_meet_accuracy_bounds(case_runs, name, rms_max, max_max, att_rms_max):
    code, summary, out = case_runs[name]
    vehicle = load_vehicle(RUNS[name][0])
    assert code == 0
    assert summary["status"] == "completed"
    assert summary["steps"] == 3000
    assert summary["position_error_rms_m"] < rms_max
    assert summary["position_error_max_m"] < max_max
    assert summary["attitude_error_rms_deg"] < att_rms_max
    assert max(summary["thrust_peak_N"]) <= max(vehicle.max_forward)
    steps = read_run_log(out / "log.mcap").steps
    assert np.all(np.abs(steps["thrust"]) <= vehicle.max_forward + 1e-12)
    errors = np.linalg.norm(steps["eta_true"][:, :3] - steps["x_d"][:, :3], axis=1)
    assert_allclose(summary["position_error_rms_m"], np.sqrt(np.mean(errors**2)), rtol=1e-12)
    assert errors.max() < max_max
    for key in (
        "scenario",
        "seed",
        "control_period_s",
        "attitude_error_max_deg",
        "wall_time_s",
        "real_time_factor",
    ):
        assert key in summary
    assert summary["real_time_factor"] > 0
    for figure in summary["figures"]:
        assert (out / figure).stat().st_size > 10_000


@pytest.mark.parametrize("name", ["case2", "bluerov2_case2"])
def test_case2_faulty_thrusters_deliver_exactly_zero(case_runs, name):
    _, _, out = case_runs[name]
    vehicle_name, lost = RUNS[name]
    lost = list(lost)
    kept = [i for i in range(load_vehicle(vehicle_name).n_thrusters) if i not in lost]
    log = read_run_log(out / "log.mcap")
    t = log.steps["t"]
    after = t >= 12.0 - 1e-9
    assert np.all(log.steps["thrust"][after][:, lost] == 0.0)
    assert np.any(np.abs(log.steps["thrust"][~after][:, lost[0]]) > 1.0)
    assert np.all(np.abs(log.steps["thrust"][after][:, kept]).max(axis=0) > 1.0)
    assert np.all(log.steps["psi"][after][:, lost] == 0.0)
    assert np.all(log.steps["fault"][after][:, lost] == 1)
    limits = load_vehicle(vehicle_name).max_forward
    assert np.all(np.abs(log.steps["thrust"]) <= limits + 1e-12)


def test_log_time_is_integer_simulation_time(case_runs):
    from mcap.reader import make_reader

    _, _, out = case_runs["case1"]
    with open(out / "log.mcap", "rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages(topics=[STEP_TOPIC])]
    assert times == [k * 10_000_000 for k in range(3000)]


@pytest.mark.parametrize("name", list(RUNS))
def test_each_logged_step_follows_from_the_model(case_runs, name):
    """eta, nu at t+h equal the SPEC model integrated over [t, t+h) with that step's thrust."""
    _, _, out = case_runs[name]
    log = read_run_log(out / "log.mcap")
    s = log.steps
    model = VehicleModel(load_vehicle(RUNS[name][0]))
    ones = np.ones(model.vehicle.n_thrusters)
    healthy = np.zeros(model.vehicle.n_thrusters, dtype=int)
    for k in (0, 1, 500, 1199, 1200, 1201, 2998):
        x0 = np.concatenate([s["eta_true"][k], s["nu_true"][k]])
        thrust = s["thrust"][k]  # delivered over [t, t+h): fed as an ideal healthy command

        def rhs(_t, x, thrust=thrust):
            return plant_derivative(x, thrust, healthy, ones, model)

        sol = solve_ivp(rhs, (0.0, 0.01), x0, method="DOP853", rtol=1e-12, atol=1e-14)
        x1 = np.concatenate([s["eta_true"][k + 1], s["nu_true"][k + 1]])
        assert_allclose(sol.y[:, -1], x1, rtol=0, atol=1e-9)


def test_same_seed_gives_byte_identical_logs(fmu_env, tmp_path):
    scenario = builtin_scenario("case2").with_overrides(duration_s=13.0)
    from co_sim.fmu.build import ensure_fmu

    fmu = ensure_fmu(2, vehicle=load_vehicle("odin"))
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    simulate(scenario, fmu_path=fmu, log_path=a)
    simulate(scenario, fmu_path=fmu, log_path=b)
    assert a.read_bytes() == b.read_bytes()


def test_fmi2_and_fmi3_give_identical_logs(fmu_env, tmp_path):
    """Every step message is byte-identical; only the run record names the FMU."""
    from mcap.reader import make_reader

    scenario = builtin_scenario("case2").with_overrides(duration_s=13.0)
    from co_sim.fmu.build import ensure_fmu

    payloads = {}
    for version in (2, 3):
        path = tmp_path / f"fmi{version}.mcap"
        simulate(
            scenario, fmu_path=ensure_fmu(version, vehicle=load_vehicle("odin")), log_path=path
        )
        with open(path, "rb") as f:
            payloads[version] = [
                (c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()
            ]
    assert len(payloads[2]) > 1300
    assert payloads[2] == payloads[3]


@pytest.mark.slow
def test_python_plant_matches_fmu_plant(fmu_env):
    scenario = builtin_scenario("case2").with_overrides(duration_s=14.0)
    from co_sim.fmu.build import ensure_fmu

    fmu = simulate(scenario, fmu_path=ensure_fmu(2, vehicle=load_vehicle("odin")))
    py = simulate(scenario, plant="python")
    assert fmu.completed and py.completed
    assert_allclose(py.arrays["eta_true"][:, :3], fmu.arrays["eta_true"][:, :3], rtol=0, atol=1e-6)
    assert_allclose(py.arrays["eta_true"][:, 3:], fmu.arrays["eta_true"][:, 3:], rtol=0, atol=1e-6)


_PITCH_OVER = """
    name = "pitch-over"
    duration_s = 3.0
    [noise]
    attitude_mean_deg = 0.0
    attitude_std_deg = 0.0
    [trajectory]
    kind = "hold"
    attitude_deg = [0.0, 89.0, 0.0]
    [initial]
    eta_offset = [0.0, 0.0, 0.0, 0.0, -9.0, 0.0]
    [controller]
    zeta = [1.0, 1.0, 1.0, 1.0, 0.1, 1.0]
    [plant]
    parameters = { thrust_max = 1000.0 }
"""


def test_plant_error_mid_run_stops_with_a_finished_log(fmu_env, tmp_path, capsys):
    """An underdamped pitch manoeuvre overshoots into the Euler singularity."""
    scenario_file = tmp_path / "pitch.toml"
    scenario_file.write_text(textwrap.dedent(_PITCH_OVER))
    out = tmp_path / "run"
    code = main(["run", str(scenario_file), "--out", str(out), "--no-figures"])
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"].startswith("plant_error:")
    assert "Discard" in summary["status"]
    assert "Euler singularity" in summary["status"]
    assert 5 < summary["steps"] < 300
    log = read_run_log(out / "log.mcap")
    assert log.n_steps == summary["steps"]
    assert log.result["status"] == summary["status"]
    assert np.all(np.isfinite(log.steps["eta_true"]))
    assert "plant_error" in capsys.readouterr().err


def test_existing_outputs_are_never_overwritten(fmu_env, tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("mine")
    code = main(["run", "case1", "--out", str(out), "--duration", "0.1"])
    assert code == 2
    assert (out / "summary.json").read_text() == "mine"
    assert "--force" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("control_period_s = -0.01\n", "control_period_s"),
        ("[[faults]]\nthruster = 12\ntime_s = 1.0\n", r"faults\.0\.thruster"),
        ("colour = 'blue'\n", "colour: unknown key"),
    ],
)
def test_bad_scenario_file_exits_2_before_running(tmp_path, capsys, body, match):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    out = tmp_path / "never"
    code = main(["run", str(path), "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert re.search(match, err)
    assert not out.exists()


@pytest.mark.parametrize(
    ("fault_belief", "duration_s"),
    [
        ("oracle", 12.37),  # measured currents filled in blocks, the last one partial
        ("detector", 12.37),  # measured one step at a time, as the detector reads them
        ("oracle", 0.01),  # a single step
    ],
)
def test_measurements_are_truth_plus_the_seeded_noise(fmu_env, fault_belief, duration_s):
    """Step k measures its true pose and velocity and the current drawn over
    [t_{k-1}, t_k), each plus the noise the scenario's seed gives step k."""
    from co_sim.fmu.build import ensure_fmu
    from co_sim.scenario.sensors import SensorModel

    base = builtin_scenario("case2")
    controller = base.controller.model_dump(mode="json") | {"fault_belief": fault_belief}
    scenario = base.with_overrides(duration_s=duration_s, controller=controller)
    result = simulate(scenario, fmu_path=ensure_fmu(2, vehicle=load_vehicle("odin")))
    arrays, n = result.arrays, result.steps
    assert n == scenario.steps
    noise, current_noise = np.empty((n, 12)), np.empty((n, 8))
    SensorModel(scenario.noise, scenario.seed, 8).noise_into(noise, current_noise)
    truth = np.hstack([arrays["eta_true"], arrays["nu_true"]])
    measured = np.hstack([arrays["eta_meas"], arrays["nu_meas"]])
    assert measured.tobytes() == (noise + truth).tobytes()
    # before the first step the motors idle: I_idle + k_I |0|
    idle = motor_current(np.zeros(8), np.zeros(8, dtype=int), scenario.vehicle_description())
    drawn_before = np.vstack([idle, arrays["current"][:-1]])
    assert arrays["current_meas"].tobytes() == (current_noise + drawn_before).tobytes()


@pytest.mark.parametrize("plant", ["fmu2", "fmu3", "python"])
def test_exchange_is_set_step_and_sample(request, plant):
    """The loop's one-call ``exchange`` gives what the three separate calls give."""
    from co_sim.run.context import open_plant

    scenario = builtin_scenario("case2")
    eta0, nu0 = np.array([1.0, 0, 0, 0.01, 0, 1.6]), np.array([0.1, 0.2, 0, 0, 0, 0.05])
    fmu = request.getfixturevalue("plant_fmu2" if plant == "fmu2" else "plant_fmu3")
    kind = "python" if plant == "python" else "fmu"
    one, three = (open_plant(scenario, kind, fmu, eta0, nu0) for _ in range(2))
    commands = np.random.default_rng(3).uniform(-30.0, 30.0, (20, 8))
    try:
        for k, cmd in enumerate(commands):
            t = k * 0.01
            one.exchange(cmd, t, 0.01)
            three.set_thrust_cmd(cmd, t)
            three.do_step(t, 0.01)
            assert one.sample().tobytes() == three.sample().tobytes()
    finally:
        one.close()
        three.close()


def test_an_unknown_plant_is_refused_before_anything_opens(tmp_path):
    from co_sim.errors import UsageError

    log = tmp_path / "log.mcap"
    with pytest.raises(UsageError, match=r"plant must be one of \('fmu', 'python'\), got 'matlab'"):
        simulate(builtin_scenario("case1"), plant="matlab", log_path=log)
    assert not log.exists()


# --- any vehicle's log; a third vehicle, nothing but its file ------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", ["bluerov2_case1", "bluerov2_case2"])
def test_a_bluerov_log_replays_without_its_vehicle_file(case_runs, name, capsys):
    assert main(["replay", str(case_runs[name][2] / "log.mcap"), "--verify"]) == 0
    assert "reproduced bit for bit" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["case1", "bluerov2_case1"])
def test_a_log_draws_its_own_vehicles_thrusters(case_runs, name):
    with open(case_runs[name][2] / "log.mcap", "rb") as f:
        schema, channel, message = next(make_reader(f).iter_messages(topics=[SCENE_TOPIC]))
    (entity,) = decode_message(schema, channel, message.data)["entities"]
    hull, *thrusters = entity["spheres"]
    vehicle = load_vehicle(RUNS[name][0])
    # the hull is the sphere of the displaced volume; each thruster where the file puts it
    radius = (3.0 * vehicle.V / (4.0 * np.pi)) ** (1.0 / 3.0)
    assert_allclose(hull["size"]["x"], 2.0 * radius, rtol=1e-12)
    got = [[t["pose"]["position"][a] for a in "xyz"] for t in thrusters]
    assert_allclose(got, vehicle.positions, rtol=0, atol=1e-15)


@pytest.mark.slow
def test_a_six_thruster_rank_five_vehicle_runs_and_holds_what_it_can(tmp_path, fmu_cache):
    out = tmp_path / "hexa"
    scenario_file = tmp_path / "hexa_circle.toml"
    scenario_file.write_text(
        f'vehicle = "{HEXA}"\nduration_s = 5.0\nseed = 3\n[controller]\ndegrade = true\n'
    )
    assert main(["run", str(scenario_file), "--out", str(out), "--no-figures"]) == 0
    log = read_run_log(out / "log.mcap")
    assert log.n_thrusters == 6 and log.steps["thrust"].shape == (500, 6)
    held = {tuple(np.flatnonzero(row)) for row in log.steps["held_dofs"]}
    assert len(held) == 1
    (axes,) = held
    assert 3 not in axes  # nothing rolls it: roll is not held
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    lower = -load_vehicle(HEXA).max_reverse
    upper = load_vehicle(HEXA).max_forward
    assert np.all((log.steps["thrust"] >= lower - 1e-12) & (log.steps["thrust"] <= upper + 1e-12))
