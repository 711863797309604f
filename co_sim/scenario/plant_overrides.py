"""A scenario's ``[plant] parameters`` (SPEC sec. 2's names) mapped onto its vehicle's keys.

The one place that maps them: a scenario's ``[plant] parameters = { thrust_max = 50.0 }``
becomes the vehicle with every thruster's ``max_forward`` and ``max_reverse`` at 50 N,
and the scenario carries that vehicle (:class:`~co_sim.scenario.spec.Scenario`
applies :func:`with_plant_overrides` when it is validated). Each key acts on any
vehicle the same way:

===============  ===========================================================
key              the vehicle's keys it sets
===============  ===========================================================
``m``            ``[rigid_body] m``
``zG``           ``[rigid_body] r_G[3]``
``rho``          ``[rigid_body] rho``, and ``M_A`` scaled by the density ratio
``g``            ``[rigid_body] g``
``dt1``, ``d1``  ``[hydrodynamics] D_quad`` translational, angular (3 each)
``dt2``, ``d2``  ``[hydrodynamics] D_lin`` translational, angular (3 each)
``thrust_max``   every thruster's ``max_forward`` and ``max_reverse``
``thrust_tau``   every thruster's ``tau``
``I_idle``,      every thruster's current model
``k_I``,
``I_stall``
===============  ===========================================================

The shape parameters of ODIN's sphere (``r``, ``rho_v``, ``R``, ``Rz``) name no
key of a vehicle: they are refused, naming the vehicle keys that replace them. The plant's
``thrust_scale`` (SPEC sec. 10) is no vehicle key either: it acts on the plant only, as the
key ``[plant] thrust_scale`` of :class:`~co_sim.scenario.spec.PlantSpec`, so that the
controller keeps believing the vehicle's curves; given here it is refused, naming that key.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

__all__ = ["PLANT_OVERRIDE_KEYS", "REPLACED_KEYS", "with_plant_overrides"]

_RIGID_BODY = {"m": "m", "rho": "rho", "g": "g"}
_DAMPING = {"dt1": ("D_quad", 0), "d1": ("D_quad", 3), "dt2": ("D_lin", 0), "d2": ("D_lin", 3)}
_THRUSTER = {
    "thrust_max": ("max_forward", "max_reverse"),
    "thrust_tau": ("tau",),
    "I_idle": ("I_idle",),
    "k_I": ("k_I",),
    "I_stall": ("I_stall",),
}

PLANT_OVERRIDE_KEYS = ("zG", *_RIGID_BODY, *_DAMPING, *_THRUSTER)
"""The ``[plant] parameters`` keys a scenario may set (SPEC sec. 2's names)."""

REPLACED_KEYS = {
    "r": "[rigid_body] V and I_O and [hydrodynamics] M_A",
    "rho_v": "[rigid_body] I_O",
    "R": "[[thrusters]] position",
    "Rz": "[[thrusters]] position",
}
"""ODIN's shape parameters, refused: the vehicle keys to set instead."""


def _check_keys(overrides: Mapping[str, Any]) -> None:
    replaced = sorted(k for k in overrides if k in REPLACED_KEYS)
    if replaced:
        hints = "; ".join(f"{k}: set the vehicle's {REPLACED_KEYS[k]}" for k in replaced)
        msg = f"plant parameter(s) {replaced} no longer exist ({hints} in a vehicle table)"
        raise ValueError(msg)
    if "thrust_scale" in overrides:
        msg = (
            "plant parameter thrust_scale is not a vehicle key: it is a key of [plant] itself "
            "(plant.thrust_scale, the plant's factor on every thruster curve's thrust)"
        )
        raise ValueError(msg)
    unknown = sorted(set(overrides) - set(PLANT_OVERRIDE_KEYS))
    if unknown:
        msg = f"unknown plant parameter(s) {unknown}; known: {sorted(PLANT_OVERRIDE_KEYS)}"
        raise ValueError(msg)


def with_plant_overrides(table: Mapping[str, Any], overrides: Mapping[str, float]) -> dict:
    """The vehicle table ``table`` with the ``[plant] parameters`` ``overrides`` applied.

    Parameters
    ----------
    table : mapping
        A vehicle's table (``Vehicle.as_dict()``: ``rigid_body``, ``hydrodynamics``
        as full matrices, ``thrusters``).
    overrides : mapping
        Keys of :data:`PLANT_OVERRIDE_KEYS` to values (SI, SPEC sec. 2's units).

    Returns
    -------
    dict
        A new table (validate it with ``co_sim.scenario.vehicle_file.vehicle_from_dict``,
        which range-checks the values).

    Raises
    ------
    ValueError
        For a key of :data:`REPLACED_KEYS` (naming the vehicle keys to set) or an
        unknown key.
    """
    _check_keys(overrides)
    out = copy.deepcopy(dict(table))
    body, hydro = out["rigid_body"], out["hydrodynamics"]
    for key, value in overrides.items():
        value = float(value)
        if key == "rho":
            ratio = value / float(body["rho"])
            hydro["M_A"] = [[ratio * float(x) for x in row] for row in hydro["M_A"]]
        if key in _RIGID_BODY:
            body[_RIGID_BODY[key]] = value
        elif key == "zG":
            body["r_G"] = [*list(body["r_G"])[:2], value]
        elif key in _DAMPING:
            name, first = _DAMPING[key]
            entries = enumerate(hydro[name])
            hydro[name] = [value if first <= i < first + 3 else x for i, x in entries]
        else:
            for thruster in out["thrusters"]:
                for name in _THRUSTER[key]:
                    thruster[name] = value
    return out
