"""Sweeps of an analysis: spectral radius against the control period, poles against k."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from co_sim.analysis.plant_loop import AXIS_GROUPS, ScenarioLoop, scenario_plant, with_controller
from co_sim.analysis.records import complex_pairs
from co_sim.scenario.spec import Scenario
from ftc_component.analysis import model_error_eigenvalues, sampled_spectral_radius

__all__ = ["period_sweep", "factor_sweep"]

_PERIOD_SWEEP_POINTS = 60
_FACTOR_SWEEP_POINTS = 41
_FACTOR_SWEEP_MAX = 10.0


def _period_grid(bounds_h: Sequence[float]) -> np.ndarray:
    """60 periods (s), geometric, from 0.05x the least finite bound to 2x the largest."""
    finite = [h for h in bounds_h if math.isfinite(h)]
    h_hi = 2.0 * max(finite) if finite else 10.0
    h_lo = max(1e-3, 0.05 * min(finite)) if finite else 1e-3
    return np.geomspace(h_lo, h_hi, _PERIOD_SWEEP_POINTS)


def _factor_grid(bounds_k: Sequence[float]) -> np.ndarray:
    """41 factors k from 1 to 1.6x the largest finite bound's excess over 1 (within [2, 10])."""
    finite = [k for k in bounds_k if math.isfinite(k)]
    k_hi = min(_FACTOR_SWEEP_MAX, max(2.0, 1.0 + 1.6 * (max(finite) - 1.0))) if finite else 2.0
    return np.linspace(1.0, k_hi, _FACTOR_SWEEP_POINTS)


def period_sweep(
    kp: np.ndarray,
    kv: np.ndarray,
    loop: ScenarioLoop,
    variants: Mapping[str, Scenario],
    bounds_h: Sequence[float],
    ki: np.ndarray | None = None,
) -> dict[str, Any]:
    """Spectral radius per axis group against the control period, exact model (k = 1).

    Parameters
    ----------
    kp, kv : ndarray, shape (6,)
        The scenario's gains (1/s^2, 1/s), for the double integrator.
    loop : ScenarioLoop
        The linearised plant and control block.
    variants : mapping
        Per group, the isolating scenario of its linearised-plant bound (the
        scenario itself for a group not listed).
    bounds_h : sequence of float
        The period bounds found (s); the grid spans them.
    ki : ndarray, shape (6,), optional
        The scenario's integral gains (1/s^3), for the double integrator; 0 by default.

    Returns
    -------
    dict
        ``period_s`` (the grid), ``double_integrator`` and ``linearised_plant``
        (per group, the largest pole modulus at each period).
    """
    grid = _period_grid(bounds_h)
    ki = np.zeros(len(kp)) if ki is None else np.asarray(ki, dtype=float)
    ideal = {}
    plant = {}
    for group, axes in AXIS_GROUPS.items():
        ideal[group] = [
            max(sampled_spectral_radius(kp[i], kv[i], h, 0, ki[i]) for i in axes) for h in grid
        ]
        variant = variants.get(group) or loop.scenario
        config = with_controller(variant, hydro_scale=1.0)
        plant[group] = [loop.radius(config, h, group) for h in grid]
    return {"period_s": grid.tolist(), "double_integrator": ideal, "linearised_plant": plant}


def factor_sweep(
    kp: np.ndarray,
    kv: np.ndarray,
    eta0: np.ndarray,
    loop: ScenarioLoop,
    variants: Mapping[str, Scenario],
    bounds_k: Sequence[float],
    ki: np.ndarray | None = None,
) -> dict[str, Any]:
    """Poles of the continuous linearised loop, and the sampled loop's radius, against k.

    Parameters
    ----------
    kp, kv : ndarray, shape (6,)
        The scenario's gains (1/s^2, 1/s).
    eta0 : ndarray, shape (6,)
        Operating point (NED m, rad).
    loop : ScenarioLoop
        The linearised plant and control block; the sampled loop is taken at
        its scenario's control period.
    variants : mapping
        Per group, the isolating scenario of its linearised-plant factor bound.
    bounds_k : sequence of float
        The factor bounds found; the grid spans them.
    ki : ndarray, shape (6,), optional
        The scenario's integral gains (1/s^3); 0 by default.

    Returns
    -------
    dict
        ``hydro_scale`` (the grid), ``continuous_eigenvalues`` (12 ``[re, im]``
        pairs per k, 1/s; one more per axis with ``Ki > 0``),
        ``sampled_spectral_radius`` (per group, per k).
    """
    scenario = loop.scenario
    ks = _factor_grid(bounds_k)
    eig = model_error_eigenvalues(kp, kv, ks, scenario_plant(scenario), eta0, ki=ki)
    sampled = {}
    for group in AXIS_GROUPS:
        variant = variants.get(group) or scenario
        sampled[group] = [
            loop.radius(
                with_controller(variant, hydro_scale=float(k)), scenario.control_period_s, group
            )
            for k in ks
        ]
    return {
        "hydro_scale": ks.tolist(),
        "continuous_eigenvalues": [complex_pairs(row) for row in eig],
        "sampled_spectral_radius": sampled,
    }
