"""The campaign's outcome grid: survival per fault set (columns) and method (rows)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.campaign.plan import SURVIVAL_POSITION_M, SURVIVAL_YAW_DEG
from co_sim.plotting import pyplot

__all__ = ["plot_campaign"]


def plot_campaign(
    rows: Sequence[Mapping[str, Any]], totals: Mapping[str, Mapping[str, Any]], path: Path
) -> Path:
    """Draw the outcome grid of ``rows`` into ``path`` (PNG).

    A cell's colour is the fraction of its seeds that survived (green all, red
    none); a black cross marks a cell where some run did not complete.

    Parameters
    ----------
    rows : sequence of mapping
        The campaign's rows (:func:`co_sim.campaign.task.run_task`), in row order.
    totals : mapping
        :func:`co_sim.campaign.runner.campaign_totals` of ``rows``: its methods,
        in its order, are the grid's rows, labelled with their survivors.
    path : Path
        The PNG file to write.

    Returns
    -------
    Path
        ``path``.
    """
    plt = pyplot()
    methods = list(totals)
    sets = list(dict.fromkeys(tuple(r["faults"]) for r in rows))
    col = {s: j for j, s in enumerate(sets)}
    row_of = {m: i for i, m in enumerate(methods)}
    survived = np.zeros((len(methods), len(sets)))
    runs = np.zeros((len(methods), len(sets)))
    failed = np.zeros((len(methods), len(sets)), dtype=bool)
    for r in rows:
        i, j = row_of[r["method"]], col[tuple(r["faults"])]
        runs[i, j] += 1
        survived[i, j] += bool(r["survived"])
        failed[i, j] |= r["status"] != "completed"
    fraction = np.divide(survived, runs, out=np.zeros_like(survived), where=runs > 0)
    width = max(8.0, 0.17 * len(sets) + 2.5)
    fig, ax = plt.subplots(figsize=(width, 1.6 + 0.55 * len(methods) + 0.9))
    ax.pcolormesh(
        np.arange(len(sets) + 1) - 0.5,
        np.arange(len(methods) + 1) - 0.5,
        fraction,
        cmap="RdYlGn",
        vmin=0.0,
        vmax=1.0,
        edgecolors="white",
        linewidth=0.4,
    )
    ax.invert_yaxis()
    fy, fx = np.nonzero(failed)
    ax.plot(fx, fy, "kx", ms=4, mew=0.8, linestyle="none", label="run did not complete")
    sizes = [len(s) for s in sets]
    for j in range(1, len(sets)):
        if sizes[j] != sizes[j - 1]:
            ax.axvline(j - 0.5, color="k", lw=1.2)
    ax.set_xticks(range(len(sets)))
    ax.set_xticklabels(["+".join(map(str, s)) for s in sets], rotation=90, fontsize=6)
    ax.set_yticks(range(len(methods)))
    ax.set_yticklabels(
        [f"{m} ({totals[m]['survived']}/{totals[m]['runs']})" for m in methods], fontsize=9
    )
    ax.set_xlabel("faulty thrusters")
    ax.set_title(
        "Fault campaign: survival per fault set (green survived, red not; "
        f"x = run did not complete); < {SURVIVAL_POSITION_M * 100:g} cm, "
        f"< {SURVIVAL_YAW_DEG:g} deg yaw after the fault",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)
