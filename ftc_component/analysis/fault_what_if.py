"""Would a dive have survived losing thrusters: its demanded wrench re-allocated per fault set.

Readings fixed here (SPEC sec. 12, "What-if on a real dive"):

- The demand at each instant is the wrench the thrusters produced, ``tau = E F``, from
  each thruster's force ``F`` (N). From motor outputs ``u`` in [-1, 1] the thruster
  model is, where a vehicle has no thrust curve, the linear map of
  :func:`~ftc_component.thrusters.linear_thrusts`: ``F = s u`` times ``max_forward``
  (``s u >= 0``) or ``max_reverse``, with ``s`` the sense of a positive output (-1 for
  ArduSub on the shipped vehicles).
- Attainable: under a fault set (``psi = 0`` on it), the demand is attainable within
  the limits when the box-constrained allocation over the working thrusters
  (:func:`~ftc_component.allocation.box_qp.allocate_box_qp` on all six axes, the box
  ``|F_i| <= min(max_forward_i, max_reverse_i)``) leaves on every axis j a residual
  ``|tau_j - (E F)_j| <= ATTAINABLE_RTOL * sum_i |E_ji| limit_i`` (a fraction of what
  all thrusters together can produce on that axis, so the test is scale-free per axis).
- Per allocator of the registry: it allocates the demand on the axes the degradation
  rule holds for the fault set (:func:`~ftc_component.vehicle.held_task_axes`), as a
  controller would; the plant clips its command to ``[-max_reverse, max_forward]``; the
  instant is met when the clipped forces give the six-axis demand to the same
  tolerance. Its thrust ratio is ``max_i |F_i| / limit_i`` of the command before
  clipping (above 1: the allocator asks for more than the thruster has).
- The instants are the rows given, in order; identical demands are allocated once.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..allocation.box_qp import allocate_box_qp
from ..allocation.registry import ALLOCATOR_NAMES, allocator_by_name
from ..axes import FULL_TASK
from ..errors import ConfigurationError, InfeasibleTaskError
from ..vehicle.configuration import MAX_COUNTED_FAULT_SETS, thruster_config_matrix
from ..vehicle.degradation import held_task_axes
from ..vehicle.description import Vehicle

__all__ = [
    "ATTAINABLE_RTOL",
    "demanded_wrench",
    "axis_scales",
    "FaultSetOutcome",
    "FaultWhatIf",
    "fault_what_if",
]

ATTAINABLE_RTOL = 1e-6
"""Largest residual on an axis, as a fraction of that axis's full authority
(``sum_i |E_ji| limit_i``), for a demand to count as attained. The box-constrained
allocation meets an attainable demand to about 1e-15 of it; an unattainable one misses
by at least its distance outside the attainable set."""


def demanded_wrench(config: np.ndarray, thrusts) -> np.ndarray:
    """The wrench ``tau = E F`` (N, N m) at each instant, shape (N, 6), from ``F`` (N, n)."""
    forces = np.asarray(thrusts, dtype=float)
    return forces @ np.asarray(config, dtype=float).T


def axis_scales(config: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """``sum_i |E_ji| limit_i`` per axis j (N, N m): what all thrusters can produce on it."""
    return np.abs(np.asarray(config, dtype=float)) @ np.asarray(limit, dtype=float)


class FaultSetOutcome(NamedTuple):
    """One fault set and one allocator over a dive.

    Attributes
    ----------
    failed : tuple of int
        The lost thrusters (1-based; empty for none).
    allocator : str
        The allocator's registry name.
    held : tuple of int or None
        The task axes the degradation rule holds (0..5: x, y, z, roll, pitch, yaw);
        None when it can hold none.
    given_up : tuple of int
        The axes it gives up (all six when ``held`` is None).
    attainable_share : float
        Share of the instants whose demand is attainable within the limits (the
        box-constrained allocation's residual; the same for every allocator).
    first_unattainable : int or None
        Index of the first instant whose demand is not attainable.
    first_unattainable_time : float or None
        Its time (the ``time`` given), None when all are attainable.
    met_share : float
        Share of the instants this allocator's clipped command meets the demand.
    first_unmet : int or None
        Index of the first instant it does not.
    worst_thrust_ratio : float or None
        Largest ``|F_i| / limit_i`` it commands over the dive; None when nothing is held.
    """

    failed: tuple[int, ...]
    allocator: str
    held: tuple[int, ...] | None
    given_up: tuple[int, ...]
    attainable_share: float
    first_unattainable: int | None
    first_unattainable_time: float | None
    met_share: float
    first_unmet: int | None
    worst_thrust_ratio: float | None


@dataclass(frozen=True)
class FaultWhatIf:
    """The what-if of one dive: a row per fault set and allocator, most fragile first.

    Attributes
    ----------
    rows : tuple of FaultSetOutcome
        Sorted by attainable share, met share, first unattainable instant (earliest
        first), worst thrust ratio (largest first), then the fault set.
    n_instants : int
        Instants of the dive.
    max_faults : int
        Largest fault set tried (every set of 0..max_faults thrusters is a row).
    allocators : tuple of str
        The allocators tried.
    rtol : float
        The attainability tolerance (:data:`ATTAINABLE_RTOL` by default).
    attainable : dict of tuple of int to ndarray of bool
        Per fault set (1-based thrusters, sorted; ``()`` for none), whether each instant's
        demand is attainable: the flags behind ``attainable_share``, shape (n_instants,).
    """

    rows: tuple[FaultSetOutcome, ...]
    n_instants: int
    max_faults: int
    allocators: tuple[str, ...]
    rtol: float
    attainable: dict[tuple[int, ...], np.ndarray]

    columns = FaultSetOutcome._fields
    """The table's column names, the fields of :class:`FaultSetOutcome`."""

    def row(self, failed, allocator: str) -> FaultSetOutcome:
        """The row of fault set ``failed`` (1-based thrusters) and ``allocator``."""
        key = tuple(sorted(int(i) for i in failed))
        for r in self.rows:
            if r.failed == key and r.allocator == allocator:
                return r
        msg = f"no row for fault set {list(key)} and allocator {allocator!r}"
        raise KeyError(msg)


def _checked_dive(vehicle: Vehicle, thrusts, time) -> tuple[np.ndarray, np.ndarray]:
    forces = np.asarray(thrusts, dtype=float)
    n = vehicle.n_thrusters
    if forces.ndim != 2 or forces.shape[1] != n or forces.shape[0] < 1:
        msg = (
            f"thrusts must be N x {n} (one column per thruster of vehicle "
            f"{vehicle.name!r}, N >= 1), got shape {forces.shape}"
        )
        raise ConfigurationError(msg)
    if not np.all(np.isfinite(forces)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(forces), axis=1))[0])
        msg = f"thrusts must be finite, instant {bad} is {forces[bad].tolist()}"
        raise ConfigurationError(msg)
    times = np.arange(forces.shape[0], dtype=float) if time is None else np.asarray(time, float)
    if times.shape != (forces.shape[0],) or not np.all(np.isfinite(times)):
        msg = f"time must hold {forces.shape[0]} finite values, got shape {times.shape}"
        raise ConfigurationError(msg)
    return forces, times


def _fault_sets(n: int, max_faults: int) -> list[tuple[int, ...]]:
    if not (isinstance(max_faults, int) and 0 <= max_faults <= n):
        msg = f"max_faults must be an integer in 0..{n}, got {max_faults!r}"
        raise ConfigurationError(msg)
    count = sum(math.comb(n, k) for k in range(max_faults + 1))
    if count > MAX_COUNTED_FAULT_SETS:
        msg = (
            f"--max-faults {max_faults} on {n} thrusters is {count} fault sets, more than "
            f"{MAX_COUNTED_FAULT_SETS} (MAX_COUNTED_FAULT_SETS)"
        )
        raise ConfigurationError(msg)
    return [c for k in range(max_faults + 1) for c in itertools.combinations(range(n), k)]


def _first(flags: np.ndarray) -> int | None:
    misses = np.flatnonzero(~flags)
    return int(misses[0]) if misses.size else None


def _met(config, tau, forces, tol) -> bool:
    return bool(np.all(np.abs(tau - config @ forces) <= tol))


def fault_what_if(
    vehicle: Vehicle,
    thrusts,
    *,
    time=None,
    max_faults: int = 1,
    allocators=ALLOCATOR_NAMES,
    rtol: float = ATTAINABLE_RTOL,
) -> FaultWhatIf:
    """Re-allocate a dive's demanded wrench under every fault set of up to ``max_faults``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its ``E``, limits and degradation rule).
    thrusts : array_like, shape (N, n)
        Each instant's thruster forces (N) as flown: a dive's through
        :func:`~ftc_component.thrusters.linear_thrusts` (or a curve), a run log's commanded thrusts.
    time : array_like, shape (N,), optional
        The instants' times (any unit; the row reports the first unattainable one's);
        their indices by default.
    max_faults : int, optional
        Largest fault set (every set of 0..max_faults thrusters is tried).
    allocators : sequence of str, optional
        Registry names (every allocator by default).
    rtol : float, optional
        The attainability tolerance (:data:`ATTAINABLE_RTOL`), in (0, 1).

    Returns
    -------
    FaultWhatIf

    Raises
    ------
    ConfigurationError
        On thrusts of the wrong shape or not finite, a ``time`` of the wrong size,
        ``max_faults`` out of range or with more than ``MAX_COUNTED_FAULT_SETS`` sets,
        an unknown allocator or a tolerance out of range.
    """
    forces, times = _checked_dive(vehicle, thrusts, time)
    if not (isinstance(rtol, float) and 0.0 < rtol < 1.0):
        msg = f"rtol must be a float in (0, 1), got {rtol!r}"
        raise ConfigurationError(msg)
    chosen = tuple(allocators)
    if not chosen:
        msg = "at least one allocator is needed"
        raise ConfigurationError(msg)
    methods = [allocator_by_name(name) for name in chosen]
    n = vehicle.n_thrusters
    sets = _fault_sets(n, max_faults)
    config = thruster_config_matrix(vehicle)
    limit = np.asarray(vehicle.allocation_limit, dtype=float)
    low, high = -np.asarray(vehicle.max_reverse, float), np.asarray(vehicle.max_forward, float)
    tol = rtol * axis_scales(config, limit)
    demands, inverse = np.unique(demanded_wrench(config, forces), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    count = forces.shape[0]
    rows = []
    attainable_by_set = {}
    for combo in sets:
        psi = np.ones(n)
        psi[list(combo)] = 0.0
        try:
            held = held_task_axes(vehicle, psi)
        except InfeasibleTaskError:
            held = None
        given_up = tuple(a for a in FULL_TASK if held is None or a not in held)
        attainable = np.array(
            [
                _met(config, tau, allocate_box_qp(config, tau, psi, limit).thrust, tol)
                for tau in demands
            ]
        )[inverse]
        attainable.setflags(write=False)
        attainable_by_set[tuple(i + 1 for i in combo)] = attainable
        first = _first(attainable)
        for name, method in zip(chosen, methods, strict=True):
            if held is None:
                met, ratio = np.zeros(count, bool), None
            else:
                rows_held = list(held)
                met_unique, ratios = [], []
                for tau in demands:
                    command = method.allocate(
                        config[rows_held], tau[rows_held], psi, limit, task_axes=held
                    ).thrust
                    ratios.append(float(np.max(np.abs(command) / limit)))
                    met_unique.append(_met(config, tau, np.clip(command, low, high), tol))
                met = np.array(met_unique)[inverse]
                ratio = max(ratios)
            rows.append(
                FaultSetOutcome(
                    failed=tuple(i + 1 for i in combo),
                    allocator=name,
                    held=held,
                    given_up=given_up,
                    attainable_share=float(np.mean(attainable)),
                    first_unattainable=first,
                    first_unattainable_time=None if first is None else float(times[first]),
                    met_share=float(np.mean(met)),
                    first_unmet=_first(met),
                    worst_thrust_ratio=ratio,
                )
            )
    order = {name: j for j, name in enumerate(chosen)}

    def fragility(r: FaultSetOutcome):
        return (
            r.attainable_share,
            r.met_share,
            count if r.first_unattainable is None else r.first_unattainable,
            -(math.inf if r.worst_thrust_ratio is None else r.worst_thrust_ratio),
            len(r.failed),
            r.failed,
            order[r.allocator],
        )

    return FaultWhatIf(
        rows=tuple(sorted(rows, key=fragility)),
        n_instants=count,
        max_faults=max_faults,
        allocators=chosen,
        rtol=rtol,
        attainable=attainable_by_set,
    )
