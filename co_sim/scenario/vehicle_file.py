"""Vehicle files: a TOML description of a vehicle, validated into a ``Vehicle`` (SPEC sec. 8)."""

from __future__ import annotations

import collections
import json
import math
from pathlib import Path
from typing import Annotated, Any

from pydantic import (
    AfterValidator,
    BaseModel,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from co_sim.errors import VehicleError
from co_sim.scenario.curve_file import load_curve
from co_sim.scenario.fields import (
    STRICT,
    FiniteFloat,
    FreeText,
    NonNegFloat,
    PlainName,
    PositiveFloat,
    as_check,
    dotted_location,
    format_validation_error,
)
from co_sim.scenario.toml_file import read_toml
from ftc_component.axes import N_DOF
from ftc_component.errors import ConfigurationError
from ftc_component.vehicle import Thruster, ThrusterCurve, Vehicle
from ftc_component.vehicle.description import (
    MAX_ARDUSUB_MOTOR,
    check_curve_limit,
    check_deadband,
)
from ftc_component.vehicle.validation import (
    MAX_THRUSTERS,
    added_mass_matrix,
    check_inertia_about_gravity_centre,
    check_mass_conditioning,
    check_plausible,
    check_thruster_count,
    inertia_matrix,
    rigid_body_mass,
    unit_vector,
)

__all__ = [
    "VEHICLE_DIR",
    "BUILTIN_VEHICLES",
    "DEFAULT_VEHICLE",
    "ThrusterSpec",
    "RigidBodySpec",
    "HydrodynamicsSpec",
    "VehicleSpec",
    "vehicle_from_dict",
    "load_vehicle",
    "check_simulatable",
]

VEHICLE_DIR = Path(__file__).parents[1] / "data" / "vehicles"
"""Where the built-in vehicle files ship (package data)."""

BUILTIN_VEHICLES = tuple(sorted(path.stem for path in VEHICLE_DIR.glob("*.toml")))
"""The built-in vehicles by name: the stems of the files in :data:`VEHICLE_DIR`."""

DEFAULT_VEHICLE = "odin"
"""The vehicle of a scenario that names none, and of the tools' defaults: the paper's,
``co_sim/data/vehicles/odin.toml``, one vehicle file like the others."""

_STRICT = STRICT

Vector3 = Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)]
SixNonNeg = Annotated[list[NonNegFloat], Field(min_length=N_DOF, max_length=N_DOF)]


def _plausible(quantity: str) -> AfterValidator:
    """The plausibility bound of ``quantity`` (``ftc_component.vehicle.validation.PLAUSIBLE``)."""

    def check(value):
        check_plausible(quantity, value)

    return AfterValidator(as_check(check))


def _plain_numbers(value: list) -> list:
    """``value`` if it is a list of numbers or of lists of numbers (no bool, no string)."""
    for i, row in enumerate(value):
        entries = row if isinstance(row, list) else [row]
        for entry in entries:
            if isinstance(entry, bool) or not isinstance(entry, (int, float)):
                msg = f"entry {i} holds {entry!r}, not a number"
                raise ValueError(msg)
            if not math.isfinite(entry):
                msg = f"entry {i} holds {entry!r}, not a finite number"
                raise ValueError(msg)
    return value


Inertia = Annotated[list, AfterValidator(_plain_numbers), AfterValidator(as_check(inertia_matrix))]
"""3 numbers (the diagonal) or a 3x3 symmetric positive definite matrix (kg m^2)."""

AddedMass = Annotated[
    list, AfterValidator(_plain_numbers), AfterValidator(as_check(added_mass_matrix))
]
"""6 numbers (the diagonal) or a 6x6 symmetric positive semi-definite matrix."""


def _by_curve() -> Any:
    """The default of a key a curve replaces: None, validated even when absent, so that
    :meth:`ThrusterSpec._replaced_by_curve` requires it of a thruster without a curve."""
    return Field(default=None, validate_default=True)


_CURVE_REPLACES = {
    "max_forward": "",
    "max_reverse": "",
    "deadband": "the curve's zero interval is the deadband",
    "I_idle": "the curve's current replaces I_idle + k_I |F|",
    "k_I": "the curve's current replaces I_idle + k_I |F|",
}
"""The keys of an ideal thruster a curve fills (the limits) or replaces (with why)."""

_CURVE_ONLY = ("slew", "lost_current_fraction")
"""The keys that apply to a thruster with a curve only."""


class ThrusterSpec(BaseModel):
    """One ``[[thrusters]]`` table: see :class:`ftc_component.vehicle.Thruster`."""

    model_config = _STRICT
    # first, so that the keys a curve replaces are validated knowing it (SPEC sec. 10)
    curve: Any = None
    """A shipped curve's name or an inline table (:func:`load_curve`), as a ThrusterCurve."""
    position: Annotated[Vector3, _plausible("position")]
    direction: Vector3
    max_forward: Annotated[PositiveFloat, _plausible("max_forward")] | None = _by_curve()
    max_reverse: Annotated[PositiveFloat, _plausible("max_reverse")] | None = _by_curve()
    deadband: Annotated[NonNegFloat, _plausible("deadband")] | None = _by_curve()
    tau: Annotated[NonNegFloat, _plausible("tau")] = 0.0
    I_idle: Annotated[NonNegFloat, _plausible("I_idle")] | None = _by_curve()
    k_I: Annotated[NonNegFloat, _plausible("k_I")] | None = _by_curve()
    I_stall: Annotated[NonNegFloat, _plausible("I_stall")]
    slew: Annotated[PositiveFloat, _plausible("slew")] | None = None
    """Largest thrust rate (N/s) of a thruster with a curve."""
    lost_current_fraction: Annotated[NonNegFloat, Field(le=1.0)] | None = None
    """Of a thruster with a curve: the fraction of the curve's current drawn with the
    propeller lost (default :data:`DEFAULT_LOST_CURRENT_FRACTION`)."""
    ardusub_motor: Annotated[int, Field(ge=1, le=MAX_ARDUSUB_MOTOR)] | None = None
    """The ArduSub motor (1..8) driving this thruster, for dive logs (SPEC sec. 12)."""

    @field_validator("direction")
    @classmethod
    def _unit(cls, value: list[float]) -> list[float]:
        unit_vector(value)
        return value

    @field_validator("curve")
    @classmethod
    def _load_curve(cls, value: Any) -> ThrusterCurve | None:
        if value is None:
            return None
        try:
            return load_curve(value)
        except VehicleError as exc:
            raise ValueError(str(exc)) from None

    @field_validator(*_CURVE_REPLACES)
    @classmethod
    def _replaced_by_curve(cls, value: float | None, info: ValidationInfo) -> float | None:
        if "curve" not in info.data:  # a curve given but invalid: reported on its own
            return value
        curve = info.data["curve"]
        name = info.field_name
        if curve is None:
            if value is None and name == "deadband":
                return 0.0
            if value is None:
                raise PydanticCustomError("missing", "Field required")
            return value
        if name in ("max_forward", "max_reverse"):
            try:
                return check_curve_limit(name, value, curve)
            except ConfigurationError as exc:
                raise ValueError(str(exc)) from None
        if value is not None:
            msg = (
                f"a thruster with a curve takes no {name} ({_CURVE_REPLACES[name]}); give "
                "the curve or the ideal thruster's keys, not both"
            )
            raise ValueError(msg)
        return 0.0

    @field_validator(*_CURVE_ONLY)
    @classmethod
    def _only_with_curve(cls, value: float | None, info: ValidationInfo) -> float | None:
        if value is not None and info.data.get("curve", False) is None:
            msg = "applies to a thruster with a curve only (SPEC sec. 10); this one has none"
            raise ValueError(msg)
        return value

    def to_thruster(self) -> Thruster:
        """The :class:`ftc_component.vehicle.Thruster` this table describes."""
        values = self.model_dump(exclude={"curve", *_CURVE_ONLY})
        if self.curve is not None:
            values["curve"] = self.curve
            values["slew"] = self.slew
            if self.lost_current_fraction is not None:
                values["lost_current_fraction"] = self.lost_current_fraction
        return Thruster(**values)

    @model_validator(mode="after")
    def _deadband_below_limits(self) -> ThrusterSpec:
        try:
            check_deadband(self.deadband, self.max_forward, self.max_reverse)
        except ConfigurationError as exc:
            msg = f"deadband: {exc}"
            raise ValueError(msg) from None
        return self


class RigidBodySpec(BaseModel):
    """The ``[rigid_body]`` table: mass, centres, inertia about CO, volume, rho, g."""

    model_config = _STRICT
    m: Annotated[PositiveFloat, _plausible("m")]
    r_G: Annotated[Vector3, _plausible("r_G")]
    I_O: Inertia
    V: Annotated[PositiveFloat, _plausible("V")]
    r_B: Annotated[Vector3, _plausible("r_B")]
    rho: Annotated[PositiveFloat, _plausible("rho")]
    g: Annotated[PositiveFloat, _plausible("g")]

    @model_validator(mode="after")
    def _definite_about_gravity_centre(self) -> RigidBodySpec:
        try:
            check_inertia_about_gravity_centre(self.m, self.r_G, inertia_matrix(self.I_O))
        except ConfigurationError as exc:
            msg = f"I_O with r_G: {exc}"
            raise ValueError(msg) from None
        return self


class HydrodynamicsSpec(BaseModel):
    """The ``[hydrodynamics]`` table: added mass and damping."""

    model_config = _STRICT
    M_A: AddedMass
    D_lin: Annotated[SixNonNeg, _plausible("D_lin")]
    D_quad: Annotated[SixNonNeg, _plausible("D_quad")]


class VehicleSpec(BaseModel):
    """A vehicle file's contents, validated (SPEC sec. 8)."""

    model_config = _STRICT
    name: PlainName
    description: FreeText = ""
    rigid_body: RigidBodySpec
    hydrodynamics: HydrodynamicsSpec
    thrusters: Annotated[list[ThrusterSpec], Field(min_length=1)]

    @field_validator("thrusters", mode="before")
    @classmethod
    def _not_too_many(cls, value: Any) -> Any:
        # before the tables are validated one by one: a file of a million is refused at once
        if isinstance(value, list) and len(value) > MAX_THRUSTERS:
            check_thruster_count(len(value))
        return value

    @model_validator(mode="after")
    def _unique_ardusub_motors(self) -> VehicleSpec:
        given: dict[int, list[int]] = {}
        for i, t in enumerate(self.thrusters, start=1):
            if t.ardusub_motor is not None:
                given.setdefault(t.ardusub_motor, []).append(i)
        repeated = {m: owners for m, owners in sorted(given.items()) if len(owners) > 1}
        if repeated:
            listed = "; ".join(f"motor {m} on thrusters {owners}" for m, owners in repeated.items())
            msg = f"thrusters: ardusub_motor must be unique within a vehicle, got {listed}"
            raise ValueError(msg)
        return self

    @model_validator(mode="after")
    def _mass_well_conditioned(self) -> VehicleSpec:
        body = self.rigid_body
        mass = rigid_body_mass(body.m, body.r_G, inertia_matrix(body.I_O))
        try:
            check_mass_conditioning(mass + added_mass_matrix(self.hydrodynamics.M_A))
        except ConfigurationError as exc:
            msg = f"rigid_body with hydrodynamics.M_A: {exc}"
            raise ValueError(msg) from None
        return self

    def to_vehicle(self) -> Vehicle:
        """The :class:`ftc_component.vehicle.Vehicle` this file describes."""
        body, hydro = self.rigid_body, self.hydrodynamics
        thrusters = tuple(t.to_thruster() for t in self.thrusters)
        return Vehicle(
            name=self.name,
            description=self.description,
            m=body.m,
            r_G=body.r_G,
            I_O=body.I_O,
            V=body.V,
            r_B=body.r_B,
            rho=body.rho,
            g=body.g,
            M_A=hydro.M_A,
            D_lin=hydro.D_lin,
            D_quad=hydro.D_quad,
            thrusters=thrusters,
        )


def _location(loc: tuple) -> str:
    """``thrusters.3.direction (thruster 4)``: the dotted key, with a thruster's number."""
    text = dotted_location(loc)
    if len(loc) >= 2 and loc[0] == "thrusters" and isinstance(loc[1], int):
        text += f" (thruster {loc[1] + 1})"
    return text


_VALIDATED: collections.OrderedDict[str, Vehicle] = collections.OrderedDict()
"""The last :data:`_VALIDATED_KEPT` vehicles validated, by their data's canonical JSON: a
``Vehicle`` is immutable (its arrays read-only), so the same data gives the same one.
The analysis re-resolves its scenario's vehicle about a thousand times a run."""

_VALIDATED_KEPT = 64


def _canonical(data: Any) -> str | None:
    """``data`` as sorted JSON (floats by ``repr``, which reads back exactly), or None
    when it holds what JSON does not (it is then validated afresh)."""
    try:
        return json.dumps(data, sort_keys=True, allow_nan=True)
    except (TypeError, ValueError):
        return None


def vehicle_from_dict(data: dict[str, Any], origin: str = "") -> Vehicle:
    """Validate a vehicle from plain data (a TOML document) into a ``Vehicle``.

    Data validated before gives the ``Vehicle`` it gave then (:data:`_VALIDATED`); a
    refusal is never kept, so bad data is refused, with its ``origin``, every time.

    Raises
    ------
    VehicleError
        Naming the offending key, for unknown keys, wrong types or shapes and
        out-of-range values (non-unit direction, indefinite inertia or added
        mass, negative damping, a limit <= 0).
    """
    key = _canonical(data)
    if key is not None and key in _VALIDATED:
        _VALIDATED.move_to_end(key)
        return _VALIDATED[key]
    vehicle = _validated_vehicle(data, origin)
    if key is not None:
        _VALIDATED[key] = vehicle
        while len(_VALIDATED) > _VALIDATED_KEPT:
            _VALIDATED.popitem(last=False)
    return vehicle


def _validated_vehicle(data: dict[str, Any], origin: str) -> Vehicle:
    where = origin or "data"
    try:
        spec = VehicleSpec.model_validate(data)
    except ValidationError as exc:
        msg = format_validation_error(exc, "vehicle", where, _location)
        raise VehicleError(msg) from None
    try:
        return spec.to_vehicle()
    except ConfigurationError as exc:  # a check the schema does not repeat
        msg = f"invalid vehicle {where}: {exc}"
        raise VehicleError(msg) from None


def load_vehicle(spec: str | Path) -> Vehicle:
    """A built-in vehicle by name (:data:`BUILTIN_VEHICLES`), or a vehicle TOML file by path.

    A file's missing ``name`` defaults to the file's stem.

    Raises
    ------
    VehicleError
        For an unknown name, an unreadable or malformed file, or invalid content.
    """
    text = str(spec)
    path = VEHICLE_DIR / f"{text}.toml" if text in BUILTIN_VEHICLES else Path(text)
    if not path.is_file():
        msg = (
            f"vehicle {text!r} is neither a built-in ({', '.join(BUILTIN_VEHICLES)}) "
            "nor an existing file"
        )
        raise VehicleError(msg)
    data = read_toml(path, text, "vehicle", VehicleError)
    data.setdefault("name", path.stem)
    return vehicle_from_dict(data, origin=f"file {text!r}")


def check_simulatable(vehicle: Vehicle) -> Vehicle:
    """``vehicle`` if the plant FMU and the controller can simulate it as it is described.

    Every command that simulates a vehicle (``run``, ``campaign``, ``analyze``, the
    exports, ``replay --closed-loop``) resolves it through this check. A vehicle of ideal
    thrusters and one whose thrusters all carry a measured curve (SPEC sec. 10: its plant
    takes ESC commands) pass; refused are

    - a vehicle where only some thrusters carry a curve: its plant FMU takes either
      commands for every thruster or forces for every one, and running the others as
      ideal thrusters beside curves would mix units in one input vector;
    - a thruster with a slew limit but no lag (``tau = 0``): the plant's slew limit bounds
      the rate of the thrust lag (``fmu_src/model/model.c``), so it needs ``tau > 0``.

    Raises
    ------
    VehicleError
        Naming the thrusters and why.
    """
    curves = [t.curve is not None for t in vehicle.thrusters]
    if any(curves) and not all(curves):
        without = ", ".join(str(i) for i, c in enumerate(curves, start=1) if not c)
        with_curve = ", ".join(str(i) for i, c in enumerate(curves, start=1) if c)
        msg = (
            f"vehicle {vehicle.name!r} cannot be simulated: thruster(s) {without} carry no "
            f"measured curve while thruster(s) {with_curve} do (SPEC sec. 10); the plant takes "
            "ESC commands for every thruster or forces for every one: give every thruster a "
            "curve, or none"
        )
        raise VehicleError(msg)
    unlagged = [
        str(i)
        for i, t in enumerate(vehicle.thrusters, start=1)
        if t.slew is not None and not t.tau > 0.0
    ]
    if unlagged:
        msg = (
            f"vehicle {vehicle.name!r} cannot be simulated: thruster(s) {', '.join(unlagged)} "
            "have a slew limit but no lag (tau = 0); the plant's slew limit bounds the rate "
            "of the thrust lag, so give them tau > 0 (or no slew)"
        )
        raise VehicleError(msg)
    return vehicle
