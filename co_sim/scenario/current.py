"""The ocean current a scenario puts the plant in: constant, or Gauss-Markov per axis."""

from __future__ import annotations

import math

import numpy as np

from co_sim.scenario.spec import CurrentSpec

__all__ = ["CURRENT_STREAM", "current_series"]

CURRENT_STREAM = 0x63757272
"""Second word of the current's generator seed, ``[seed, CURRENT_STREAM]``: a stream of
its own, so a run's sensor noise is the same with and without a current."""


def current_series(spec: CurrentSpec, seed: int, period_s: float, n_steps: int) -> np.ndarray:
    """The current (NED, m/s) held over each control period: shape ``(n_steps, 3)``.

    Constant when every ``spec.std_mps`` is 0. Otherwise each axis is the exact
    discretisation of the first-order Gauss-Markov process ``v' = -(v - mean) / T
    + w`` (Fossen 2011, sec. 8.3) over one period ``h``: ``v_{k+1} = mean + a
    (v_k - mean) + std sqrt(1 - a^2) xi_k``, ``a = exp(-h / T)``, ``xi_k``
    standard normal, starting at the mean, each value clipped to ``+-limit_mps``
    (the clipped value is the next step's start, as a saturated integrator).

    Parameters
    ----------
    spec : CurrentSpec
        Mean, stationary standard deviation, time constant and limits.
    seed : int
        The run's seed; the generator is ``numpy.random.default_rng([seed,
        CURRENT_STREAM])`` (PCG64).
    period_s : float
        The control period ``h`` (s).
    n_steps : int
        Number of control periods.
    """
    mean = np.array(spec.velocity_ned_mps, dtype=float)
    series = np.empty((n_steps, 3))
    series[:] = mean
    std = np.array(spec.std_mps, dtype=float)
    if not np.any(std) or n_steps == 0:
        return series
    a = math.exp(-period_s / spec.time_constant_s)
    gain = std * math.sqrt(1.0 - a * a)
    limit = np.array(spec.limit_mps, dtype=float)
    draws = np.random.default_rng([seed, CURRENT_STREAM]).standard_normal((n_steps, 3))
    v = mean.copy()
    for k in range(n_steps):
        series[k] = v
        v = np.clip(mean + a * (v - mean) + gain * draws[k], -limit, limit)
    return series
