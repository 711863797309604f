"""Names and value references of the ODIN plant FMU's variables (SPEC sec. 3).

This module is the one Python definition of the FMU's interface; the C side is
``fmu_src/model/config.h`` and the XML side the two hand-kept ``modelDescription.xml``
files. ``tests/test_fmu_build.py`` checks that all of them agree.

Value references are unique across types and identical in FMI 2.0 and FMI 3.0.
Names are structured and 1-based: ``thrust_cmd[1]`` .. ``thrust_cmd[8]``.
"""

from __future__ import annotations

__all__ = [
    "MODEL_IDENTIFIER",
    "INSTANTIATION_TOKEN",
    "N_STATES",
    "VR_TIME",
    "THRUST_CMD",
    "EFFICIENCY",
    "FAULT",
    "ETA",
    "NU",
    "THRUST",
    "CURRENT",
    "ETA0",
    "NU0",
    "DER_ETA",
    "DER_NU",
    "THRUST_LAG",
    "DER_THRUST_LAG",
    "PHYSICAL_PARAMETERS",
    "PARAMETERS",
    "INTERNAL_STEP",
    "THRUST_CMD_NAMES",
    "EFFICIENCY_NAMES",
    "FAULT_NAMES",
    "ETA_NAMES",
    "NU_NAMES",
    "THRUST_NAMES",
    "CURRENT_NAMES",
    "ETA0_NAMES",
    "NU0_NAMES",
    "STATE_NAMES",
    "VARIABLES",
    "variable_name",
    "indexed_names",
]

MODEL_IDENTIFIER = "odin"
"""The FMU's model identifier (shared library ``odin.so``)."""

INSTANTIATION_TOKEN = "{04b272b9-28bb-4aae-b2b9-f133cdaeffb3}"
"""The FMI 2.0 ``guid`` and FMI 3.0 ``instantiationToken``."""

N_STATES = 20
"""Model Exchange states: ``eta`` (6), ``nu`` (6), ``thrust_lag`` (8).

The number is fixed by the XML: with ``thrust_tau == 0`` the 8 lag states stay
constant (zero derivative) and are not used.
"""

VR_TIME = 0
"""The independent variable ``time`` (FMI 3.0 only)."""


def _block(first: int, count: int) -> tuple[int, ...]:
    return tuple(range(first, first + count))


def indexed_names(base: str, count: int) -> tuple[str, ...]:
    """FMU structured names ``base[1]`` .. ``base[count]`` (SPEC sec. 3)."""
    return tuple(f"{base}[{i}]" for i in range(1, count + 1))


THRUST_CMD = _block(1, 8)
"""Inputs ``thrust_cmd[1..8]``: commanded thruster forces (N)."""
EFFICIENCY = _block(9, 8)
"""Inputs ``efficiency[1..8]``: delivered fraction in [0, 1]."""
FAULT = _block(17, 8)
"""Inputs ``fault[1..8]`` (Integer / Int32): 0 healthy, 1 lost propeller, 2 jammed."""
ETA = _block(25, 6)
"""Outputs ``eta[1..6]``: pose ``[x, y, z, phi, theta, psi]`` (NED m, rad)."""
NU = _block(31, 6)
"""Outputs ``nu[1..6]``: body velocity ``[u, v, w, p, q, r]`` (m/s, rad/s)."""
THRUST = _block(37, 8)
"""Outputs ``thrust[1..8]``: delivered thruster forces (N)."""
CURRENT = _block(45, 8)
"""Outputs ``current[1..8]``: motor currents (A)."""
ETA0 = _block(53, 6)
"""Parameters ``eta0[1..6]``: initial pose."""
NU0 = _block(59, 6)
"""Parameters ``nu0[1..6]``: initial body velocity."""

PHYSICAL_PARAMETERS = (
    "r",
    "m",
    "zG",
    "rho",
    "rho_v",
    "g",
    "dt1",
    "dt2",
    "d1",
    "d2",
    "R",
    "Rz",
    "thrust_max",
    "thrust_tau",
    "I_idle",
    "k_I",
    "I_stall",
)
"""The fields of ``ftc_component.parameters.OdinParameters``, in their order."""

INTERNAL_STEP = 82
"""Parameter ``internal_step`` (s): the Co-Simulation RK4 step."""

PARAMETERS: dict[str, int] = {
    **{name: 65 + i for i, name in enumerate(PHYSICAL_PARAMETERS)},
    "internal_step": INTERNAL_STEP,
}
"""Scalar parameters by name: the physical parameters and ``internal_step``."""

DER_ETA = _block(83, 6)
"""Locals ``der(eta[1..6])``."""
DER_NU = _block(89, 6)
"""Locals ``der(nu[1..6])``."""
THRUST_LAG = _block(95, 8)
"""Locals ``thrust_lag[1..8]``: the thruster efforts behind the lag (N)."""
DER_THRUST_LAG = _block(103, 8)
"""Locals ``der(thrust_lag[1..8])`` (N/s)."""

THRUST_CMD_NAMES = indexed_names("thrust_cmd", 8)
EFFICIENCY_NAMES = indexed_names("efficiency", 8)
FAULT_NAMES = indexed_names("fault", 8)
ETA_NAMES = indexed_names("eta", 6)
NU_NAMES = indexed_names("nu", 6)
THRUST_NAMES = indexed_names("thrust", 8)
CURRENT_NAMES = indexed_names("current", 8)
ETA0_NAMES = indexed_names("eta0", 6)
NU0_NAMES = indexed_names("nu0", 6)
_THRUST_LAG_NAMES = indexed_names("thrust_lag", 8)

STATE_NAMES = ETA_NAMES + NU_NAMES + _THRUST_LAG_NAMES
"""The Model Exchange continuous states, in the order of the state vector."""

VARIABLES: dict[str, int] = {
    **dict(zip(THRUST_CMD_NAMES, THRUST_CMD, strict=True)),
    **dict(zip(EFFICIENCY_NAMES, EFFICIENCY, strict=True)),
    **dict(zip(FAULT_NAMES, FAULT, strict=True)),
    **dict(zip(ETA_NAMES, ETA, strict=True)),
    **dict(zip(NU_NAMES, NU, strict=True)),
    **dict(zip(THRUST_NAMES, THRUST, strict=True)),
    **dict(zip(CURRENT_NAMES, CURRENT, strict=True)),
    **dict(zip(ETA0_NAMES, ETA0, strict=True)),
    **dict(zip(NU0_NAMES, NU0, strict=True)),
    **PARAMETERS,
    **{f"der({n})": vr for n, vr in zip(ETA_NAMES, DER_ETA, strict=True)},
    **{f"der({n})": vr for n, vr in zip(NU_NAMES, DER_NU, strict=True)},
    **dict(zip(_THRUST_LAG_NAMES, THRUST_LAG, strict=True)),
    **{f"der({n})": vr for n, vr in zip(_THRUST_LAG_NAMES, DER_THRUST_LAG, strict=True)},
}
"""Every variable common to FMI 2.0 and 3.0, name -> value reference
(FMI 3.0 adds ``time`` at :data:`VR_TIME`)."""

_NAME_OF = {vr: name for name, vr in VARIABLES.items()}


def variable_name(value_reference: int) -> str:
    """The FMU variable name of ``value_reference``.

    Raises
    ------
    KeyError
        If no variable has this value reference.
    """
    if value_reference == VR_TIME:
        return "time"
    return _NAME_OF[value_reference]
