"""The fault what-if on a log: its demanded wrench re-allocated per fault set (SPEC sec. 12).

The computation is :func:`ftc_component.analysis.fault_what_if.fault_what_if`; here are the
log's side (which thrusts, which vehicle, which times), the table, the CSV and the timeline.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from co_sim.errors import LogError, UsageError, VehicleError
from co_sim.log import RunLog
from co_sim.log.dive_import import THRUST_MODEL, is_imported_dive
from co_sim.outputs import output_error, write_file
from co_sim.scenario.vehicle_file import BUILTIN_VEHICLES, load_vehicle, vehicle_from_dict
from ftc_component.analysis.fault_what_if import (
    FaultWhatIf,
    fault_what_if,
)
from ftc_component.axes import AXIS_NAMES
from ftc_component.vehicle import Vehicle

__all__ = [
    "CSV_FILE",
    "TIMELINE_FILE",
    "LoggedThrusts",
    "logged_thrusts",
    "run_fault_what_if",
    "table_lines",
    "csv_text",
    "plot_timeline",
    "write_outputs",
]

CSV_FILE = "fault_what_if.csv"
"""The what-if's rows, one per fault set and allocator."""

TIMELINE_FILE = "fault_what_if_timeline.png"
"""Per fault set, the instants whose demand is attainable, against time."""

_TIMELINE_SETS = 40
"""At most this many fault sets (the most fragile) drawn in the timeline."""


@dataclass(frozen=True)
class LoggedThrusts:
    """The thrusts a log holds, with its vehicle and times.

    Attributes
    ----------
    vehicle : Vehicle
    time_s : ndarray, shape (N,)
        The instants (s, the log's ``t``).
    thrusts : ndarray, shape (N, n)
        A dive's thrusts (its motor outputs by the import's thrust model) or a run's
        commanded thrusts (``thrust_cmd``); finite.
    what : str
        Which, in words.
    warnings : tuple of str
        Instants left out (non-finite thrusts).
    """

    vehicle: Vehicle
    time_s: np.ndarray
    thrusts: np.ndarray
    what: str
    warnings: tuple[str, ...] = ()


def _log_vehicle(run: dict) -> Vehicle:
    scenario = run.get("scenario")
    value = scenario.get("vehicle") if isinstance(scenario, dict) else None
    try:
        if isinstance(value, str) and value in BUILTIN_VEHICLES:
            return load_vehicle(value)
        if isinstance(value, dict):
            return vehicle_from_dict(value, origin="of the log's run record")
    except VehicleError as exc:
        msg = f"the log's vehicle cannot be used: {exc}"
        raise LogError(msg) from None
    msg = "the log's run record names no vehicle (scenario.vehicle)"
    raise LogError(msg)


def logged_thrusts(log: RunLog) -> LoggedThrusts:
    """The thrusts of ``log``: an imported dive's, or a run's commanded ones.

    Raises
    ------
    LogError
        When the log's vehicle is unusable or no instant has finite thrusts.
    """
    vehicle = _log_vehicle(log.run)
    if is_imported_dive(log.run):
        dive = log.run.get("dive", {})
        model = dive.get("thrust_model", THRUST_MODEL) if isinstance(dive, dict) else THRUST_MODEL
        what = f"the imported dive's thrusts ({model} of its ArduSub motor outputs)"
    else:
        what = "the run's commanded thrusts (thrust_cmd)"
    thrusts = np.asarray(log.steps["thrust_cmd"], dtype=float)
    time_s = np.asarray(log.steps["t"], dtype=float)
    finite = np.all(np.isfinite(thrusts), axis=1) & np.isfinite(time_s)
    warnings = []
    if not finite.all():
        warnings.append(
            f"{int(np.count_nonzero(~finite))} of {len(finite)} instant(s) left out: their "
            f"thrusts or times are not finite"
        )
    if not finite.any():
        msg = f"the log holds no instant with finite thrusts ({len(finite)} steps)"
        raise LogError(msg)
    return LoggedThrusts(vehicle, time_s[finite], thrusts[finite], what, tuple(warnings))


def run_fault_what_if(
    logged: LoggedThrusts, max_faults: int, allocators
) -> tuple[FaultWhatIf, dict[tuple[int, ...], np.ndarray]]:
    """:func:`~ftc_component.analysis.fault_what_if.fault_what_if` on ``logged``, and its
    per-instant attainability per fault set (1-based thrusters), for the timeline.

    Raises
    ------
    UsageError
        For ``max_faults`` beyond the vehicle's thruster count.
    """
    n = logged.vehicle.n_thrusters
    if max_faults > n:
        msg = f"--max-faults {max_faults} is more than the vehicle's {n} thrusters"
        raise UsageError(msg)
    result = fault_what_if(
        logged.vehicle,
        logged.thrusts,
        time=logged.time_s,
        max_faults=max_faults,
        allocators=tuple(allocators),
    )
    return result, result.attainable


def _set_name(failed) -> str:
    return "none" if not failed else ",".join(map(str, failed))


def _axes(axes) -> str:
    return "-" if not axes else " ".join(AXIS_NAMES[a] for a in axes)


def _number(value, fmt: str) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, fmt)


_HEADER = (
    "failed",
    "allocator",
    "attainable %",
    "first unattainable s",
    "met %",
    "worst thrust ratio",
    "axes given up",
)


def table_lines(result: FaultWhatIf) -> list[str]:
    """The what-if as a text table, most fragile sets first (the rows' order)."""
    rows = [
        (
            _set_name(r.failed),
            r.allocator,
            f"{100.0 * r.attainable_share:.1f}",
            _number(r.first_unattainable_time, ".3f"),
            f"{100.0 * r.met_share:.1f}",
            _number(r.worst_thrust_ratio, ".3f"),
            _axes(r.given_up),
        )
        for r in result.rows
    ]
    widths = [max(len(h), *(len(row[j]) for row in rows)) for j, h in enumerate(_HEADER)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(_HEADER, widths, strict=True)).rstrip()]
    lines += [
        "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in rows
    ]
    return lines


def csv_text(result: FaultWhatIf) -> str:
    """The rows as CSV: failed thrusters (``;``-separated), allocator, shares, instants,
    worst thrust ratio, held and given-up axes (names, space-separated)."""
    buffer = io.StringIO()
    w = csv.writer(buffer, lineterminator="\n")
    w.writerow(
        [
            "failed",
            "allocator",
            "attainable_share",
            "first_unattainable_index",
            "first_unattainable_time_s",
            "met_share",
            "first_unmet_index",
            "worst_thrust_ratio",
            "held_axes",
            "given_up_axes",
        ]
    )
    for r in result.rows:
        w.writerow(
            [
                ";".join(map(str, r.failed)),
                r.allocator,
                repr(r.attainable_share),
                "" if r.first_unattainable is None else r.first_unattainable,
                "" if r.first_unattainable_time is None else repr(r.first_unattainable_time),
                repr(r.met_share),
                "" if r.first_unmet is None else r.first_unmet,
                "" if r.worst_thrust_ratio is None else repr(r.worst_thrust_ratio),
                "" if r.held is None else " ".join(AXIS_NAMES[a] for a in r.held),
                " ".join(AXIS_NAMES[a] for a in r.given_up),
            ]
        )
    return buffer.getvalue()


def plot_timeline(path: Path, result: FaultWhatIf, timeline, time_s: np.ndarray) -> None:
    """One row per fault set (most fragile on top): attainable instants green, others red."""
    from co_sim.plotting import pyplot

    plt = pyplot()
    from matplotlib.colors import ListedColormap

    sets = list(dict.fromkeys(r.failed for r in result.rows))[:_TIMELINE_SETS]
    grid = np.array([timeline[s] for s in sets], dtype=float)
    height = max(2.5, 0.25 * len(sets) + 1.2)
    fig, ax = plt.subplots(figsize=(10, height))
    t0, t1 = float(time_s[0]), float(time_s[-1]) if len(time_s) > 1 else float(time_s[0]) + 1.0
    edges = np.r_[time_s, time_s[-1] + (time_s[-1] - time_s[-2] if len(time_s) > 1 else 1.0)]
    ax.pcolormesh(
        edges,
        np.arange(len(sets) + 1),
        grid,
        cmap=ListedColormap(["#d62728", "#2ca02c"]),
        vmin=0.0,
        vmax=1.0,
        shading="flat",
    )
    ax.set_yticks(np.arange(len(sets)) + 0.5)
    ax.set_yticklabels([f"lost {_set_name(s)}" for s in sets], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(t0, max(t1, edges[-1]))
    ax.set_xlabel("t (s)")
    ax.set_title("Demand attainable within the limits (green) per fault set, most fragile on top")
    try:
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    except OSError as exc:
        Path(path).unlink(missing_ok=True)
        raise output_error(path, exc) from None
    finally:
        plt.close(fig)


def write_outputs(out: Path, result: FaultWhatIf, timeline, time_s) -> list[Path]:
    """The CSV and the timeline figure in ``out`` (a directory that exists)."""
    csv_path = write_file(out / CSV_FILE, csv_text(result))
    figure = out / TIMELINE_FILE
    plot_timeline(figure, result, timeline, time_s)
    return [csv_path, figure]
