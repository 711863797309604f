"""The benchmarks' one timing helper: median and quartiles, timed calls, CPU and machine.

Every benchmark in :mod:`co_sim.bench` reports a sample of timings by its
median and interquartile range (:func:`spread`), and heads its report with the
machine it ran on (:func:`machine_description`) and the command that ran it
(:func:`command_line`). These are figures of one, often shared, machine: the
median and the quartiles resist the outliers a busy neighbour causes, and
ratios measured side by side in one run are the robust part.
"""

from __future__ import annotations

import os
import platform
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.campaign.executors import available_cpus

__all__ = [
    "spread",
    "time_call",
    "cpu_name",
    "machine_info",
    "machine_description",
    "command_line",
]

_CPUINFO = Path("/proc/cpuinfo")


def spread(values: Sequence[float], *, suffix: str = "") -> dict[str, float]:
    """Median, quartiles, extremes and count of a sample of timings.

    Parameters
    ----------
    values : sequence of float
        The sample (any unit; at least one value).
    suffix : str, optional
        Appended to every key but ``n``, naming the unit (``"_us"``: ``median_us``).

    Returns
    -------
    dict
        ``median``, ``q25`` and ``q75`` (the 25th and 75th percentiles, linear
        interpolation between order statistics as ``numpy.percentile``), ``min``,
        ``max`` (each followed by ``suffix``) and ``n``, the sample size.

    Raises
    ------
    ValueError
        For an empty sample.
    """
    sample = np.asarray(values, dtype=float)
    if sample.size == 0:
        msg = "the spread of an empty sample is undefined"
        raise ValueError(msg)
    q25, median, q75 = np.percentile(sample, [25, 50, 75])
    return {
        f"median{suffix}": float(median),
        f"q25{suffix}": float(q25),
        f"q75{suffix}": float(q75),
        f"min{suffix}": float(sample.min()),
        f"max{suffix}": float(sample.max()),
        "n": int(sample.size),
    }


def time_call(fn: Callable[[], object], *, number: int = 2000, repeat: int = 15) -> dict:
    """Time ``fn()`` per call (us): :func:`spread` over ``repeat`` batches of ``number`` calls.

    One call before the batches warms caches up and is not timed. The result
    holds the ``_us`` statistics of :func:`spread`, ``number`` and ``repeat``.
    """
    fn()
    per_call = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        per_call.append((time.perf_counter() - start) / number * 1e6)
    return {**spread(per_call, suffix="_us"), "number": number, "repeat": repeat}


def cpu_name() -> str:
    """The CPU's model name (from ``/proc/cpuinfo`` where there is one), else the platform's."""
    try:
        with open(_CPUINFO, encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_info() -> dict[str, Any]:
    """The machine a benchmark runs on, as JSON-ready fields.

    ``processor`` (:func:`cpu_name`), ``architecture``, ``cpus`` (the
    machine's), ``usable_cpus`` (this process's affinity), ``system`` (OS and
    release), ``python`` and ``numpy`` (versions).
    """
    return {
        "processor": cpu_name(),
        "architecture": platform.machine(),
        "cpus": os.cpu_count(),
        "usable_cpus": available_cpus(),
        "system": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


def machine_description(info: Mapping[str, Any] | None = None) -> str:
    """One line describing the machine: :func:`machine_info`, or ``info`` recorded earlier."""
    m = machine_info() if info is None else info
    return (
        f"{m['processor']} ({m['architecture']}), {m['cpus']} CPUs ({m['usable_cpus']} usable), "
        f"{m['system']}, Python {m['python']}, numpy {m['numpy']}"
    )


def command_line(prog: str, argv: Sequence[str] | None = None) -> str:
    """The command a benchmark report names: ``prog`` and ``argv`` (by default this process's)."""
    given = sys.argv[1:] if argv is None else argv
    return " ".join([prog, *given])
