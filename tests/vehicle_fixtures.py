"""Test-only vehicles (SPEC sec. 8, issue 14): nothing in them is ODIN's.

``hexa``: a third vehicle.

Six thrusters: four horizontal ones in the plane of CO (x, y and yaw; no moment about x
or y) and two vertical ones on the y axis (depth and roll), so nothing pitches it:
``rank E = 5``. Forward and reverse limits differ on every thruster, two have a deadband,
one a lag, and each has its own current model. Its centre of gravity is 3 cm below the
centre of buoyancy and its pitch is damped, but its roll has no linear damping: the
degradation rule must find that dropping pitch is safe and dropping roll is not.
"""

from __future__ import annotations

import dataclasses
import math

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.vehicle import Thruster, Vehicle

__all__ = [
    "HEXA_ZG",
    "HEXA_D_LIN",
    "hexa_thrusters",
    "hexa",
    "SIX_OF_BLUEROV_CHANGES",
    "six_of_bluerov",
]

HEXA_ZG = 0.03
"""Centre of gravity below CO (m); the centre of buoyancy is at CO."""

HEXA_D_LIN = (12.0, 14.0, 16.0, 0.0, 0.9, 0.7)
"""Linear damping (N s/m, N m s): none in roll."""

_S = math.sqrt(0.5)


def hexa_thrusters() -> tuple[Thruster, ...]:
    """The six thrusters: 1-4 horizontal at 45 deg, 5-6 vertical on the y axis."""
    horizontal = [
        # position, direction, max_forward, max_reverse, deadband, I_idle, k_I, I_stall
        ((0.25, 0.18, 0.0), (_S, -_S, 0.0), 40.0, 28.0, 0.6, 0.15, 0.30, 11.0),
        ((0.25, -0.18, 0.0), (_S, _S, 0.0), 41.0, 29.0, 0.0, 0.20, 0.25, 12.0),
        ((-0.25, 0.18, 0.0), (-_S, -_S, 0.0), 42.0, 30.0, 0.4, 0.25, 0.35, 13.0),
        ((-0.25, -0.18, 0.0), (-_S, _S, 0.0), 43.0, 31.0, 0.0, 0.30, 0.20, 14.0),
    ]
    thrusters = [
        Thruster(
            position=p,
            direction=d,
            max_forward=f,
            max_reverse=r,
            deadband=db,
            I_idle=i0,
            k_I=k,
            I_stall=st,
        )
        for p, d, f, r, db, i0, k, st in horizontal
    ]
    thrusters.append(
        Thruster(
            position=(0.0, 0.3, 0.0),
            direction=(0.0, 0.0, -1.0),
            max_forward=25.0,
            max_reverse=18.0,
            tau=0.05,
            I_idle=0.1,
            k_I=0.40,
            I_stall=9.0,
        )
    )
    thrusters.append(
        Thruster(
            position=(0.0, -0.3, 0.0),
            direction=(0.0, 0.0, -1.0),
            max_forward=26.0,
            max_reverse=19.0,
            I_idle=0.35,
            k_I=0.45,
            I_stall=10.0,
        )
    )
    return tuple(thrusters)


def hexa() -> Vehicle:
    """The third vehicle: 22 kg, 6 thrusters, rank 5, roll undamped."""
    m, rho, g = 22.0, 1025.0, 9.81
    return Vehicle(
        name="hexa",
        m=m,
        r_G=(0.0, 0.0, HEXA_ZG),
        I_O=(0.55, 0.65, 0.75),
        V=21.8 / rho,  # 0.2 kg heavy: W - B = 1.96 N
        r_B=(0.0, 0.0, 0.0),
        rho=rho,
        g=g,
        M_A=(9.0, 11.0, 13.0, 0.22, 0.31, 0.27),
        D_lin=HEXA_D_LIN,
        D_quad=(55.0, 65.0, 75.0, 1.2, 1.3, 1.4),
        thrusters=hexa_thrusters(),
        description="test fixture: six thrusters, no pitch authority, no linear roll damping",
    )


SIX_OF_BLUEROV_CHANGES = (
    {"max_forward": 30.0, "max_reverse": 20.0, "deadband": 0.5},
    {"max_forward": 25.0, "max_reverse": 25.0, "tau": 0.05},
    {},
    {"deadband": 1.0},
    {"max_reverse": 10.0, "tau": 0.1},
    {},
)
"""Changes to the BlueROV2's thrusters 1-6 (N, s): asymmetric limits, deadbands, two lags."""


def six_of_bluerov() -> Vehicle:
    """Six of the BlueROV2 Heavy's thrusters (four horizontal, two vertical: rank 5) with
    :data:`SIX_OF_BLUEROV_CHANGES`; lagged thrusters 2 and 5, deadbands on 1 and 4."""
    rov = load_vehicle("bluerov2_heavy")
    thrusters = tuple(
        dataclasses.replace(t, **c)
        for t, c in zip(rov.thrusters, SIX_OF_BLUEROV_CHANGES, strict=False)
    )
    return dataclasses.replace(rov, name="six_of_bluerov", thrusters=thrusters)
