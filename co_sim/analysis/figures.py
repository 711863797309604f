"""Figures of ``ftc-cosim analyze``: pole maps, margins, k and period sweeps, confirmations."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.plotting import pyplot
from ftc_component.analysis import loop_frequency_responses, sampled_closed_loop
from ftc_component.axes import AXIS_NAMES
from ftc_component.errors import ConfigurationError

__all__ = [
    "ANALYSIS_FIGURES",
    "plot_bode",
    "plot_nyquist",
    "plot_pole_map",
    "plot_margins",
    "plot_root_locus",
    "plot_period_sweep",
    "plot_confirmations",
    "write_analysis_figures",
]

ANALYSIS_FIGURES = {
    "poles": "pole_map.png",
    "margins": "margins.png",
    "root_locus": "root_locus_k.png",
    "period_sweep": "period_sweep.png",
    "confirmations": "confirmations.png",
}
"""File name of each figure inside an analysis directory."""

_GROUP_COLORS = {"translation": "C0", "rotation": "C3"}
_MODEL_STYLES = {"double_integrator": "--", "linearised_plant": "-"}


def _complex(pairs) -> np.ndarray:
    arr = np.asarray(pairs, dtype=float).reshape(-1, 2)
    return arr[:, 0] + 1j * arr[:, 1]


def _gains(analysis: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(analysis["gains"]["Kp"]), np.asarray(analysis["gains"]["Kv"])


def _integral_gains(analysis: Mapping[str, Any]) -> np.ndarray:
    """``Ki`` per axis (1/s^3): zeros when the analysis has none (the paper's law)."""
    return np.asarray(analysis["gains"].get("Ki", [0.0] * len(AXIS_NAMES)), dtype=float)


def _distinct_axes(kp: np.ndarray, kv: np.ndarray, ki: np.ndarray | None = None) -> list[int]:
    """One axis index per distinct (Kp, Kv, Ki) triple, in axis order."""
    ki = np.zeros(len(kp)) if ki is None else ki
    seen: list[tuple[float, float, float]] = []
    axes = []
    for i, gains in enumerate(zip(kp.tolist(), kv.tolist(), ki.tolist(), strict=True)):
        if gains not in seen:
            seen.append(gains)
            axes.append(i)
    return axes


def _unit_circle(ax) -> None:
    theta = np.linspace(0.0, 2.0 * math.pi, 400)
    ax.plot(np.cos(theta), np.sin(theta), color="0.4", lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")


def _save(fig, path: Path) -> Path:
    from matplotlib.ticker import NullLocator

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() == "log":
                # decades only: the minor ticks of a log axis over a few decades were
                # ~600 tick objects, a third of drawing the confirmations figure
                axis.set_minor_locator(NullLocator())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path


def _zoom_limits(values: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """Square limits around ``values`` with a margin of 10 % of the span (at least 0.02)."""
    re_lo, re_hi = float(np.min(values.real)), float(np.max(values.real))
    im_lo, im_hi = float(np.min(values.imag)), float(np.max(values.imag))
    half = 0.5 * max(re_hi - re_lo, im_hi - im_lo) * 1.2 + 0.02
    re_mid, im_mid = 0.5 * (re_lo + re_hi), 0.5 * (im_lo + im_hi)
    return (re_mid - half, re_mid + half), (im_mid - half, im_mid + half)


def _view_radius(radius: Any) -> float:
    """``radius`` as a finite float > 0 (strings refused)."""
    try:
        value = math.nan if isinstance(radius, (str, bytes)) else float(radius)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        msg = f"radius must be a finite number > 0, got {radius!r}"
        raise ConfigurationError(msg)
    return value


def plot_bode(
    axes: Sequence[Any],
    kp: Any,
    kv: Any,
    period: float | None = None,
    delay_steps: int = 0,
    task_axes: Sequence[int] | None = None,
    omega: np.ndarray | None = None,
    ki: Any = None,
) -> list[Any]:
    """Draw the Bode plot of each axis's loop transfer on two matplotlib Axes.

    The curves are :func:`ftc_component.analysis.loop_frequency_responses`.

    Parameters
    ----------
    axes : pair of matplotlib.axes.Axes
        Magnitude (dB) and phase (deg) axes, frequency in rad/s.
    kp, kv, period, delay_steps
        As in :func:`ftc_component.analysis.loop_transfer`.
    ki : array_like, optional
        Integral gains (1/s^3), 6 values or one scalar; 0 by default.
    task_axes : sequence of int, optional
        Indices into :data:`~ftc_component.axes.AXIS_NAMES` to draw; all six by default.
    omega : ndarray, optional
        Frequencies (rad/s); by default 600 points from ``0.01 min(wn)`` to
        ``100 max(wn, Kv)`` (continuous) or the Nyquist frequency (discrete).

    Returns
    -------
    list of matplotlib.lines.Line2D
        The magnitude and phase lines, in drawing order.

    Raises
    ------
    ConfigurationError
        If ``axes`` is not two Axes.
    """
    if len(axes) != 2:
        msg = f"plot_bode needs two Axes (magnitude, phase), got {len(axes)}"
        raise ConfigurationError(msg)
    ax_mag, ax_phase = axes
    w, curves = loop_frequency_responses(kp, kv, period, delay_steps, task_axes, omega, ki)
    lines = []
    for name, response in curves:
        mag_db = 20.0 * np.log10(np.abs(response))
        phase_deg = np.degrees(np.unwrap(np.angle(response)))
        lines += ax_mag.semilogx(w, mag_db, label=name)
        lines += ax_phase.semilogx(w, phase_deg, label=name)
    ax_mag.axhline(0.0, color="0.5", linewidth=0.8)
    ax_phase.axhline(-180.0, color="0.5", linewidth=0.8)
    ax_mag.set_ylabel("|L| (dB)")
    ax_phase.set_ylabel("phase of L (deg)")
    ax_phase.set_xlabel("frequency (rad/s)")
    ax_mag.legend(loc="best")
    return lines


def plot_nyquist(
    ax: Any,
    kp: Any,
    kv: Any,
    period: float | None = None,
    delay_steps: int = 0,
    task_axes: Sequence[int] | None = None,
    omega: np.ndarray | None = None,
    radius: float = 4.0,
    ki: Any = None,
) -> list[Any]:
    """Draw the Nyquist curve of each axis's loop transfer on a matplotlib Axes.

    The positive-frequency branch is solid, its mirror dashed; the critical
    point -1 is marked. Points farther than ``radius`` from the origin are
    clipped to the view (the double integrator's curve starts at infinity).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes (real and imaginary part of L).
    kp, kv, period, delay_steps, task_axes, omega, ki
        As in :func:`plot_bode`.
    radius : float, optional
        Half-width of the view around the origin (> 0).

    Returns
    -------
    list of matplotlib.lines.Line2D

    Raises
    ------
    ConfigurationError
        If ``radius`` is not a finite number > 0.
    """
    radius = _view_radius(radius)
    w, curves = loop_frequency_responses(kp, kv, period, delay_steps, task_axes, omega, ki)
    lines = []
    for name, response in curves:
        (line,) = ax.plot(response.real, response.imag, label=name)
        lines.append(line)
        lines += ax.plot(response.real, -response.imag, linestyle="--", color=line.get_color())
    lines += ax.plot([-1.0], [0.0], marker="+", color="r", markersize=12, linestyle="none")
    ax.set_xlim(-radius, radius)
    ax.set_ylim(-radius, radius)
    ax.set_aspect("equal")
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.legend(loc="best")
    return lines


def plot_pole_map(analysis: Mapping[str, Any], path: Path) -> Path:
    """s-plane (Eq. 13 and the linearised loop at the scenario's k) and z-plane poles."""
    plt = pyplot()
    fig, (ax_s, ax_z, ax_zoom) = plt.subplots(1, 3, figsize=(15.0, 5.0))
    everything = []
    for name in AXIS_NAMES:
        p = _complex(analysis["error_poles"][name])
        everything.append(p)
        ax_s.plot(p.real, p.imag, "o", ms=7, mfc="none", label=f"Eq. 13 {name}")
    model_error = analysis["model_error"]
    coupled = _complex(model_error["coupled_eigenvalues"])
    everything.append(coupled)
    ax_s.plot(
        coupled.real,
        coupled.imag,
        "kx",
        ms=7,
        label=f"linearised loop, k = {model_error['hydro_scale']:g}",
    )
    s_all = np.concatenate(everything)
    # Double poles of a numerically linearised matrix split by ~1e-4: keep the
    # imaginary axis on the scale of the real parts so they read as real.
    im_half = max(float(np.max(np.abs(s_all.imag))), 0.3 * float(np.max(np.abs(s_all.real))))
    ax_s.set_ylim(-1.1 * im_half, 1.1 * im_half)
    ax_s.axvline(0.0, color="0.4", lw=0.8)
    ax_s.set_xlabel("Re s (1/s)")
    ax_s.set_ylabel("Im s (rad/s)")
    ax_s.set_title("continuous closed loop")
    ax_s.grid(True, alpha=0.3)
    ax_s.legend(fontsize=7, loc="best")

    loop = analysis["linearised_plant_loop"]
    z = _complex(loop["poles"])
    groups = loop["pole_groups"]
    kp, kv = _gains(analysis)
    ki = _integral_gains(analysis)
    h = float(analysis["period_s"])
    ideal = {
        i: sampled_closed_loop(kp[i], kv[i], h, 0, ki[i]).poles()
        for i in _distinct_axes(kp, kv, ki)
    }
    for ax in (ax_z, ax_zoom):
        for group, color in _GROUP_COLORS.items():
            sel = np.array([g == group for g in groups])
            if np.any(sel):
                ax.plot(
                    z[sel].real,
                    z[sel].imag,
                    "o",
                    color=color,
                    ms=6,
                    label=f"plant loop, {group} modes",
                )
        for i, p in ideal.items():
            ax.plot(
                p.real,
                p.imag,
                "+",
                ms=10,
                label=f"double integrator ({AXIS_NAMES[i]}: Kp={kp[i]:g}, Kv={kv[i]:g}"
                + (f", Ki={ki[i]:g})" if ki[i] > 0.0 else ")"),
            )
        _unit_circle(ax)
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
        ax.grid(True, alpha=0.3)
    ax_z.set_title(f"sampled loop, h = {h:g} s (max |z| = {loop['spectral_radius']['all']:.4f})")
    ax_z.legend(fontsize=7, loc="best")
    xlim, ylim = _zoom_limits(np.concatenate([z, *ideal.values()]))
    ax_zoom.set_xlim(*xlim)
    ax_zoom.set_ylim(*ylim)
    ax_zoom.set_aspect("equal", adjustable="box")
    ax_zoom.set_title("zoom on the poles")
    fig.suptitle(f"{analysis['scenario']}: closed-loop poles")
    return _save(fig, path)


def plot_margins(analysis: Mapping[str, Any], path: Path) -> Path:
    """Bode and Nyquist plots of the sampled loop broken at the plant input."""
    plt = pyplot()
    kp, kv = _gains(analysis)
    ki = _integral_gains(analysis)
    h = float(analysis["period_s"])
    axes_idx = _distinct_axes(kp, kv, ki)
    fig = plt.figure(figsize=(12.0, 6.0))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.4, 1.0))
    ax_mag = fig.add_subplot(grid[0, 0])
    ax_phase = fig.add_subplot(grid[1, 0], sharex=ax_mag)
    ax_nyq = fig.add_subplot(grid[:, 1])
    plot_bode((ax_mag, ax_phase), kp, kv, period=h, task_axes=axes_idx, ki=ki)
    plot_nyquist(ax_nyq, kp, kv, period=h, task_axes=axes_idx, radius=3.0, ki=ki)
    lines = []
    for i in axes_idx:
        m = analysis["margins"][AXIS_NAMES[i]]
        gm = "inf" if m["gain_margin"] is None else f"{m['gain_margin']:.3g}"
        if m.get("lower_gain_margin") is not None:
            gm += f" (down to {m['lower_gain_margin']:.3g})"
        lines.append(
            f"{AXIS_NAMES[i]}: GM {gm}, PM {m['phase_margin_deg']:.1f} deg "
            f"at {m['crossover_rad_s']:.3g} rad/s"
        )
    ax_mag.set_title("; ".join(lines), fontsize=8)
    ax_mag.grid(True, alpha=0.3)
    ax_phase.grid(True, alpha=0.3)
    ax_nyq.grid(True, alpha=0.3)
    ax_nyq.set_title("Nyquist (solid: w > 0)")
    fig.suptitle(
        f"{analysis['scenario']}: loop broken at the plant input, h = {h:g} s (ZOH); "
        "axes with equal gains are drawn once"
    )
    return _save(fig, path)


def plot_root_locus(analysis: Mapping[str, Any], path: Path) -> Path:
    """Eigenvalues of the linearised loop as k sweeps, and the sampled loop's radius."""
    plt = pyplot()
    sweep = analysis["sweeps"]["factor"]
    ks = np.asarray(sweep["hydro_scale"])
    fig, (ax_s, ax_r) = plt.subplots(1, 2, figsize=(12.0, 5.0))
    eig = np.array([_complex(row) for row in sweep["continuous_eigenvalues"]])
    scatter = ax_s.scatter(
        eig.real.ravel(), eig.imag.ravel(), c=np.repeat(ks, eig.shape[1]), s=10, cmap="viridis"
    )
    fig.colorbar(scatter, ax=ax_s, label="model-error factor k")
    ax_s.axvline(0.0, color="0.4", lw=0.8)
    ax_s.set_xlabel("Re s (1/s)")
    ax_s.set_ylabel("Im s (rad/s)")
    ax_s.set_title("continuous linearised loop: eigenvalues vs k")
    ax_s.grid(True, alpha=0.3)
    for group, color in _GROUP_COLORS.items():
        ax_r.plot(ks, sweep["sampled_spectral_radius"][group], color=color, label=f"{group} modes")
    ax_r.axhline(1.0, color="0.4", lw=0.8)
    for bound in analysis["bounds"]:
        if bound["kind"] == "critical_model_factor" and bound["value"] is not None:
            style = ":" if bound["model"] == "continuous_linearisation" else "-."
            ax_r.axvline(
                bound["value"],
                color=_GROUP_COLORS[bound["group"]],
                ls=style,
                lw=1.0,
                label=f"{bound['group']} k = {bound['value']:.4g} ({bound['model']})",
            )
    ax_r.set_xlabel("model-error factor k")
    ax_r.set_ylabel("spectral radius")
    h = analysis["linearised_plant_loop"]["period_s"]
    ax_r.set_title(f"sampled plant loop at h = {h:g} s")
    ax_r.grid(True, alpha=0.3)
    ax_r.legend(fontsize=7, loc="best")
    fig.suptitle(f"{analysis['scenario']}: model error on M_A, C_A, D (root locus in k)")
    return _save(fig, path)


def plot_period_sweep(analysis: Mapping[str, Any], path: Path) -> Path:
    """Spectral radius against the control period, double integrator vs linearised plant."""
    plt = pyplot()
    sweep = analysis["sweeps"]["period"]
    h = np.asarray(sweep["period_s"])
    fig, ax = plt.subplots(figsize=(8.5, 5.0))
    for model, style in _MODEL_STYLES.items():
        for group, color in _GROUP_COLORS.items():
            ax.semilogx(h, sweep[model][group], color=color, ls=style, label=f"{group}, {model}")
    for bound in analysis["bounds"]:
        if bound["kind"] == "max_period_no_delay" and bound["value"] is not None:
            ax.axvline(
                bound["value"],
                color=_GROUP_COLORS[bound["group"]],
                ls=_MODEL_STYLES[bound["model"]],
                lw=0.8,
                alpha=0.7,
            )
    ax.axhline(1.0, color="0.4", lw=0.8)
    ax.axvline(analysis["period_s"], color="k", ls=":", lw=1.0, label="scenario period")
    ax.set_xlabel("control period h (s)")
    ax.set_ylabel("spectral radius (no delay)")
    ax.set_ylim(0.0, 3.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{analysis['scenario']}: sampled-data stability, exact model (k = 1)")
    return _save(fig, path)


def plot_confirmations(analysis: Mapping[str, Any], path: Path) -> Path:
    """Error norm over its initial value in each confirmation run, inside and outside."""
    plt = pyplot()
    items = analysis["confirmations"]
    cols = 2
    rows = max(1, math.ceil(len(items) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(11.0, 3.0 * rows), squeeze=False)
    for ax, c in zip(axes.ravel(), items, strict=False):
        for key, color in (("inside_run", "C2"), ("outside_run", "C3")):
            run = c[key]
            ratio = np.array([np.nan if r is None else r for r in run["trace_ratio"]], dtype=float)
            label = f"{key.split('_')[0]} {run['value']:.4g}: {run['verdict']}"
            ax.semilogy(run["trace_t_s"], ratio, color=color, label=label)
        ax.axhline(10.0, color="0.4", ls="--", lw=0.8)
        ax.axhline(0.5, color="0.4", ls=":", lw=0.8)
        verdict = "confirmed" if c["confirmed"] else "not confirmed"
        ax.set_title(
            f"{c['bound']} {c['group']} ({c['model']}) = {c['value']:.4g}: {verdict}", fontsize=8
        )
        ax.set_xlabel("time (s)")
        ax.set_ylabel("error norm / initial")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    for ax in axes.ravel()[len(items) :]:
        ax.set_visible(False)
    fig.suptitle(f"{analysis['scenario']}: co-simulation just inside and just outside each bound")
    return _save(fig, path)


def write_analysis_figures(analysis: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Every analysis figure into ``out_dir`` (the confirmations only if there are any)."""
    out_dir = Path(out_dir)
    paths = [
        plot_pole_map(analysis, out_dir / ANALYSIS_FIGURES["poles"]),
        plot_margins(analysis, out_dir / ANALYSIS_FIGURES["margins"]),
        plot_root_locus(analysis, out_dir / ANALYSIS_FIGURES["root_locus"]),
        plot_period_sweep(analysis, out_dir / ANALYSIS_FIGURES["period_sweep"]),
    ]
    if analysis["confirmations"]:
        paths.append(plot_confirmations(analysis, out_dir / ANALYSIS_FIGURES["confirmations"]))
    return paths
