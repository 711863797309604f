"""ODIN's parameters (``OdinParameters``) as the plant FMU's generic parameter values.

The plant FMU takes Fossen's generic vehicle parameters (SPEC sec. 8: ``m``,
``r_G``, ``I_O``, ``V``, ``r_B``, ``rho``, ``g``, ``M_A``, ``D_lin``, ``D_quad``
and per thruster ``position``, ``direction``, ``max_forward``, ``max_reverse``,
``deadband``, ``tau``, ``I_idle``, ``k_I``, ``I_stall``). Scenarios still name
ODIN's parameters of SPEC sec. 2 (``[plant] parameters = { thrust_max = 40.0 }``);
:func:`fmu_parameter_values` is the one place that maps them, used by every
caller that sets plant parameters by name (``FmuPlant``, ``FmuModelExchange``,
the OSP and SSP systems).
"""

from __future__ import annotations

import math

from co_sim.fmu.variables import PHYSICAL_PARAMETERS
from ftc_component.parameters import N_THRUSTERS, OdinParameters

__all__ = ["fmu_parameter_values"]

# Thruster layout recovered from the paper's E (as co_sim/data/vehicles/odin.toml):
# horizontal thrusters 1-4 at radius Rz, tangential; vertical 5-8 at radius R, pushing up.
# (sign of x, sign of y) of each position, and of each horizontal direction.
_HORIZONTAL_POSITION = ((1, -1), (-1, -1), (-1, 1), (1, 1))
_HORIZONTAL_DIRECTION = ((1, 1), (-1, 1), (-1, -1), (1, -1))
_VERTICAL_POSITION = ((1, -1), (-1, -1), (-1, 1), (1, 1))


def _thruster_geometry(params: OdinParameters) -> tuple[list[float], list[float]]:
    """Positions and directions (row-major, n x 3) of ODIN's eight thrusters."""
    s = math.sin(math.pi / 4.0)
    rzs, rs = params.Rz * s, params.R * s
    positions: list[float] = []
    directions: list[float] = []
    for (px, py), (dx, dy) in zip(_HORIZONTAL_POSITION, _HORIZONTAL_DIRECTION, strict=True):
        positions += [px * rzs, py * rzs, 0.0]
        directions += [dx * s, dy * s, 0.0]
    for px, py in _VERTICAL_POSITION:
        positions += [px * rs, py * rs, 0.0]
        directions += [0.0, 0.0, -1.0]
    return positions, directions


def fmu_parameter_values(params: OdinParameters | None = None) -> dict[str, float]:
    """The plant FMU's physical parameter values (name -> SI value) of ODIN's ``params``.

    SPEC sec. 8's mapping: ``I_O = I I3`` with ``I = (8/15) pi rho_v r^5``,
    ``r_G = (0, 0, zG)``, ``r_B = 0``, ``V = (4/3) pi r^3``,
    ``M_A = diag(m_a, m_a, m_a, 0, 0, 0)``, ``D_lin = (dt2 x3, d2 x3)``,
    ``D_quad = (dt1 x3, d1 x3)``; every thruster ``max_forward = max_reverse =
    thrust_max``, ``tau = thrust_tau``, no deadband, ODIN's current model.
    For ``OdinParameters()`` these are the numbers of ``load_vehicle("odin")``,
    the FMU's start values.

    Returns
    -------
    dict
        Keys in the FMU's value-reference order (``co_sim.fmu.variables.PHYSICAL_PARAMETERS``).
    """
    p = OdinParameters() if params is None else params
    n = N_THRUSTERS
    inertia, added = p.inertia, p.added_mass
    positions, directions = _thruster_geometry(p)
    mass_added = [0.0] * 36
    for i in range(3):
        mass_added[i * 6 + i] = added
    values = [
        p.m,
        *(0.0, 0.0, p.zG),
        *(inertia, 0.0, 0.0, 0.0, inertia, 0.0, 0.0, 0.0, inertia),
        4.0 / 3.0 * math.pi * p.r**3,
        *(0.0, 0.0, 0.0),
        p.rho,
        p.g,
        *mass_added,
        *([p.dt2] * 3 + [p.d2] * 3),
        *([p.dt1] * 3 + [p.d1] * 3),
        *positions,
        *directions,
        *([p.thrust_max] * n),
        *([p.thrust_max] * n),
        *([0.0] * n),
        *([p.thrust_tau] * n),
        *([p.I_idle] * n),
        *([p.k_I] * n),
        *([p.I_stall] * n),
    ]
    return dict(zip(PHYSICAL_PARAMETERS, (float(v) for v in values), strict=True))
