"""Task feasibility under a fault set, and graceful degradation to the task that can be held.

Readings fixed here (SPEC sec. 4):

- Rank test: see :mod:`.linalg` (:data:`RANK_RTOL` on the singular values of
  ``mu Psi^(1/2)``).
- Graceful degradation (:data:`DEGRADATION_ORDER`): keep all six axes; else
  drop roll and pitch (ODIN's ``zG`` keeps them passively stable); else drop
  depth (ODIN is only 2 N heavy, it sinks slowly), then yaw, keeping the
  horizontal position longest; when no horizontal position can be held, depth
  and yaw, then either alone. For any other vehicle (``vehicle=``) that the
  freed roll and pitch stay upright is checked, not assumed:
  :func:`ftc_component.vehicle.degradation_order` keeps an entry only when they
  are passively upright on it, and otherwise holds again the fewest of them.
- Which thrusters a fault set leaves able to hold a task is decided on the
  thruster configuration matrix ``E``: the task axes are held when the rows of
  ``E`` that produce them (x, y, z, roll, pitch, yaw -> the body wrench
  components X, Y, Z, K, M, N at level attitude) keep full rank over the
  working thrusters (see :func:`wrench_task_matrix`). For all six axes this is
  the rank of ``mu Psi mu^T`` itself (``mu = T E``, ``T`` invertible). For fewer
  axes the rows of ``mu`` keep full rank for every set of 1-3 faults, because
  ``M^-1`` couples surge with pitch and sway with roll (``m zG``): a vertical
  thruster's moment accelerates the vehicle sideways for an instant, but it
  cannot sustain a horizontal force. Allocating on that reading loses the
  vehicle (thrusters 1 and 2 lost: above 100 N and 0.2 m off within seconds,
  ``tests/test_closed_loop_python.py``), so the wrench rank decides.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import thruster_config_matrix
from ..errors import ConfigurationError, InfeasibleTaskError
from ..parameters import AXIS_NAMES, N_THRUSTERS, OdinParameters
from .interface import _as_task_axes, validate_psi
from .linalg import RANK_RTOL, _rank_from_singular_values, _scaled_svd

if TYPE_CHECKING:
    from ..vehicle.description import Vehicle

__all__ = [
    "FULL_TASK",
    "DEGRADATION_ORDER",
    "failed_thrusters",
    "describe_fault_set",
    "task_rank",
    "is_feasible",
    "check_feasible",
    "wrench_task_matrix",
    "held_task_axes",
    "tolerable_fault_sets",
]

FULL_TASK = (0, 1, 2, 3, 4, 5)
"""All six task axes."""

DEGRADATION_ORDER = (
    (0, 1, 2, 3, 4, 5),
    (0, 1, 2, 5),
    (0, 1, 5),
    (0, 1, 2),
    (0, 1),
    (2, 5),
    (2,),
    (5,),
)
"""Task axes tried in turn by graceful degradation; the first feasible set wins.

Roll and pitch go first (``zG`` keeps them passively stable), then depth (ODIN
is only about 2 N heavy), then yaw: horizontal position, then yaw, are kept
longest. When no horizontal position can be held, depth and yaw, then either
alone, are the last resorts.

Dropping roll and pitch is ODIN's fact, not every vehicle's: with ``vehicle=``,
:func:`held_task_axes` takes each entry as a preference and holds again the roll
or pitch a vehicle cannot leave free (:mod:`ftc_component.vehicle.degradation`).
"""


def failed_thrusters(psi: np.ndarray) -> tuple[int, ...]:
    """1-based numbers of the thrusters with ``psi == 0``."""
    return tuple(int(i) + 1 for i in np.flatnonzero(np.asarray(psi) == 0.0))


def describe_fault_set(psi: np.ndarray) -> str:
    """A short human description of ``psi``: failed and degraded thrusters."""
    weights = np.asarray(psi, dtype=float)
    failed = failed_thrusters(weights)
    degraded = [
        f"{i + 1}:{w:g}" for i, w in enumerate(weights) if 0.0 < w < 1.0
    ]
    parts = [f"failed thrusters {list(failed)}" if failed else "no failed thruster"]
    if degraded:
        parts.append(f"degraded (weight) {degraded}")
    return ", ".join(parts)


def _axes_label(task_axes: tuple[int, ...]) -> str:
    return "(" + ", ".join(AXIS_NAMES[i] for i in task_axes) + ")"


def task_rank(mu: np.ndarray, psi: np.ndarray) -> int:
    """Numerical rank of ``mu Psi mu^T`` (the rank of ``mu Psi^(1/2)``, :data:`RANK_RTOL`)."""
    mu = np.asarray(mu, dtype=float)
    weights = validate_psi(psi, mu.shape[1])
    _, _, s, _ = _scaled_svd(mu, weights)
    return _rank_from_singular_values(s)


def is_feasible(mu: np.ndarray, psi: np.ndarray) -> bool:
    """True when the working thrusters span all ``m`` task directions of ``mu``."""
    return task_rank(mu, psi) == np.asarray(mu).shape[0]


def _infeasible_message(psi, task_axes, rank: int, s: np.ndarray) -> str:
    """Why Eq. 15 has no answer: the fault set, the task, the rank and the singular-value ratio."""
    ratio = float(s[-1] / s[0]) if s[0] > 0.0 else 0.0
    return (
        f"{describe_fault_set(psi)}: the working thrusters span only {rank} of the "
        f"{len(task_axes)} task directions {_axes_label(task_axes)}, so Eq. 15 has no "
        f"solution (mu Psi mu^T is rank-deficient: sigma_min/sigma_max = {ratio:.1e} "
        f"<= {RANK_RTOL:.0e})"
    )


def check_feasible(mu: np.ndarray, psi: np.ndarray, task_axes=None) -> None:
    """Raise ``InfeasibleTaskError`` unless ``mu Psi mu^T`` has full rank ``m``."""
    mu = np.asarray(mu, dtype=float)
    weights = validate_psi(psi, mu.shape[1])
    axes = _as_task_axes(task_axes, mu.shape[0])
    _, _, s, _ = _scaled_svd(mu, weights)
    rank = _rank_from_singular_values(s)
    if rank < mu.shape[0]:
        msg = _infeasible_message(weights, axes, rank, s)
        raise InfeasibleTaskError(msg)


def _check_vehicle(vehicle, params: OdinParameters | None) -> None:
    """Raise unless ``vehicle`` is a :class:`~ftc_component.vehicle.Vehicle` and ``params`` None.

    The vehicle package is imported here, not at the top: ``ftc_component.vehicle``
    imports this module (its fault-set counts use the rank rule), so it is taken
    on first use, as are the other vehicle modules below.
    """
    from ..vehicle.description import check_one_model

    check_one_model(params, vehicle, "the thruster layout")


def _config_matrix(params: OdinParameters | None, vehicle: Vehicle | None) -> np.ndarray:
    """ODIN's ``E`` from ``params`` (the default), or ``vehicle``'s; not both."""
    if vehicle is None:
        return thruster_config_matrix(params)
    _check_vehicle(vehicle, params)
    from ..vehicle.configuration import thruster_config_matrix as vehicle_config_matrix

    return vehicle_config_matrix(vehicle)


def wrench_task_matrix(
    task_axes, params: OdinParameters | None = None, *, vehicle: Vehicle | None = None
) -> np.ndarray:
    """Rows of ``E`` that produce the task axes at level attitude (len(task_axes) x n).

    At ``phi = theta = 0`` the task axes x, y, z, phi, theta, psi are driven by
    the body wrench components X, Y, Z, K, M, N up to a rotation about z (which
    mixes only x and y), so a fault set holds a task exactly when these rows keep
    full rank over the working thrusters. ``E`` is ODIN's (``params``, n = 8) by
    default, or that of ``vehicle`` (its n thrusters).
    """
    axes = _as_task_axes(task_axes, len(tuple(task_axes)))
    return _config_matrix(params, vehicle)[list(axes)]


def held_task_axes(
    psi: np.ndarray,
    order=DEGRADATION_ORDER,
    params: OdinParameters | None = None,
    *,
    vehicle: Vehicle | None = None,
) -> tuple[int, ...]:
    """The first task-axis set of ``order`` the working thrusters can hold.

    Parameters
    ----------
    psi : ndarray, shape (n,)
        Diagonal of the thruster fault matrix (0 failed, 1 healthy), n = 8 for
        ODIN, ``vehicle.n_thrusters`` otherwise.
    order : sequence of sequence of int, optional
        Task-axis sets (0..5: x, y, z, roll, pitch, yaw) tried in turn;
        :data:`DEGRADATION_ORDER` by default.
    params : OdinParameters, optional
        ODIN's parameters (the default vehicle): ``order`` is used as given, as
        ``zG`` keeps ODIN upright in roll and pitch.
    vehicle : Vehicle, optional
        Any vehicle instead of ``params``: each entry of ``order`` stands for
        itself and then for itself with some of the roll and pitch it frees held
        again, and a candidate is held only where the roll and pitch it leaves
        free stay passively upright (:func:`ftc_component.vehicle.held_task_axes_on`,
        on the vehicle's ``E``).

    Returns
    -------
    tuple of int
        The held task axes.

    Raises
    ------
    InfeasibleTaskError
        When no set of the order is feasible.
    ConfigurationError
        On a ``psi`` of the wrong size or out of [0, 1], or both ``params`` and
        ``vehicle`` given.
    """
    if vehicle is not None:
        _check_vehicle(vehicle, params)
        from ..vehicle.degradation import held_task_axes_on  # see _check_vehicle

        return held_task_axes_on(vehicle, psi, order)
    weights = validate_psi(psi)
    for axes in order:
        if is_feasible(wrench_task_matrix(axes, params), weights):
            return tuple(axes)
    msg = (
        f"{describe_fault_set(weights)}: no task in the degradation order "
        f"{[_axes_label(tuple(o)) for o in order]} can be held"
    )
    raise InfeasibleTaskError(msg)


def tolerable_fault_sets(
    max_faults: int,
    task_axes=FULL_TASK,
    params: OdinParameters | None = None,
    *,
    min_faults: int = 1,
) -> list[tuple[int, ...]]:
    """Fault sets (1-based thruster numbers) that keep ``task_axes`` feasible.

    Every set of ``min_faults..max_faults`` failed thrusters is tried with
    ``psi = 0`` on it and 1 elsewhere, on :func:`wrench_task_matrix`.

    Returns
    -------
    list of tuple of int
        The tolerable sets, by size then lexicographically.
    """
    if not (0 <= min_faults <= max_faults <= N_THRUSTERS):
        msg = f"need 0 <= min_faults <= max_faults <= {N_THRUSTERS}, got {min_faults}, {max_faults}"
        raise ConfigurationError(msg)
    matrix = wrench_task_matrix(task_axes, params)
    found = []
    for k in range(min_faults, max_faults + 1):
        for combo in itertools.combinations(range(N_THRUSTERS), k):
            psi = np.ones(N_THRUSTERS)
            psi[list(combo)] = 0.0
            if is_feasible(matrix, psi):
                found.append(tuple(i + 1 for i in combo))
    return found
