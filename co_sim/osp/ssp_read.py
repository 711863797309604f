"""Reading an SSP package of :func:`co_sim.osp.ssp.export_ssp` and checking it against its FMUs."""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lxml import etree

from co_sim.osp.controller_fmu import COMMAND_DELAY, controller_parameters
from co_sim.osp.ssp import (
    ODIN_ANNOTATION_TYPE,
    ODIN_SSP_NAMESPACE,
    SSC_NAMESPACE,
    SSD_NAMESPACE,
    SSV_NAMESPACE,
    SYSTEM_STRUCTURE_FILE,
    FmuInterface,
    SspError,
    fmu_interface,
    validate_ssp_xml,
)
from co_sim.osp.system import (
    COMMAND_DELAY_STEPS,
    CONTROLLER_NAME,
    PLANT_NAME,
    Connection,
    fault_events,
    plant_initial_values,
    system_connections,
)
from co_sim.scenario.spec import Scenario, scenario_from_dict

__all__ = [
    "SspConnector",
    "SspComponent",
    "SspFaultEvent",
    "SspVariant",
    "SspDescription",
    "CheckedParameterSet",
    "read_ssp",
    "read_parameter_values",
    "check_ssp",
]

_NS = {"ssd": SSD_NAMESPACE, "ssc": SSC_NAMESPACE, "ssv": SSV_NAMESPACE, "odin": ODIN_SSP_NAMESPACE}
_TYPES = ("Real", "Integer", "Boolean", "String")
_PARSERS = {
    "Real": float,
    "Integer": int,
    "Boolean": lambda text: text.strip() in ("true", "1"),
    "String": str,
}


@dataclass(frozen=True)
class SspConnector:
    """A component's connector: its FMU variable name, kind, type and unit."""

    name: str
    kind: str
    type: str | None
    unit: str | None


@dataclass
class SspComponent:
    """A ``ssd:Component``: its FMU inside the package, connectors and bound ``.ssv`` files."""

    name: str
    source: str
    connectors: dict[str, SspConnector] = field(default_factory=dict)
    bindings: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class SspFaultEvent:
    """One ``odin:FaultEvent``: set ``element.variable`` to ``value`` at ``time`` (s)."""

    time: float
    element: str
    variable: str
    value: float | int | bool | str


@dataclass
class SspVariant:
    """One ``.ssd`` of the package: a variant binding one parameter set.

    Attributes
    ----------
    file : str
        Its name in the package (``case2.ssd``, or ``SystemStructure.ssd``).
    parameter_set : str
        The set its components bind (the ``odin:ParameterSet`` annotation's name).
    components : dict
        Component name to :class:`SspComponent`.
    connections : list of Connection
        In file order.
    base_step, stop_time : float or None
        ``osp:FixedStepAlgorithm/@baseStepSize`` and ``DefaultExperiment/@stopTime`` (s).
    scenario_file, faults_file : str or None
        The resolved scenario and libcosim's fault scenario file, in the package.
    command_delay_steps : int or None
        The coupling the controller parameter set assumes.
    fault_events : list of SspFaultEvent
    """

    file: str
    parameter_set: str
    components: dict[str, SspComponent] = field(default_factory=dict)
    connections: list[Connection] = field(default_factory=list)
    base_step: float | None = None
    stop_time: float | None = None
    scenario_file: str | None = None
    faults_file: str | None = None
    command_delay_steps: int | None = None
    fault_events: list[SspFaultEvent] = field(default_factory=list)


@dataclass
class SspDescription:
    """What :func:`read_ssp` finds in a package: every variant, by parameter set."""

    path: Path
    default: str
    """The parameter set :data:`SYSTEM_STRUCTURE_FILE` binds."""
    variants: dict[str, SspVariant] = field(default_factory=dict)
    members: frozenset[str] = frozenset()

    def variant(self, parameter_set: str | None = None) -> SspVariant:
        """The variant binding ``parameter_set`` (the default one when None).

        Raises
        ------
        SspError
            Naming the sets the package holds.
        """
        name = self.default if parameter_set is None else parameter_set
        if name not in self.variants:
            msg = f"{str(self.path)!r} has no parameter set {name!r}; it holds " + ", ".join(
                repr(n) for n in self.variants
            )
            raise SspError(msg)
        return self.variants[name]


@dataclass(frozen=True)
class CheckedParameterSet:
    """A parameter set that :func:`check_ssp` found consistent with its FMUs and scenario."""

    description: SspDescription
    variant: SspVariant
    scenario: Scenario
    plant_values: dict[str, Any]
    controller_values: dict[str, Any]


def _parse(z: zipfile.ZipFile, where: str, member: str) -> etree._Element:
    try:
        data = z.read(member)
    except KeyError:
        msg = f"{where}: {member!r} is not in the package"
        raise SspError(msg) from None
    try:
        root = etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        msg = f"{where}: {member!r} is not valid XML: {exc}"
        raise SspError(msg) from None
    validate_ssp_xml(root, f"{where}:{member}")
    return root


def _float(text: str | None) -> float | None:
    return None if text is None else float(text)


def _variant(z: zipfile.ZipFile, where: str, member: str) -> SspVariant:
    root = _parse(z, where, member)
    system = root.find("ssd:System", _NS)
    ours = None
    for annotation in system.iterfind("ssd:Annotations/ssc:Annotation", _NS):
        if annotation.get("type") == ODIN_ANNOTATION_TYPE:
            ours = annotation.find("odin:ParameterSet", _NS)
    if ours is None:
        msg = (
            f"{where}:{member} has no {ODIN_ANNOTATION_TYPE!r} annotation: it was not "
            "written by co_sim.osp.ssp.export_ssp"
        )
        raise SspError(msg)
    delay = ours.get("commandDelaySteps")
    variant = SspVariant(
        file=member,
        parameter_set=ours.get("name", ""),
        scenario_file=ours.get("scenario"),
        faults_file=ours.get("faults"),
        command_delay_steps=None if delay is None else int(delay),
    )
    for event in ours.iterfind("odin:FaultEvent", _NS):
        parse = _PARSERS.get(event.get("type", ""), str)
        variant.fault_events.append(
            SspFaultEvent(
                float(event.get("time", "nan")),
                event.get("element", ""),
                event.get("variable", ""),
                parse(event.get("value", "")),
            )
        )
    for element in system.iterfind("ssd:Elements/ssd:Component", _NS):
        component = SspComponent(element.get("name", ""), element.get("source", ""))
        for c in element.iterfind("ssd:Connectors/ssd:Connector", _NS):
            kind = unit = None
            for name in _TYPES:
                typed = c.find(f"ssc:{name}", _NS)
                if typed is not None:
                    kind, unit = name, typed.get("unit")
            connector = SspConnector(c.get("name", ""), c.get("kind", ""), kind, unit)
            component.connectors[connector.name] = connector
        for binding in element.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", _NS):
            component.bindings.append(binding.get("source", ""))
        variant.components[component.name] = component
    for c in system.iterfind("ssd:Connections/ssd:Connection", _NS):
        variant.connections.append(
            Connection(
                c.get("startElement", ""),
                c.get("startConnector", ""),
                c.get("endElement", ""),
                c.get("endConnector", ""),
            )
        )
    experiment = root.find("ssd:DefaultExperiment", _NS)
    if experiment is not None:
        variant.stop_time = _float(experiment.get("stopTime"))
        step = experiment.find(
            "ssd:Annotations/ssc:Annotation/{*}Algorithm/{*}FixedStepAlgorithm", _NS
        )
        if step is not None:
            variant.base_step = _float(step.get("baseStepSize"))
    return variant


def read_ssp(path: Path) -> SspDescription:
    """Parse a package: every ``.ssd`` at its root, each validated against SSP 1.0.

    Raises
    ------
    SspError
        When the file is missing or not a zip, lacks ``SystemStructure.ssd``, or
        holds an ``.ssd`` that fails the schema or lacks this package's annotation.
    """
    path = Path(path)
    where = str(path)
    if not path.is_file():
        msg = f"no SSP package at {where!r}"
        raise SspError(msg)
    try:
        z = zipfile.ZipFile(path)
    except zipfile.BadZipFile as exc:
        msg = f"{where!r} is not an SSP package (not a zip archive: {exc})"
        raise SspError(msg) from None
    with z:
        members = frozenset(z.namelist())
        if SYSTEM_STRUCTURE_FILE not in members:
            msg = f"{where!r} is not an SSP package: no {SYSTEM_STRUCTURE_FILE} at its root"
            raise SspError(msg)
        default = _variant(z, where, SYSTEM_STRUCTURE_FILE)
        desc = SspDescription(path, default.parameter_set, members=members)
        variants = sorted(m for m in members if m.endswith(".ssd") and "/" not in m)
        for member in variants:
            if member == SYSTEM_STRUCTURE_FILE:
                continue
            variant = _variant(z, where, member)
            if variant.parameter_set in desc.variants:
                msg = f"{where}: parameter set {variant.parameter_set!r} is bound by two variants"
                raise SspError(msg)
            desc.variants[variant.parameter_set] = variant
        desc.variants.setdefault(default.parameter_set, default)
    return desc


def read_parameter_values(path: Path, member: str) -> dict[str, Any]:
    """The typed values of one ``.ssv`` in package ``path`` (name to float, int, bool, str)."""
    with zipfile.ZipFile(path) as z:
        root = _parse(z, str(path), member)
    values: dict[str, Any] = {}
    for parameter in root.iterfind("ssv:Parameters/ssv:Parameter", _NS):
        for kind, parse in _PARSERS.items():
            typed = parameter.find(f"ssv:{kind}", _NS)
            if typed is not None:
                values[parameter.get("name", "")] = parse(typed.get("value", ""))
    return values


def _interfaces(desc: SspDescription, variant: SspVariant) -> dict[str, FmuInterface]:
    where = f"{desc.path}:{variant.file}"
    for name in (PLANT_NAME, CONTROLLER_NAME):
        if name not in variant.components:
            msg = f"{where}: no component named {name!r} (found {sorted(variant.components)})"
            raise SspError(msg)
    out = {}
    with zipfile.ZipFile(desc.path) as z:
        for name, component in variant.components.items():
            if component.source not in desc.members:
                msg = f"{where}: component {name!r} names {component.source!r}, not in the package"
                raise SspError(msg)
            out[name] = fmu_interface(io.BytesIO(z.read(component.source)))
    return out


def _connection_problems(variant: SspVariant, interfaces: dict[str, FmuInterface]) -> list[str]:
    problems = []
    for name, component in variant.components.items():
        ports = interfaces[name].ports
        for c in component.connectors.values():
            port = ports.get(c.name)
            if port is None:
                problems.append(f"connector {name}.{c.name} is no variable of {component.source}")
            elif c.type is not None and c.type != port.type:
                problems.append(f"connector {name}.{c.name} is {c.type}, the FMU's is {port.type}")
            elif c.kind != port.causality:
                problems.append(
                    f"connector {name}.{c.name} is an {c.kind}, the FMU's is {port.causality}"
                )
    for c in variant.connections:
        ends = ((c.source, c.output, "output"), (c.target, c.input, "input"))
        for element, variable, causality in ends:
            component = variant.components.get(element)
            if component is None:
                problems.append(f"connection {c}: no component {element!r}")
                continue
            port = interfaces[element].ports.get(variable)
            if port is None:
                problems.append(
                    f"connection {c}: {element}.{variable} is no variable of {component.source}"
                )
            elif port.causality != causality:
                problems.append(
                    f"connection {c}: {element}.{variable} is an {port.causality}, not an "
                    f"{causality}"
                )
            elif variable not in component.connectors:
                problems.append(f"connection {c}: {element} declares no connector {variable!r}")
    return problems


def _check_same(where: str, sim: str, found: dict, expected: dict, scenario: Scenario) -> None:
    differ = [
        f"{name} ({found.get(name)!r}, scenario {value!r})"
        for name, value in expected.items()
        if found.get(name) != value
    ]
    extra = sorted(set(found) - set(expected))
    differ += [f"{name} (not a parameter of the scenario)" for name in extra]
    if differ:
        msg = (
            f"{where}: {sim} parameters differ from scenario {scenario.name!r}: "
            + ", ".join(differ[:5])
            + (f" and {len(differ) - 5} more" if len(differ) > 5 else "")
            + "; export the package again"
        )
        raise SspError(msg)


def _bound_values(desc: SspDescription, variant: SspVariant, name: str) -> dict[str, Any]:
    values: dict[str, Any] = {}
    for source in variant.components[name].bindings:
        if source not in desc.members:
            msg = f"{desc.path}:{variant.file}: {name} binds {source!r}, not in the package"
            raise SspError(msg)
        values.update(read_parameter_values(desc.path, source))  # later bindings win (SSP)
    return values


def _scenario(desc: SspDescription, variant: SspVariant) -> Scenario:
    where = f"{desc.path}:{variant.file}"
    member = variant.scenario_file
    if member is None or member not in desc.members:
        msg = f"{where}: the scenario file {member!r} is not in the package"
        raise SspError(msg)
    with zipfile.ZipFile(desc.path) as z:
        data = json.loads(z.read(member).decode("utf-8"))
    return scenario_from_dict(data, origin=f"{desc.path}:{member}")


def check_ssp(desc: SspDescription, parameter_set: str | None = None) -> CheckedParameterSet:
    """Check one parameter set's variant before a master runs it.

    Every connector and both ends of every connection must name a variable of
    the component's FMU with the same type and direction; the control loop's
    ``12 + 2 n`` connections (the set's vehicle's ``n`` thrusters) must all be
    there; each bound parameter must be a variable of its FMU; and the
    parameters, step, coupling and fault events must be those of the set's
    scenario (the run's log describes that scenario).

    Raises
    ------
    SspError
        Naming every connection or connector that does not match its FMU, each
        missing loop connection, or the first differing parameters.
    """
    variant = desc.variant(parameter_set)
    where = f"{desc.path}:{variant.file}"
    interfaces = _interfaces(desc, variant)
    problems = _connection_problems(variant, interfaces)
    if problems:
        msg = (
            f"{where}: {len(problems)} connector(s) or connection(s) no longer match the "
            "FMUs' variables: " + "; ".join(problems)
        )
        raise SspError(msg)
    scenario = _scenario(desc, variant)
    present = set(variant.connections)
    missing = [str(c) for c in system_connections(scenario.n_thrusters) if c not in present]
    if missing:
        msg = f"{where} lacks {len(missing)} connection(s) of the control loop: " + ", ".join(
            missing
        )
        raise SspError(msg)
    values = {name: _bound_values(desc, variant, name) for name in (PLANT_NAME, CONTROLLER_NAME)}
    for name, found in values.items():
        ports = interfaces[name].ports
        unknown = [
            p for p in found if p not in ports or ports[p].causality not in ("parameter", "input")
        ]
        if unknown:
            msg = (
                f"{where}: parameter set {variant.parameter_set!r} names "
                + ", ".join(repr(p) for p in unknown[:5])
                + f", no parameter or input of {variant.components[name].source}"
            )
            raise SspError(msg)
    if variant.command_delay_steps != COMMAND_DELAY_STEPS:
        msg = (
            f"{where}: commandDelaySteps {variant.command_delay_steps} is not "
            f"{COMMAND_DELAY_STEPS} (the Jacobi coupling of every SSP master)"
        )
        raise SspError(msg)
    h = scenario.control_period_s
    if variant.base_step is None or abs(variant.base_step - h) > 1e-12 * h:
        msg = f"{where}: base step {variant.base_step!r} s is not the control period {h!r} s"
        raise SspError(msg)
    _check_same(where, PLANT_NAME, values[PLANT_NAME], plant_initial_values(scenario), scenario)
    expected = controller_parameters(scenario, COMMAND_DELAY_STEPS)
    _check_same(where, CONTROLLER_NAME, values[CONTROLLER_NAME], expected, scenario)
    events = [
        {"time": e.time, "model": e.element, "variable": e.variable, "value": e.value}
        for e in variant.fault_events
    ]
    if events != fault_events(scenario):
        msg = f"{where}: the fault events are not those of scenario {scenario.name!r}"
        raise SspError(msg)
    if int(values[CONTROLLER_NAME][COMMAND_DELAY]) != COMMAND_DELAY_STEPS:
        msg = f"{where}: the controller's {COMMAND_DELAY} must be {COMMAND_DELAY_STEPS}"
        raise SspError(msg)
    return CheckedParameterSet(desc, variant, scenario, values[PLANT_NAME], values[CONTROLLER_NAME])
