"""The paper's figures (Fig. 1-6) drawn from run arrays with matplotlib."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from co_sim.plotting import pyplot
from ftc_component.angles import DEG_PER_RAD

__all__ = [
    "FIGURE_FILES",
    "plot_paths",
    "plot_task_trajectories",
    "plot_task_errors",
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


def _task_grid(path: Path, title: str, t: np.ndarray, series, labels, legend: bool = True) -> Path:
    """Six task axes in a 3x2 grid against time; ``series`` is ``[(values (n, 6), style,
    line width, label), ...]``."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(10, 7.5), sharex=True)
    for i, ax in enumerate(axes.T.ravel()):
        for values, style, width, label in series:
            ax.plot(t, values[:, i], style, lw=width, label=label)
        ax.set_ylabel(labels[i])
        ax.grid(True, alpha=0.3)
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
    return _task_grid(path, title, arr["t"], [(err, "C3", 0.8, "true error")], labels)


def plot_thruster_forces(
    name: str,
    arr: Mapping[str, np.ndarray],
    path: Path,
    fault_onsets: Mapping[int, float] | None = None,
    thrust_max: float | None = None,
) -> Path:
    """Fig. 6: the eight delivered thruster forces, fault instants marked."""
    plt = pyplot()
    t = arr["t"]
    fig, axes = plt.subplots(4, 2, figsize=(10, 8.5), sharex=True, sharey=True)
    for i in range(8):
        ax = axes[i % 4, i // 4]
        ax.plot(t, arr["thrust"][:, i], "C0", lw=0.8, label="delivered")
        ax.plot(t, arr["thrust_cmd"][:, i], "C1", lw=0.6, alpha=0.7, label="commanded")
        kind = "horizontal" if i < 4 else "vertical"
        ax.set_ylabel(f"F{i + 1} (N)\n{kind}")
        if fault_onsets and (i + 1) in fault_onsets:
            ax.axvline(fault_onsets[i + 1], color="C3", ls=":", lw=1.5, label="fault")
        if thrust_max is not None:
            for sign in (-1, 1):
                ax.axhline(sign * thrust_max, color="0.5", ls="--", lw=0.6)
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    handles, labels = [], []
    for ax in axes.ravel():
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


def write_run_figures(
    out_dir: Path,
    name: str,
    arr: Mapping[str, np.ndarray],
    fault_onsets: Mapping[int, float] | None = None,
    thrust_max: float | None = None,
) -> list[Path]:
    """All four figures of one run into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    return [
        plot_paths({name: arr}, out_dir / FIGURE_FILES["paths"]),
        plot_task_trajectories(name, arr, out_dir / FIGURE_FILES["trajectories"]),
        plot_task_errors(name, arr, out_dir / FIGURE_FILES["errors"]),
        plot_thruster_forces(
            name, arr, out_dir / FIGURE_FILES["thrusters"], fault_onsets, thrust_max
        ),
    ]
