"""Names a run is configured by: the masters and the plants (import-light, for the CLI)."""

from __future__ import annotations

__all__ = [
    "NATIVE_MASTER",
    "LIBCOSIM_MASTER",
    "MASTERS",
    "ECOS_MASTER",
    "FMPY_MASTER",
    "SSP_MASTERS",
    "DEFAULT_SSP_MASTER",
    "ALL_MASTERS",
    "FMU_PLANT",
    "PYTHON_PLANT",
    "PLANT_KINDS",
]

NATIVE_MASTER = "native"
"""This package's fixed-step loop (:func:`co_sim.run.master.simulate`)."""
LIBCOSIM_MASTER = "libcosim"
"""DNV's libcosim on the exported OSP system (:func:`co_sim.run.libcosim.simulate_libcosim`)."""
MASTERS = (NATIVE_MASTER, LIBCOSIM_MASTER)
"""The masters a scenario can run in, by name."""
ECOS_MASTER = "ecos"
"""NTNU's Ecos (``ecospy``) on an SSP package."""
FMPY_MASTER = "fmpy"
"""A Jacobi loop over fmpy's SSP reader and FMU classes (:mod:`co_sim.run.ssp`)."""
SSP_MASTERS = (LIBCOSIM_MASTER, ECOS_MASTER, FMPY_MASTER)
"""Masters that run an SSP package."""
DEFAULT_SSP_MASTER = LIBCOSIM_MASTER
"""The master of ``ftc-cosim run PACKAGE.ssp`` unless told otherwise."""
ALL_MASTERS = tuple(dict.fromkeys(MASTERS + SSP_MASTERS))
"""Every master ``ftc-cosim run`` knows."""

FMU_PLANT = "fmu"
"""The plant FMU (C, FMI 2.0 or 3.0 Co-Simulation)."""
PYTHON_PLANT = "python"
"""The Python reference plant (:mod:`ftc_component.reference_plant`)."""
PLANT_KINDS = (FMU_PLANT, PYTHON_PLANT)
"""The plants the native master steps."""
