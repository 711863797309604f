"""The control block as an FMU, the OSP system, and libcosim as a second master: for ODIN, the
BlueROV2 Heavy and a six-thruster vehicle (SPEC sec. 8), with SSP packages of the BlueROV2."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from masters import HAS_PYTHONFMU, master_problem
from numpy.testing import assert_allclose
from repo_paths import HEXA

from co_sim.cli import main
from co_sim.errors import ScenarioError, UsageError
from co_sim.fmu.build import scenario_fmu
from co_sim.fmu.vehicle_parameters import vehicle_parameter_values, vehicle_table
from co_sim.log import read_run_log
from co_sim.osp.controller_fmu import (
    COMMAND_DELAY,
    VEHICLE_NAME_PARAMETER,
    ControllerBlock,
    ControllerPorts,
    block_scenario,
    controller_parameters,
    controller_variables,
    export_controller_fmu,
    thruster_count,
)
from co_sim.osp.errors import MissingExtraError, OspError
from co_sim.osp.ssp import SspError, export_ssp
from co_sim.osp.system import (
    CONTROLLER_NAME,
    OSP_NAMESPACE,
    PLANT_FILE,
    PLANT_NAME,
    SYSTEM_FILE,
    export_system,
    fault_events,
    plant_initial_values,
    plant_thruster_count,
    read_system,
    system_connections,
)
from co_sim.run.master import simulate
from co_sim.scenario.spec import FaultEvent, builtin_scenario, load_scenario
from co_sim.scenario.vehicle_file import load_vehicle, vehicle_from_dict


def _libcosim_problem() -> str | None:
    try:
        from co_sim.run.libcosim import load_libcosim

        load_libcosim()
    except MissingExtraError as exc:
        return str(exc)
    return None


_LIBCOSIM_PROBLEM = _libcosim_problem()
needs_pythonfmu = pytest.mark.skipif(
    not HAS_PYTHONFMU, reason="pythonfmu (the 'osp' extra) is not installed"
)
needs_libcosim = pytest.mark.skipif(
    _LIBCOSIM_PROBLEM is not None or not HAS_PYTHONFMU,
    reason=f"libcosimpy cannot be used on this platform: {_LIBCOSIM_PROBLEM}",
)


def _with_controller(scenario, **changes):
    spec = scenario.controller.model_dump(mode="json")
    spec.update(changes)
    return scenario.with_overrides(controller=spec)


def _needs(master: str):
    problem = master_problem(master)
    return pytest.mark.skipif(problem is not None, reason=f"{master}: {problem}")


def _hexa(duration_s: float = 1.0):
    """A short circle on the six-thruster vehicle, holding the axes its E can (no roll)."""
    scenario = builtin_scenario("case1").with_overrides(vehicle=str(HEXA), seed=3)
    controller = scenario.controller.model_dump(mode="json") | {"degrade": True}
    return scenario.with_overrides(duration_s=duration_s, controller=controller)


def _with_detector(scenario):
    controller = scenario.controller.model_dump(mode="json") | {"fault_belief": "detector"}
    return scenario.with_overrides(controller=controller)


SCENARIOS = {
    "bluerov2_case2": (lambda: builtin_scenario("bluerov2_case2"), 8),
    "hexa": (_hexa, 6),
    "odin_case2": (lambda: builtin_scenario("case2"), 8),
}
"""Scenario builders by id, with their vehicles' thruster counts."""


def _scenario(key):
    build, n = SCENARIOS[key]
    return build(), n


# --- parameters and the block, without any FMU ---------------------------------


def _varied():
    sc = builtin_scenario("case2")
    sc = _with_controller(sc, fault_belief="detector", thrust_limit_N=35.0, allocator="box_qp")
    return sc.with_overrides(
        seed=123,
        control_period_s=0.02,
        trajectory={"kind": "hold", "depth_m": 1.5, "attitude_deg": [0.0, 0.0, 45.0]},
        plant={"internal_step_s": 1e-3, "parameters": {"m": 130.0, "thrust_max": 50.0}},
    )

def _model_table(table: dict) -> dict:
    """A vehicle table without ``ardusub_motor``: the FMU parameters carry the vehicle's
    model (SPEC sec. 8), and ArduSub's motor numbering (SPEC sec. 12, read only by
    ``log import``) is no part of it, so it does not come back through them."""
    thrusters = [{k: v for k, v in t.items() if k != "ardusub_motor"} for t in table["thrusters"]]
    return {**table, "thrusters": thrusters}



@pytest.mark.parametrize(
    ("scenario", "n"),
    [
        (builtin_scenario("case1"), 8),
        (builtin_scenario("case2"), 8),
        (_varied(), 8),
        (builtin_scenario("bluerov2_case2"), 8),
        (_hexa(), 6),
    ],
    ids=["case1", "case2", "varied", "bluerov2_case2", "hexa"],
)
def test_parameters_round_trip_to_the_same_control_block(scenario, n):
    values = controller_parameters(scenario)
    assert thruster_count(values) == n
    assert values[VEHICLE_NAME_PARAMETER] == scenario.vehicle_name
    back = block_scenario(values)
    for section in ("controller", "trajectory", "noise"):
        assert getattr(back, section) == getattr(scenario, section)
    assert back.seed == scenario.seed
    assert back.control_period_s == scenario.control_period_s
    assert _model_table(back.vehicle) == _model_table(scenario.vehicle)
    back_table = back.vehicle_description().as_dict()
    assert back_table == _model_table(scenario.vehicle_description().as_dict())
    assert values[COMMAND_DELAY] == 1


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [
        ("controller.allocator", "foo", "controller.allocator"),
        ("controller.wn[4]", -1.0, r"controller.wn.3"),
        ("trajectory.kind", "square", "trajectory.kind"),
        ("model.m", -5.0, r"rigid_body\.m: Input should be greater than 0"),
    ],
)
def test_invalid_parameters_name_the_parameter(name, value, match):
    values = controller_parameters(builtin_scenario("case1"))
    values[name] = value
    with pytest.raises(ScenarioError, match=match):
        block_scenario(values)


def test_variables_have_the_documented_interface():
    variables = {v.name: v for v in controller_variables()}
    for base, count, causality, kind in (
        ("eta", 6, "input", "Real"),
        ("nu", 6, "input", "Real"),
        ("current", 8, "input", "Real"),
        ("fault", 8, "input", "Integer"),
        ("thrust_cmd", 8, "output", "Real"),
        ("psi", 8, "output", "Real"),
        ("held_dofs", 6, "output", "Integer"),
    ):
        for i in range(1, count + 1):
            v = variables[f"{base}[{i}]"]
            assert (v.causality, v.type) == (causality, kind)
    assert f"{'eta'}[7]" not in variables
    params = [v for v in controller_variables() if v.causality == "parameter"]
    assert {"controller.allocator", "controller.hydro_scale", "controller.fault_belief"} <= {
        v.name for v in params
    }
    assert all(v.start is not None for v in params)


def _block(scenario, delay=0):
    ports = ControllerPorts(controller_parameters(scenario, delay))
    return ControllerBlock(ports), ports


@pytest.mark.parametrize(
    ("t", "h", "match"),
    [
        (0.0, 0.02, "differs from the block's sampling period"),
        (0.01, 0.01, "is not sample 0"),
    ],
)
def test_block_refuses_a_step_that_is_not_its_next_sample(t, h, match):
    block, _ = _block(builtin_scenario("case1"))
    with pytest.raises(OspError, match=match):
        block.step(t, h)


@pytest.mark.parametrize(
    ("build", "n"),
    [(lambda: builtin_scenario("case1"), 8), (lambda: builtin_scenario("bluerov2_case2"), 8),
     (_hexa, 6)],
    ids=["case1", "bluerov2_case2", "hexa"],
)  # fmt: skip
def test_block_holds_the_native_masters_first_command(fmu_cache, build, n):
    scenario = build().with_overrides(duration_s=0.01)
    native = simulate(scenario, fmu_path=scenario_fmu(scenario, 2))
    block, ports = _block(scenario)
    ports.eta[:] = native.arrays["eta_true"][0]
    ports.nu[:] = native.arrays["nu_true"][0]
    ports.current[:] = scenario.vehicle_description().I_idle  # nothing commanded yet
    block.step(0.0, 0.01)
    assert ports.thrust_cmd.shape == ports.current_meas.shape == (n,)
    assert_allclose(ports.thrust_cmd, native.arrays["thrust_cmd"][0], rtol=0, atol=1e-12)
    assert_allclose(ports.current_meas, native.arrays["current_meas"][0], rtol=0, atol=1e-12)
    assert_allclose(ports.eta_meas, native.arrays["eta_meas"][0], rtol=0, atol=1e-15)
    assert ports.sample_time == 0.0


# --- the controller FMU in fmpy --------------------------------------------------


@pytest.fixture(scope="module")
def case2_detector():
    """Case 2 with the current-based detector, to 13 s: the fault at 12 s is declared."""
    return _with_controller(builtin_scenario("case2"), fault_belief="detector").with_overrides(
        duration_s=13.0
    )


@pytest.fixture(scope="module")
def controller_fmu(tmp_path_factory, case2_detector):
    """Controller FMU for a master that applies its output in the step it was computed."""
    if not HAS_PYTHONFMU:
        pytest.skip("pythonfmu (the 'osp' extra) is not installed")
    path = tmp_path_factory.mktemp("ctrl") / "odin_ftc_controller.fmu"
    return export_controller_fmu(path, case2_detector, command_delay_steps=0)


@needs_pythonfmu
def test_controller_fmu_passes_fmpy_validation(controller_fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(controller_fmu)) == []
    md = read_model_description(str(controller_fmu))
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None and md.modelExchange is None
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["controller.hydro_scale"].start == "1.25"
    assert by_name["controller.fault_belief"].start == "detector"
    assert by_name[COMMAND_DELAY].start == "0"
    assert len(md.outputs) == len([v for v in controller_variables() if v.causality == "output"])


@needs_pythonfmu
def test_controller_fmu_in_fmpy_reproduces_the_native_commands(
    controller_fmu, case2_detector, plant_fmu2
):
    """fmpy.simulate_fmu, driven by the plant outputs a native run recorded."""
    from fmpy import simulate_fmu

    native = simulate(case2_detector, fmu_path=plant_fmu2)
    a = native.arrays
    n = native.steps
    h = case2_detector.control_period_s
    params = case2_detector.vehicle_description()
    # the current the controller samples at t_k is the plant's output after step k-1
    current = np.vstack([params.I_idle, a["current"][:-1]])
    names = (
        [f"eta[{i}]" for i in range(1, 7)]
        + [f"nu[{i}]" for i in range(1, 7)]
        + [f"current[{i}]" for i in range(1, 9)]
    )
    signals = np.zeros(n, dtype=[("time", float)] + [(name, float) for name in names])
    signals["time"] = np.arange(n) * h
    for j in range(6):
        signals[f"eta[{j + 1}]"] = a["eta_true"][:, j]
        signals[f"nu[{j + 1}]"] = a["nu_true"][:, j]
    for j in range(8):
        signals[f"current[{j + 1}]"] = current[:, j]
    outputs = (
        [f"thrust_cmd[{i}]" for i in range(1, 9)]
        + [f"psi[{i}]" for i in range(1, 9)]
        + [f"current_meas[{i}]" for i in range(1, 9)]
        + [f"fdi_detected_at[{i}]" for i in range(1, 9)]
        + ["sample_time"]
    )
    result = simulate_fmu(
        str(controller_fmu),
        start_time=0.0,
        stop_time=n * h,
        step_size=h,
        output_interval=h,
        input=signals,
        output=outputs,
    )
    assert len(result) == n + 1
    # row k + 1 holds what doStep(t_k) computed from the sample at t_k
    rows = result[1:]
    assert_allclose(rows["sample_time"], np.arange(n) * h, rtol=0, atol=1e-12)
    fmu_cmd = np.column_stack([rows[f"thrust_cmd[{i}]"] for i in range(1, 9)])
    fmu_psi = np.column_stack([rows[f"psi[{i}]"] for i in range(1, 9)])
    fmu_current = np.column_stack([rows[f"current_meas[{i}]"] for i in range(1, 9)])
    assert_allclose(fmu_cmd, a["thrust_cmd"], rtol=0, atol=1e-9)
    assert_allclose(fmu_current, a["current_meas"], rtol=0, atol=1e-12)
    assert np.array_equal(fmu_psi, a["psi"])
    detected = [rows[f"fdi_detected_at[{i}]"][-1] for i in range(1, 9)]
    expected = [-1.0 if d is None else d for d in native.summary["fault_detected_at_s"]]
    assert detected == expected
    assert detected[0] > 12.0 and detected[7] > 12.0


# --- the OSP system ----------------------------------------------------------------


def test_fault_events_land_on_the_native_masters_step():
    scenario = builtin_scenario("case2").with_overrides(
        faults=[
            {"thruster": 1, "time_s": 12.0, "mode": "lost_propeller"},
            {"thruster": 8, "time_s": 12.004, "mode": "jammed", "efficiency": 0.5},
        ]
    )
    events = fault_events(scenario)
    assert [(e["model"], e["variable"], e["value"]) for e in events] == [
        (PLANT_NAME, "fault[1]", 1),
        (CONTROLLER_NAME, "fault[1]", 1),
        (PLANT_NAME, "fault[8]", 2),
        (PLANT_NAME, "efficiency[8]", 0.5),
        (CONTROLLER_NAME, "fault[8]", 2),
    ]
    assert [e["time"] for e in events] == [1200 * 0.01] * 2 + [1201 * 0.01] * 3


@pytest.fixture(scope="module")
def case2_system(tmp_path_factory, plant_fmu2):
    if not HAS_PYTHONFMU:
        pytest.skip("pythonfmu (the 'osp' extra) is not installed")
    out = tmp_path_factory.mktemp("osp") / "case2"
    return export_system(builtin_scenario("case2"), out, plant_fmu=plant_fmu2)


@needs_pythonfmu
def test_exported_system_describes_the_scenario(case2_system):
    desc = read_system(case2_system.system_file)
    assert desc.base_step == 0.01
    assert desc.step_sizes == {PLANT_NAME: 0.01, CONTROLLER_NAME: 0.01}
    assert desc.sources[PLANT_NAME] == case2_system.plant_fmu.resolve()
    assert desc.connections == system_connections(8)
    assert len(desc.connections) == 28
    assert desc.initial_values[CONTROLLER_NAME]["controller.hydro_scale"] == 1.25
    assert desc.initial_values[PLANT_NAME]["eta0[1]"] == 1.0  # on the circle, x = radius
    assert desc.initial_values[PLANT_NAME]["eta0[6]"] == np.pi / 2
    faults = json.loads(case2_system.faults_file.read_text())
    assert faults["end"] == 30.0 and len(faults["events"]) == 4


@needs_libcosim
def test_exported_system_loads_in_libcosim_unchanged(case2_system):
    from libcosimpy.CosimExecution import CosimExecution

    text_before = case2_system.system_file.read_bytes()
    execution = CosimExecution.from_osp_config_file(str(case2_system.system_file))
    names = sorted(s.name.decode() for s in execution.slave_infos())
    assert names == sorted([PLANT_NAME, CONTROLLER_NAME])
    index = execution.slave_index_from_instance_name(CONTROLLER_NAME)
    variables = {v.name.decode() for v in execution.slave_variables(index)}
    assert {"thrust_cmd[8]", "eta[1]", "controller.allocator"} <= variables
    del execution
    assert case2_system.system_file.read_bytes() == text_before


def _edited_copy(system, tmp_path, name, edit):
    target = tmp_path / name
    shutil.copytree(system.directory, target)
    edit(target)
    return target


def _edit_xml(path, change):
    ET.register_namespace("", OSP_NAMESPACE)
    tree = ET.parse(path)
    change(tree.getroot())
    tree.write(path, encoding="utf-8", xml_declaration=True)


def _q(tag):
    return f"{{{OSP_NAMESPACE}}}{tag}"


def _drop_connection(directory):
    def change(root):
        connections = root.find(_q("Connections"))
        for conn in connections.findall(_q("VariableConnection")):
            if conn.find(_q("Variable")).get("name") == "thrust_cmd[3]":
                connections.remove(conn)

    _edit_xml(directory / SYSTEM_FILE, change)


def _bogus_connection(directory):
    path = directory / SYSTEM_FILE
    extra = (
        '<VariableConnection><Variable simulator="controller" name="psi[1]"/>'
        '<Variable simulator="odin" name="thrust_cmd[99]"/></VariableConnection>'
    )
    path.write_text(path.read_text().replace("</Connections>", extra + "</Connections>"))


def _corrupt_plant(directory):
    (directory / PLANT_FILE).write_bytes(b"this is not an FMU")


def _other_gain(directory):
    def change(root):
        for item in root.iter(_q("InitialValue")):
            if item.get("variable") == "controller.wn[1]":
                item.find(_q("Real")).set("value", "3.0")

    _edit_xml(directory / SYSTEM_FILE, change)


@needs_libcosim
@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            _drop_connection,
            r"lacks 1 connection\(s\) of the control loop: "
            r"controller\.thrust_cmd\[3\] -> odin\.thrust_cmd\[3\]",
        ),
        (_bogus_connection, r"libcosim rejected .*No such variable: odin:thrust_cmd\[99\]"),
        (_corrupt_plant, r"libcosim rejected .*odin_plant\.fmu.*Not a zip archive"),
        (_other_gain, r"controller parameters differ from scenario 'case2': controller\.wn\[1\]"),
    ],
    ids=["connection-removed", "unknown-variable", "corrupt-fmu", "edited-parameter"],
)
def test_an_edited_system_is_refused_with_the_reason(case2_system, tmp_path, edit, match):
    from co_sim.run.libcosim import simulate_libcosim

    directory = _edited_copy(case2_system, tmp_path, edit.__name__, edit)
    with pytest.raises(OspError, match=match):
        simulate_libcosim(builtin_scenario("case2"), directory)


@needs_libcosim
def test_libcosim_itself_runs_a_system_without_a_loop_connection(case2_system, tmp_path):
    """Why the master checks connections: libcosim accepts the open loop silently."""
    from libcosimpy.CosimExecution import CosimExecution

    directory = _edited_copy(case2_system, tmp_path, "open", _drop_connection)
    execution = CosimExecution.from_osp_config_file(str(directory / SYSTEM_FILE))
    assert execution.num_slaves() == 2
    assert execution.step()
    del execution


# --- libcosim as a master, against the native one -----------------------------------


@pytest.fixture(scope="module")
def libcosim_runs(fmu_env, plant_fmu2, tmp_path_factory):
    """``ftc-cosim run case1|case2 --master libcosim`` and the native runs to compare with."""
    if _LIBCOSIM_PROBLEM is not None or not HAS_PYTHONFMU:
        pytest.skip(f"libcosimpy cannot be used on this platform: {_LIBCOSIM_PROBLEM}")
    out = tmp_path_factory.mktemp("libcosim")
    runs = {}
    for name in ("case1", "case2"):
        code = main(["run", name, "--master", "libcosim", "--out", str(out / name), "--no-figures"])
        summary = json.loads((out / name / "summary.json").read_text())
        log = read_run_log(out / name / "log.mcap")
        scenario = builtin_scenario(name)
        jacobi = simulate(scenario, fmu_path=plant_fmu2, command_delay_steps=1)
        sequential = simulate(scenario, fmu_path=plant_fmu2)
        runs[name] = (code, summary, log, jacobi, sequential)
    return runs


@needs_libcosim
@pytest.mark.parametrize("name", ["case1", "case2"])
def test_libcosim_gives_the_native_trajectory(libcosim_runs, name):
    code, summary, log, jacobi, _ = libcosim_runs[name]
    assert code == 0
    assert summary["status"] == "completed" and summary["master"] == "libcosim"
    assert summary["steps"] == jacobi.steps == 3000
    steps = log.steps
    assert_allclose(steps["eta_true"], jacobi.arrays["eta_true"], rtol=0, atol=1e-9)
    assert_allclose(steps["nu_true"], jacobi.arrays["nu_true"], rtol=0, atol=1e-9)
    assert_allclose(steps["thrust"], jacobi.arrays["thrust"], rtol=0, atol=1e-6)
    assert np.array_equal(steps["fault"], jacobi.arrays["fault"])
    assert np.array_equal(steps["psi"], jacobi.arrays["psi"])
    for key in ("position_error_rms_m", "position_error_max_m", "attitude_error_rms_deg"):
        assert summary[key] == pytest.approx(jacobi.summary[key], rel=1e-9, abs=1e-12)
    assert log.run["master"] == "libcosim"
    assert log.run["command_delay_steps"] == 1


@needs_libcosim
@pytest.mark.parametrize("name", ["case1", "case2"])
def test_jacobi_coupling_differs_from_the_sequential_native_loop(libcosim_runs, name):
    """The comparison is not trivial: one period of delay moves the vehicle measurably."""
    _, _, log, jacobi, sequential = libcosim_runs[name]
    assert np.all(log.steps["thrust"][0] == 0.0)  # nothing commanded before the first sample
    shift = np.max(np.abs(log.steps["eta_true"][:, :3] - sequential.arrays["eta_true"][:, :3]))
    assert 1e-5 < shift < 5e-3


@needs_libcosim
def test_case2_survives_thrusters_1_and_8_in_libcosim(libcosim_runs):
    _, summary, log, jacobi, _ = libcosim_runs["case2"]
    after = log.steps["t"] >= 12.0 - 1e-9
    assert np.all(log.steps["fault"][after][:, [0, 7]] == 1)
    assert np.all(log.steps["fault"][~after] == 0)
    assert np.all(log.steps["thrust"][after][:, [0, 7]] == 0.0)
    assert np.all(log.steps["psi"][after][:, [0, 7]] == 0.0)
    assert np.all(np.abs(log.steps["thrust"]) <= 40.0)
    assert summary["position_error_rms_m"] < 12e-3
    assert summary["position_error_max_m"] < 20e-3
    assert summary["fault_onsets_s"] == {"1": 12.0, "8": 12.0} == jacobi.summary["fault_onsets_s"]


@needs_libcosim
def test_libcosim_reports_a_controller_error_like_the_native_master(plant_fmu2, tmp_path):
    from co_sim.run.libcosim import simulate_libcosim

    triple = [FaultEvent(thruster=i, time_s=0.05).model_dump(mode="json") for i in (1, 2, 3)]
    scenario = builtin_scenario("case1").with_overrides(duration_s=0.2, faults=triple)
    system = export_system(scenario, tmp_path / "osp", plant_fmu=plant_fmu2)
    result = simulate_libcosim(scenario, system.directory, log_path=tmp_path / "log.mcap")
    native = simulate(scenario, fmu_path=plant_fmu2, command_delay_steps=1)
    assert result.status.startswith("controller_error: controller error at t = 0.050000 s")
    reason = native.status.removeprefix("controller_error: ")
    assert reason in result.status and "span only 4 of the 6" in reason
    assert result.steps == native.steps == 5
    assert read_run_log(tmp_path / "log.mcap").result["status"] == result.status


# --- the command line ----------------------------------------------------------------


@needs_pythonfmu
def test_export_commands_write_their_files(fmu_env, tmp_path, capsys):
    fmu = tmp_path / "ctrl.fmu"
    assert main(["export-controller", "--scenario", "case2", "--output", str(fmu)]) == 0
    assert fmu.is_file()
    assert "odin-ftc-cosim" in capsys.readouterr().out  # what the FMU needs at run time
    out = tmp_path / "sys"
    assert main(["export-system", "--scenario", "case1", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} >= {SYSTEM_FILE, "faults.json", PLANT_FILE}
    assert main(["export-system", "--scenario", "case1", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["export-controller", "--output", "x.zip"], "must end in .fmu"),
        (["run", "case1", "--master", "libcosim", "--fmi-version", "3"], "FMI 2.0 plant FMU"),
        (["run", "case1", "--master", "libcosim", "--plant", "python"], "FMI 2.0 plant FMU"),
    ],
)
def test_bad_input_exits_2(fmu_env, tmp_path, capsys, monkeypatch, argv, match):
    monkeypatch.chdir(tmp_path)
    if argv[0] == "export-controller" and not HAS_PYTHONFMU:
        pytest.skip("pythonfmu (the 'osp' extra) is not installed")
    assert main(argv) == 2
    assert match in capsys.readouterr().err


@pytest.mark.parametrize(
    ("module", "argv"),
    [
        ("libcosimpy", ["run", "case1", "--master", "libcosim", "--duration", "0.1"]),
        ("pythonfmu", ["export-controller", "--output", "c.fmu"]),
    ],
)
def test_a_missing_extra_is_named(fmu_env, tmp_path, capsys, monkeypatch, module, argv):
    real = importlib.util.find_spec

    def find_spec(name, *args, **kwargs):
        return None if name == module else real(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--out", str(tmp_path / "run")] if argv[0] == "run" else argv) == 2
    err = capsys.readouterr().err
    assert f"{module} is needed" in err and "pip install 'odin-ftc-cosim[osp]'" in err
    assert not (tmp_path / "c.fmu").exists()


def test_native_master_refuses_an_unknown_coupling(plant_fmu2):
    with pytest.raises(UsageError, match="command_delay_steps must be 0 or 1"):
        simulate(builtin_scenario("case1"), fmu_path=plant_fmu2, command_delay_steps=2)


@needs_libcosim
def test_an_fmu_libcosim_rejects_exits_2_with_its_message(
    plant_fmu2, tmp_path, capsys, monkeypatch
):
    """A plant FMU whose model description lost a variable the system connects."""
    import zipfile

    from co_sim.fmu.build import DIGEST_SUFFIX
    from co_sim.hashing import file_sha256

    cache = tmp_path / "cache"
    cache.mkdir()
    broken = cache / plant_fmu2.name
    with zipfile.ZipFile(plant_fmu2) as src, zipfile.ZipFile(broken, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "modelDescription.xml":
                data = data.replace(b'name="thrust_cmd[3]"', b'name="thrust_command[3]"')
            dst.writestr(info, data)
    # recorded as if its build had written it: the cache serves it as intact
    (cache / (broken.name + DIGEST_SUFFIX)).write_text(file_sha256(broken) + "\n")
    monkeypatch.setenv("ODIN_FTC_CACHE_DIR", str(cache))
    out = tmp_path / "run"
    code = main(["run", "case1", "--master", "libcosim", "--duration", "0.1", "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert "libcosim rejected" in err and "No such variable: odin:thrust_cmd[3]" in err
    assert not (out / "summary.json").exists()


# ====================== any vehicle: the BlueROV2 Heavy and the hexa (SPEC sec. 8)
# --- a vehicle's numbers as FMU parameters ---------------------------------------------------
@pytest.mark.parametrize("vehicle", ["bluerov2_heavy", "odin", str(HEXA)])
def test_a_vehicle_table_is_rebuilt_exactly_from_its_parameter_values(vehicle):
    original = load_vehicle(vehicle)
    values = vehicle_parameter_values(original)
    assert len(values) == 67 + 13 * original.n_thrusters  # 67 rigid-body and hydro entries
    assert values["m"] == original.m and values[f"I_stall[{original.n_thrusters}]"] > 0.0
    table = vehicle_table(original.name, original.description, values, original.n_thrusters)
    assert vehicle_from_dict(table).as_dict() == _model_table(original.as_dict())


# --- the controller FMU's interface ----------------------------------------------------------
def test_odins_controller_parameters_are_its_vehicle_files():
    values = controller_parameters(builtin_scenario("case2"))
    assert thruster_count(values) == 8
    assert values[VEHICLE_NAME_PARAMETER] == "odin" and values["model.max_forward[8]"] == 40.0
    assert not any(name == "model.thrust_max" for name in values)


def test_parameters_of_an_older_odin_layout_are_refused_naming_the_fix():
    values = {"model.thrust_max": 40.0, "model.m": 125.0}
    with pytest.raises(OspError, match=r"model\.name is missing: exported by an older version"):
        thruster_count(values)


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [
        ("model.m", -5.0, r"rigid_body\.m: Input should be greater than 0"),
        ("model.direction[2,1]", 2.0, r"thrusters\.1\.direction \(thruster 2\): must be a unit"),
        ("model.max_reverse[6]", 0.0, r"thrusters\.5\.max_reverse \(thruster 6\)"),
    ],
)
def test_an_invalid_vehicle_parameter_names_its_vehicle_file_key(name, value, match):
    values = controller_parameters(_hexa())
    values[name] = value
    with pytest.raises(ScenarioError, match=match):
        block_scenario(values)


@pytest.mark.parametrize("key", list(SCENARIOS))
def test_controller_variables_have_one_entry_per_thruster(key):
    scenario, n = _scenario(key)
    variables = controller_variables(controller_parameters(scenario))
    by_name = {v.name: v for v in variables}
    for base, causality in (
        ("current", "input"),
        ("fault", "input"),
        ("thrust_cmd", "output"),
        ("psi", "output"),
        ("current_meas", "output"),
        ("fdi_mode", "output"),
        ("fdi_detected_at", "output"),
    ):
        assert [by_name[f"{base}[{i}]"].causality for i in range(1, n + 1)] == [causality] * n
        assert f"{base}[{n + 1}]" not in by_name
    ports = ControllerPorts(controller_parameters(scenario))
    assert ports.n_thrusters == n and ports.thrust_cmd.shape == ports.fdi_detected_at.shape == (n,)


# --- the OSP system ----------------------------------------------------------------------------
@pytest.mark.parametrize(("n", "count"), [(8, 28), (6, 24), (2, 16)])
def test_the_loop_has_twelve_plus_two_n_connections(n, count):
    connections = system_connections(n)
    assert len(connections) == count
    commands = [c for c in connections if c.source == CONTROLLER_NAME]
    assert [c.output for c in commands] == [f"thrust_cmd[{i}]" for i in range(1, n + 1)]
    assert all(c.target == PLANT_NAME and c.input == c.output for c in commands)
    currents = [c.output for c in connections if c.output.startswith("current[")]
    assert currents == [f"current[{i}]" for i in range(1, n + 1)]


def test_the_plant_is_given_every_number_of_its_vehicle():
    scenario = builtin_scenario("bluerov2_case2")
    values = plant_initial_values(scenario)
    vehicle = load_vehicle("bluerov2_heavy")
    assert values["m"] == 13.5 and values["V"] == 0.0134 and values["rho"] == 1000.0
    assert_allclose([values[f"max_forward[{i}]"] for i in range(1, 9)], vehicle.max_forward)
    assert_allclose(
        [values[f"position[5,{j}]"] for j in (1, 2, 3)], vehicle.positions[4], rtol=0, atol=0
    )
    assert values["eta0[6]"] == np.pi / 2  # the scenario's attitude [0, 0, 90 deg]
    assert set(vehicle_parameter_values(vehicle)) < set(values)


@pytest.fixture(scope="module")
def exported(fmu_cache, tmp_path_factory):
    """``export-controller`` and ``export-system --vehicle`` for the BlueROV2 and the hexa."""
    if not HAS_PYTHONFMU:
        pytest.skip("pythonfmu (the 'osp' extra) is not installed")
    out = tmp_path_factory.mktemp("exports")
    codes = {}
    for vehicle in ("bluerov2_heavy", str(HEXA)):
        name = Path(vehicle).stem
        argv = ["--scenario", "case1", "--vehicle", vehicle]
        fmu = out / f"{name}.fmu"
        codes[name, "controller"] = main(["export-controller", *argv, "--output", str(fmu)])
        codes[name, "system"] = main(["export-system", *argv, "--out", str(out / name)])
    return out, codes


def _model_variables(fmu: Path) -> dict[str, str]:
    """Name to causality of an FMU's variables, from its ``modelDescription.xml``."""
    with zipfile.ZipFile(fmu) as z:
        text = z.read("modelDescription.xml").decode()
    return dict(re.findall(r'<ScalarVariable name="([^"]+)"[^>]*causality="(\w+)"', text))


@needs_pythonfmu
@pytest.mark.parametrize(("name", "n"), [("bluerov2_heavy", 8), ("hexa", 6)])
def test_export_controller_sizes_the_fmu_by_the_vehicle(exported, name, n):
    from fmpy.validation import validate_fmu

    out, codes = exported
    assert codes[name, "controller"] == 0
    fmu = out / f"{name}.fmu"
    assert validate_fmu(str(fmu)) == []
    variables = _model_variables(fmu)
    for base, causality in (("current", "input"), ("fault", "input"), ("thrust_cmd", "output")):
        found = sorted(int(m) for m in re.findall(rf"{base}\[(\d+)\]", " ".join(variables)))
        assert found == list(range(1, n + 1))
        assert {variables[f"{base}[{i}]"] for i in range(1, n + 1)} == {causality}
    assert variables[f"model.I_stall[{n}]"] == "parameter"
    assert "model.thrust_max" not in variables


@needs_pythonfmu
@pytest.mark.parametrize(("name", "n"), [("bluerov2_heavy", 8), ("hexa", 6)])
def test_export_system_connects_the_vehicles_n_thrusters(exported, name, n):
    out, codes = exported
    assert codes[name, "system"] == 0
    desc = read_system(out / name / SYSTEM_FILE)
    assert desc.connections == system_connections(n)
    commands = [c for c in desc.connections if c.output.startswith("thrust_cmd[")]
    assert len(commands) == n and len(desc.connections) == 12 + 2 * n
    assert plant_thruster_count(desc.sources[PLANT_NAME]) == n
    plant = desc.initial_values[PLANT_NAME]
    assert plant["m"] == load_vehicle(name if n == 8 else HEXA).m
    assert desc.initial_values[CONTROLLER_NAME][VEHICLE_NAME_PARAMETER] == name
    scenario = json.loads((out / name / "scenario.json").read_text())
    assert len(scenario["vehicle"]["thrusters"]) == n


@needs_pythonfmu
def test_a_system_with_another_vehicles_fmu_is_refused(fmu_cache, plant_fmu2, tmp_path):
    with pytest.raises(OspError, match=r"has 8 thrusters but hexa has 6: export the system"):
        export_system(_hexa(), tmp_path / "wrong", plant_fmu=plant_fmu2)
    from co_sim.osp.system import check_system

    odin = export_system(builtin_scenario("case1").with_overrides(duration_s=0.1), tmp_path / "o")
    differ = r"parameters differ from scenario 'bluerov2_case1': .*model\.name \('odin', scenario"
    with pytest.raises(OspError, match=differ):
        check_system(read_system(odin.system_file), builtin_scenario("bluerov2_case1"))


def test_an_ssp_package_holds_one_vehicle_and_its_fmu(plant_fmu2, tmp_path):
    scenarios = [builtin_scenario("case1"), builtin_scenario("bluerov2_case1")]
    with pytest.raises(SspError, match=r"run different vehicles: .*one package per vehicle"):
        export_ssp(scenarios, tmp_path / "mixed.ssp")
    with pytest.raises(OspError, match=r"has 8 thrusters but hexa has 6"):
        export_ssp([_hexa()], tmp_path / "hexa.ssp", plant_fmu=plant_fmu2)
    assert not any(tmp_path.iterdir())


# --- libcosim for the BlueROV2 and the hexa, against the native master ------------------------
BLUEROV_SECONDS = 13.0
"""Past the loss of thrusters 1 and 5 at 12 s and its detection (30 ms after)."""


@pytest.fixture(scope="module")
def bluerov_libcosim(fmu_cache, tmp_path_factory):
    """``run bluerov2_case2 --master libcosim`` (to 13 s), its replays, the native runs."""
    problem = master_problem("libcosim")
    if problem is not None:
        pytest.skip(f"libcosimpy cannot be used on this platform: {problem}")
    out = tmp_path_factory.mktemp("bluerov-libcosim")
    argv = ["run", "bluerov2_case2", "--master", "libcosim", "--no-figures"]
    code = main([*argv, "--duration", str(BLUEROV_SECONDS), "--out", str(out / "run")])
    log_path = out / "run" / "log.mcap"
    again = main(["replay", str(log_path), "--closed-loop", "--out", str(out / "again")])
    scenario = builtin_scenario("bluerov2_case2").with_overrides(duration_s=BLUEROV_SECONDS)
    jacobi = simulate(scenario, fmu_path=scenario_fmu(scenario, 2), command_delay_steps=1)
    return code, out, read_run_log(log_path), jacobi, again


@pytest.mark.slow
@_needs("libcosim")
def test_the_bluerov_in_libcosim_gives_the_native_trajectory(bluerov_libcosim):
    code, out, log, jacobi, _ = bluerov_libcosim
    assert code == 0
    summary = json.loads((out / "run" / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["master"] == "libcosim"
    assert log.n_thrusters == 8 and summary["steps"] == jacobi.steps == 1300
    steps = log.steps
    assert_allclose(steps["eta_true"], jacobi.arrays["eta_true"], rtol=0, atol=1e-9)
    assert_allclose(steps["nu_true"], jacobi.arrays["nu_true"], rtol=0, atol=1e-9)
    assert_allclose(steps["thrust"], jacobi.arrays["thrust"], rtol=0, atol=1e-6)
    assert np.array_equal(steps["fault"], jacobi.arrays["fault"])
    assert np.array_equal(steps["psi"], jacobi.arrays["psi"])
    for key in ("position_error_rms_m", "position_error_max_m", "attitude_error_rms_deg"):
        assert summary[key] == pytest.approx(jacobi.summary[key], rel=1e-9, abs=1e-12)
    assert log.run["command_delay_steps"] == 1 and log.run["scenario"]["vehicle"]["name"] == (
        "bluerov2_heavy"
    )


@pytest.mark.slow
@_needs("libcosim")
def test_the_bluerov_in_libcosim_loses_thrusters_1_and_5_at_12_s(bluerov_libcosim):
    _, _, log, _, _ = bluerov_libcosim
    after = log.steps["t"] >= 12.0 - 1e-9
    assert np.all(log.steps["fault"][after][:, [0, 4]] == 1)
    assert np.all(log.steps["fault"][~after] == 0)
    assert np.all(log.steps["thrust"][after][:, [0, 4]] == 0.0)
    assert np.all(np.abs(log.steps["thrust"]) <= load_vehicle("bluerov2_heavy").max_forward)
    assert log.result["fault_detected_at_s"] == [None] * 8  # the oracle: nothing to detect


@pytest.mark.slow
@_needs("libcosim")
def test_a_bluerov_libcosim_log_replays(bluerov_libcosim, capsys):
    from log_digests import masked_log_digest

    _, out, _, _, again = bluerov_libcosim
    capsys.readouterr()
    assert main(["replay", str(out / "run" / "log.mcap"), "--verify"]) == 0
    assert "all 1300 commands reproduced bit for bit" in capsys.readouterr().out
    assert again == 0
    report = json.loads((out / "again" / "closed_loop.json").read_text())
    assert report["master"] == "libcosim" and report["identical"] is True
    assert masked_log_digest(out / "again" / "log.mcap") == masked_log_digest(
        out / "run" / "log.mcap"
    )


@pytest.mark.slow
@_needs("libcosim")
def test_the_controller_fmus_detector_declares_the_bluerovs_faults(fmu_cache, tmp_path):
    """The current-based detector inside the FMU: the native master's n detection times."""
    from co_sim.run.libcosim import simulate_libcosim

    scenario = _with_detector(builtin_scenario("bluerov2_case2")).with_overrides(duration_s=12.5)
    system = export_system(scenario, tmp_path / "osp")
    result = simulate_libcosim(scenario, system.directory, log_path=tmp_path / "log.mcap")
    native = simulate(scenario, fmu_path=scenario_fmu(scenario, 2), command_delay_steps=1)
    assert result.status == native.status == "completed"
    detected = result.summary["fault_detected_at_s"]
    assert len(detected) == 8 and detected == native.summary["fault_detected_at_s"]
    assert [i for i, t in enumerate(detected) if t is not None] == [0, 4]
    assert 12.0 < detected[0] < 12.1
    assert np.array_equal(result.arrays["psi"], native.arrays["psi"])
    log = read_run_log(tmp_path / "log.mcap")
    assert log.result["fault_detected_at_s"] == detected


@pytest.mark.slow
@_needs("libcosim")
def test_the_hexa_runs_in_libcosim_holding_what_it_can(fmu_cache, tmp_path):
    from co_sim.run.libcosim import simulate_libcosim

    scenario = _hexa(duration_s=1.0)
    system = export_system(scenario, tmp_path / "osp")
    result = simulate_libcosim(scenario, system.directory, log_path=tmp_path / "log.mcap")
    native = simulate(scenario, fmu_path=scenario_fmu(scenario, 2), command_delay_steps=1)
    assert result.status == native.status == "completed"
    log = read_run_log(tmp_path / "log.mcap")
    assert log.n_thrusters == 6 and log.steps["thrust"].shape == (100, 6)
    assert_allclose(log.steps["eta_true"], native.arrays["eta_true"], rtol=0, atol=1e-9)
    assert_allclose(log.steps["thrust"], native.arrays["thrust"], rtol=0, atol=1e-6)
    assert np.array_equal(log.steps["held_dofs"], native.arrays["held_dofs"])
    held = {tuple(np.flatnonzero(row)) for row in log.steps["held_dofs"]}
    assert len(held) == 1 and 3 not in held.pop()  # nothing rolls it: roll is not held
    assert len(log.result["fault_detected_at_s"]) == 6


# --- an SSP package of the BlueROV2 in each master ---------------------------------------------
SSP_MASTERS = ("libcosim", "ecos", "fmpy")


@pytest.fixture(scope="module")
def bluerov_package(fmu_cache, tmp_path_factory):
    """Both BlueROV2 scenarios, 2 s each, in one package."""
    if not HAS_PYTHONFMU:
        pytest.skip("pythonfmu (the 'osp' extra) is not installed")
    out = tmp_path_factory.mktemp("bluerov-ssp") / "bluerov.ssp"
    scenarios = [
        builtin_scenario(name).with_overrides(duration_s=2.0)
        for name in ("bluerov2_case1", "bluerov2_case2")
    ]
    return export_ssp(scenarios, out), scenarios


@pytest.mark.slow
@pytest.mark.parametrize("master", [pytest.param(m, marks=_needs(m)) for m in SSP_MASTERS])
def test_a_bluerov_ssp_package_gives_the_native_trajectory(bluerov_package, master):
    from co_sim.osp.ssp_read import check_ssp, read_ssp
    from co_sim.run.ssp import simulate_ssp

    package, scenarios = bluerov_package
    scenario = scenarios[1]
    checked = check_ssp(read_ssp(package.path), scenario.name)
    assert len(checked.variant.connections) == 28
    assert checked.plant_values["m"] == 13.5
    result = simulate_ssp(package.path, parameter_set=scenario.name, master=master)
    jacobi = simulate(scenario, fmu_path=scenario_fmu(scenario, 2), command_delay_steps=1)
    assert result.status == "completed" and result.steps == jacobi.steps == 200
    assert_allclose(result.arrays["eta_true"], jacobi.arrays["eta_true"], rtol=0, atol=1e-9)
    assert_allclose(result.arrays["thrust_cmd"], jacobi.arrays["thrust_cmd"], rtol=0, atol=1e-6)
    assert result.arrays["thrust"].shape == (200, 8)
    assert len(result.summary["fault_detected_at_s"]) == 8


def test_a_hexa_scenario_file_reaches_the_controller_parameters(tmp_path):
    scenario_file = tmp_path / "hexa_circle.toml"
    scenario_file.write_text(f'vehicle = "{HEXA}"\nduration_s = 1.0\n')
    values = controller_parameters(load_scenario(scenario_file))
    assert thruster_count(values) == 6 and values["model.max_forward[1]"] == 40.0
