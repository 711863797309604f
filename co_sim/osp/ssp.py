"""The plant and controller FMUs as one SSP 1.0 package, one parameter set per scenario."""

from __future__ import annotations

import math
import re
import shutil
import tempfile
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from lxml import etree

from co_sim import __version__
from co_sim.osp.controller_fmu import (
    block_scenario,
    controller_parameters,
    export_controller_fmu,
)
from co_sim.osp.errors import OspError
from co_sim.osp.formats import SSP_SUFFIX
from co_sim.osp.system import (
    COMMAND_DELAY_STEPS,
    CONTROLLER_FILE,
    CONTROLLER_NAME,
    PLANT_FILE,
    PLANT_FMI_VERSION,
    PLANT_NAME,
    check_exportable,
    check_plant_fmu,
    fault_events,
    fault_scenario,
    plant_initial_values,
    system_connections,
)
from co_sim.outputs import json_text
from co_sim.scenario.spec import Scenario

__all__ = [
    "SSP_SUFFIX",
    "SSP_VERSION",
    "SSD_NAMESPACE",
    "SSC_NAMESPACE",
    "SSV_NAMESPACE",
    "OSP_ANNOTATIONS_NAMESPACE",
    "ECOS_SCENARIO_NAMESPACE",
    "ODIN_SSP_NAMESPACE",
    "OSP_ANNOTATION_TYPE",
    "ECOS_SCENARIO_ANNOTATION_TYPE",
    "ODIN_ANNOTATION_TYPE",
    "SYSTEM_STRUCTURE_FILE",
    "RESOURCES_DIR",
    "PLANT_SOURCE",
    "CONTROLLER_SOURCE",
    "PLAIN_NAME",
    "SspError",
    "is_plain_name",
    "check_plain_name",
    "FmuPort",
    "FmuInterface",
    "SspPackage",
    "fmu_interface",
    "schema_dir",
    "validate_ssp_xml",
    "parameter_set_files",
    "export_ssp",
]

SSP_VERSION = "1.0"
"""The SSP standard version written (``version`` of every ``.ssd`` and ``.ssv``)."""

SSD_NAMESPACE = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NAMESPACE = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NAMESPACE = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP_ANNOTATIONS_NAMESPACE = "http://opensimulationplatform.com/SSP/OSPAnnotations"
"""libcosim's SSP annotations (``osp:Algorithm``, ``osp:FixedStepAlgorithm``)."""
ECOS_SCENARIO_NAMESPACE = "http://github.com/Ecos-platform/libecos/resources/schema/ScenarioConfig"
"""Ecos's scenario format (``ecos:Scenario``), also read from an SSD annotation."""
ODIN_SSP_NAMESPACE = "urn:odin-ftc-cosim:ssp:1"
"""This package's annotation: the parameter set, its scenario and its fault events."""

# libcosim and Ecos match elements by their literal prefixed names (``ssd:System``),
# so the prefixes are part of the format, not a choice of style.
_NSMAP = {
    "ssd": SSD_NAMESPACE,
    "ssc": SSC_NAMESPACE,
    "ssv": SSV_NAMESPACE,
    "osp": OSP_ANNOTATIONS_NAMESPACE,
    "ecos": ECOS_SCENARIO_NAMESPACE,
    "odin": ODIN_SSP_NAMESPACE,
}

OSP_ANNOTATION_TYPE = "com.opensimulationplatform"
"""Annotation type libcosim reads in ``DefaultExperiment`` (the fixed-step algorithm)."""
ECOS_SCENARIO_ANNOTATION_TYPE = "com.github.ecos-platform.scenario"
"""Annotation type Ecos reads in ``DefaultExperiment`` (timed variable assignments)."""
ODIN_ANNOTATION_TYPE = "org.odin-ftc-cosim.parameter-set"
"""Annotation type of this package's ``odin:ParameterSet`` (on the ``ssd:System``)."""

SYSTEM_STRUCTURE_FILE = "SystemStructure.ssd"
"""The default variant (the first parameter set); ``<set>.ssd`` beside it for each set."""
RESOURCES_DIR = "resources"
PLANT_SOURCE = f"{RESOURCES_DIR}/{PLANT_FILE}"
CONTROLLER_SOURCE = f"{RESOURCES_DIR}/{CONTROLLER_FILE}"
_SSV_FILE = "{component}.ssv"
_FAULTS_FILE = "faults.json"
_SCENARIO_FILE = "scenario.json"

_SYSTEM_NAME = "odin_ftc_loop"
PLAIN_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,99}")
"""A name that is never a path: a parameter set, a component, each segment of a member's
path. It starts with a letter, digit or ``_`` (so it is never ``.``, ``..`` or absolute),
holds no ``/`` or ``\\`` and at most 100 characters."""
_ZIP_DATE_TIME = (1980, 1, 1, 0, 0, 0)
_FMI_TYPES = {
    "Real": "Real",
    "Integer": "Integer",
    "Enumeration": "Integer",
    "Boolean": "Boolean",
    "String": "String",
}
"""FMI 2.0 variable type to SSP connector / parameter type."""

# Controller outputs that have no unit in the pythonfmu FMU take the units of the
# plant variable measuring the same quantity (its UnitDefinitions are the source).
_SAME_UNITS_AS_PLANT = {
    "eta_meas": "eta",
    "x_d": "eta",
    "nu_meas": "nu",
    "x_d_dot": "nu",
    "current_meas": "current",
    "fdi_detected_at": "internal_step",
    "sample_time": "internal_step",
}
_ACCELERATION_UNITS = {"m/s": "m/s2", "rad/s": "rad/s2"}
_ACCELERATIONS = ("x_d_ddot", "unallocated")
"""Controller outputs in the units of ``nu``'s time derivative."""


class SspError(OspError):
    """An SSP package cannot be written, is not one of ours, or does not match its FMUs."""


@dataclass(frozen=True)
class FmuPort:
    """One variable of an FMU as an SSP connector or parameter sees it.

    Attributes
    ----------
    name : str
        The FMU variable's name (``eta[1]``).
    type : {"Real", "Integer", "Boolean", "String"}
    causality : str
        FMI causality (``input``, ``output``, ``parameter``, ...).
    unit : str or None
        The FMU's unit, None when it declares none.
    description : str or None
    """

    name: str
    type: str
    causality: str
    unit: str | None
    description: str | None


@dataclass(frozen=True)
class FmuInterface:
    """The variables and unit definitions of one FMU (its ``modelDescription.xml``)."""

    ports: dict[str, FmuPort]
    units: dict[str, dict[str, float]]
    """Unit name to its SI base-unit exponents, ``factor`` and ``offset``."""


@dataclass(frozen=True)
class SspPackage:
    """A written package: its path and the parameter sets it holds, default first."""

    path: Path
    parameter_sets: tuple[str, ...]

    @property
    def default_parameter_set(self) -> str:
        """The set :data:`SYSTEM_STRUCTURE_FILE` binds."""
        return self.parameter_sets[0]


def fmu_interface(fmu: Path | IO[bytes]) -> FmuInterface:
    """Read the variables and units of an FMI 2.0 FMU with fmpy.

    Parameters
    ----------
    fmu : Path or binary file
        The ``.fmu`` file, or its bytes opened as a file (an FMU inside a package).

    Raises
    ------
    SspError
        When the file is not an FMU fmpy can read.
    """
    from fmpy import read_model_description

    try:
        md = read_model_description(str(fmu) if isinstance(fmu, Path) else fmu, validate=False)
    except Exception as exc:  # fmpy raises bare exceptions for a bad archive or XML
        where = str(fmu) if isinstance(fmu, Path) else "an FMU in the package"
        msg = f"{where!r} is not a readable FMU: {type(exc).__name__}: {exc}"
        raise SspError(msg) from None
    ports = {}
    for v in md.modelVariables:
        kind = _FMI_TYPES.get(v.type)
        if kind is None:
            continue
        ports[v.name] = FmuPort(v.name, kind, v.causality, v.unit, v.description)
    units = {}
    for u in md.unitDefinitions:
        base = u.baseUnit
        exponents = (
            {}
            if base is None
            else {k: getattr(base, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")}
        )
        if base is not None:
            exponents.update(factor=base.factor, offset=base.offset)
        units[u.name] = exponents
    return FmuInterface(ports, units)


def schema_dir() -> Path:
    """The SSP 1.0 XML schemas (the Modelica Association's XSDs) that fmpy ships."""
    import fmpy

    return Path(fmpy.__file__).parent / "ssp" / "schema"


_SCHEMAS: dict[str, etree.XMLSchema] = {}
_SCHEMA_FILES = {
    SSD_NAMESPACE: "SystemStructureDescription.xsd",
    SSV_NAMESPACE: "SystemStructureParameterValues.xsd",
}


def validate_ssp_xml(root: etree._Element, where: str) -> None:
    """Validate an ``.ssd`` or ``.ssv`` root element against its SSP 1.0 schema.

    Raises
    ------
    SspError
        Naming ``where`` and the schema's first complaints.
    """
    namespace = etree.QName(root).namespace
    name = _SCHEMA_FILES.get(namespace)
    if name is None:
        msg = f"{where}: root element {root.tag!r} is not an SSP 1.0 SSD or SSV"
        raise SspError(msg)
    schema = _SCHEMAS.get(name)
    if schema is None:
        schema = _SCHEMAS[name] = etree.XMLSchema(etree.parse(str(schema_dir() / name)))
    if not schema.validate(root):
        errors = "; ".join(f"line {e.line}: {e.message}" for e in list(schema.error_log)[:3])
        msg = f"{where} is not valid SSP {SSP_VERSION} ({name}): {errors}"
        raise SspError(msg)


def parameter_set_files(name: str) -> dict[str, str]:
    """Paths inside the package of parameter set ``name``'s files.

    Returns
    -------
    dict
        ``ssd`` (its variant), ``odin`` and ``controller`` (the components'
        ``.ssv``), ``faults`` (libcosim's scenario file) and ``scenario`` (the
        resolved scenario).
    """
    folder = f"{RESOURCES_DIR}/{name}"
    return {
        "ssd": f"{name}.ssd",
        PLANT_NAME: f"{folder}/{_SSV_FILE.format(component=PLANT_NAME)}",
        CONTROLLER_NAME: f"{folder}/{_SSV_FILE.format(component=CONTROLLER_NAME)}",
        "faults": f"{folder}/{_FAULTS_FILE}",
        "scenario": f"{folder}/{_SCENARIO_FILE}",
    }


def _q(prefix: str, tag: str) -> str:
    return f"{{{_NSMAP[prefix]}}}{tag}"


def _typed(value: Any, where: str) -> tuple[str, str]:
    """SSV element name and text of a parameter value."""
    if isinstance(value, bool):
        return "Boolean", "true" if value else "false"
    if isinstance(value, int):
        if not -(2**31) <= value < 2**31:
            msg = f"{where} = {value} does not fit the FMI Integer (32 bit)"
            raise SspError(msg)
        return "Integer", str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            msg = f"{where} = {value!r} is not finite"
            raise SspError(msg)
        return "Real", repr(value)
    if isinstance(value, str):
        return "String", value
    msg = f"{where} = {value!r} has no SSP type"
    raise SspError(msg)


def _units_element(parent: etree._Element, prefix: str, names, units) -> None:
    if not names:
        return
    element = etree.SubElement(parent, _q(prefix, "Units"))
    for name in sorted(names):
        unit = etree.SubElement(element, _q("ssc", "Unit"), {"name": name})
        base = units[name]
        attrs = {k: str(v) for k, v in base.items() if k not in ("factor", "offset") and v}
        if base.get("factor", 1.0) != 1.0:
            attrs["factor"] = repr(float(base["factor"]))
        if base.get("offset", 0.0) != 0.0:
            attrs["offset"] = repr(float(base["offset"]))
        etree.SubElement(unit, _q("ssc", "BaseUnit"), attrs)


def _parameter_set_xml(
    set_name: str, component: str, values: dict[str, Any], ports: dict[str, FmuPort], units
) -> etree._Element:
    root = etree.Element(
        _q("ssv", "ParameterSet"),
        {
            "version": SSP_VERSION,
            "name": set_name,
            "generationTool": f"odin-ftc-cosim {__version__}",
            "description": f"{component} parameters of scenario {set_name!r}",
        },
        nsmap={"ssv": SSV_NAMESPACE, "ssc": SSC_NAMESPACE},
    )
    parameters = etree.SubElement(root, _q("ssv", "Parameters"))
    used: set[str] = set()
    for name, value in values.items():
        kind, text = _typed(value, f"{component}.{name}")
        parameter = etree.SubElement(parameters, _q("ssv", "Parameter"), {"name": name})
        attrs = {"value": text}
        unit = ports[name].unit
        if kind == "Real" and unit is not None:
            attrs["unit"] = unit
            used.add(unit)
        etree.SubElement(parameter, _q("ssv", kind), attrs)
    _units_element(root, "ssv", used, units)
    return root


@dataclass(frozen=True)
class _Connector:
    name: str
    kind: str
    type: str
    unit: str | None
    description: str | None


def _connectors(
    plant: FmuInterface, controller: FmuInterface, n_thrusters: int
) -> dict[str, list[_Connector]]:
    """Each component's connectors: the loop's ends, the plant's and controller's outputs.

    Inputs the fault schedule drives (``fault``, ``efficiency``) are left out: SSP
    connects a connector or leaves it at its start value, and fmpy.ssp would wire
    an unconnected input connector to an arbitrary output.
    """
    loop = system_connections(n_thrusters)
    inputs = {(c.target, c.input) for c in loop}
    units: dict[tuple[str, str], str | None] = {}
    for c in loop:
        unit = plant.ports[c.output if c.source == PLANT_NAME else c.input].unit
        units[(c.source, c.output)] = units[(c.target, c.input)] = unit

    def controller_unit(name: str) -> str | None:
        if (CONTROLLER_NAME, name) in units:
            return units[(CONTROLLER_NAME, name)]
        base, _, index = name.partition("[")
        suffix = f"[{index}" if index else ""
        if base in _SAME_UNITS_AS_PLANT:
            other = _SAME_UNITS_AS_PLANT[base]
            port = plant.ports.get(other + suffix) or plant.ports.get(other)
            return None if port is None else port.unit
        if base in _ACCELERATIONS:
            port = plant.ports.get("nu" + suffix)
            return None if port is None else _ACCELERATION_UNITS.get(port.unit or "")
        return None

    out: dict[str, list[_Connector]] = {}
    for component, interface in ((PLANT_NAME, plant), (CONTROLLER_NAME, controller)):
        connectors = []
        for port in interface.ports.values():
            connected_input = (component, port.name) in inputs
            if port.causality != "output" and not connected_input:
                continue
            unit = port.unit
            if unit is None:
                unit = (
                    controller_unit(port.name)
                    if component == CONTROLLER_NAME
                    else units.get((component, port.name))
                )
            connectors.append(
                _Connector(port.name, port.causality, port.type, unit, port.description)
            )
        out[component] = connectors
    return out


def _check_parameters(component: str, values: dict[str, Any], ports: dict[str, FmuPort]) -> None:
    wrong = [
        name
        for name in values
        if name not in ports or ports[name].causality not in ("parameter", "input")
    ]
    if wrong:
        msg = (
            f"the {component} FMU has no parameter or input named "
            + ", ".join(repr(n) for n in wrong[:5])
            + (f" and {len(wrong) - 5} more" if len(wrong) > 5 else "")
        )
        raise SspError(msg)


def _annotation(parent: etree._Element, kind: str) -> etree._Element:
    annotations = parent.find(_q("ssd", "Annotations"))
    if annotations is None:
        annotations = etree.SubElement(parent, _q("ssd", "Annotations"))
    return etree.SubElement(annotations, _q("ssc", "Annotation"), {"type": kind})


def _variant_xml(
    scenario: Scenario,
    connectors: dict[str, list[_Connector]],
    units: dict[str, dict[str, float]],
) -> etree._Element:
    name = scenario.name
    files = parameter_set_files(name)
    h = float(scenario.control_period_s)
    root = etree.Element(
        _q("ssd", "SystemStructureDescription"),
        {
            "version": SSP_VERSION,
            "name": f"odin_ftc_{name}",
            "generationTool": f"odin-ftc-cosim {__version__}",
            "description": (
                f"{_vehicle_label(scenario)} plant FMU and fault-tolerant controller FMU in "
                f"closed loop, parameter set {name!r}"
            ),
        },
        nsmap={k: _NSMAP[k] for k in ("ssd", "ssc", "ssv", "osp", "ecos", "odin")},
    )
    system = etree.SubElement(
        root,
        _q("ssd", "System"),
        {
            "name": _SYSTEM_NAME,
            "description": "plant eta, nu, current to the controller; thrust_cmd back",
        },
    )
    elements = etree.SubElement(system, _q("ssd", "Elements"))
    used_units: set[str] = set()
    for component, source in ((PLANT_NAME, PLANT_SOURCE), (CONTROLLER_NAME, CONTROLLER_SOURCE)):
        element = etree.SubElement(
            elements,
            _q("ssd", "Component"),
            {
                "name": component,
                "type": "application/x-fmu-sharedlibrary",
                "source": source,
                "implementation": "CoSimulation",
            },
        )
        holder = etree.SubElement(element, _q("ssd", "Connectors"))
        for c in connectors[component]:
            attrs = {"name": c.name, "kind": c.kind}
            if c.description:
                attrs["description"] = c.description
            connector = etree.SubElement(holder, _q("ssd", "Connector"), attrs)
            type_attrs = {}
            if c.type == "Real" and c.unit is not None:
                type_attrs["unit"] = c.unit
                used_units.add(c.unit)
            etree.SubElement(connector, _q("ssc", c.type), type_attrs)
        bindings = etree.SubElement(element, _q("ssd", "ParameterBindings"))
        etree.SubElement(bindings, _q("ssd", "ParameterBinding"), {"source": files[component]})
    connections = etree.SubElement(system, _q("ssd", "Connections"))
    for c in system_connections(scenario.n_thrusters):
        etree.SubElement(
            connections,
            _q("ssd", "Connection"),
            {
                "startElement": c.source,
                "startConnector": c.output,
                "endElement": c.target,
                "endConnector": c.input,
            },
        )
    events = fault_events(scenario)
    ours = etree.SubElement(
        _annotation(system, ODIN_ANNOTATION_TYPE),
        _q("odin", "ParameterSet"),
        {
            "name": name,
            "scenario": files["scenario"],
            "faults": files["faults"],
            "commandDelaySteps": str(COMMAND_DELAY_STEPS),
            "description": (
                "SSP 1.0 has no events: at each FaultEvent's time (s, a communication "
                "point) the importer must set the variable before the step from that time "
                "(libcosim: load the 'faults' file with its scenario manager; Ecos reads "
                "the com.github.ecos-platform.scenario annotation). The controller "
                "expects a Jacobi master (commandDelaySteps = 1)."
            ),
        },
    )
    for event in events:
        kind, text = _typed(event["value"], event["variable"])
        etree.SubElement(
            ours,
            _q("odin", "FaultEvent"),
            {
                "time": repr(float(event["time"])),
                "element": event["model"],
                "variable": event["variable"],
                "type": kind,
                "value": text,
            },
        )
    _units_element(root, "ssd", used_units, units)
    experiment = etree.SubElement(
        root,
        _q("ssd", "DefaultExperiment"),
        {"startTime": "0.0", "stopTime": repr(float(scenario.duration_s))},
    )
    algorithm = etree.SubElement(
        _annotation(experiment, OSP_ANNOTATION_TYPE), _q("osp", "Algorithm")
    )
    etree.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), {"baseStepSize": repr(h)})
    if events:
        ecos = etree.SubElement(
            _annotation(experiment, ECOS_SCENARIO_ANNOTATION_TYPE),
            _q("ecos", "Scenario"),
            {"name": f"fault events of {name}", "eps": repr(h / 2)},
        )
        by_time: dict[float, list[dict[str, Any]]] = {}
        for event in events:
            by_time.setdefault(float(event["time"]), []).append(event)
        for t, group in by_time.items():
            action = etree.SubElement(ecos, _q("ecos", "action"), {"t": repr(t)})
            for event in group:
                kind, text = _typed(event["value"], event["variable"])
                variable = etree.SubElement(
                    action, _q("ecos", "variable"), {"id": f"{event['model']}::{event['variable']}"}
                )
                etree.SubElement(variable, _q("ecos", kind.lower()), {"value": text})
    return root


def _vehicle_label(scenario: Scenario) -> str:
    return scenario.vehicle_name


def _check_one_vehicle(scenarios: Sequence[Scenario]) -> None:
    """Refuse scenarios of different vehicles: a package holds one plant and one
    controller FMU, whose variables (and start values) are one vehicle's."""
    first = scenarios[0]
    for other in scenarios[1:]:
        if other.vehicle != first.vehicle:
            msg = (
                f"scenarios {first.name!r} ({first.vehicle_name}, {first.n_thrusters} "
                f"thrusters) and {other.name!r} ({other.vehicle_name}, {other.n_thrusters} "
                "thrusters) run different vehicles: an SSP package holds one vehicle's "
                "FMUs, so export one package per vehicle"
            )
            raise SspError(msg)


def _check_names(scenarios: Sequence[Scenario]) -> list[str]:
    if not scenarios:
        msg = "an SSP package needs at least one scenario"
        raise SspError(msg)
    names = [sc.name for sc in scenarios]
    for name in names:
        if not is_plain_name(name):
            msg = (
                f"scenario name {name!r} cannot name a parameter set: it names files in "
                "the package, so use letters, digits, '_', '-', '.' and '+' only"
            )
            raise SspError(msg)
        if name == Path(SYSTEM_STRUCTURE_FILE).stem:
            msg = f"scenario name {name!r} is the default variant's file name"
            raise SspError(msg)
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        msg = f"scenario names must differ within a package: {duplicates} given twice"
        raise SspError(msg)
    return names


def is_plain_name(name: str) -> bool:
    """Whether ``name`` matches :data:`PLAIN_NAME` (a name, never a path)."""
    return PLAIN_NAME.fullmatch(name) is not None


def check_plain_name(kind: str, name: str, where: str) -> None:
    """Refuse a name read from a package that is not a :data:`PLAIN_NAME`.

    Parameters
    ----------
    kind : str
        What the name names (``component``, ``parameter set``), for the message.
    name : str
    where : str
        The package and member it was read from.

    Raises
    ------
    SspError
        Naming the name and where it was found.
    """
    if not is_plain_name(name):
        msg = (
            f"{where}: {kind} name {name!r} is not a plain name (letters, digits, '_', '-', "
            "'.' and '+', starting with a letter, digit or '_', at most 100 characters); "
            "a name never names a path"
        )
        raise SspError(msg)


def _xml_bytes(root: etree._Element) -> bytes:
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _json_bytes(data: Any) -> bytes:
    return (json_text(data, indent=2) + "\n").encode("utf-8")


def export_ssp(
    scenarios: Sequence[Scenario],
    output: Path,
    *,
    plant_fmu: Path | None = None,
    controller_fmu: Path | None = None,
) -> SspPackage:
    """Write ``scenarios`` as one SSP 1.0 package: two FMUs, one parameter set each.

    The package holds, for parameter sets ``S`` (the scenario names, the first
    the default)::

        SystemStructure.ssd           the default variant (the first set)
        S.ssd                         one variant per set, binding only that set
        resources/odin_plant.fmu      the FMI 2.0 plant
        resources/odin_ftc_controller.fmu
        resources/S/odin.ssv          plant parameters (SI units as the FMU declares)
        resources/S/controller.ssv    controller parameters (command_delay_steps = 1)
        resources/S/faults.json       libcosim scenario file of the fault events
        resources/S/scenario.json     the resolved scenario

    Each variant binds one ``.ssv`` per component (SSP applies every binding of
    an element, the later winning, so alternatives are variants, not bindings).
    Connectors carry the FMUs' types and units; the ``12 + 2 n`` connections close
    the loop for the vehicle's ``n`` thrusters (28 for ODIN;
    :func:`co_sim.osp.system.system_connections`). ``DefaultExperiment`` gives
    the control period to libcosim (``osp:FixedStepAlgorithm``) and the fault
    events to Ecos (``ecos:Scenario``); the ``odin:ParameterSet`` annotation on
    the system lists the same events for any other importer. Every ``.ssd`` and
    ``.ssv`` is validated against the SSP 1.0 schemas before the package is
    written.

    Parameters
    ----------
    scenarios : sequence of Scenario
        At least one, all of one vehicle; distinct names made of letters, digits,
        ``_.+-``.
    output : Path
        The ``.ssp`` file (replaced; its directory is created).
    plant_fmu : Path, optional
        An FMI 2.0 plant FMU with the vehicle's thruster count; the vehicle's
        (:func:`co_sim.fmu.build.scenario_fmu`) by default.
    controller_fmu : Path, optional
        A controller FMU from :func:`export_controller_fmu` for the vehicle;
        exported when omitted.

    Returns
    -------
    SspPackage

    Raises
    ------
    SspError
        For an unusable name or output path, scenarios of different vehicles, a
        scenario parameter the FMUs lack, or XML that fails the schema.
    OspError
        When the plant FMU's thruster count is not the vehicle's.
    """
    output = Path(output)
    if output.suffix != SSP_SUFFIX:
        msg = f"SSP package path {str(output)!r} must end in {SSP_SUFFIX}"
        raise SspError(msg)
    if output.is_dir():
        msg = f"SSP package path {str(output)!r} is a directory"
        raise SspError(msg)
    names = _check_names(scenarios)
    _check_one_vehicle(scenarios)
    for scenario in scenarios:
        check_exportable(scenario)
    if plant_fmu is None:
        from co_sim.fmu.build import scenario_fmu

        plant_fmu = scenario_fmu(scenarios[0], PLANT_FMI_VERSION)
    check_plant_fmu(f"SSP package {str(output)!r}", Path(plant_fmu), scenarios[0])
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="odin-ssp-") as tmp:
        if controller_fmu is None:
            controller_fmu = export_controller_fmu(
                Path(tmp) / CONTROLLER_FILE, scenarios[0], command_delay_steps=COMMAND_DELAY_STEPS
            )
        plant = fmu_interface(Path(plant_fmu))
        controller = fmu_interface(Path(controller_fmu))
        connectors = _connectors(plant, controller, scenarios[0].n_thrusters)
        entries: dict[str, bytes] = {}
        for scenario in scenarios:
            files = parameter_set_files(scenario.name)
            plant_values = plant_initial_values(scenario)
            controller_values = controller_parameters(scenario, COMMAND_DELAY_STEPS)
            block_scenario(controller_values)  # fail here, not in the importer
            for component, values, interface in (
                (PLANT_NAME, plant_values, plant),
                (CONTROLLER_NAME, controller_values, controller),
            ):
                _check_parameters(component, values, interface.ports)
                ssv = _parameter_set_xml(
                    scenario.name, component, values, interface.ports, plant.units
                )
                validate_ssp_xml(ssv, files[component])
                entries[files[component]] = _xml_bytes(ssv)
            ssd = _variant_xml(scenario, connectors, plant.units)
            validate_ssp_xml(ssd, files["ssd"])
            entries[files["ssd"]] = _xml_bytes(ssd)
            entries[files["faults"]] = _json_bytes(fault_scenario(scenario))
            entries[files["scenario"]] = _json_bytes(scenario.to_dict())
        entries = {SYSTEM_STRUCTURE_FILE: entries[parameter_set_files(names[0])["ssd"]], **entries}
        part = output.with_name(output.name + ".part")
        try:
            with zipfile.ZipFile(part, "w") as z:
                for name, data in entries.items():
                    info = zipfile.ZipInfo(name, date_time=_ZIP_DATE_TIME)
                    info.compress_type = zipfile.ZIP_DEFLATED
                    z.writestr(info, data)
                fmus = ((PLANT_SOURCE, plant_fmu), (CONTROLLER_SOURCE, controller_fmu))
                for source, fmu in fmus:  # already compressed: stored as they are
                    info = zipfile.ZipInfo(source, date_time=_ZIP_DATE_TIME)
                    with open(fmu, "rb") as src, z.open(info, "w") as dst:
                        shutil.copyfileobj(src, dst)
            part.replace(output)
        finally:
            part.unlink(missing_ok=True)
    return SspPackage(output, tuple(names))
