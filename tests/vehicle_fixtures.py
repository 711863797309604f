"""Test-only vehicles built from the shipped ones (SPEC sec. 8)."""

from __future__ import annotations

import dataclasses

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.vehicle import Vehicle

__all__ = ["HEXA_CHANGES", "hexa_vehicle"]

HEXA_CHANGES = (
    {"max_forward": 30.0, "max_reverse": 20.0, "deadband": 0.5},
    {"max_forward": 25.0, "max_reverse": 25.0, "tau": 0.05},
    {},
    {"deadband": 1.0},
    {"max_reverse": 10.0, "tau": 0.1},
    {},
)
"""Changes to the BlueROV2's thrusters 1-6 (N, s): asymmetric limits, deadbands, two lags."""


def hexa_vehicle() -> Vehicle:
    """Six of the BlueROV2 Heavy's thrusters (four horizontal, two vertical: rank 5) with
    :data:`HEXA_CHANGES`; lagged thrusters 2 and 5, deadbands on 1 and 4."""
    rov = load_vehicle("bluerov2_heavy")
    thrusters = tuple(
        dataclasses.replace(t, **c) for t, c in zip(rov.thrusters, HEXA_CHANGES, strict=False)
    )
    return dataclasses.replace(rov, name="hexa", thrusters=thrusters)
