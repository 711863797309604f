"""The campaign's plan: fault sets, methods, survival bounds, and every task of a campaign.

A campaign injects every set of ``1..max_faults`` faulty thrusters at one time
into a base scenario (Case 2 by default) and runs it under each *method* (a
fault belief, an allocator and a degradation switch, :data:`METHODS`) and each
noise seed. :func:`plan_campaign` resolves each run into a *task*, a plain dict
holding the fully resolved scenario and the FMU path, which
:func:`co_sim.campaign.task.run_task` maps to one row.

Survival (issue 7): the run completes and, from the fault onset to the end,
the position error ``|p - p_d|`` (3-D, m) stays below
:data:`SURVIVAL_POSITION_M` and the yaw error ``|wrap(psi - psi_d)|`` below
:data:`SURVIVAL_YAW_DEG`. On a mission (SPEC sec. 11) the position error is the
cross-track error instead, the distance from the true position to the mission's
path, below :data:`SURVIVAL_CROSS_TRACK_M`, and every waypoint must be reached.

Several fault instants (``fault_times``, e.g. one on a leg and one in a turn)
make a task per fault set, method, seed and instant: survival is per fault set
and per instant.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.campaign.rows import CAMPAIGN_FORMAT_VERSION
from co_sim.errors import UsageError
from co_sim.hashing import file_sha256
from co_sim.run.names import PLANT_KINDS
from co_sim.scenario.spec import DETECTOR_BELIEF, ORACLE_BELIEF, Scenario
from ftc_component.axes import AXIS_NAMES
from ftc_component.faults import FAILURE_MODE_NAMES
from ftc_component.vehicle import MAX_COUNTED_FAULT_SETS

__all__ = [
    "SURVIVAL_POSITION_M",
    "SURVIVAL_CROSS_TRACK_M",
    "check_fault_times",
    "SURVIVAL_YAW_DEG",
    "DEFAULT_FAULT_TIME_S",
    "DEFAULT_FAULT_MODE",
    "MethodSpec",
    "METHODS",
    "DEFAULT_METHODS",
    "fault_set_count",
    "fault_sets",
    "row_key",
    "CampaignFmu",
    "campaign_fmu",
    "CampaignPlan",
    "plan_campaign",
]

SURVIVAL_POSITION_M = 0.05
"""Survival bound on the 3-D position error after the fault (m)."""

SURVIVAL_YAW_DEG = 5.0
"""Survival bound on the yaw error after the fault (deg)."""

SURVIVAL_CROSS_TRACK_M = 0.5
"""Survival bound on a mission's cross-track error after the fault (m).

On a mission the vehicle is judged by how far it leaves its track, not by its
distance from a moving point: a fault that slows it along a leg while it stays
on the leg has not failed the mission (its lag is reported, not judged). The
bound is the mission's own waypoint reach radius
(:data:`ftc_component.mission.DEFAULT_REACH_RADIUS_M`, 0.5 m): within it of the
track the mission counts the vehicle as being where it was sent, and it is a
quarter of ``bluerov2_survey``'s 2 m leg spacing, so the vehicle stays nearer its
own leg than the next one's swath by a margin of half the spacing. Every waypoint
must also be reached within that radius."""

DEFAULT_FAULT_TIME_S = 12.0
"""Fault onset of the campaign (Case 2's, s)."""

DEFAULT_FAULT_MODE = "lost_propeller"
"""Plant fault mode of the campaign's faulty thrusters unless told otherwise."""


@dataclass(frozen=True)
class MethodSpec:
    """How the control block meets a fault: the controller settings a method sets.

    Attributes
    ----------
    allocator : str
        ``ControllerSpec.allocator`` (see :mod:`ftc_component.controller`).
    degrade : bool
        ``ControllerSpec.degrade``: drop task axes an infeasible fault set cannot hold.
    fault_belief : {"oracle", "detector"}
        Where ``Psi`` comes from: the true faults, or the motor-current detector.
    description : str
        One line for reports.
    """

    allocator: str
    degrade: bool
    fault_belief: str
    description: str

    def controller_changes(self) -> dict[str, Any]:
        """The ``controller`` fields this method overrides in a scenario."""
        return {
            "allocator": self.allocator,
            "degrade": self.degrade,
            "fault_belief": self.fault_belief,
        }


METHODS: dict[str, MethodSpec] = {
    "paper": MethodSpec(
        "pinv_fast",
        False,
        ORACLE_BELIEF,
        "the paper: Eq. 16, full 6-DOF task, oracle faults, no saturation handling",
    ),
    "best": MethodSpec(
        "box_qp",
        True,
        DETECTOR_BELIEF,
        "the project's: current-based detector, box-constrained QP allocation, degradation",
    ),
    "redistributed": MethodSpec(
        "redistributed",
        True,
        DETECTOR_BELIEF,
        "as 'best' with the redistributed pseudoinverse instead of the box QP",
    ),
}
"""The campaign's methods by name.

``best`` uses the box-constrained QP. Measured on the 92-set Case 2 campaign
(``ftc-cosim campaign --methods paper best redistributed``): it and the
redistributed pseudoinverse survive the same 58 sets with identical rows, since
no step of any run saturates (the largest command is 32.1 N of 40 N) and both
return Eq. 15 unchanged within the limits; a run costs the same with either
(median 0.29 s). The QP is kept as ``best`` because it is the exact solution
when a limit does bind; ``redistributed`` stays so the comparison can be rerun.
"""

DEFAULT_METHODS = ("paper", "best")
"""Methods a campaign runs unless told otherwise."""


def _count_text(count: int) -> str:
    """``166,667,500``; a count past 15 digits as its power of ten."""
    return f"{count:,}" if count < 10**15 else f"about 10^{len(str(count)) - 1}"


def fault_set_count(max_faults: int, min_faults: int = 1, *, n_thrusters: int) -> int:
    """How many sets :func:`fault_sets` gives, ``sum C(n_thrusters, k)`` over the sizes,
    counted without enumerating one, and refused past the bound.

    The bound is :data:`ftc_component.vehicle.MAX_COUNTED_FAULT_SETS`, the most fault
    sets the vehicle's counts try: each of a campaign's sets is a run per method and
    seed, and the degradation rule's declaration is decided for each before any run,
    so ``C(n, k)``, which grows as ``n^k`` (1000 thrusters, ``--max-faults 3``: over
    166 million sets), is refused up front instead of never finishing.

    Raises
    ------
    UsageError
        When the sizes are not ``1 <= min_faults <= max_faults <= n_thrusters``, or
        the sets are more than the bound (the message names ``--max-faults``, the
        count and the bound).
    """
    if not (1 <= min_faults <= max_faults <= n_thrusters):
        msg = (
            f"fault set sizes must satisfy 1 <= min_faults <= max_faults <= {n_thrusters} "
            f"(the vehicle's thrusters), got {min_faults}..{max_faults}"
        )
        raise UsageError(msg)
    count = sum(math.comb(n_thrusters, k) for k in range(min_faults, max_faults + 1))
    if count > MAX_COUNTED_FAULT_SETS:
        msg = (
            f"--max-faults {max_faults} of {n_thrusters} thrusters gives {_count_text(count)} "
            f"fault sets, more than the bound of {MAX_COUNTED_FAULT_SETS:,} a campaign runs "
            "(each set is a run per method and seed): lower --max-faults"
        )
        raise UsageError(msg)
    return count


def fault_sets(max_faults: int, min_faults: int = 1, *, n_thrusters: int) -> list[tuple[int, ...]]:
    """Every set of ``min_faults..max_faults`` of ``n_thrusters`` (1-based), by size then
    lexically.

    ``fault_sets(3, n_thrusters=8)`` (ODIN's vehicle) has ``8 + 28 + 56 = 92`` sets.

    Raises
    ------
    UsageError
        As :func:`fault_set_count`, before any set is enumerated.
    """
    fault_set_count(max_faults, min_faults, n_thrusters=n_thrusters)
    thrusters = range(1, n_thrusters + 1)
    return [
        combo
        for k in range(min_faults, max_faults + 1)
        for combo in itertools.combinations(thrusters, k)
    ]


SURVIVAL_AXES = tuple(AXIS_NAMES[i] for i in (0, 1, 2, 5))
"""The task axes survival measures (position and yaw error: x, y, z, yaw): a fault set is declared
holdable when the degradation rule keeps all of them."""


def declared_held(base: Scenario, sets: Sequence[tuple[int, ...]]) -> dict:
    """The axes the degradation rule declares it holds for each fault set (names), or None.

    Decided on the base scenario's vehicle before any run, with its
    passive-stability check (``ftc_component.vehicle.held_task_axes``). A
    campaign's rows set it beside what the run then held, so that the
    declaration is confirmed or refuted by the runs.
    """
    from ftc_component.errors import InfeasibleTaskError
    from ftc_component.vehicle import held_task_axes

    vehicle = base.vehicle_description()
    declared: dict = {}
    for faults in sets:
        psi = np.ones(base.n_thrusters)
        psi[[i - 1 for i in faults]] = 0.0
        try:
            axes = held_task_axes(vehicle, psi)
        except InfeasibleTaskError:
            declared[faults] = None
            continue
        declared[faults] = [AXIS_NAMES[i] for i in axes]
    return declared


def _holds_survival_axes(held: list[str] | None) -> bool:
    return held is not None and all(axis in held for axis in SURVIVAL_AXES)


def row_key(faults: Sequence[int], method: str, seed: int, fault_time: float | None = None) -> str:
    """The key of a row: ``"1-8|paper|2"`` (fault set, method, seed), and with several
    fault instants the instant too: ``"1-8|paper|2|60"`` (s, as ``repr`` of the float
    without a trailing ``.0``)."""
    key = f"{'-'.join(str(int(i)) for i in faults)}|{method}|{int(seed)}"
    if fault_time is None:
        return key
    return f"{key}|{float(fault_time):g}"


def check_fault_times(times: Sequence[float], duration_s: float) -> list[float]:
    """The campaign's fault instants (s), checked: each finite, in ``[0, duration_s)``, none twice.

    Raises
    ------
    UsageError
        Naming the first bad instant (and why), or that none was given.
    """
    values = list(times)
    if not values:
        msg = "fault times: give at least one instant (s)"
        raise UsageError(msg)
    seen: set[float] = set()
    out = []
    for i, value in enumerate(values):
        try:
            number = float(value)
        except (TypeError, ValueError):
            msg = f"fault time {i + 1} ({value!r}) is not a number of seconds"
            raise UsageError(msg) from None
        if isinstance(value, bool) or not math.isfinite(number):
            msg = f"fault time {i + 1} ({value!r}) must be a finite number of seconds"
            raise UsageError(msg)
        if not (0.0 <= number < duration_s):
            msg = f"fault time {number} s must lie in [0, {duration_s}) s, the duration of the run"
            raise UsageError(msg)
        if number in seen:
            msg = f"fault time {number} s is given twice; each instant once"
            raise UsageError(msg)
        seen.add(number)
        out.append(number)
    return out


@dataclass(frozen=True)
class CampaignFmu:
    """The plant FMU a campaign runs, as its identity records it.

    Attributes
    ----------
    path : Path
        Absolute path of the FMU (every worker must be able to read it).
    fmi_version : int or None
        The FMI version when the FMU is this package's cached build, None for
        an FMU given by path.
    sha256 : str
        Hex SHA-256 of the FMU file.
    """

    path: Path
    fmi_version: int | None
    sha256: str


def campaign_fmu(fmu: Path | None, fmi_version: int, vehicle) -> CampaignFmu:
    """The plant FMU of a campaign: the one at ``fmu``, or the cached build of ``fmi_version``
    for ``vehicle`` (a ``Vehicle``).

    Raises
    ------
    UsageError
        If ``fmu`` is given and is not a file.
    """
    if fmu is not None:
        if not fmu.is_file():
            msg = f"FMU {str(fmu)!r} does not exist"
            raise UsageError(msg)
        path, version = fmu.resolve(), None
    else:
        from co_sim.fmu.build import ensure_fmu

        path, version = ensure_fmu(fmi_version, vehicle=vehicle).resolve(), fmi_version
    return CampaignFmu(path=path, fmi_version=version, sha256=file_sha256(path))


@dataclass
class CampaignPlan:
    """Every task of a campaign, and what identifies the campaign's rows.

    Attributes
    ----------
    identity : dict
        What makes rows of two campaigns comparable: base scenario, fault time
        and mode, plant, FMU hash, survival bounds, method definitions. Rows
        are only resumed from a rows file with the same identity.
    config : dict
        ``identity`` plus the extent (fault sets, methods, seeds).
    tasks : list of dict
        One per (fault set, method, seed), in row order; the input of
        :func:`co_sim.campaign.task.run_task`.
    """

    identity: dict[str, Any]
    config: dict[str, Any]
    tasks: list[dict[str, Any]]

    @property
    def keys(self) -> list[str]:
        """The row keys, in row order."""
        return [task["key"] for task in self.tasks]


def _survival(base: Scenario) -> dict[str, Any]:
    """The survival bounds of a campaign over ``base`` (a mission's are on its track)."""
    if base.trajectory.is_mission:
        return {
            "cross_track_max_m": SURVIVAL_CROSS_TRACK_M,
            "yaw_error_max_deg": SURVIVAL_YAW_DEG,
            "all_waypoints_reached": True,
        }
    return {"position_error_max_m": SURVIVAL_POSITION_M, "yaw_error_max_deg": SURVIVAL_YAW_DEG}


def _run_scenario(
    base: Scenario, faults: tuple[int, ...], method: str, seed: int, onset: float, mode: str
) -> Scenario:
    """The base scenario with the fault set, the method's controller and the seed."""
    controller = base.controller.model_dump(mode="json")
    controller.update(METHODS[method].controller_changes())
    events = [{"thruster": i, "time_s": onset, "mode": mode, "efficiency": None} for i in faults]
    name = f"{base.name}-{method}-faults-{'-'.join(map(str, faults))}-seed-{seed}"
    return base.with_overrides(name=name, seed=seed, faults=events, controller=controller)


def plan_campaign(
    base: Scenario,
    *,
    max_faults: int = 3,
    seeds: int = 1,
    methods: Sequence[str] = DEFAULT_METHODS,
    fault_time_s: float = DEFAULT_FAULT_TIME_S,
    fault_mode: str = DEFAULT_FAULT_MODE,
    plant: str = "fmu",
    fmu_path: Path | None = None,
    fmi_version: int | None = None,
    fmu_sha256: str | None = None,
    fault_times: Sequence[float] | None = None,
) -> CampaignPlan:
    """Every task of a campaign over ``base``.

    Parameters
    ----------
    base : Scenario
        The scenario the faults are injected into; its own faults are replaced.
    max_faults : int
        Largest fault set (1..n, the vehicle's thrusters); every set of
        1..``max_faults`` thrusters is run, at most
        :data:`~ftc_component.vehicle.MAX_COUNTED_FAULT_SETS` sets
        (:func:`fault_set_count`).
    seeds : int
        Noise seeds per fault set and method: ``base.seed + 0 .. seeds - 1``.
    methods : sequence of str
        Names in :data:`METHODS`.
    fault_time_s : float
        Fault onset (s), before the end of the run.
    fault_times : sequence of float, optional
        Several fault onsets (s) instead of ``fault_time_s``
        (:func:`check_fault_times`): every task is run at each, its row carrying
        the instant (``fault_time_s``); with more than one the key does too.
    fault_mode : {"lost_propeller", "jammed"}
        Plant fault mode of every faulty thruster.
    plant : {"fmu", "python"}
        The plant; ``fmu_path`` is then required for ``"fmu"``. The path must be
        readable by every worker (on a cluster: a shared file system).
    fmi_version, fmu_sha256 : optional
        Recorded in the identity (rows of another FMU are not resumed).

    Raises
    ------
    UsageError
        For an unknown method, an out-of-range size or seed count, more fault sets
        than the bound, a fault time outside the run (non-finite, or repeated), or a
        missing FMU path.
    """
    names = list(dict.fromkeys(methods))
    unknown = [m for m in names if m not in METHODS]
    if not names or unknown:
        msg = f"unknown or no method(s) {unknown or names}; known: {list(METHODS)}"
        raise UsageError(msg)
    if not (isinstance(seeds, int) and seeds >= 1):
        msg = f"seeds must be an integer >= 1, got {seeds!r}"
        raise UsageError(msg)
    times = check_fault_times(
        [fault_time_s] if fault_times is None else fault_times, base.duration_s
    )
    several = len(times) > 1
    if fault_mode not in FAILURE_MODE_NAMES:
        msg = f"fault mode must be one of {FAILURE_MODE_NAMES}, got {fault_mode!r}"
        raise UsageError(msg)
    if plant not in PLANT_KINDS:
        msg = f"plant must be one of {PLANT_KINDS}, got {plant!r}"
        raise UsageError(msg)
    if plant == "fmu" and fmu_path is None:
        msg = "a campaign on the FMU plant needs the FMU's path (build it first)"
        raise UsageError(msg)
    sets = fault_sets(max_faults, n_thrusters=base.n_thrusters)
    declared = declared_held(base, sets)
    seed_list = [base.seed + i for i in range(seeds)]
    identity = {
        "format_version": CAMPAIGN_FORMAT_VERSION,
        "scenario": base.to_dict(),
        "fault_time_s": times[0],
        **({"fault_times_s": times} if several else {}),
        "fault_mode": fault_mode,
        "plant": plant,
        "fmi_version": fmi_version,
        "fmu_sha256": fmu_sha256,
        "survival": _survival(base),
        "methods": {
            name: {**spec.controller_changes(), "description": spec.description}
            for name, spec in METHODS.items()
        },
    }
    config = {
        **identity,
        "max_faults": max_faults,
        "fault_sets": len(sets),
        "methods_run": names,
        "seeds": seed_list,
    }
    tasks = []
    for onset, faults, method, seed in itertools.product(times, sets, names, seed_list):
        scenario = _run_scenario(base, faults, method, seed, onset, fault_mode)
        if several:
            scenario = scenario.with_overrides(name=f"{scenario.name}-at-{onset:g}s")
        tasks.append(
            {
                "key": row_key(faults, method, seed, onset if several else None),
                "faults": list(faults),
                # what the rule declares, for the methods that apply it
                **(
                    {
                        "declared_held": declared[faults],
                        "declared_holdable": _holds_survival_axes(declared[faults]),
                    }
                    if METHODS[method].degrade
                    else {}
                ),
                "method": method,
                "seed": seed,
                "fault_time_s": onset,
                "scenario": scenario.to_dict(),
                "plant": plant,
                "fmu_path": None if fmu_path is None else str(fmu_path),
            }
        )
    return CampaignPlan(identity=identity, config=config, tasks=tasks)
