"""Test-only vehicles (SPEC sec. 8, issue 14), and ODIN's vehicle file with changes.

``hexa``: a third vehicle (nothing in it is ODIN's). ``SEC2``: the paper's parameters of
SPEC sec. 2, the numbers ODIN's vehicle file is held to (no module of the package holds
them). ``odin_with``: ODIN's vehicle file with SPEC sec. 2's parameters changed, through
the scenario's one mapping (``co_sim.scenario.plant_overrides``).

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
from types import SimpleNamespace

from co_sim.scenario.plant_overrides import with_plant_overrides
from co_sim.scenario.vehicle_file import load_vehicle, vehicle_from_dict
from ftc_component.vehicle import Thruster, Vehicle

__all__ = [
    "COARSE_T200_ROWS",
    "curve_vehicle",
    "SEC2",
    "odin_with",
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


def _sec2() -> SimpleNamespace:
    p = SimpleNamespace(
        r=0.31,
        m=125.0,
        zG=0.05,
        rho=1000.0,
        rho_v=965.0,
        g=9.81,
        dt1=148.0,
        dt2=100.0,
        d1=280.0,
        d2=230.0,
        R=0.381,
        Rz=0.508,
        thrust_max=40.0,
        thrust_tau=0.0,
        I_idle=0.2,
        k_I=0.1,
        I_stall=8.0,
    )
    p.inertia = 8.0 / 15.0 * math.pi * p.rho_v * p.r**5
    p.added_mass = 2.0 / 3.0 * math.pi * p.rho * p.r**3
    p.buoyancy = 4.0 / 3.0 * math.pi * p.r**3 * p.rho * p.g
    p.net_weight = p.m * p.g - p.buoyancy
    return p


SEC2 = _sec2()
"""SPEC sec. 2: ``r, m, zG, rho, rho_v, g, dt1, dt2, d1, d2, R, Rz``, the thruster
assumptions ``thrust_max, thrust_tau, I_idle, k_I, I_stall`` and the derived ``inertia``
(8/15 pi rho_v r^5), ``added_mass`` (2/3 pi rho r^3), ``buoyancy`` and ``net_weight``."""


def odin_with(**overrides: float) -> Vehicle:
    """ODIN's vehicle file with SPEC sec. 2's parameters ``overrides`` (``thrust_max=25``,
    ``thrust_tau=0.05``, ``I_idle=0.3``, ...), as a scenario's ``[plant] parameters``."""
    table = with_plant_overrides(load_vehicle("odin").as_dict(), overrides)
    return vehicle_from_dict(table, origin="odin_with")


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


COARSE_T200_ROWS = (
    (1100.0, -39.91, 24.30),
    (1300.0, -14.12, 4.40),
    (1468.0, -0.39, 0.05),
    (1472.0, 0.0, 0.0),
    (1528.0, 0.0, 0.0),
    (1532.0, 0.39, 0.05),
    (1700.0, 17.85, 4.58),
    (1900.0, 51.48, 23.83),
)
"""A coarse T200-like table (PWM us, thrust N, current A), rows of SPEC sec. 10's samples."""


def curve_vehicle(curve, *, only=None, **changes) -> Vehicle:
    """The BlueROV2 Heavy's body with ``curve`` on every thruster (or on those of ``only``,
    0-based): limits from the curve, no linear current model, deadband or lag, then
    ``changes`` (``slew``, ``tau``, ``I_stall``, ``lost_current_fraction``, ...)."""
    base = load_vehicle("bluerov2_heavy")
    low, high = curve.thrust_range
    thrusters = tuple(
        t
        if only is not None and i not in only
        else dataclasses.replace(
            t,
            **{
                "max_forward": high,
                "max_reverse": -low,
                "I_idle": 0.0,
                "k_I": 0.0,
                "deadband": 0.0,
                "tau": 0.0,
                "curve": curve,
                **changes,
            },
        )
        for i, t in enumerate(base.thrusters)
    )
    return dataclasses.replace(base, name="curve_test", thrusters=thrusters)
