"""The paper's figures (Fig. 1-6) drawn from run arrays with matplotlib."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from co_sim.plotting import pyplot
from ftc_component.angles import DEG_PER_RAD

__all__ = [
    "FIGURE_FILES",
    "MISSION_FIGURE_FILES",
    "ALL_FIGURE_FILES",
    "plot_mission_plan",
    "plot_cross_track",
    "plot_paths",
    "plot_task_trajectories",
    "plot_task_errors",
    "ThrusterPanels",
    "thruster_axes",
    "plot_thruster_forces",
    "write_run_figures",
]

FIGURE_FILES = {
    "paths": "fig1_paths.png",
    "trajectories": "task_trajectories.png",
    "errors": "task_errors.png",
    "thrusters": "fig6_thruster_forces.png",
}
"""File name of each figure inside a run directory."""

MISSION_FIGURE_FILES = {
    "plan": "mission_plan.png",
    "cross_track": "mission_cross_track.png",
}
"""The figures a mission run adds (SPEC sec. 11)."""

ALL_FIGURE_FILES = {**FIGURE_FILES, **MISSION_FIGURE_FILES}
"""Every figure a run may draw."""

_AXIS_LABELS = ("x (m)", "y (m)", "z (m)", "roll (deg)", "pitch (deg)", "yaw (deg)")


def _to_display(values: np.ndarray) -> np.ndarray:
    """Positions in m, angles converted to deg (columns 3-5)."""
    out = np.array(values, dtype=float, copy=True)
    out[:, 3:] *= DEG_PER_RAD
    return out


def plot_paths(runs: Mapping[str, Mapping[str, np.ndarray]], path: Path) -> Path:
    """Fig. 1: desired and actual path in the horizontal plane, one panel per run."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(runs), figsize=(5.0 * len(runs), 4.8), squeeze=False)
    for ax, (name, arr) in zip(axes[0], runs.items(), strict=True):
        ax.plot(arr["x_d"][:, 1], arr["x_d"][:, 0], "k--", lw=1.2, label="desired")
        ax.plot(arr["eta_true"][:, 1], arr["eta_true"][:, 0], "C0", lw=1.0, label="actual")
        ax.set_xlabel("y, east (m)")
        ax.set_ylabel("x, north (m)")
        ax.set_title(f"{name}: horizontal path")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
    fig.suptitle("Desired and actual task-space path (cf. paper Fig. 1)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _task_grid(
    path: Path, title: str, t: np.ndarray, series, labels, legend: bool = True, current=None
) -> Path:
    """Six task axes in a 3x2 grid against time; ``series`` is ``[(values (n, 6), style,
    line width, label), ...]``; ``current`` (n, 3; NED m/s), when given, is drawn on a
    second axis of the x, y and z panels."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(10, 7.5), sharex=True)
    for i, ax in enumerate(axes.T.ravel()):
        for values, style, width, label in series:
            ax.plot(t, values[:, i], style, lw=width, label=label)
        ax.set_ylabel(labels[i])
        ax.grid(True, alpha=0.3)
        if current is not None and i < 3:
            twin = ax.twinx()
            twin.plot(t, current[:, i], "C2--", lw=0.8, label="current")
            twin.set_ylabel(f"current {'NED'[i]} (m/s)", color="C2")
            twin.tick_params(axis="y", colors="C2")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    if legend:
        axes[0, 0].legend(loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_task_trajectories(name: str, arr: Mapping[str, np.ndarray], path: Path) -> Path:
    """Fig. 2/4: the six task-space coordinates, desired and actual, against time."""
    series = [
        (_to_display(arr["x_d"]), "k--", 1.2, "desired"),
        (_to_display(arr["eta_true"]), "C0", 1.0, "actual"),
    ]
    title = f"{name}: task-space trajectories (cf. paper Fig. 2 / 4)"
    return _task_grid(path, title, arr["t"], series, _AXIS_LABELS)


def plot_task_errors(name: str, arr: Mapping[str, np.ndarray], path: Path) -> Path:
    """Fig. 3/5: task-space errors ``x_d - x`` (mm and deg), angle errors wrapped."""
    err = arr["x_d"] - arr["eta_true"]
    err[:, 3:] = np.mod(err[:, 3:] + np.pi, 2 * np.pi) - np.pi
    err[:, :3] *= 1e3
    err[:, 3:] *= DEG_PER_RAD
    labels = ("e_x (mm)", "e_y (mm)", "e_z (mm)", "e_roll (deg)", "e_pitch (deg)", "e_yaw (deg)")
    title = f"{name}: task-space errors of the true state (cf. paper Fig. 3 / 5)"
    current = arr.get("current_ned")
    if current is not None and not np.any(current):
        current = None  # no current: the figure as the paper's
    return _task_grid(
        path, title, arr["t"], [(err, "C3", 0.8, "true error")], labels, current=current
    )


@dataclass(frozen=True)
class ThrusterPanels:
    """What Fig. 6 says of each thruster: its kind (by direction), its limits (N), and
    whether the vehicle's thrusters run on measured curves (their commands are then drawn
    on a second axis, in the curve's unit)."""

    kinds: tuple[str, ...]
    max_forward: tuple[float, ...]
    max_reverse: tuple[float, ...]
    on_curves: bool = False

    @classmethod
    def of_vehicle(cls, vehicle, bounds: tuple[np.ndarray, np.ndarray]) -> ThrusterPanels:
        """From a ``Vehicle`` and the plant's thrust bounds.

        Parameters
        ----------
        vehicle : Vehicle
            Its thruster directions give the kinds: ``vertical`` for a direction
            within 10 deg of body z, ``horizontal`` within 10 deg of the x-y
            plane, else ``oblique``.
        bounds : (ndarray (n,), ndarray (n,))
            ``(lower, upper)`` thrust of each thruster (N), as
            :meth:`Scenario.plant_thrust_bounds` gives them (ODIN's
            ``+-thrust_max``, another vehicle's ``-max_reverse``, ``max_forward``).

        Raises
        ------
        ValueError
            If ``bounds`` do not hold one lower and one upper limit per thruster.
        """
        n = vehicle.n_thrusters
        lower, upper = (np.asarray(b, dtype=float) for b in bounds)
        if lower.shape != (n,) or upper.shape != (n,):
            msg = (
                f"bounds must hold {n} lower and {n} upper limits, got shapes "
                f"{lower.shape} and {upper.shape}"
            )
            raise ValueError(msg)
        vertical = math.cos(math.radians(10.0))
        horizontal = math.sin(math.radians(10.0))
        kinds = []
        for d in vehicle.directions:
            dz = abs(float(d[2]))
            kinds.append(
                "vertical" if dz >= vertical else "horizontal" if dz <= horizontal else "oblique"
            )
        on_curves = all(t.curve is not None for t in vehicle.thrusters)
        return cls(tuple(kinds), tuple(map(float, upper)), tuple(map(float, -lower)), on_curves)


def thruster_axes(plt, n: int):
    """Fig. 6's grid: one panel per thruster in two columns, filled top to bottom.

    Thrusters ``1..ceil(n/2)`` fill the left column and the rest the right one
    (ODIN: 1-4 left, 5-8 right); the panels share both axes, each column's last
    panel is labelled ``time (s)`` with its tick labels, and for an odd ``n`` the
    spare panel at the bottom right is hidden.

    Parameters
    ----------
    plt : module
        ``matplotlib.pyplot`` (:func:`co_sim.plotting.pyplot`).
    n : int
        Number of thrusters (>= 1).

    Returns
    -------
    fig : Figure
        10 in wide, 2.125 in per row.
    axes : list of Axes
        The ``n`` panels in thruster order.

    Raises
    ------
    ValueError
        If ``n < 1``.
    """
    if n < 1:
        msg = f"a thruster grid needs at least one thruster, got {n}"
        raise ValueError(msg)
    rows = -(-n // 2)
    fig, grid = plt.subplots(
        rows, 2, figsize=(10, 2.125 * rows), sharex=True, sharey=True, squeeze=False
    )
    bottoms = [grid[-1, 0], grid[-1, 1]]
    if n % 2:
        grid[-1, 1].set_visible(False)
        if rows > 1:  # the right column ends a row higher: it gets the time axis there
            bottoms[1] = grid[-2, 1]
            bottoms[1].tick_params(labelbottom=True)
    for ax in bottoms:
        ax.set_xlabel("time (s)")
    return fig, [grid[i % rows, i // rows] for i in range(n)]


def plot_thruster_forces(
    name: str,
    arr: Mapping[str, np.ndarray],
    path: Path,
    fault_onsets: Mapping[int, float] | None = None,
    thrusters: ThrusterPanels | None = None,
) -> Path:
    """Fig. 6: the delivered thruster forces, one panel each, fault instants marked.

    ``n`` thrusters fill two columns top to bottom (ODIN: 1-4 left, 5-8 right);
    ``thrusters`` labels each panel and draws its limits. On a curve vehicle each panel
    also draws the command the plant got (``arr["command"]``, PWM us for the T200) on a
    second axis: the thrust in N and the command in its unit side by side.
    """
    plt = pyplot()
    t = arr["t"]
    fig, axes = thruster_axes(plt, arr["thrust"].shape[1])
    twins = []
    for i, ax in enumerate(axes):
        ax.plot(t, arr["thrust"][:, i], "C0", lw=0.8, label="delivered")
        ax.plot(t, arr["thrust_cmd"][:, i], "C1", lw=0.6, alpha=0.7, label="commanded")
        kind = f"\n{thrusters.kinds[i]}" if thrusters is not None else ""
        ax.set_ylabel(f"F{i + 1} (N){kind}")
        if fault_onsets and (i + 1) in fault_onsets:
            ax.axvline(fault_onsets[i + 1], color="C3", ls=":", lw=1.5, label="fault")
        if thrusters is not None:
            for limit in (-thrusters.max_reverse[i], thrusters.max_forward[i]):
                ax.axhline(limit, color="0.5", ls="--", lw=0.6)
            if thrusters.on_curves and "command" in arr:
                twin = ax.twinx()
                twin.plot(t, arr["command"][:, i], "C2", lw=0.5, alpha=0.8, label="command")
                twin.set_ylabel(f"u{i + 1}", color="C2")
                twin.tick_params(axis="y", labelcolor="C2", labelsize=7)
                twins.append(twin)
        ax.grid(True, alpha=0.3)
    handles, labels = [], []
    for ax in [*axes, *twins]:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    fig.legend(handles, labels, loc="upper right")
    fig.suptitle(f"{name}: thruster forces (cf. paper Fig. 6)")
    fig.tight_layout(rect=(0, 0, 0.9, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _fault_instants(fault_onsets: Mapping[int, float] | None) -> dict[float, list[int]]:
    """Thrusters lost at each instant (s), in time order."""
    instants: dict[float, list[int]] = {}
    for thruster, at in sorted((fault_onsets or {}).items(), key=lambda item: item[1]):
        instants.setdefault(float(at), []).append(int(thruster))
    return instants


def _sample_at(t: np.ndarray, at: float) -> int:
    return int(min(np.searchsorted(t, at - 1e-9), t.size - 1))


def plot_mission_plan(
    name: str,
    arr: Mapping[str, np.ndarray],
    mission,
    path: Path,
    fault_onsets: Mapping[int, float] | None = None,
    radius: float | None = None,
) -> Path:
    """A mission's plan view (north up, east right): path, waypoints, reference and track.

    The vehicle's position at each fault instant is marked and labelled with the
    thrusters lost; ``radius`` (m) draws each waypoint's reach circle.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    vertices, waypoints = mission.path, mission.waypoints
    ax.plot(vertices[:, 1], vertices[:, 0], color="0.6", lw=3.0, alpha=0.6, label="path")
    ax.plot(arr["x_d"][:, 1], arr["x_d"][:, 0], "k--", lw=0.9, label="reference")
    ax.plot(arr["eta_true"][:, 1], arr["eta_true"][:, 0], "C0", lw=1.0, label="vehicle")
    ax.plot(waypoints[:, 1], waypoints[:, 0], "s", color="C1", ms=5, label="waypoints")
    for i, point in enumerate(waypoints):
        ax.annotate(
            str(i),
            (point[1], point[0]),
            textcoords="offset points",
            xytext=(4, 4),
            fontsize=7,
            color="C1",
        )
        if radius is not None:
            ax.add_patch(
                plt.Circle((point[1], point[0]), radius, color="C1", fill=False, lw=0.5, alpha=0.5)
            )
    t = arr["t"]
    for k, (at, lost) in enumerate(_fault_instants(fault_onsets).items()):
        i = _sample_at(t, at)
        east, north = arr["eta_true"][i, 1], arr["eta_true"][i, 0]
        label = f"fault at {at:g} s (thrusters {', '.join(map(str, lost))})"
        ax.plot(east, north, "X", color="C3", ms=11, label=label if k < 4 else None)
    ax.set_xlabel("y, east (m)")
    ax.set_ylabel("x, north (m)")
    ax.set_title(f"{name}: mission plan view")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_cross_track(
    name: str,
    arr: Mapping[str, np.ndarray],
    mission,
    path: Path,
    fault_onsets: Mapping[int, float] | None = None,
) -> Path:
    """Cross-track error (distance from the true position to the path, mm) against time,
    the along-track lag beneath it, fault instants marked."""
    from ftc_component.mission import along_track_lag, polyline_distance

    plt = pyplot()
    t = arr["t"]
    distance, _, _ = polyline_distance(arr["eta_true"][:, :3], mission.path)
    lag, moving = along_track_lag(arr["eta_true"][:, :3], arr["x_d"][:, :3], arr["x_d_dot"][:, :3])
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    top.plot(t, distance * 1e3, "C3", lw=0.8, label="cross-track error")
    top.set_ylabel("cross-track (mm)")
    bottom.plot(t, np.where(moving, lag, np.nan) * 1e3, "C0", lw=0.8, label="along-track lag")
    bottom.set_ylabel("along-track lag (mm)")
    bottom.set_xlabel("time (s)")
    for ax in (top, bottom):
        for k, (at, lost) in enumerate(_fault_instants(fault_onsets).items()):
            label = f"fault (thrusters {', '.join(map(str, lost))})" if k < 4 else None
            ax.axvline(at, color="C3", ls=":", lw=1.5, label=label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{name}: distance from the mission's path")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_run_figures(
    out_dir: Path,
    name: str,
    arr: Mapping[str, np.ndarray],
    fault_onsets: Mapping[int, float] | None = None,
    thrusters: ThrusterPanels | None = None,
    mission=None,
) -> list[Path]:
    """The four figures of one run into ``out_dir``, and the two of ``mission`` (a mission
    trajectory: ``path``, ``waypoints``) when given; returns their paths."""
    out_dir = Path(out_dir)
    paths = [
        plot_paths({name: arr}, out_dir / FIGURE_FILES["paths"]),
        plot_task_trajectories(name, arr, out_dir / FIGURE_FILES["trajectories"]),
        plot_task_errors(name, arr, out_dir / FIGURE_FILES["errors"]),
        plot_thruster_forces(
            name, arr, out_dir / FIGURE_FILES["thrusters"], fault_onsets, thrusters
        ),
    ]
    if mission is not None:
        from ftc_component.mission import DEFAULT_REACH_RADIUS_M

        plan = out_dir / MISSION_FIGURE_FILES["plan"]
        paths.append(
            plot_mission_plan(name, arr, mission, plan, fault_onsets, DEFAULT_REACH_RADIUS_M)
        )
        cross = out_dir / MISSION_FIGURE_FILES["cross_track"]
        paths.append(plot_cross_track(name, arr, mission, cross, fault_onsets))
    return paths
