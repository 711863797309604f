"""Scenarios: the one resolved, validated description of a co-simulation run."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    Field,
    ValidationError,
    field_validator,
    model_serializer,
    model_validator,
)

from co_sim.errors import ScenarioError, VehicleError
from co_sim.scenario.fields import (
    STRICT,
    FiniteFloat,
    NonNegFloat,
    PlainName,
    PositiveFloat,
    bounded,
    format_validation_error,
)
from co_sim.scenario.path_csv import MAX_PATH_ROWS, read_path_csv
from co_sim.scenario.plant_overrides import with_plant_overrides
from co_sim.scenario.toml_file import read_toml
from co_sim.scenario.vehicle_file import (
    BUILTIN_VEHICLES,
    DEFAULT_VEHICLE,
    check_simulatable,
    load_vehicle,
    vehicle_from_dict,
)
from ftc_component.allocation import ALLOCATOR_NAMES, DEFAULT_ALLOCATOR
from ftc_component.axes import N_DOF, PITCH_LIMIT_DEG
from ftc_component.controller import DEFAULT_WN, DEFAULT_ZETA, default_ki
from ftc_component.faults import FAULT_MODE_NAMES
from ftc_component.mission import ALONG_TRACK_HEADING, HEADING_MODES, MIN_LEG_M, TURNS
from ftc_component.vehicle import Vehicle

__all__ = [
    "SCHEMA_VERSION",
    "DEFAULT_VEHICLE",
    "MAX_STEPS",
    "MIN_CONTROL_PERIOD_S",
    "MAX_HYDRO_SCALE",
    "MAX_THRUST_SCALE",
    "MAX_DISTANCE_M",
    "MAX_ATTITUDE_NOISE_DEG",
    "MAX_SPEED_MPS",
    "MAX_RATE_DPS",
    "MAX_CURRENT_NOISE_A",
    "FAULT_BELIEFS",
    "ORACLE_BELIEF",
    "DETECTOR_BELIEF",
    "MISSION_KINDS",
    "MISSION_KEYS",
    "TRAJECTORY_KINDS",
    "MAX_WAYPOINTS",
    "MAX_LAWNMOWER_LEGS",
    "TrajectorySpec",
    "NoiseSpec",
    "FaultEvent",
    "InitialSpec",
    "ControllerSpec",
    "PlantSpec",
    "CurrentSpec",
    "Scenario",
    "builtin_scenario",
    "BUILTIN_SCENARIOS",
    "BLUEROV2_WN",
    "CASE_CURRENT_NED_MPS",
    "SURVEY_CURRENT_NED_MPS",
    "SURVEY_FAULT_TIME_S",
    "ODIN_BOX_WAYPOINTS_M",
    "ODIN_BOX_FAULT_TIME_S",
    "BLUEROV2_VEHICLE",
    "BLUEROV2_T200_VEHICLE",
    "T200_SAG_THRUST_SCALE",
    "load_scenario",
    "scenario_from_dict",
    "thruster_count",
]

SCHEMA_VERSION = 1
"""Version of the scenario layout (stored in every log's ``run`` record)."""


MAX_STEPS = 5_000_000
"""Most control steps one run holds: a run keeps one record per step in memory
(about 0.7 KiB each), so a longer run is refused before anything is allocated."""

MIN_CONTROL_PERIOD_S = 1.0e-5
"""Shortest control period (s) accepted; the log's time is whole nanoseconds."""

MAX_HYDRO_SCALE = 1.0e3
"""Largest ``controller.hydro_scale``: a model a thousand times off in added mass and
damping is no model (ten times the largest factor ``ftc-cosim analyze`` searches by
default, 100); beyond it the controller's mass matrix degrades and near 1e308 overflows."""

MAX_DISTANCE_M = 1.0e5
"""Largest distance (m) of the reference (circle diameter, depth) and of the position
noise: 100 km is past any run of this tool, and a reference of 1e308 m overflows the
controller's first step."""

MAX_ATTITUDE_NOISE_DEG = 180.0
"""Largest attitude noise mean or standard deviation (deg): beyond half a turn an angle
error is no longer an error of that size."""

MAX_SPEED_MPS = 1.0e3
"""Largest linear velocity noise and ocean current limit (m/s): sound in water is
1500 m/s; no vehicle or current comes near this."""

MAX_RATE_DPS = 1.0e5
"""Largest angular velocity noise (deg/s): about 280 turns a second."""

MAX_THRUST_SCALE = 2.0
"""Largest ``[plant] thrust_scale``: a battery sags (factors below 1) and a fresh one or
another propeller may push a little more than the table, but a thruster giving more
than twice its measured curve is another thruster (give its own curve)."""

MAX_CURRENT_NOISE_A = 1.0e6
"""Largest motor current noise (A): the bound on a thruster's currents
(``ftc_component.vehicle.validation.PLAUSIBLE``)."""

ORACLE_BELIEF = "oracle"
"""Psi from the true faults, as the paper assumes."""

DETECTOR_BELIEF = "detector"
"""Psi from the current-based fault detector."""

FAULT_BELIEFS = (ORACLE_BELIEF, DETECTOR_BELIEF)
"""Where the controller's Psi comes from: the true faults (the paper) or the detector."""

_STRICT = STRICT

SixFloats = Annotated[list[FiniteFloat], Field(min_length=N_DOF, max_length=N_DOF)]
SixPositive = Annotated[list[PositiveFloat], Field(min_length=N_DOF, max_length=N_DOF)]
SixNonNeg = Annotated[list[NonNegFloat], Field(min_length=N_DOF, max_length=N_DOF)]
ThreeFloats = Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)]
ThreeNonNeg = Annotated[list[NonNegFloat], Field(min_length=3, max_length=3)]
ThreePositive = Annotated[list[PositiveFloat], Field(min_length=3, max_length=3)]

_DISTANCE = bounded(MAX_DISTANCE_M, "m", "MAX_DISTANCE_M: 100 km is past any run")
_ATTITUDE = bounded(MAX_ATTITUDE_NOISE_DEG, "deg", "an angle error beyond half a turn")
_SPEED = bounded(MAX_SPEED_MPS, "m/s", "MAX_SPEED_MPS: no vehicle or current comes near")


MISSION_KINDS = ("waypoints", "lawnmower", "file")
"""The trajectory kinds that are missions (SPEC sec. 11): judged by cross-track error."""

TRAJECTORY_KINDS = ("circle", "hold", *MISSION_KINDS)
"""Every ``trajectory.kind``."""

_KIND_KEYS = {
    "waypoints": {"waypoints", "speed_mps", "heading", "yaw_deg", "dwell_s"},
    "lawnmower": {
        "origin_m",
        "heading_deg",
        "leg_length_m",
        "legs",
        "spacing_m",
        "turn",
        "speed_mps",
        "heading",
        "yaw_deg",
        "dwell_s",
    },
    "file": {"path", "poses"},
}
"""The mission keys each kind reads (besides the filter's, read by every mission)."""

_FILTER_KEYS = {"omega_ref", "velocity_limit", "acceleration_limit"}
_REQUIRED_KEYS = {
    "waypoints": ("waypoints", "speed_mps"),
    "lawnmower": ("leg_length_m", "legs", "spacing_m", "speed_mps"),
    "file": ("poses",),
}

MAX_WAYPOINTS = 10_000
"""Most waypoints a mission may list (a survey of 5,000 legs)."""

MAX_LAWNMOWER_LEGS = 5_000
"""Most legs a lawnmower survey may have."""

_Position = Annotated[list[Annotated[FiniteFloat, _DISTANCE]], Field(min_length=3, max_length=3)]
_Pose = Annotated[list[FiniteFloat], Field(min_length=7, max_length=7)]
_MissionSpeed = Annotated[PositiveFloat, _SPEED]


class TrajectorySpec(BaseModel):
    """Reference trajectory: SPEC sec. 5's horizontal circle, station keeping, or a mission.

    Missions (SPEC sec. 11; :mod:`ftc_component.mission`), smoothed by Fossen's
    reference filter (``omega_ref``, ``velocity_limit``, ``acceleration_limit``):

    - ``waypoints``: ``waypoints`` (NED m, at least 2, consecutive ones apart),
      ``speed_mps``, ``heading`` (``fixed``: ``yaw_deg``, one or per waypoint,
      ``attitude_deg``'s yaw by default; ``along_track``: each leg's direction),
      ``dwell_s`` (a wait at each waypoint after the first, or one per waypoint);
    - ``lawnmower``: ``origin_m`` (x, y), ``heading_deg`` of the first leg,
      ``leg_length_m``, ``legs``, ``spacing_m``, ``turn``, at ``depth_m``, flown
      like ``waypoints`` (``heading`` ``along_track`` by default);
    - ``file``: ``path`` of a pose CSV (:mod:`co_sim.scenario.path_csv`), relative
      to the scenario file and inside its folder, read when the file is loaded into
      ``poses`` (rows ``t, x, y, z, roll, pitch, yaw``; s, m, rad), which the
      resolved scenario carries.

    Roll and pitch of ``waypoints`` and ``lawnmower`` are ``attitude_deg``'s. A
    key the kind does not read is refused, and the mission keys are left out of a
    circle's or a hold's serialised form (so those scenarios' records are as before).
    """

    model_config = _STRICT
    kind: Literal[TRAJECTORY_KINDS] = "circle"
    diameter_m: Annotated[PositiveFloat, _DISTANCE] = 2.0
    period_s: PositiveFloat = 30.0
    depth_m: Annotated[FiniteFloat, _DISTANCE] = 0.0
    attitude_deg: Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)] = [0.0, 0.0, 90.0]
    # --- missions (None: not given) ---
    waypoints: Annotated[list[_Position], Field(min_length=2, max_length=MAX_WAYPOINTS)] | None = (
        None
    )
    speed_mps: _MissionSpeed | None = None
    heading: Literal[HEADING_MODES] | None = None
    yaw_deg: FiniteFloat | list[FiniteFloat] | None = None
    dwell_s: NonNegFloat | list[NonNegFloat] | None = None
    origin_m: (
        Annotated[list[Annotated[FiniteFloat, _DISTANCE]], Field(min_length=2, max_length=2)] | None
    ) = None
    heading_deg: FiniteFloat | None = None
    leg_length_m: Annotated[PositiveFloat, _DISTANCE] | None = None
    legs: Annotated[int, Field(ge=1, le=MAX_LAWNMOWER_LEGS)] | None = None
    spacing_m: Annotated[PositiveFloat, _DISTANCE] | None = None
    turn: Literal[TURNS] | None = None
    path: str | None = None
    poses: Annotated[list[_Pose], Field(min_length=2, max_length=MAX_PATH_ROWS)] | None = None
    omega_ref: PositiveFloat | SixPositive | None = None
    velocity_limit: SixPositive | None = None
    acceleration_limit: SixPositive | None = None

    @field_validator("attitude_deg")
    @classmethod
    def _attitude_pitch(cls, value: list[float]) -> list[float]:
        if abs(value[1]) >= PITCH_LIMIT_DEG:
            msg = (
                f"pitch {value[1]} deg is at the Euler singularity"
                f" (|pitch| < {PITCH_LIMIT_DEG} deg)"
            )
            raise ValueError(msg)
        return value

    @field_validator("waypoints")
    @classmethod
    def _no_repeats(cls, value: list[list[float]] | None) -> list[list[float]] | None:
        if value is None:
            return value
        for i in range(len(value) - 1):
            apart = math.dist(value[i], value[i + 1])
            if apart < MIN_LEG_M:
                msg = (
                    f"waypoints {i} and {i + 1} repeat the same position ({apart:.3g} m apart;"
                    f" consecutive waypoints must be at least {MIN_LEG_M} m apart)"
                )
                raise ValueError(msg)
        return value

    @field_validator("poses")
    @classmethod
    def _poses_in_time(cls, value: list[list[float]] | None) -> list[list[float]] | None:
        if value is None:
            return value
        if value[0][0] < 0.0:
            msg = f"pose 0: time {value[0][0]!r} s is negative"
            raise ValueError(msg)
        for i in range(1, len(value)):
            if value[i][0] <= value[i - 1][0]:
                msg = (
                    f"pose {i}: time {value[i][0]!r} s does not increase (pose {i - 1} has "
                    f"{value[i - 1][0]!r} s)"
                )
                raise ValueError(msg)
        return value

    @model_validator(mode="after")
    def _keys_of_the_kind(self) -> TrajectorySpec:
        given = {key for key in MISSION_KEYS if getattr(self, key) is not None}
        if self.kind not in MISSION_KINDS:
            if given:
                msg = (
                    f"{', '.join(sorted(given))}: not read by kind {self.kind!r} (a mission"
                    f" key: kind is one of {', '.join(MISSION_KINDS)})"
                )
                raise ValueError(msg)
            return self
        unused = given - _KIND_KEYS[self.kind] - _FILTER_KEYS
        if unused:
            msg = f"{', '.join(sorted(unused))}: not read by kind {self.kind!r}"
            raise ValueError(msg)
        if self.kind == "file" and self.poses is None and self.path is not None:
            msg = (
                f"path {self.path!r}: a pose file is read when its scenario is loaded from a"
                " file (ftc-cosim run SCENARIO.toml); from plain data give poses"
            )
            raise ValueError(msg)
        missing = [key for key in _REQUIRED_KEYS[self.kind] if getattr(self, key) is None]
        if missing:
            msg = f"kind {self.kind!r} needs {', '.join(missing)}"
            raise ValueError(msg)
        if self.heading == ALONG_TRACK_HEADING and self.yaw_deg is not None:
            msg = 'yaw_deg: the legs set the yaw with heading "along_track"; give it with "fixed"'
            raise ValueError(msg)
        count = self._waypoint_count()
        for key in ("yaw_deg", "dwell_s"):
            value = getattr(self, key)
            if isinstance(value, list) and len(value) != count:
                msg = f"{key}: one number, or one per waypoint ({count}), got {len(value)}"
                raise ValueError(msg)
        return self

    def _waypoint_count(self) -> int:
        if self.kind == "waypoints":
            return len(self.waypoints)
        if self.kind == "lawnmower":
            return 2 * self.legs
        return len(self.poses)

    @model_serializer(mode="wrap")
    def _without_unset_mission_keys(self, handler):
        # a key not given is left out: a circle's or a hold's record stays as it was
        data = handler(self)
        return {k: v for k, v in data.items() if k not in MISSION_KEYS or v is not None}

    @property
    def is_mission(self) -> bool:
        """True for a mission kind (:data:`MISSION_KINDS`)."""
        return self.kind in MISSION_KINDS


MISSION_KEYS = frozenset().union(*_KIND_KEYS.values(), _FILTER_KEYS)
"""Every key of ``[trajectory]`` that only a mission reads (a circle or a hold refuses it):
drop them when turning a mission scenario's trajectory into a hold."""


class NoiseSpec(BaseModel):
    """Sensor noise (SPEC sec. 5): biased Gaussian, per axis."""

    model_config = _STRICT
    position_mean_m: Annotated[FiniteFloat, _DISTANCE] = 1.0e-3
    position_std_m: Annotated[NonNegFloat, _DISTANCE] = 1.5e-3
    attitude_mean_deg: Annotated[FiniteFloat, _ATTITUDE] = 0.1
    attitude_std_deg: Annotated[NonNegFloat, _ATTITUDE] = 0.1
    linear_velocity_std_mps: Annotated[NonNegFloat, _SPEED] = 0.0
    angular_velocity_std_dps: Annotated[
        NonNegFloat, bounded(MAX_RATE_DPS, "deg/s", "MAX_RATE_DPS: 280 turns a second")
    ] = 0.0
    current_std_A: Annotated[
        NonNegFloat, bounded(MAX_CURRENT_NOISE_A, "A", "no thruster motor draws a megaampere")
    ] = 0.05


class FaultEvent(BaseModel):
    """One scheduled plant change: a thruster's fault mode and/or efficiency at a time."""

    model_config = _STRICT
    thruster: Annotated[int, Field(ge=1)]
    time_s: NonNegFloat
    mode: Literal[FAULT_MODE_NAMES] = "lost_propeller"
    efficiency: Annotated[float, Field(ge=0.0, le=1.0)] | None = None


class InitialSpec(BaseModel):
    """Offsets added to the start-on-reference initial state (SPEC sec. 5 starts on it)."""

    model_config = _STRICT
    eta_offset: SixFloats = [0.0] * N_DOF
    """Pose offset: x, y, z (m) and roll, pitch, yaw (deg)."""
    nu_offset: SixFloats = [0.0] * N_DOF
    """Body velocity offset: u, v, w (m/s) and p, q, r (deg/s)."""


class ControllerSpec(BaseModel):
    """The control block's configuration (SPEC sec. 4-5)."""

    model_config = _STRICT
    allocator: Literal[ALLOCATOR_NAMES] = DEFAULT_ALLOCATOR
    degrade: bool = False
    hydro_scale: Annotated[
        PositiveFloat,
        bounded(MAX_HYDRO_SCALE, "", "MAX_HYDRO_SCALE: a model a thousand times off is no model"),
    ] = 1.0
    wn: SixPositive = list(DEFAULT_WN)
    zeta: SixPositive = [DEFAULT_ZETA] * N_DOF
    thrust_limit_N: PositiveFloat | None = None
    fault_belief: Literal[FAULT_BELIEFS] = ORACLE_BELIEF
    ki: SixNonNeg = [0.0] * N_DOF
    """Integral gains (1/s^3) per axis; all 0 is the paper's law (SPEC sec. 9)."""
    anti_windup: bool = True
    """Hold the integral while the allocation saturates (False only to compare)."""


class CurrentSpec(BaseModel):
    """The ocean current the plant sees (SPEC sec. 9), NED, m/s.

    Constant at ``velocity_ned_mps`` when every ``std_mps`` is 0; otherwise a
    first-order Gauss-Markov process per axis about that mean (Fossen 2011, sec.
    8.3): ``v' = -(v - mean) / T + w``, stationary standard deviation ``std_mps``,
    drawn from a generator seeded by the run's seed (its own stream: the sensor
    noise stays as without a current), and held within ``+-limit_mps``.
    """

    model_config = _STRICT
    velocity_ned_mps: ThreeFloats = [0.0, 0.0, 0.0]
    std_mps: ThreeNonNeg = [0.0, 0.0, 0.0]
    time_constant_s: PositiveFloat = 60.0
    limit_mps: Annotated[ThreePositive, _SPEED] = [2.0, 2.0, 2.0]

    @model_validator(mode="after")
    def _mean_within_limits(self) -> CurrentSpec:
        outside = [i for i in range(3) if abs(self.velocity_ned_mps[i]) > self.limit_mps[i]]
        if outside:
            msg = (
                f"velocity_ned_mps {self.velocity_ned_mps} is outside limit_mps "
                f"{self.limit_mps} on axis {[i + 1 for i in outside]}"
            )
            raise ValueError(msg)
        return self

    @property
    def is_zero(self) -> bool:
        """True when there is no current at all (the plant's inputs stay 0)."""
        return not any(self.velocity_ned_mps) and not any(self.std_mps)


class PlantSpec(BaseModel):
    """The plant's internal RK4 step, and ``parameters``: SPEC sec. 2's names for changes
    to the vehicle (:mod:`co_sim.scenario.plant_overrides`).

    A validated :class:`Scenario` has applied ``parameters`` to its vehicle table and
    holds them empty (so a scenario round-trips without applying them twice).
    """

    model_config = _STRICT
    internal_step_s: PositiveFloat = 1.0e-3
    parameters: dict[str, FiniteFloat] = {}
    thrust_scale: Annotated[
        PositiveFloat,
        bounded(MAX_THRUST_SCALE, "", "MAX_THRUST_SCALE: a thruster pushing twice its curve"),
    ] = 1.0
    """The plant's factor on every thruster curve's thrust (SPEC sec. 10; e.g. 0.85 for a
    sagging battery) while the controller keeps its belief, the vehicle's curves: a model
    error on the actuator side. Only for a vehicle whose thrusters carry curves; 1 is none."""


class Scenario(BaseModel):
    """A fully resolved co-simulation scenario.

    Every field has a value: built-ins, TOML files and command-line overrides all
    produce one of these, and it is what the log's ``run`` record stores and what
    replay and campaigns read back.
    """

    model_config = _STRICT
    name: PlainName
    """A plain file name (it names the default output directory): the rule of vehicle
    names (:data:`ftc_component.vehicle.validation.NAME_PATTERN`)."""
    schema_version: Literal[1] = SCHEMA_VERSION
    duration_s: PositiveFloat = 30.0
    control_period_s: PositiveFloat = 0.01
    seed: Annotated[int, Field(ge=0)] = 0
    trajectory: TrajectorySpec = TrajectorySpec()
    noise: NoiseSpec = NoiseSpec()
    faults: list[FaultEvent] = []
    initial: InitialSpec = InitialSpec()
    controller: ControllerSpec = ControllerSpec()
    plant: PlantSpec = PlantSpec()
    vehicle: dict[str, Any] = Field(default=DEFAULT_VEHICLE, validate_default=True)
    """The vehicle's full table (a name or file given is resolved to it)."""
    current: CurrentSpec = CurrentSpec()

    @model_validator(mode="before")
    @classmethod
    def _plant_parameters_into_vehicle(cls, data: Any) -> Any:
        # [plant] parameters become the vehicle's numbers (one mapping, plant_overrides),
        # so that every consumer reads one vehicle and a round trip applies them once.
        if not isinstance(data, dict):
            return data
        plant = data.get("plant")
        if isinstance(plant, PlantSpec):
            plant = plant.model_dump(mode="json")
        overrides = plant.get("parameters") if isinstance(plant, dict) else None
        if not overrides or not isinstance(overrides, dict):
            return data
        for key, value in overrides.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                msg = f"plant.parameters.{key}: {value!r} is not a number"
                raise ValueError(msg)
        table = _vehicle_table(data.get("vehicle", DEFAULT_VEHICLE))
        data = dict(data)
        data["vehicle"] = with_plant_overrides(table, overrides)
        data["plant"] = {**plant, "parameters": {}}
        return data

    @field_validator("vehicle", mode="before")
    @classmethod
    def _resolved_vehicle(cls, value: Any) -> Any:
        # A name or file becomes the vehicle's full table, so that the scenario (and
        # the log's run record, a campaign task) carries the vehicle, not a reference.
        if not isinstance(value, (str, dict)):
            return value
        return _vehicle_table(value)

    @field_validator("control_period_s")
    @classmethod
    def _period_not_absurd(cls, value: float) -> float:
        if value < MIN_CONTROL_PERIOD_S:
            msg = f"{value!r} s is below the shortest control period, {MIN_CONTROL_PERIOD_S} s"
            raise ValueError(msg)
        return value

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        steps = self.duration_s / self.control_period_s
        if steps > MAX_STEPS:
            msg = (
                f"duration_s / control_period_s = {steps:.4g} steps, more than the {MAX_STEPS:,}"
                " one run holds in memory: shorten duration_s or lengthen control_period_s"
            )
            raise ValueError(msg)
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            msg = (
                f"duration_s = {self.duration_s} is not a whole number of control periods "
                f"of {self.control_period_s} s"
            )
            raise ValueError(msg)
        if self.control_period_s > self.duration_s:
            msg = "control_period_s is longer than duration_s"
            raise ValueError(msg)
        n = self.n_thrusters
        if len(self.faults) > n:
            msg = f"{len(self.faults)} faults listed but {self.vehicle_name} has only {n} thrusters"
            raise ValueError(msg)
        for i, event in enumerate(self.faults):
            if event.thruster > n:
                msg = (
                    f"faults.{i}.thruster: {event.thruster} is not a thruster of "
                    f"{self.vehicle_name} (1..{n})"
                )
                raise ValueError(msg)
        if self.plant.thrust_scale != 1.0 and not _has_curve_table(self.vehicle):
            msg = (
                f"plant.thrust_scale: {self.plant.thrust_scale!r} scales the thrust of measured "
                f"thruster curves (SPEC sec. 10), and {self.vehicle_name}'s thrusters have "
                "none; leave it at 1 or give the vehicle curves"
            )
            raise ValueError(msg)
        seen: set[tuple[int, float]] = set()
        for event in self.faults:
            key = (event.thruster, event.time_s)
            if key in seen:
                msg = f"thruster {event.thruster} has two fault events at t = {event.time_s} s"
                raise ValueError(msg)
            seen.add(key)
        return self

    def notices(self) -> list[str]:
        """What the scenario asks that will not act as it may seem (printed as warnings).

        A fault event at or after the run's end never acts (a built-in run with a
        shorter ``--duration`` is the usual cause); several events on one thruster
        apply in time order, each replacing the last.
        """
        notes = []
        end = self.steps * self.control_period_s
        for i, event in enumerate(self.faults):
            if self.fault_step(event) >= self.steps:
                notes.append(
                    f"faults.{i}: thruster {event.thruster}'s event at {event.time_s:g} s is"
                    f" not before the run's end at {end:g} s and never acts"
                )
        times: dict[int, list[float]] = {}
        for event in self.faults:
            times.setdefault(event.thruster, []).append(event.time_s)
        for thruster, ts in sorted(times.items()):
            if len(ts) > 1:
                listed = ", ".join(f"{t:g}" for t in sorted(ts))
                notes.append(
                    f"thruster {thruster} has {len(ts)} fault events (t = {listed} s): they"
                    " apply in time order, each replacing the one before"
                )
        return notes

    # --- derived quantities -------------------------------------------------------
    @property
    def steps(self) -> int:
        """Number of control steps."""
        return round(self.duration_s / self.control_period_s)

    @property
    def period_ns(self) -> int:
        """Control period in integer nanoseconds (log time is ``k * period_ns``)."""
        return round(self.control_period_s * 1e9)

    @property
    def vehicle_name(self) -> str:
        """The vehicle's name (``odin``, ``bluerov2_heavy``, a file's name)."""
        return str(self.vehicle["name"])

    @property
    def n_thrusters(self) -> int:
        """The vehicle's number of thrusters."""
        return thruster_count(self.vehicle)

    def vehicle_description(self) -> Vehicle:
        """The vehicle, validated (SPEC sec. 8), refused when the plant cannot simulate it
        as described (:func:`check_simulatable`: curves on some thrusters only, a slew
        limit without a lag)."""
        vehicle = vehicle_from_dict(self.vehicle, origin=f"of scenario {self.name!r}")
        return check_simulatable(vehicle)

    def plant_thrust_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` (n each, N): the plant's limits ``lower_i <= F_i <= upper_i``.

        ``-max_reverse`` and ``max_forward`` of each thruster (SPEC sec. 8).
        """
        return self.vehicle_description().thrust_bounds

    def allocation_limit(self) -> np.ndarray:
        """The box ``|F_i| <= limit_i`` (n, N) the scenario's controller keeps:
        ``controller.thrust_limit_N`` for every thruster when set, else
        :meth:`default_allocation_limit`."""
        if self.controller.thrust_limit_N is not None:
            return np.full(self.n_thrusters, float(self.controller.thrust_limit_N))
        return self.default_allocation_limit()

    def default_allocation_limit(self) -> np.ndarray:
        """The symmetric box ``|F_i| <= limit_i`` (n, N) the allocators keep by default:
        the smaller side of each thruster's :meth:`plant_thrust_bounds`.

        The vehicle's :attr:`Vehicle.allocation_limit`, the smaller of each
        thruster's two limits. ``controller.thrust_limit_N``, when
        set, replaces this box in the controller.
        """
        lower, upper = self.plant_thrust_bounds()
        return np.minimum(-lower, upper)

    def fault_step(self, event: FaultEvent) -> int:
        """First control step ``k`` with ``k h >= event.time_s`` (the fault acts from then)."""
        return math.ceil(event.time_s / self.control_period_s - 1e-9)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, fully resolved form (round-trips through :func:`scenario_from_dict`)."""
        return self.model_dump(mode="json")

    def with_overrides(self, **changes: Any) -> Scenario:
        """A validated copy with top-level fields replaced (``controller=...`` etc.)."""
        data = self.to_dict()
        for key, value in changes.items():
            if isinstance(value, BaseModel):
                value = value.model_dump(mode="json")
            data[key] = value
        return scenario_from_dict(data)


def _has_curve_table(table: dict[str, Any]) -> bool:
    """Whether a resolved vehicle table gives any thruster a curve."""
    thrusters = table.get("thrusters") if isinstance(table, dict) else None
    return isinstance(thrusters, list) and any(
        isinstance(t, dict) and t.get("curve") is not None for t in thrusters
    )


def _vehicle_table(value: str | dict[str, Any]) -> dict[str, Any]:
    """The full table of a scenario's ``vehicle`` value (a name, a file or a table)."""
    try:
        vehicle = load_vehicle(value) if isinstance(value, str) else vehicle_from_dict(value)
    except VehicleError as exc:
        raise ValueError(str(exc)) from None
    return vehicle.as_dict()


def thruster_count(vehicle: str | dict[str, Any]) -> int:
    """The thruster count of a scenario's ``vehicle`` value (a built-in's name or a table).

    A log reader sizes the step message with it before validating anything else
    of the ``run`` record (a log written before vehicles were resolved to tables
    names its built-in vehicle).
    """
    if isinstance(vehicle, str) and vehicle in BUILTIN_VEHICLES:
        return load_vehicle(vehicle).n_thrusters
    thrusters = vehicle.get("thrusters") if isinstance(vehicle, dict) else None
    if not isinstance(thrusters, list):
        msg = f"vehicle {str(vehicle)[:60]!r} is neither a built-in vehicle nor a vehicle table"
        raise ScenarioError(msg)
    return len(thrusters)


def scenario_from_dict(data: dict[str, Any], origin: str = "") -> Scenario:
    """Validate a scenario from plain data (a TOML table or a log's ``run`` record).

    Raises
    ------
    ScenarioError
        Naming the offending key, for unknown keys, wrong types and out-of-range values.
    """
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        msg = format_validation_error(exc, "scenario", origin or "data")
        raise ScenarioError(msg) from None


def _case1() -> Scenario:
    return Scenario(name="case1", seed=1)


def _case2() -> Scenario:
    faults = [
        FaultEvent(thruster=1, time_s=12.0, mode="lost_propeller"),
        FaultEvent(thruster=8, time_s=12.0, mode="lost_propeller"),
    ]
    return Scenario(
        name="case2", seed=2, faults=faults, controller=ControllerSpec(hydro_scale=1.25)
    )


BLUEROV2_WN = (4.0, 4.0, 4.0, 10.0, 10.0, 10.0)
"""Natural frequencies (rad/s; x, y, z, roll, pitch, yaw) of the BlueROV2 scenarios.

ODIN's translational 2 rad/s leaves the BlueROV2 about 23 mm RMS off the Case 2
circle: its damping is mostly quadratic, so the 25 % model error on it is about
2.3 N at 0.2 m/s, which ``M Kp`` must absorb, and ``Kp = wn^2`` is 4x larger at
4 rad/s (about 6 mm, measured). ``wn h = 0.04`` at the 10 ms period is far inside
the sampled-data bound; the README's BlueROV2 section gives the ``ftc-cosim
analyze`` figures."""

BLUEROV2_VEHICLE = "bluerov2_heavy"
"""The built-in vehicle of the BlueROV2 scenarios (SPEC sec. 8)."""


def _bluerov2_case1() -> Scenario:
    controller = ControllerSpec(wn=list(BLUEROV2_WN))
    return Scenario(name="bluerov2_case1", seed=1, vehicle=BLUEROV2_VEHICLE, controller=controller)


def _bluerov2_case2() -> Scenario:
    # thrusters 1 and 5: the horizontal and the vertical one at the front-starboard corner
    faults = [
        FaultEvent(thruster=1, time_s=12.0, mode="lost_propeller"),
        FaultEvent(thruster=5, time_s=12.0, mode="lost_propeller"),
    ]
    controller = ControllerSpec(wn=list(BLUEROV2_WN), hydro_scale=1.25)
    return Scenario(
        name="bluerov2_case2",
        seed=2,
        vehicle=BLUEROV2_VEHICLE,
        faults=faults,
        controller=controller,
    )


BLUEROV2_T200_VEHICLE = "bluerov2_heavy_t200"
"""The built-in vehicle of the T200 scenarios: the BlueROV2 Heavy on the measured T200
curve ``t200_16v`` (SPEC sec. 10)."""

T200_SAG_THRUST_SCALE = 0.85
"""``bluerov2_t200_sag``'s plant thrust scale: the T200s at 85 % of their 16 V curve (a
sagging battery), which the controller does not know."""


def _bluerov2_t200_case1() -> Scenario:
    return _bluerov2_case1().with_overrides(
        name="bluerov2_t200_case1", vehicle=BLUEROV2_T200_VEHICLE
    )


def _bluerov2_t200_case2() -> Scenario:
    return _bluerov2_case2().with_overrides(
        name="bluerov2_t200_case2", vehicle=BLUEROV2_T200_VEHICLE
    )


def _bluerov2_t200_sag() -> Scenario:
    plant = PlantSpec(thrust_scale=T200_SAG_THRUST_SCALE)
    return _bluerov2_t200_case2().with_overrides(name="bluerov2_t200_sag", plant=plant)


CASE_CURRENT_NED_MPS = tuple(
    -0.2 * math.cos(math.radians(45.0)) if i < 2 else 0.0 for i in range(3)
)
"""The current of the ``*_current`` scenarios: 0.2 m/s from the north-east (so flowing
south-west), NED m/s (SPEC sec. 9)."""


def _with_current(scenario: Scenario, name: str) -> Scenario:
    """``scenario`` in :data:`CASE_CURRENT_NED_MPS`, with :func:`default_ki` integral action."""
    controller = scenario.controller.model_dump(mode="json")
    controller["ki"] = list(default_ki(scenario.controller.wn))
    current = {"velocity_ned_mps": list(CASE_CURRENT_NED_MPS)}
    return scenario.with_overrides(name=name, current=current, controller=controller)


SURVEY_CURRENT_NED_MPS = (0.0, 0.1, 0.0)
"""The current of ``bluerov2_survey``: 0.1 m/s towards the east, across its north-south legs."""

SURVEY_FAULT_TIME_S = 80.0
"""When ``bluerov2_survey`` loses thrusters 1 and 5: mid-way along leg 2, its second survey
leg (southward, flown from 60 s to 100 s at 0.5 m/s; 60 s is where it leaves the corner)."""


def _bluerov2_survey() -> Scenario:
    # a lawnmower of 6 legs of 20 m, 2 m apart, at 2 m depth and 0.5 m/s; with a dwell of
    # 8 s (8 / omega_ref) at each corner the reference comes within 9 mm of it
    trajectory = TrajectorySpec(
        kind="lawnmower",
        origin_m=[0.0, 0.0],
        heading_deg=0.0,
        leg_length_m=20.0,
        legs=6,
        spacing_m=2.0,
        depth_m=2.0,
        speed_mps=0.5,
        heading="along_track",
        dwell_s=8.0,
    )
    faults = [
        FaultEvent(thruster=1, time_s=SURVEY_FAULT_TIME_S, mode="lost_propeller"),
        FaultEvent(thruster=5, time_s=SURVEY_FAULT_TIME_S, mode="lost_propeller"),
    ]
    controller = ControllerSpec(
        wn=list(BLUEROV2_WN), hydro_scale=1.25, ki=list(default_ki(BLUEROV2_WN))
    )
    return Scenario(
        name="bluerov2_survey",
        seed=4,
        duration_s=360.0,
        vehicle=BLUEROV2_VEHICLE,
        trajectory=trajectory,
        faults=faults,
        controller=controller,
        current=CurrentSpec(velocity_ned_mps=list(SURVEY_CURRENT_NED_MPS)),
    )


ODIN_BOX_WAYPOINTS_M = (
    (0.0, 0.0, 1.0),
    (4.0, 0.0, 1.5),
    (4.0, 4.0, 2.0),
    (0.0, 4.0, 1.5),
    (0.0, 0.0, 1.0),
)
"""``odin_waypoints``' box: 4 m sides, the depth changing along every leg (NED m)."""

ODIN_BOX_FAULT_TIME_S = 52.0
"""When ``odin_waypoints`` loses thrusters 1 and 8: in the 90 deg turn at the third
waypoint (reached at 48.3 s, left at 56.3 s)."""


def _odin_waypoints() -> Scenario:
    trajectory = TrajectorySpec(
        kind="waypoints",
        waypoints=[list(p) for p in ODIN_BOX_WAYPOINTS_M],
        speed_mps=0.2,
        heading="along_track",
        dwell_s=8.0,
    )
    faults = [
        FaultEvent(thruster=1, time_s=ODIN_BOX_FAULT_TIME_S, mode="lost_propeller"),
        FaultEvent(thruster=8, time_s=ODIN_BOX_FAULT_TIME_S, mode="lost_propeller"),
    ]
    return Scenario(
        name="odin_waypoints",
        seed=5,
        duration_s=130.0,
        trajectory=trajectory,
        faults=faults,
        controller=ControllerSpec(hydro_scale=1.25),
    )


BUILTIN_SCENARIOS = {
    "case1": _case1,
    "case2": _case2,
    "case2_current": lambda: _with_current(_case2(), "case2_current"),
    "bluerov2_case1": _bluerov2_case1,
    "bluerov2_case2": _bluerov2_case2,
    "bluerov2_case2_current": lambda: _with_current(_bluerov2_case2(), "bluerov2_case2_current"),
    "bluerov2_survey": _bluerov2_survey,
    "odin_waypoints": _odin_waypoints,
    "bluerov2_t200_case1": _bluerov2_t200_case1,
    "bluerov2_t200_case2": _bluerov2_t200_case2,
    "bluerov2_t200_sag": _bluerov2_t200_sag,
}
"""Built-in scenarios by name: SPEC sec. 5 (ODIN), sec. 8 (the BlueROV2 Heavy), sec. 10 (the
BlueROV2 Heavy on measured T200 thrusters: ``bluerov2_t200_*``) and sec. 11's missions
(``bluerov2_survey``, ``odin_waypoints``)."""


def builtin_scenario(name: str) -> Scenario:
    """The built-in scenario ``name`` (a key of :data:`BUILTIN_SCENARIOS`)."""
    try:
        return BUILTIN_SCENARIOS[name]()
    except KeyError:
        msg = f"no built-in scenario {name!r}; built-ins: {sorted(BUILTIN_SCENARIOS)}"
        raise ScenarioError(msg) from None


def load_scenario(spec: str | Path) -> Scenario:
    """A built-in by name, or a scenario TOML file by path.

    A file's missing ``name`` defaults to the file's stem.

    Raises
    ------
    ScenarioError
        For an unknown name, an unreadable or malformed file, or invalid content.
    """
    text = str(spec)
    if text in BUILTIN_SCENARIOS:
        return builtin_scenario(text)
    path = Path(text)
    if not path.exists():
        msg = (
            f"scenario {text!r} is neither a built-in ({', '.join(sorted(BUILTIN_SCENARIOS))}) "
            "nor an existing file"
        )
        raise ScenarioError(msg)
    data = read_toml(path, text, "scenario", ScenarioError)
    data.setdefault("name", path.stem)
    _read_pose_file(data, path, text)
    vehicle = data.get("vehicle")
    if isinstance(vehicle, str) and vehicle not in BUILTIN_VEHICLES:
        # A vehicle file named by a scenario file is found next to the scenario.
        data["vehicle"] = str(path.parent / vehicle)
    return scenario_from_dict(data, origin=f"file {text!r}")


def _read_pose_file(data: dict[str, Any], scenario_path: Path, text: str) -> None:
    """Read a ``file`` mission's ``trajectory.path`` into ``trajectory.poses`` (in place).

    The path is untrusted (a scenario file may come from anyone): it must be
    relative, and the file, symbolic links followed, must lie inside the scenario
    file's folder; it is read by :func:`co_sim.scenario.path_csv.read_path_csv`
    (a regular file, bounded in size, every line checked).
    """
    trajectory = data.get("trajectory")
    if not isinstance(trajectory, dict) or trajectory.get("kind") != "file":
        return
    name = trajectory.get("path")
    if not isinstance(name, str) or "poses" in trajectory:
        return  # no path, or poses given inline: the validation names what is wrong
    where = f"invalid scenario file {text!r}: trajectory.path"
    if not name or "\x00" in name:
        msg = f"{where}: {name!r} is not a file name"
        raise ScenarioError(msg)
    folder = scenario_path.resolve().parent
    relative = Path(name)
    if relative.is_absolute():
        msg = f"{where}: {name!r} must be relative to the scenario file's folder"
        raise ScenarioError(msg)
    target = (folder / relative).resolve()
    if not target.is_relative_to(folder):
        msg = f"{where}: {name!r} leads outside the scenario file's folder {str(folder)!r}"
        raise ScenarioError(msg)
    times, poses = read_path_csv(target, name)
    rows = np.column_stack([times, poses]).tolist()
    data["trajectory"] = {**trajectory, "poses": rows}
