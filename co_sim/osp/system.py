"""The plant and controller FMUs as an OSP system structure that libcosim loads."""

from __future__ import annotations

import math
import re
import shutil
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from co_sim.fmu.variables import indexed_names
from co_sim.fmu.vehicle_parameters import vehicle_parameter_values
from co_sim.osp.controller_fmu import (
    CONTROLLER_MODEL_NAME,
    block_scenario,
    check_ideal_thrusters,
    controller_parameters,
    export_controller_fmu,
    read_fmu_defaults,
    thruster_count,
)
from co_sim.osp.errors import OspError
from co_sim.outputs import json_text
from co_sim.scenario.spec import Scenario
from ftc_component.axes import N_DOF
from ftc_component.faults import FAULT_MODES

__all__ = [
    "OSP_NAMESPACE",
    "COMMAND_DELAY_STEPS",
    "PLANT_FMI_VERSION",
    "check_no_current",
    "check_exportable",
    "PLANT_NAME",
    "CONTROLLER_NAME",
    "SYSTEM_FILE",
    "FAULTS_FILE",
    "fault_scenario",
    "SCENARIO_FILE",
    "PLANT_FILE",
    "CONTROLLER_FILE",
    "Connection",
    "OspSystem",
    "SystemDescription",
    "system_connections",
    "plant_thruster_count",
    "check_plant_fmu",
    "plant_initial_values",
    "fault_events",
    "export_system",
    "read_system",
    "check_system",
]

PLANT_FMI_VERSION = 2
"""The FMI version of the plant FMU in an OSP system and an SSP package (libcosim,
Ecos and fmpy's SSP master all import FMI 2.0)."""

COMMAND_DELAY_STEPS = 1
"""Control periods from a command's sample to the interval it drives in an OSP system
or SSP package: every master that runs them (libcosim, Ecos, fmpy.ssp) steps both FMUs
on the inputs of the step's start (Jacobi), so the command computed from the sample at
``t_k`` reaches the plant for ``[t_{k+1}, t_{k+2})``, and the plant's first interval has
the controller's start outputs (zero thrust)."""

OSP_NAMESPACE = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
"""XML namespace of ``OspSystemStructure.xml`` (libcosim's schema, version 0.1)."""

PLANT_NAME = "odin"
"""Simulator name of the plant FMU in the system (the plant FMU's model identifier, the
same for every vehicle)."""

CONTROLLER_NAME = "controller"
"""Simulator name of the controller FMU in the system."""

SYSTEM_FILE = "OspSystemStructure.xml"
FAULTS_FILE = "faults.json"
"""libcosim scenario (``cosim_execution_load_scenario``) with the fault events."""
SCENARIO_FILE = "scenario.json"
"""The resolved scenario the system was exported from (for ``run_record``)."""
PLANT_FILE = "odin_plant.fmu"
CONTROLLER_FILE = "odin_ftc_controller.fmu"

_THRUST_CMD = re.compile(r"thrust_cmd\[(\d+)\]")
"""A plant FMU's thrust command input; its largest index is the thruster count."""


@dataclass(frozen=True)
class Connection:
    """One variable connection: ``source.output -> target.input``."""

    source: str
    output: str
    target: str
    input: str

    def __str__(self) -> str:
        return f"{self.source}.{self.output} -> {self.target}.{self.input}"


def system_connections(n_thrusters: int) -> list[Connection]:
    """The loop: plant ``eta``, ``nu``, ``current`` to the controller, ``thrust_cmd`` back.

    Parameters
    ----------
    n_thrusters : int
        The vehicle's thruster count (ODIN's 8): ``12 + 2 n`` connections.
    """
    out = [
        Connection(PLANT_NAME, name, CONTROLLER_NAME, name)
        for base, count in (("eta", N_DOF), ("nu", N_DOF), ("current", n_thrusters))
        for name in indexed_names(base, count)
    ]
    out += [
        Connection(CONTROLLER_NAME, name, PLANT_NAME, name)
        for name in indexed_names("thrust_cmd", n_thrusters)
    ]
    return out


def plant_thruster_count(fmu: Path) -> int | None:
    """The largest ``i`` of a plant FMU's ``thrust_cmd[i]``; None if it cannot be read.

    An unreadable FMU is left for libcosim to refuse with its own message, as is
    one that lacks some ``thrust_cmd[i]`` below the largest.
    """
    try:
        with zipfile.ZipFile(fmu) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
    except (OSError, KeyError, zipfile.BadZipFile, ET.ParseError):
        return None
    variables = root.find("ModelVariables")  # FMI 2.0 ScalarVariable, FMI 3.0 Float64, ...
    if variables is None:
        return None
    found = (_THRUST_CMD.fullmatch(v.get("name", "")) for v in variables)
    return max((int(m.group(1)) for m in found if m), default=None)


def check_plant_fmu(where: str, fmu: Path, scenario: Scenario) -> None:
    """Refuse a plant FMU whose thruster count is not the scenario's vehicle's.

    Raises
    ------
    OspError
        Naming ``where``, the FMU and both counts.
    """
    count = plant_thruster_count(fmu)
    if count is not None and count != scenario.n_thrusters:
        msg = (
            f"{where}: the plant FMU {str(fmu)!r} has {count} thrusters but "
            f"{scenario.vehicle_name} has {scenario.n_thrusters}: export the system again "
            "for this scenario (its vehicle's FMU: ftc-cosim build-fmu --vehicle)"
        )
        raise OspError(msg)


def plant_initial_values(scenario: Scenario) -> dict[str, float]:
    """Plant FMU parameters: physical parameters, internal step, initial state (SI, rad).

    The physical parameters are the scenario's vehicle's numbers
    (:func:`~co_sim.fmu.vehicle_parameters.vehicle_parameter_values`): every one is set,
    so the system
    runs its vehicle whatever start values the plant FMU was built with.
    """
    from co_sim.scenario.build import build_trajectory, initial_state

    eta0, nu0 = initial_state(scenario, build_trajectory(scenario))
    values = vehicle_parameter_values(scenario.vehicle_description())
    values["internal_step"] = float(scenario.plant.internal_step_s)
    values.update(zip(indexed_names("eta0", N_DOF), (float(x) for x in eta0), strict=True))
    values.update(zip(indexed_names("nu0", N_DOF), (float(x) for x in nu0), strict=True))
    return values


def fault_events(scenario: Scenario) -> list[dict[str, Any]]:
    """The scenario's fault events as libcosim scenario events (``override`` actions).

    Each event changes the plant's ``fault[i]`` (and ``efficiency[i]`` when set)
    and the controller's oracle input ``fault[i]`` at ``k h``, the first control
    step at or after the event time (the step the native master applies it at).
    """
    h = scenario.control_period_s
    events = []
    for event in scenario.faults:
        t = scenario.fault_step(event) * h
        name = f"fault[{event.thruster}]"
        mode = FAULT_MODES[event.mode]
        events.append({"time": t, "model": PLANT_NAME, "variable": name, "value": mode})
        if event.efficiency is not None:
            efficiency = f"efficiency[{event.thruster}]"
            events.append(
                {"time": t, "model": PLANT_NAME, "variable": efficiency, "value": event.efficiency}
            )
        events.append({"time": t, "model": CONTROLLER_NAME, "variable": name, "value": mode})
    return events


def fault_scenario(scenario: Scenario) -> dict[str, Any]:
    """libcosim's scenario file (``faults.json``) of the scenario's fault events."""
    return {
        "description": f"fault events of scenario {scenario.name!r}",
        "defaults": {"action": "override"},
        "events": fault_events(scenario),
        "end": float(scenario.duration_s),
    }


@dataclass(frozen=True)
class OspSystem:
    """Paths of an exported system."""

    directory: Path
    system_file: Path
    faults_file: Path
    scenario_file: Path
    plant_fmu: Path
    controller_fmu: Path


def _typed_element(value: Any) -> tuple[str, str]:
    if isinstance(value, bool):
        return "Boolean", "true" if value else "false"
    if isinstance(value, int):
        return "Integer", str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            msg = f"initial value {value!r} is not finite"
            raise OspError(msg)
        return "Real", repr(value)
    return "String", str(value)


def _q(tag: str) -> str:
    return f"{{{OSP_NAMESPACE}}}{tag}"


def _system_xml(scenario: Scenario, plant_values, controller_values) -> ET.ElementTree:
    ET.register_namespace("", OSP_NAMESPACE)
    h = repr(float(scenario.control_period_s))
    root = ET.Element(_q("OspSystemStructure"), {"version": "0.1"})
    ET.SubElement(root, _q("StartTime")).text = "0.0"
    ET.SubElement(root, _q("BaseStepSize")).text = h
    ET.SubElement(root, _q("Algorithm")).text = "fixedStep"
    simulators = ET.SubElement(root, _q("Simulators"))
    for name, source, values in (
        (PLANT_NAME, PLANT_FILE, plant_values),
        (CONTROLLER_NAME, CONTROLLER_FILE, controller_values),
    ):
        sim = ET.SubElement(
            simulators, _q("Simulator"), {"name": name, "source": source, "stepSize": h}
        )
        initial = ET.SubElement(sim, _q("InitialValues"))
        for variable, value in values.items():
            kind, text = _typed_element(value)
            item = ET.SubElement(initial, _q("InitialValue"), {"variable": variable})
            ET.SubElement(item, _q(kind), {"value": text})
    connections = ET.SubElement(root, _q("Connections"))
    for c in system_connections(scenario.n_thrusters):
        conn = ET.SubElement(connections, _q("VariableConnection"))
        ET.SubElement(conn, _q("Variable"), {"simulator": c.source, "name": c.output})
        ET.SubElement(conn, _q("Variable"), {"simulator": c.target, "name": c.input})
    tree = ET.ElementTree(root)
    ET.indent(tree)
    return tree


def check_no_current(scenario: Scenario) -> None:
    """Refuse a scenario with an ocean current: OSP systems and SSP packages carry none yet.

    The plant FMU has the ``current_ned`` inputs, but the exported systems do not
    drive them, so such a run would go without the current, silently. The native
    master runs it (``ftc-cosim run`` without ``--master``).

    Raises
    ------
    OspError
    """
    if not scenario.current.is_zero:
        msg = (
            f"scenario {scenario.name!r} has an ocean current, which OSP systems and SSP "
            "packages do not carry yet: run it with the native master"
        )
        raise OspError(msg)


def check_exportable(scenario: Scenario) -> None:
    """Refuse what OSP systems and SSP packages cannot carry: an ocean current
    (:func:`check_no_current`) and a vehicle on measured thruster curves
    (:func:`~co_sim.osp.controller_fmu.check_ideal_thrusters`). Call it before anything
    is built or written.

    Raises
    ------
    OspError
    """
    check_no_current(scenario)
    check_ideal_thrusters(scenario.vehicle_description())


def export_system(
    scenario: Scenario,
    out_dir: Path,
    *,
    plant_fmu: Path | None = None,
    controller_fmu: Path | None = None,
) -> OspSystem:
    """Write the OSP system of ``scenario`` into ``out_dir``.

    The directory receives the FMI 2.0 plant FMU, the controller FMU (exported
    for the scenario unless given), ``OspSystemStructure.xml`` (simulators with
    the scenario's parameters as initial values, the control period as base and
    simulator step, the ``12 + 2 n`` connections of the loop for the vehicle's ``n``
    thrusters: 28 for ODIN), ``faults.json``
    (a libcosim scenario with the fault events, ``end`` = the scenario's duration)
    and ``scenario.json`` (the resolved scenario). libcosim steps the system as
    a Jacobi master: the command computed from the sample at ``t_k`` drives the
    plant over ``[t_{k+1}, t_{k+2})``.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario.
    out_dir : Path
        Created if missing; the files above are replaced.
    plant_fmu : Path, optional
        An FMI 2.0 plant FMU with the vehicle's thruster count; the scenario's
        vehicle's (:func:`co_sim.fmu.build.scenario_fmu`) by default.
    controller_fmu : Path, optional
        A controller FMU from :func:`export_controller_fmu` for the scenario's
        vehicle; exported when omitted.

    Returns
    -------
    OspSystem
        The written files.

    Raises
    ------
    OspError
        When ``out_dir`` is not a directory, or the plant FMU's thruster count is
        not the vehicle's.
    """
    check_exportable(scenario)
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        msg = f"system directory {str(out_dir)!r} exists and is not a directory"
        raise OspError(msg)
    if plant_fmu is None:
        from co_sim.fmu.build import scenario_fmu

        plant_fmu = scenario_fmu(scenario, PLANT_FMI_VERSION)
    check_plant_fmu(f"system of scenario {scenario.name!r}", Path(plant_fmu), scenario)
    out_dir.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(plant_fmu, out_dir / PLANT_FILE)
    target = out_dir / CONTROLLER_FILE
    if controller_fmu is None:
        export_controller_fmu(target, scenario, command_delay_steps=1)
    else:
        shutil.copyfile(controller_fmu, target)
    controller_values = controller_parameters(scenario, command_delay_steps=1)
    tree = _system_xml(scenario, plant_initial_values(scenario), controller_values)
    system_file = out_dir / SYSTEM_FILE
    tree.write(system_file, encoding="utf-8", xml_declaration=True)
    faults = fault_scenario(scenario)
    faults_file = out_dir / FAULTS_FILE
    faults_file.write_text(json_text(faults, indent=2) + "\n", encoding="utf-8")
    scenario_file = out_dir / SCENARIO_FILE
    scenario_file.write_text(json_text(scenario.to_dict(), indent=2) + "\n", encoding="utf-8")
    return OspSystem(out_dir, system_file, faults_file, scenario_file, out_dir / PLANT_FILE, target)


@dataclass
class SystemDescription:
    """What :func:`read_system` finds in an ``OspSystemStructure.xml``.

    Attributes
    ----------
    path : Path
        The file.
    base_step : float or None
        ``BaseStepSize`` (s).
    sources : dict
        Simulator name to FMU path (resolved against the file's directory).
    step_sizes : dict
        Simulator name to ``stepSize`` (s) or None.
    initial_values : dict
        Simulator name to ``{variable: value}`` (float, int, bool or str).
    connections : list of Connection
        The ``VariableConnection`` elements, in file order.
    """

    path: Path
    base_step: float | None
    sources: dict[str, Path] = field(default_factory=dict)
    step_sizes: dict[str, float | None] = field(default_factory=dict)
    initial_values: dict[str, dict[str, Any]] = field(default_factory=dict)
    connections: list[Connection] = field(default_factory=list)


_PARSERS = {
    "Real": float,
    "Integer": int,
    "Boolean": lambda text: text.strip().lower() in ("true", "1"),
    "String": str,
}


def read_system(system_file: Path) -> SystemDescription:
    """Parse an OSP system structure (simulators, initial values, connections).

    Raises
    ------
    OspError
        When the file is missing, is not XML, or is not an OSP system structure.
    """
    path = Path(system_file)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        msg = f"no OSP system structure at {str(path)!r}"
        raise OspError(msg) from None
    except ET.ParseError as exc:
        msg = f"{str(path)!r} is not valid XML: {exc}"
        raise OspError(msg) from None
    if root.tag != _q("OspSystemStructure"):
        msg = f"{str(path)!r} is not an OspSystemStructure (root element {root.tag!r})"
        raise OspError(msg)
    base = root.findtext(_q("BaseStepSize"))
    desc = SystemDescription(path, float(base) if base else None)
    for sim in root.iterfind(f"{_q('Simulators')}/{_q('Simulator')}"):
        name = sim.get("name", "")
        desc.sources[name] = (path.parent / sim.get("source", "")).resolve()
        step = sim.get("stepSize")
        desc.step_sizes[name] = float(step) if step else None
        values: dict[str, Any] = {}
        for item in sim.iterfind(f"{_q('InitialValues')}/{_q('InitialValue')}"):
            for kind, parse in _PARSERS.items():
                typed = item.find(_q(kind))
                if typed is not None:
                    values[item.get("variable", "")] = parse(typed.get("value", ""))
        desc.initial_values[name] = values
    for conn in root.iterfind(f"{_q('Connections')}/{_q('VariableConnection')}"):
        ends = conn.findall(_q("Variable"))
        if len(ends) == 2:
            desc.connections.append(
                Connection(
                    ends[0].get("simulator", ""),
                    ends[0].get("name", ""),
                    ends[1].get("simulator", ""),
                    ends[1].get("name", ""),
                )
            )
    return desc


def check_system(desc: SystemDescription, scenario: Scenario) -> dict[str, Any]:
    """Check a system before libcosim runs it; return the controller's parameter values.

    libcosim accepts a system with a loop connection missing (the input keeps its
    start value) and aborts the process on a controller parameter that fails
    during initialisation, so both are checked here first.

    Raises
    ------
    OspError
        Naming each missing simulator or connection, a step size that is not the
        scenario's control period, a plant or controller FMU of another thruster
        count, an invalid controller parameter, or parameters that are not the
        scenario's (the log would then misdescribe the run).
    """
    where = str(desc.path)
    for name in (PLANT_NAME, CONTROLLER_NAME):
        if name not in desc.sources:
            msg = f"{where}: no simulator named {name!r} (found {sorted(desc.sources)})"
            raise OspError(msg)
    h = scenario.control_period_s
    steps = {"BaseStepSize": desc.base_step, **desc.step_sizes}
    for name, step in steps.items():
        if step is not None and abs(step - h) > 1e-12 * h:
            msg = f"{where}: {name} step {step!r} s is not the control period {h!r} s"
            raise OspError(msg)
    present = set(desc.connections)
    missing = [str(c) for c in system_connections(scenario.n_thrusters) if c not in present]
    if missing:
        msg = (
            f"{where} lacks {len(missing)} connection(s) of the control loop: "
            + ", ".join(missing)
            + " (libcosim would run the open loop, the inputs held at their start values)"
        )
        raise OspError(msg)
    controller_fmu = desc.sources[CONTROLLER_NAME]
    if not controller_fmu.is_file():
        msg = f"{where}: controller FMU {str(controller_fmu)!r} does not exist"
        raise OspError(msg)
    try:
        defaults = read_fmu_defaults(controller_fmu)
    except (KeyError, OSError, ValueError) as exc:
        msg = (
            f"{where}: {str(controller_fmu)!r} is not a {CONTROLLER_MODEL_NAME} FMU "
            f"exported by this package ({exc})"
        )
        raise OspError(msg) from None
    expected = controller_parameters(scenario, 1)
    try:
        exported_for = thruster_count(defaults["parameters"])
    except OspError as exc:
        msg = f"{where}: controller FMU {str(controller_fmu)!r}: {exc}"
        raise OspError(msg) from None
    if set(defaults["parameters"]) != set(expected):
        msg = (
            f"{where}: controller FMU {str(controller_fmu)!r} was exported for "
            f"a vehicle of {exported_for} thrusters, not {scenario.vehicle_name}'s "
            f"({scenario.n_thrusters} thrusters); export the "
            "system again for this scenario"
        )
        raise OspError(msg)
    check_plant_fmu(where, desc.sources[PLANT_NAME], scenario)
    values = dict(defaults["parameters"])
    values.update(desc.initial_values.get(CONTROLLER_NAME, {}))
    block_scenario(values)
    _check_same(where, CONTROLLER_NAME, values, expected, scenario)
    plant_values = desc.initial_values.get(PLANT_NAME, {})
    _check_same(where, PLANT_NAME, plant_values, plant_initial_values(scenario), scenario)
    return values


def _check_same(where: str, sim: str, found: dict, expected: dict, scenario: Scenario) -> None:
    differ = [
        f"{name} ({found.get(name)!r}, scenario {value!r})"
        for name, value in expected.items()
        if found.get(name) != value
    ]
    if differ:
        msg = (
            f"{where}: {sim} parameters differ from scenario {scenario.name!r}: "
            + ", ".join(differ[:5])
            + (f" and {len(differ) - 5} more" if len(differ) > 5 else "")
            + "; export the system again for this scenario"
        )
        raise OspError(msg)
