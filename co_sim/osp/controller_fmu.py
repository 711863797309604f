"""The control block as an FMI 2.0 Co-Simulation FMU: its variables, its step, its export."""

from __future__ import annotations

import contextlib
import functools
import json
import shutil
import sys
import tempfile
import zipfile
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from co_sim import __version__
from co_sim.fmu.variables import indexed_names, parameter_blocks
from co_sim.fmu.vehicle_parameters import vehicle_parameter_values, vehicle_table
from co_sim.osp.errors import OspError, require_extra
from co_sim.outputs import json_text
from co_sim.scenario.sensors import SensorModel
from co_sim.scenario.spec import Scenario, builtin_scenario, scenario_from_dict
from ftc_component.allocation import ALLOCATOR_NAMES
from ftc_component.axes import AXIS_NAMES, N_DOF

__all__ = [
    "check_ideal_thrusters",
    "CONTROLLER_MODEL_NAME",
    "DEFAULTS_RESOURCE",
    "VEHICLE_NAME_PARAMETER",
    "VEHICLE_DESCRIPTION_PARAMETER",
    "FmuVariable",
    "thruster_count",
    "controller_variables",
    "controller_parameters",
    "block_scenario",
    "ControllerPorts",
    "ControllerBlock",
    "export_controller_fmu",
    "read_fmu_defaults",
    "record_message",
    "recent_messages",
    "slave_script",
]

CONTROLLER_MODEL_NAME = "OdinFtcController"
"""``modelName`` and ``modelIdentifier`` of the controller FMU (its binary's name)."""

DEFAULTS_RESOURCE = "odin_ftc_defaults.json"
"""File in the FMU's ``resources`` holding the parameter start values of the export."""

_SLAVE_SCRIPT = Path(__file__).parents[1] / "data" / "odin_ftc_controller.py"

# Parameters mirror the scenario's sections: ``controller.wn[3]`` is
# ``scenario.controller.wn[2]``; ``model.*`` are the physical parameters of the
# controller's model of the vehicle, before hydro_scale: the vehicle's parameters
# under the plant FMU's names (``model.m``, ``model.r_G[1]``, ...,
# ``model.I_stall[n]``; SPEC sec. 8) with its name and description.
VEHICLE_NAME_PARAMETER = "model.name"
"""String parameter naming the vehicle of the ``model.*`` parameters."""
VEHICLE_DESCRIPTION_PARAMETER = "model.description"
"""String parameter holding the vehicle's description (free text), beside its name."""
_VEHICLE_STRINGS = {
    VEHICLE_NAME_PARAMETER: ("name", "the vehicle the model.* parameters describe"),
    VEHICLE_DESCRIPTION_PARAMETER: ("description", "the vehicle's description (free text)"),
}
_COUNTED_BLOCK = "max_forward"
"""The per-thruster block whose entries count a generic layout's thrusters."""
_SECTIONS = ("controller", "trajectory", "noise")
_TOP_LEVEL = {
    "control_period_s": ("Real", "sampling period of the block (s); one sample per doStep"),
    "seed": ("Integer", "seed of the sensor noise generator (numpy PCG64)"),
}
_OPTIONAL_REALS = {("controller", "thrust_limit_N"): 0.0}
"""Optional scenario fields and the FMU value that stands for None."""

COMMAND_DELAY = "command_delay_steps"
_PARAMETER_DOCS = {
    "controller.allocator": f"{', '.join(ALLOCATOR_NAMES[:-1])} or {ALLOCATOR_NAMES[-1]}",
    "controller.degrade": "hold x, y, z, yaw when a fault set leaves 6 DOF infeasible",
    "controller.hydro_scale": "factor on the model's M_A, C_A, D (Case 2: 1.25)",
    "controller.wn": "natural frequency per axis x..yaw (rad/s): Kp = wn^2",
    "controller.zeta": "damping ratio per axis: Kv = 2 zeta wn",
    "controller.thrust_limit_N": "saturation-aware allocators' limit (N); 0: each thruster's",
    "controller.fault_belief": "oracle (Psi from the fault inputs) or detector (from currents)",
    "controller.ki": "integral gain per axis x..yaw (1/s^3); all 0: the paper's law",
    "controller.anti_windup": "stop integrating after a saturated step (false: for comparison)",
    "trajectory.kind": "circle or hold (a mission, SPEC sec. 11, runs on the native master only)",
    "trajectory.diameter_m": "circle diameter (m)",
    "trajectory.period_s": "circle period (s)",
    "trajectory.depth_m": "depth of the reference (m, NED z)",
    "trajectory.attitude_deg": "reference roll, pitch, yaw (deg)",
    "noise.position_mean_m": "position noise mean (m)",
    "noise.position_std_m": "position noise standard deviation (m)",
    "noise.attitude_mean_deg": "attitude noise mean (deg)",
    "noise.attitude_std_deg": "attitude noise standard deviation (deg)",
    "noise.linear_velocity_std_mps": "linear velocity noise standard deviation (m/s)",
    "noise.angular_velocity_std_dps": "angular velocity noise standard deviation (deg/s)",
    "noise.current_std_A": "motor current noise standard deviation (A)",
}


@dataclass(frozen=True)
class FmuVariable:
    """One scalar variable of the controller FMU.

    Attributes
    ----------
    name : str
        Structured name, 1-based indices (``eta[1]``, ``controller.wn[6]``).
    type : {"Real", "Integer", "Boolean", "String"}
    causality : {"input", "output", "parameter"}
    start : float, int, bool, str or None
        Start value (inputs and parameters); None for outputs.
    description : str
        Meaning, unit and frame.
    """

    name: str
    type: str
    causality: str
    start: Any
    description: str


def _fmu_type(value: Any) -> str:
    if isinstance(value, bool):
        return "Boolean"
    if isinstance(value, int):
        return "Integer"
    if isinstance(value, float):
        return "Real"
    if isinstance(value, str):
        return "String"
    msg = f"no FMI type for scenario value {value!r}"
    raise TypeError(msg)


@functools.cache
def _parameter_layout(n_thrusters: int) -> tuple[tuple[str, str, tuple], ...]:
    """``(name, type, path)`` of every parameter; ``path`` locates it in a scenario dict.

    The vehicle of ``n_thrusters`` is described by ``model.name``,
    ``model.description`` and the plant FMU's physical parameters. The layout follows the
    field order of the
    default scenario, so it changes only when the scenario schema does.
    """
    template = Scenario(name="layout").to_dict()
    layout: list[tuple[str, str, tuple]] = []
    for key, (kind, _) in _TOP_LEVEL.items():
        layout.append((key, kind, (key,)))
    for section in _SECTIONS:
        for field, value in template[section].items():
            base = f"{section}.{field}"
            if (section, field) in _OPTIONAL_REALS:
                layout.append((base, "Real", (section, field)))
            elif isinstance(value, list):
                kind = _fmu_type(value[0])
                for i, name in enumerate(indexed_names(base, len(value))):
                    layout.append((name, kind, (section, field, i)))
            else:
                layout.append((base, _fmu_type(value), (section, field)))
    for name, (key, _) in _VEHICLE_STRINGS.items():
        layout.append((name, "String", ("vehicle", key)))
    for block in parameter_blocks(n_thrusters):
        for entry in block.names:
            layout.append((f"model.{entry}", "Real", ("model", entry)))
    return tuple(layout)


def thruster_count(values: Mapping[str, Any]) -> int:
    """The thruster count of the vehicle parameter ``values`` describe.

    Parameters
    ----------
    values : mapping
        Controller FMU parameter values (:func:`controller_parameters`, or an
        exported FMU's defaults).

    Raises
    ------
    OspError
        If ``values`` describe no vehicle (no ``model.name``: an FMU exported by an
        older version, whose model parameters were ODIN's of SPEC sec. 2).
    """
    if VEHICLE_NAME_PARAMETER not in values:
        msg = (
            f"the controller FMU's parameters name no vehicle ({VEHICLE_NAME_PARAMETER} is "
            "missing: exported by an older version); export the controller FMU again"
        )
        raise OspError(msg)
    prefix = f"model.{_COUNTED_BLOCK}["
    return sum(1 for name in values if name.startswith(prefix))


def _layout_of(scenario: Scenario) -> tuple[tuple[str, str, tuple], ...]:
    return _parameter_layout(scenario.n_thrusters)


def check_ideal_thrusters(vehicle) -> None:
    """Refuse a vehicle on measured thruster curves (SPEC sec. 10): the controller FMU's
    outputs are thrusts in N, which a curve vehicle's plant FMU does not take.

    Raises
    ------
    OspError
        Naming the thrusters with a curve.
    """
    curved = [k for k, t in enumerate(vehicle.thrusters, start=1) if t.curve is not None]
    if curved:
        msg = (
            f"vehicle {vehicle.name!r} has measured thruster curves (thrusters {curved}): the "
            "controller FMU (libcosim, Ecos, SSP packages, export-controller, export-system) "
            "sends thrusts in N and no ESC commands; run it with the native master "
            "(ftc-cosim run, --master native)"
        )
        raise OspError(msg)


def controller_parameters(scenario: Scenario, command_delay_steps: int = 1) -> dict[str, Any]:
    """The controller FMU's parameter values that reproduce ``scenario``'s control block.

    Parameters
    ----------
    scenario : Scenario
        Gains, allocator, fault belief, reference trajectory, sensor noise and seed,
        control period, and the vehicle the controller's model starts from.
    command_delay_steps : {0, 1}
        Communication steps between a sample and the interval its command drives:
        1 for a Jacobi master (libcosim), 0 for one that applies the command in
        the step it was computed (``co_sim.run.master.simulate``'s default).

    Returns
    -------
    dict
        Parameter name to value (float, int, bool or str).
    """
    vehicle = scenario.vehicle_description()
    check_ideal_thrusters(vehicle)
    data = scenario.to_dict()
    data["model"] = vehicle_parameter_values(vehicle)
    values: dict[str, Any] = {}
    for name, kind, path in _layout_of(scenario):
        node: Any = data
        for part in path:
            node = node[part]
        if node is None:
            node = _OPTIONAL_REALS[path]
        values[name] = float(node) if kind == "Real" else node
    values[COMMAND_DELAY] = int(command_delay_steps)
    return values


def block_scenario(values: Mapping[str, Any]) -> Scenario:
    """The scenario (one control period long) that parameter ``values`` describe.

    Raises
    ------
    ScenarioError
        Naming the offending parameter, for a value the scenario schema rejects
        (a ``model.*`` value by its vehicle-file key).
    """
    n_thrusters = thruster_count(values)
    data: dict[str, Any] = {section: {} for section in _SECTIONS}
    model: dict[str, float] = {}
    vehicle: dict[str, str] = {}
    for name, kind, path in _parameter_layout(n_thrusters):
        value = values[name]
        if kind == "Real":
            value = float(value)
        elif kind == "Integer":
            value = int(value)
        elif kind == "Boolean":
            value = bool(value)
        if path[0] == "model":
            model[path[1]] = value
        elif path[0] == "vehicle":
            vehicle[path[1]] = str(value)
        elif len(path) == 1:
            data[path[0]] = value
        elif len(path) == 2:
            if path in _OPTIONAL_REALS and value == _OPTIONAL_REALS[path]:
                value = None
            data[path[0]][path[1]] = value
        else:
            data[path[0]].setdefault(path[1], []).append(value)
    data["name"] = "controller-fmu"
    data["duration_s"] = data["control_period_s"]
    name, description = vehicle["name"], vehicle["description"]
    data["vehicle"] = vehicle_table(name, description, model, n_thrusters)
    return scenario_from_dict(data, origin="(controller FMU parameters)")


def controller_variables(defaults: Mapping[str, Any] | None = None) -> list[FmuVariable]:
    """Every variable of the controller FMU, in value-reference order.

    The per-thruster inputs and outputs (``current``, ``fault``, ``thrust_cmd``,
    ``psi``, ``current_meas``, ``fdi_*``) have one entry per thruster of the
    vehicle the defaults describe (:func:`thruster_count`).

    Parameters
    ----------
    defaults : mapping, optional
        Parameter start values (:func:`controller_parameters`); those of the
        built-in ``case1`` when omitted.
    """
    if defaults is None:
        defaults = controller_parameters(builtin_scenario("case1"))
    n_thrusters = thruster_count(defaults)
    out: list[FmuVariable] = []
    pose = ("x (m)", "y (m)", "z (m, down)", "roll (rad)", "pitch (rad)", "yaw (rad)")
    body = ("u (m/s)", "v (m/s)", "w (m/s)", "p (rad/s)", "q (rad/s)", "r (rad/s)")
    rate = ("x (m/s)", "y (m/s)", "z (m/s)", "roll (rad/s)", "pitch (rad/s)", "yaw (rad/s)")
    accel = ("x (m/s2)", "y (m/s2)", "z (m/s2)", "roll (rad/s2)", "pitch (rad/s2)", "yaw (rad/s2)")
    axes = AXIS_NAMES
    thrusters = tuple(f"thruster {i}" for i in range(1, n_thrusters + 1))

    def block(base: str, labels, kind: str, causality: str, start, text: str) -> None:
        for name, label in zip(indexed_names(base, len(labels)), labels, strict=True):
            out.append(FmuVariable(name, kind, causality, start, f"{text}: {label}"))

    block("eta", pose, "Real", "input", 0.0, "true pose, NED")
    block("nu", body, "Real", "input", 0.0, "true body velocity")
    block("current", thrusters, "Real", "input", 0.0, "motor current (A)")
    block("fault", thrusters, "Integer", "input", 0, "oracle fault mode (0 ok, 1 lost, 2 jammed)")
    block("thrust_cmd", thrusters, "Real", "output", None, "commanded force (N)")
    block("psi", thrusters, "Real", "output", None, "fault belief, diagonal of Psi (Eq. 15)")
    block("held_dofs", axes, "Integer", "output", None, "1 if the task axis is held")
    out.append(
        FmuVariable("saturated", "Boolean", "output", None, "a command reaches the thrust limit")
    )
    block("unallocated", accel, "Real", "output", None, "task acceleration not produced")
    block("eta_meas", pose, "Real", "output", None, "measured pose, NED")
    block("nu_meas", body, "Real", "output", None, "measured body velocity")
    block("current_meas", thrusters, "Real", "output", None, "measured motor current (A)")
    block("x_d", pose, "Real", "output", None, "reference pose, NED")
    block("x_d_dot", rate, "Real", "output", None, "reference velocity, NED")
    block("x_d_ddot", accel, "Real", "output", None, "reference acceleration, NED")
    block("fdi_mode", thrusters, "Integer", "output", None, "detector's isolated fault mode")
    block("fdi_detected_at", thrusters, "Real", "output", None, "fault declared at (s), -1 none")
    out.append(
        FmuVariable("sample_time", "Real", "output", None, "time of the sample the outputs use (s)")
    )
    out.append(
        FmuVariable(
            COMMAND_DELAY,
            "Integer",
            "parameter",
            int(defaults.get(COMMAND_DELAY, 1)),
            "steps between a sample and the interval its command drives: 1 in a Jacobi "
            "master (libcosim), 0 if the master applies the output in the same step; "
            "pairs currents with commands in the detector",
        )
    )
    blocks = {b.name: b for b in parameter_blocks(n_thrusters)}
    for name, kind, path in _parameter_layout(n_thrusters):
        key = ".".join(str(p) for p in path[:2]) if path[0] != "model" else "model"
        if path[0] in _TOP_LEVEL:
            text = _TOP_LEVEL[path[0]][1]
        elif path[0] == "vehicle":
            text = _VEHICLE_STRINGS[name][1]
        elif path[0] == "model":
            b = blocks[path[1].partition("[")[0]]
            unit = f" ({b.unit})" if b.unit else ""
            text = f"controller model's {b.description}{unit}, before hydro_scale"
        else:
            text = _PARAMETER_DOCS.get(key, key)
        out.append(FmuVariable(name, kind, "parameter", defaults[name], text))
    return out


class ControllerPorts:
    """The FMU's variable storage: input, output and parameter values.

    Inputs and outputs are numpy arrays the FMU getters and setters index into,
    the per-thruster ones of length :attr:`n_thrusters` (that of the vehicle the
    defaults describe); parameters are a dict by name.
    """

    def __init__(self, defaults: Mapping[str, Any]):
        self.parameters: dict[str, Any] = dict(defaults)
        n = thruster_count(defaults)
        self.n_thrusters = n
        self.eta = np.zeros(N_DOF)
        self.nu = np.zeros(N_DOF)
        self.current = np.zeros(n)
        self.fault = np.zeros(n, dtype=np.int64)
        self.thrust_cmd = np.zeros(n)
        self.psi = np.ones(n)
        self.held_dofs = np.ones(N_DOF, dtype=np.int64)
        self.saturated = False
        self.unallocated = np.zeros(N_DOF)
        self.eta_meas = np.zeros(N_DOF)
        self.nu_meas = np.zeros(N_DOF)
        self.current_meas = np.zeros(n)
        self.x_d = np.zeros(N_DOF)
        self.x_d_dot = np.zeros(N_DOF)
        self.x_d_ddot = np.zeros(N_DOF)
        self.fdi_mode = np.zeros(n, dtype=np.int64)
        self.fdi_detected_at = np.full(n, -1.0)
        self.sample_time = 0.0


class ControllerBlock:
    """One sample per ``doStep``: sense, believe, reference, control, hold.

    The same objects as the native master (:func:`co_sim.run.master.build_controller`,
    ``build_trajectory``, ``build_detector``, :class:`co_sim.scenario.sensors.SensorModel`)
    built from the parameters, so a run gives the same numbers as
    :func:`co_sim.run.master.simulate`.

    At ``step(t_k)`` the block adds the seeded noise to the inputs (the plant's
    outputs at ``t_k``), forms ``Psi`` (oracle: from the ``fault`` inputs;
    detector: from the measured currents, paired with the command that drove the
    plant over ``[t_{k-1}, t_k)``), evaluates the reference at ``t_k = t0 + k h``
    (an integer count times the period, not the master's floating time) and the
    control law, and writes the command and diagnostics to the outputs, where
    they stay until the next step.

    Parameters
    ----------
    ports : ControllerPorts
        Inputs, outputs and parameter values.
    start_time : float
        ``t0`` of the experiment (s).

    Raises
    ------
    ScenarioError
        For parameter values the scenario schema rejects.
    """

    def __init__(self, ports: ControllerPorts, start_time: float = 0.0):
        from co_sim.scenario.build import build_controller, build_detector, build_trajectory

        self.ports = ports
        self.scenario = block_scenario(ports.parameters)
        delay = int(ports.parameters[COMMAND_DELAY])
        if delay not in (0, 1):
            msg = f"{COMMAND_DELAY} must be 0 or 1, got {delay}"
            raise OspError(msg)
        self.period = self.scenario.control_period_s
        self.start_time = float(start_time)
        self.controller = build_controller(self.scenario)
        self.trajectory = build_trajectory(self.scenario)
        self.detector = build_detector(self.scenario)
        n = self.scenario.n_thrusters
        self.sensors = SensorModel(self.scenario.noise, self.scenario.seed, n)
        self._history = deque([np.zeros(n)] * (delay + 1), maxlen=delay + 1)
        self.samples = 0

    def _sample_index(self, current_time: float, step_size: float) -> int:
        h = self.period
        if abs(step_size - h) > 1e-9 * h:
            msg = (
                f"communication step {step_size!r} s differs from the block's sampling "
                f"period control_period_s = {h!r} s"
            )
            raise OspError(msg)
        k = round((current_time - self.start_time) / h)
        if abs(current_time - (self.start_time + k * h)) > 1e-6 * h or k != self.samples:
            msg = (
                f"doStep at t = {current_time!r} s is not sample {self.samples} "
                f"(t = {self.start_time + self.samples * h!r} s): one doStep per period, in order"
            )
            raise OspError(msg)
        return k

    def step(self, current_time: float, step_size: float) -> None:
        """Sample the inputs at ``current_time`` and hold the command in the outputs.

        Raises
        ------
        OspError
            When the step is not the next sample of period ``control_period_s``.
        FtcError
            From the control law (an infeasible fault set, a kinematic singularity).
        """
        p = self.ports
        k = self._sample_index(current_time, step_size)
        t = self.start_time + k * self.period
        sensors = self.sensors
        sensors.measure(p.eta, p.nu, p.current)
        if self.detector is None:
            psi = np.where(p.fault == 0, 1.0, 0.0)
        else:
            fdi = self.detector.update(t, self._history[0], sensors.current_meas)
            psi = np.array(fdi.psi, dtype=float)
            p.fdi_mode[:] = fdi.mode
            p.fdi_detected_at[:] = [-1.0 if d is None else float(d) for d in fdi.detected_at]
        x_d, x_d_dot, x_d_ddot = self.trajectory.reference(t)
        ctrl = self.controller.step(
            t, sensors.eta_meas, sensors.nu_meas, x_d, x_d_dot, x_d_ddot, psi
        )
        self._history.append(np.array(ctrl.thrust_cmd, dtype=float))
        self.samples = k + 1
        p.thrust_cmd[:] = ctrl.thrust_cmd
        p.psi[:] = psi
        p.held_dofs[:] = 0
        p.held_dofs[list(ctrl.held_dofs)] = 1
        p.saturated = bool(ctrl.saturated)
        p.unallocated[:] = ctrl.unallocated
        p.eta_meas[:] = sensors.eta_meas
        p.nu_meas[:] = sensors.nu_meas
        p.current_meas[:] = sensors.current_meas
        p.x_d[:] = x_d
        p.x_d_dot[:] = x_d_dot
        p.x_d_ddot[:] = x_d_ddot
        p.sample_time = t


_MESSAGES: dict[str, deque] = {}


def record_message(instance_name: str, text: str) -> None:
    """Keep an FMU instance's error message where an in-process master can read it.

    The FMU reports errors through the FMI logger as any FMU does; libcosim's C
    API gives a master no access to those messages, so when the FMU runs in the
    master's own Python process the slave also records them here.
    """
    _MESSAGES.setdefault(instance_name, deque(maxlen=8)).append(text)


def recent_messages(instance_name: str, clear: bool = True) -> list[str]:
    """Error messages an in-process controller FMU instance recorded, oldest first."""
    messages = list(_MESSAGES.get(instance_name, ()))
    if clear:
        _MESSAGES.pop(instance_name, None)
    return messages


def slave_script() -> Path:
    """The pythonfmu slave script shipped with the package (copied into each FMU)."""
    return _SLAVE_SCRIPT


def _restore_sys_path(saved: list[str]) -> None:
    sys.path[:] = saved


def export_controller_fmu(
    output: Path,
    scenario: Scenario | None = None,
    *,
    command_delay_steps: int = 1,
) -> Path:
    """Export the control block as an FMI 2.0 Co-Simulation FMU with pythonfmu.

    The FMU's parameter start values reproduce ``scenario`` (``case1`` when None),
    and its per-thruster inputs and outputs are those of the scenario's vehicle
    (``thrust_cmd[1..n]``, ...): an FMU is exported per thruster count, its
    ``model.*`` parameters (the vehicle's numbers) can still be changed at
    instantiation. Sensor noise lives inside the FMU: the scenario's seeded generator, so a run
    draws the same sequence as the native master (set the ``noise.*`` parameters
    to 0 for none).

    At run time the FMU needs the importing process to host CPython (>= 3.10)
    with this package (``odin-ftc-cosim``) and its dependencies importable: the
    FMU ships only its slave script and pythonfmu's glue, and the slave imports
    ``co_sim`` and ``ftc_component``. Python importers (fmpy, libcosimpy) work as
    they are; pythonfmu's Linux binary does not link ``libpython``, so a
    non-Python importer must load it first (``LD_PRELOAD``; not tested here).
    The slave module is cached per process: two controller FMUs of different
    package versions cannot run in one process.

    Parameters
    ----------
    output : Path
        The ``.fmu`` file to write (replaced if it exists; its directory is created).
    scenario : Scenario, optional
        The scenario whose control block the start values describe.
    command_delay_steps : {0, 1}
        See :func:`controller_parameters`.

    Returns
    -------
    Path
        The written FMU.

    Raises
    ------
    MissingExtraError
        When pythonfmu is not installed (the ``osp`` extra).
    OspError
        When the output path is not a ``.fmu`` file or pythonfmu fails.
    """
    require_extra("pythonfmu", "export the controller FMU")
    from pythonfmu.builder import FmuBuilder

    output = Path(output)
    if output.suffix != ".fmu":
        msg = f"controller FMU path {str(output)!r} must end in .fmu"
        raise OspError(msg)
    if output.is_dir():
        msg = f"controller FMU path {str(output)!r} is a directory"
        raise OspError(msg)
    scenario = builtin_scenario("case1") if scenario is None else scenario
    defaults = controller_parameters(scenario, command_delay_steps)
    block_scenario(defaults)  # fail here, not inside the FMU, on invalid values
    output.parent.mkdir(parents=True, exist_ok=True)
    saved_path = list(sys.path)
    with tempfile.TemporaryDirectory(prefix="odin-ctrl-fmu-") as tmp:
        work = Path(tmp)
        script = work / _SLAVE_SCRIPT.name
        shutil.copy2(_SLAVE_SCRIPT, script)
        resource = work / "resources_src" / DEFAULTS_RESOURCE
        resource.parent.mkdir()
        resource.write_text(
            json_text(
                {
                    "parameters": defaults,
                    "scenario": scenario.to_dict(),
                    "package_version": __version__,
                },
                indent=1,
                sort_keys=True,
            ),
            encoding="utf-8",
        )
        built = work / "out" / output.name
        try:
            FmuBuilder.build_FMU(
                script,
                dest=built,
                project_files=[resource],
                canHandleVariableCommunicationStepSize=False,
                canGetAndSetFMUstate=False,
            )
        except Exception as exc:  # pythonfmu raises bare exceptions of many kinds
            msg = f"pythonfmu could not build the controller FMU: {type(exc).__name__}: {exc}"
            raise OspError(msg) from exc
        finally:
            _restore_sys_path(saved_path)
        _finish_model_description(built)
        tmp_out = output.with_name(output.name + ".part")
        shutil.copyfile(built, tmp_out)
        tmp_out.replace(output)
    return output


def _finish_model_description(fmu: Path) -> None:
    """Add the ``InitialUnknowns`` pythonfmu leaves out of ``modelDescription.xml``."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(fmu) as z:
        entries = {info.filename: z.read(info) for info in z.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    structure = root.find("ModelStructure")
    outputs = structure.find("Outputs") if structure is not None else None
    if outputs is not None and structure.find("InitialUnknowns") is None:
        initial = ET.SubElement(structure, "InitialUnknowns")
        for unknown in outputs:
            ET.SubElement(initial, "Unknown", {"index": unknown.get("index")})
    ET.indent(root)
    text = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    entries["modelDescription.xml"] = text
    tmp = fmu.with_name(fmu.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    tmp.replace(fmu)


def read_fmu_defaults(fmu: Path) -> dict[str, Any]:
    """The ``odin_ftc_defaults.json`` of an exported controller FMU."""
    with contextlib.closing(zipfile.ZipFile(fmu)) as z:
        return json.loads(z.read(f"resources/{DEFAULTS_RESOURCE}").decode("utf-8"))
