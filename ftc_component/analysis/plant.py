"""The plant an analysis linearises: a vehicle's model behind the plant FMU's thruster model.

A :class:`~ftc_component.vehicle.Vehicle` on Fossen's model
(:class:`~ftc_component.vehicle.VehicleModel`) with per-thruster forward and
reverse limits, a deadband and an optional first-order lag, through the one
vector field of the reference plant (:class:`~ftc_component.reference_plant.PlantField`).
A vehicle whose thrusters carry measured curves (SPEC sec. 10) takes ESC commands; its
field is given either in those (``inputs="command"``) or in thrust (N, ``inputs="thrust"``,
the default), a demanded thrust turned into a command by the inverse of the vehicle's own
curves (the controller's belief) and back into thrust by the plant's curves.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..errors import ConfigurationError
from ..reference_plant import PlantField
from ..thrusters import commanded_effort
from ..vehicle import Vehicle, VehicleModel, curve_commands

__all__ = [
    "checked_vehicle",
    "plant_model",
    "lag_thrusters",
    "ideal_thrusters",
    "plant_vector_field",
    "plant_state0",
    "PLANT_INPUTS",
    "hover_commands",
]

PLANT_INPUTS = ("thrust", "command")
"""What a linearised plant's inputs are: the thrust (N) demanded of each thruster, or, for a
curve vehicle, the ESC command (the curves' units) the plant FMU takes."""


def _checked_inputs(inputs: str) -> str:
    if inputs not in PLANT_INPUTS:
        msg = f"inputs must be one of {PLANT_INPUTS}, got {inputs!r}"
        raise ConfigurationError(msg)
    return inputs


def hover_commands(plant: Vehicle, thrust0: np.ndarray) -> np.ndarray:
    """The ESC command (n,) of each thruster of a curve vehicle for the thrust ``thrust0``
    (N): the inverse of its curve with deadband compensation (0 N gives the neutral
    command), as the controller turns its allocation into commands.

    Raises
    ------
    ConfigurationError
        If some thruster of ``plant`` carries no curve.
    """
    plant = checked_vehicle(plant)
    curves = plant.curves
    without = [i + 1 for i, c in enumerate(curves) if c is None]
    if without:
        msg = f"thruster(s) {without} of {plant.name} carry no curve: they take no command"
        raise ConfigurationError(msg)
    return curve_commands(curves, np.asarray(thrust0, dtype=float))


def checked_vehicle(plant: Vehicle) -> Vehicle:
    """``plant`` when it is a :class:`~ftc_component.vehicle.Vehicle`, else raise.

    Raises
    ------
    ConfigurationError
        If ``plant`` is not a ``Vehicle``.
    """
    if not isinstance(plant, Vehicle):
        msg = f"the plant must be a Vehicle, got {type(plant).__name__}"
        raise ConfigurationError(msg)
    return plant


def plant_model(plant: Vehicle, hydro_scale: float = 1.0) -> VehicleModel:
    """The model of ``plant`` with ``M_A``, ``C_A``, ``D`` scaled by ``hydro_scale``:
    ``thruster_config`` (E, 6 x n), ``mass``, ``mass_inv`` (6 x 6) and
    ``nonlinear_forces(eta, nu)`` (6,; N, N m)."""
    return VehicleModel(checked_vehicle(plant), hydro_scale=hydro_scale)


def lag_thrusters(plant: Vehicle) -> tuple[int, ...]:
    """Indices (0-based) of the thrusters with a first-order lag (``tau > 0``).

    Their efforts (N) are plant states after ``[eta, nu]``, in this order.
    """
    return tuple(int(i) for i in np.flatnonzero(checked_vehicle(plant).tau > 0.0))


def ideal_thrusters(plant: Vehicle) -> Vehicle:
    """``plant`` with ideal thrusters: no lag and no deadband (the paper's).

    The limits stay. A vehicle that has neither lag nor deadband is returned as it is.
    """
    plant = checked_vehicle(plant)
    if not (np.any(plant.tau != 0.0) or np.any(plant.deadband != 0.0)):
        return plant
    thrusters = tuple(dataclasses.replace(t, tau=0.0, deadband=0.0) for t in plant.thrusters)
    return dataclasses.replace(plant, thrusters=thrusters)


def plant_vector_field(
    plant: Vehicle, *, thrust_scale: float = 1.0, inputs: str = "thrust"
) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``f(x, thrust_cmd) -> x_dot`` of the true plant, healthy thrusters.

    A curve vehicle's ``thrust_cmd`` is, with ``inputs="thrust"``, the thrust (N) demanded
    of each thruster, which :func:`hover_commands` turns into its command; with
    ``inputs="command"`` the commands themselves. Its plant multiplies every curve's
    thrust by ``thrust_scale``. A vehicle of ideal thrusters takes forces (N) either way.

    The reference plant's :class:`~ftc_component.reference_plant.PlantField` (which
    the FMU reproduces) on :func:`plant_model`: the model behind the plant FMU's
    thruster model (:func:`~ftc_component.thrusters.commanded_effort`, lag
    ``(sat(cmd) - effort) / tau``). The state is ``[eta, nu]`` (NED m, rad; body
    m/s, rad/s) followed by the efforts (N) of :func:`lag_thrusters`;
    ``thrust_cmd`` holds the n commanded forces (N).

    Raises
    ------
    KinematicSingularityError
        When evaluated at ``|theta|`` at the Euler singularity.
    """
    inputs = _checked_inputs(inputs)
    field = PlantField(plant_model(plant), thrust_scale)
    fault = np.zeros(field.n_thrusters, dtype=np.int64)
    efficiency = np.ones(field.n_thrusters)
    curves = field.curves

    def healthy_field(x: np.ndarray, thrust_cmd: np.ndarray) -> np.ndarray:
        return field(x, thrust_cmd, fault, efficiency)

    if curves is None or inputs == "command":
        return healthy_field

    def thrust_field(x: np.ndarray, thrust: np.ndarray) -> np.ndarray:
        return field(x, curve_commands(curves, thrust), fault, efficiency)

    return thrust_field


def plant_state0(
    plant: Vehicle,
    eta0: np.ndarray,
    nu0: np.ndarray,
    thrust0: np.ndarray,
    *,
    thrust_scale: float = 1.0,
) -> np.ndarray:
    """The state ``[eta0, nu0, efforts]`` with each lag in equilibrium with ``thrust0`` (N):
    a lagged thruster's effort is its command after the thruster model
    (:func:`~ftc_component.thrusters.commanded_effort`); a curve vehicle's is
    ``thrust_scale * curve(command)`` at the command :func:`hover_commands` gives."""
    plant = checked_vehicle(plant)
    lagged = list(lag_thrusters(plant))
    parts = [np.asarray(eta0, dtype=float), np.asarray(nu0, dtype=float)]
    if lagged:
        if plant.has_curves:
            field = PlantField(plant_model(plant), thrust_scale)
            effort = field.commanded_effort(hover_commands(plant, thrust0))
        else:
            effort = commanded_effort(plant, thrust0)
        parts.append(np.asarray(effort, dtype=float)[lagged])
    return np.concatenate(parts)
