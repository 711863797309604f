"""Linear analysis of the task-space error dynamics (Eq. 13) with python-control (SPEC sec. 5-6)."""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

import control
import numpy as np

from .angles import wrap_angle
from .dynamics import OdinModel
from .errors import ConfigurationError
from .kinematics import check_pitch, kinematics_matrix, kinematics_matrix_dot
from .parameters import AXIS_NAMES, N_DOF, N_THRUSTERS, OdinParameters
from .reference_plant import plant_derivative

__all__ = [
    "DEFAULT_OPERATING_POINT",
    "DEFAULT_LINEARIZATION_STEP",
    "DEFAULT_MODEL_FACTOR_CAP",
    "error_dynamics",
    "error_poles",
    "natural_frequency_damping",
    "step_response_info",
    "sampled_closed_loop",
    "sampled_spectral_radius",
    "max_stable_period",
    "loop_transfer",
    "loop_margins",
    "plot_bode",
    "plot_nyquist",
    "linearize",
    "linearize_python_plant",
    "model_error_closed_loop",
    "model_error_eigenvalues",
    "model_error_axis_coefficients",
    "model_error_axis_poles",
    "critical_model_factor",
    "critical_model_factor_coupled",
    "critical_model_factor_closed_form",
    "analyze",
]

"""Names of the six task axes ``x = eta`` (S = I, m = 6)."""

DEFAULT_OPERATING_POINT = (0.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2.0)
"""Operating point ``eta0`` (NED m, rad): at rest, attitude ``[0, 0, 90 deg]`` (SPEC sec. 5)."""

DEFAULT_LINEARIZATION_STEP = 1e-6
"""Central-difference step (relative, see :func:`linearize`)."""

DEFAULT_MODEL_FACTOR_CAP = 100.0
"""Largest model-error factor ``k`` searched; a loop still stable there counts as +inf."""

_PERIOD_RTOL = 1e-9
_FACTOR_RTOL = 1e-6
_FACTOR_START = 1e-3  # first ``k - 1`` of the geometric scan for the critical factor
_FACTOR_SCAN_POINTS = 40
_PERIOD_SCAN_GROWTH = 1.25
_DC_ASYMPTOTE_FRACTION = 1e-3  # phase crossings below this * wn are the -180 deg DC asymptote
_MARGIN_GRID_POINTS = 500


# --------------------------------------------------------------------------- validation


def _as_axis_vector(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as 6 positive finite floats (a scalar is broadcast)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        msg = f"{name} must be 6 numbers (one per task axis) or one number, got {value!r}"
        raise ConfigurationError(msg) from None
    if arr.shape == ():
        arr = np.full(N_DOF, float(arr))
    if arr.shape != (N_DOF,):
        msg = f"{name} must hold {N_DOF} values (one per task axis), got shape {arr.shape}"
        raise ConfigurationError(msg)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        msg = f"{name} must be finite and > 0 on every axis, got {arr.tolist()}"
        raise ConfigurationError(msg)
    return arr


def _validate_gains(kp: Any, kv: Any) -> tuple[np.ndarray, np.ndarray]:
    return _as_axis_vector(kp, "Kp"), _as_axis_vector(kv, "Kv")


def _validate_positive(value: Any, name: str, unit: str) -> float:
    try:
        number = math.nan if isinstance(value, (str, bytes)) else float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0.0):
        msg = f"{name} must be a finite number > 0 {unit}, got {value!r}"
        raise ConfigurationError(msg)
    return number


def _validate_delay(delay_steps: Any) -> int:
    if isinstance(delay_steps, bool) or not isinstance(delay_steps, (int, np.integer)):
        msg = f"delay_steps must be an integer >= 0, got {delay_steps!r}"
        raise ConfigurationError(msg)
    if delay_steps < 0:
        msg = f"delay_steps must be >= 0, got {delay_steps!r}"
        raise ConfigurationError(msg)
    return int(delay_steps)


def _validate_operating_point(eta0: Any) -> np.ndarray:
    eta = np.asarray(DEFAULT_OPERATING_POINT if eta0 is None else eta0, dtype=float)
    if eta.shape != (N_DOF,) or not np.all(np.isfinite(eta)):
        msg = f"operating point eta0 must be 6 finite values (m, rad), got {eta0!r}"
        raise ConfigurationError(msg)
    check_pitch(float(eta[4]))
    return eta


def _ideal_thruster_params(params: OdinParameters | None) -> OdinParameters:
    """The parameters with ``thrust_tau = 0``: the model-error analysis uses ideal thrusters."""
    p = params or OdinParameters()
    if p.thrust_tau != 0.0:
        p = dataclasses.replace(p, thrust_tau=0.0)
    return p


# --------------------------------------------------------------------------- Eq. 13


def error_dynamics(kp: Any, kv: Any) -> list[control.StateSpace]:
    """Ideal closed loop of each task axis under Eq. 12 with an exact model.

    Each system has the state ``[x, x_dot]`` of one axis, the set-point ``x_d``
    (``x_dot_d = x_ddot_d = 0``) as input and ``x`` as output:
    ``A = [[0, 1], [-Kp, -Kv]]``, ``B = [0, Kp]^T``, ``C = [1, 0]``. Its
    homogeneous part is Eq. 13, ``e_ddot + Kv e_dot + Kp e = 0`` with
    ``e = x_d - x``; a unit step of the input is a unit set-point change, so
    :func:`control.step_info` gives the error's rise and settling times.

    Parameters
    ----------
    kp, kv : array_like
        Proportional (1/s^2) and derivative (1/s) gains, 6 values or one scalar.

    Returns
    -------
    list of control.StateSpace
        One continuous-time SISO system per axis of :data:`AXIS_NAMES`.
    """
    kp, kv = _validate_gains(kp, kv)
    return [
        control.ss([[0.0, 1.0], [-p, -v]], [[0.0], [p]], [[1.0, 0.0]], [[0.0]], name=axis)
        for axis, p, v in zip(AXIS_NAMES, kp, kv, strict=True)
    ]


def error_poles(kp: Any, kv: Any) -> np.ndarray:
    """Poles (1/s) of Eq. 13 per axis, the roots of ``s^2 + Kv s + Kp``.

    Returns
    -------
    ndarray of complex, shape (6, 2)
        Per axis, sorted by real part then imaginary part.
    """
    return np.array([np.sort_complex(sys.poles()) for sys in error_dynamics(kp, kv)])


def natural_frequency_damping(kp: Any, kv: Any) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequency (rad/s) and damping ratio of Eq. 13 per axis.

    Computed with :func:`control.damp`; they equal ``sqrt(Kp)`` and
    ``Kv / (2 sqrt(Kp))``.

    Returns
    -------
    wn, zeta : ndarray, shape (6,)
    """
    wn = np.empty(N_DOF)
    zeta = np.empty(N_DOF)
    for i, sys in enumerate(error_dynamics(kp, kv)):
        w, z, _ = control.damp(sys, doprint=False)
        # Overdamped axes have two real poles: report the pair's sqrt(Kp) and
        # Kv / (2 sqrt(Kp)) from the characteristic polynomial they share.
        wn[i] = math.sqrt(float(np.prod(w)))
        zeta[i] = float(np.sum(w * z)) / (2.0 * wn[i])
    return wn, zeta


def step_response_info(kp: Any, kv: Any) -> list[dict[str, float]]:
    """Set-point step response of each axis, from :func:`control.step_info`.

    Returns
    -------
    list of dict
        Per axis: ``rise_time_s`` (10 % to 90 %), ``settling_time_s`` (2 %),
        ``overshoot_percent``, ``peak_time_s``.
    """
    out = []
    for sys in error_dynamics(kp, kv):
        info = control.step_info(sys)
        out.append(
            {
                "rise_time_s": float(info["RiseTime"]),
                "settling_time_s": float(info["SettlingTime"]),
                "overshoot_percent": float(info["Overshoot"]),
                "peak_time_s": float(info["PeakTime"]),
            }
        )
    return out


# --------------------------------------------------------------------------- sampled data


def _double_integrator() -> control.StateSpace:
    """One axis of the exactly linearised plant, ``x_ddot = a``; outputs ``[x, x_dot]``."""
    return control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), np.zeros((2, 1)))


def _unit_delay(steps: int, period: float) -> control.StateSpace:
    """A delay of ``steps`` samples (a shift register) as a discrete SISO system."""
    if steps == 0:
        return control.ss([], [], [], [[1.0]], dt=period)
    a = np.eye(steps, k=-1)
    b = np.zeros((steps, 1))
    b[0, 0] = 1.0
    c = np.zeros((1, steps))
    c[0, -1] = 1.0
    return control.ss(a, b, c, [[0.0]], dt=period)


def _feedback_gain(kp: float, kv: float, period: float | None) -> control.StateSpace:
    """The PD law on one axis, ``a = [Kp, Kv] [x, x_dot]`` (used in negative feedback)."""
    return control.ss([], [], [], [[kp, kv]], dt=period)


def sampled_closed_loop(
    kp: float, kv: float, period: float, delay_steps: int = 0
) -> control.StateSpace:
    """Discrete closed loop of one task axis at control period ``period``.

    The plant is the double integrator ``x_ddot = a`` (what the exact-model
    linearisation leaves of each axis) behind a zero-order hold,
    discretised with :func:`control.c2d`; the controller samples ``x`` and
    ``x_dot`` and commands ``a = -Kp x - Kv x_dot`` (Eq. 12 about a constant
    set-point) after ``delay_steps`` whole periods.

    Parameters
    ----------
    kp, kv : float
        Gains of the axis (1/s^2, 1/s).
    period : float
        Control period h (s).
    delay_steps : int, optional
        Steps of measurement delay (0: the command computed from the sample at
        ``t_k`` is applied over ``[t_k, t_k + h)``).

    Returns
    -------
    control.StateSpace
        Discrete-time autonomous loop (input: an additive acceleration
        command, output ``[x, x_dot]``), ``2 + delay_steps`` states.
    """
    kp = _validate_positive(kp, "Kp", "(1/s^2)")
    kv = _validate_positive(kv, "Kv", "(1/s)")
    period = _validate_positive(period, "control period", "(s)")
    delay_steps = _validate_delay(delay_steps)
    plant = control.c2d(_double_integrator(), period, method="zoh")
    controller = control.series(_feedback_gain(kp, kv, period), _unit_delay(delay_steps, period))
    return control.feedback(plant, controller, sign=-1)


@functools.lru_cache(maxsize=4096)
def _spectral_radius(kp: float, kv: float, period: float, delay_steps: int) -> float:
    poles = sampled_closed_loop(kp, kv, period, delay_steps).poles()
    return float(np.max(np.abs(poles)))


def sampled_spectral_radius(kp: float, kv: float, period: float, delay_steps: int = 0) -> float:
    """Largest pole modulus of :func:`sampled_closed_loop`; the loop is stable below 1."""
    return _spectral_radius(float(kp), float(kv), float(period), _validate_delay(delay_steps))


@functools.lru_cache(maxsize=256)
def _max_stable_period_axis(kp: float, kv: float, delay_steps: int) -> float:
    # Scan upward from a period far inside the stable region (the loop tends to
    # the continuous one as h -> 0) until the spectral radius reaches 1, then
    # bisect between the last stable and the first unstable period.
    h = 1e-3 / max(math.sqrt(kp), kv)
    if _spectral_radius(kp, kv, h, delay_steps) >= 1.0:
        msg = f"sampled loop (Kp={kp}, Kv={kv}) is unstable even at h = {h:.3g} s"
        raise ConfigurationError(msg)
    lo = h
    hi = h * _PERIOD_SCAN_GROWTH
    while _spectral_radius(kp, kv, hi, delay_steps) < 1.0:
        lo, hi = hi, hi * _PERIOD_SCAN_GROWTH
        if hi > 1e6:
            return math.inf
    while hi - lo > _PERIOD_RTOL * hi:
        mid = 0.5 * (lo + hi)
        if _spectral_radius(kp, kv, mid, delay_steps) < 1.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def max_stable_period(kp: Any, kv: Any, delay_steps: int = 0) -> np.ndarray:
    """Largest control period (s) per axis for which the sampled loop is stable.

    The first period, growing from 0, at which the spectral radius of
    :func:`sampled_closed_loop` reaches 1, found by a geometric scan
    (factor 1.25) and bisection to a relative tolerance of 1e-9. Without delay
    this is ``min(2 / Kv, 2 Kv / Kp)`` (Jury's test on the loop's quadratic),
    0.5 s for ``Kp = Kv = 4`` (SPEC sec. 6).

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    delay_steps : int, optional
        Steps of measurement delay.

    Returns
    -------
    ndarray, shape (6,)
    """
    kp, kv = _validate_gains(kp, kv)
    delay_steps = _validate_delay(delay_steps)
    pairs = zip(kp, kv, strict=True)
    return np.array([_max_stable_period_axis(float(p), float(v), delay_steps) for p, v in pairs])


# --------------------------------------------------------------------------- loop margins


def loop_transfer(
    kp: float, kv: float, period: float | None = None, delay_steps: int = 0
) -> control.StateSpace:
    """Loop transfer of one axis broken at the plant input.

    ``L = K P`` with ``P`` the double integrator (outputs ``x``, ``x_dot``) and
    ``K = [Kp, Kv]``, in the negative-feedback convention of
    :func:`control.stability_margins`: ``L(s) = (Kp + Kv s) / s^2``
    continuous, or its zero-order-hold discretisation at ``period`` followed
    by ``delay_steps`` samples of delay.

    Parameters
    ----------
    kp, kv : float
        Gains (1/s^2, 1/s).
    period : float, optional
        Control period (s); None for the continuous-time loop.
    delay_steps : int, optional
        Steps of delay (discrete loop only).
    """
    kp = _validate_positive(kp, "Kp", "(1/s^2)")
    kv = _validate_positive(kv, "Kv", "(1/s)")
    delay_steps = _validate_delay(delay_steps)
    plant = _double_integrator()
    if period is None:
        if delay_steps:
            msg = "delay_steps needs a control period (the delay is whole samples)"
            raise ConfigurationError(msg)
        return control.series(plant, _feedback_gain(kp, kv, None))
    period = _validate_positive(period, "control period", "(s)")
    plant_d = control.c2d(plant, period, method="zoh")
    return control.series(plant_d, _feedback_gain(kp, kv, period), _unit_delay(delay_steps, period))


def _finite_or_inf(value: Any) -> float:
    value = float(value)
    return value if math.isfinite(value) else math.inf


def _evaluate_siso(sys: control.StateSpace, points: np.ndarray) -> np.ndarray:
    """``C (p I - A)^-1 B + D`` of a SISO system at each complex point, batched."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    points = np.asarray(points, dtype=complex).ravel()
    if a.size == 0:
        return np.full(points.shape, complex(d[0, 0]))
    eye = np.eye(a.shape[0])
    resolvent = points[:, None, None] * eye - a
    x = np.linalg.solve(resolvent, np.broadcast_to(b, (points.size, *b.shape)))
    return (c @ x)[:, 0, 0] + d[0, 0]


def _discrete_response_data(
    loop: control.StateSpace, kp: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(|L|, phase deg, omega)`` of a discrete loop on a dense grid below Nyquist."""
    w_nyquist = math.pi / loop.dt
    w_lo = min(_DC_ASYMPTOTE_FRACTION * math.sqrt(kp), 1e-3 * w_nyquist)
    omega = np.geomspace(w_lo, (1.0 - 1e-6) * w_nyquist, _MARGIN_GRID_POINTS)
    response = _evaluate_siso(loop, np.exp(1j * omega * loop.dt))
    return np.abs(response), np.degrees(np.unwrap(np.angle(response))), omega


@functools.lru_cache(maxsize=1024)
def _axis_margins(kp: float, kv: float, period: float | None, delay_steps: int) -> dict:
    loop = loop_transfer(kp, kv, period, delay_steps)
    # For a discrete loop the 'poly' method is ill-conditioned at the double
    # integrator's double pole z = 1 once h sqrt(Kp) is small (spurious
    # crossings, or a UserWarning and a coarse fallback): stability_margins
    # gets the loop's exact frequency response on a dense grid instead.
    discrete = loop.isdtime(strict=True)
    sysdata = _discrete_response_data(loop, kp) if discrete else loop
    with np.errstate(all="ignore"):
        gm, pm, sm, wpc, wgc, _ = control.stability_margins(
            sysdata, epsw=_DC_ASYMPTOTE_FRACTION * math.sqrt(kp)
        )
    gm = _finite_or_inf(gm) if gm is not None else math.inf
    wpc = float(wpc) if wpc is not None and math.isfinite(float(wpc)) else math.nan
    if discrete:
        # The grid stops short of the Nyquist frequency: a loop whose phase
        # is -180 deg exactly there (z = -1, as for the double integrator
        # under ZOH without delay) has its gain margin at z = -1.
        # The same end point bounds the least distance to -1.
        at_nyquist = complex(_evaluate_siso(loop, np.array([-1.0]))[0])
        if at_nyquist.real < 0.0 and abs(at_nyquist.imag) <= 1e-9 * abs(at_nyquist):
            gm_nyquist = 1.0 / abs(at_nyquist)
            if gm_nyquist < gm:
                gm, wpc = gm_nyquist, math.pi / loop.dt
        sm = min(float(sm), abs(1.0 + at_nyquist))
    else:
        # |1 + L| tends to |1 + D| at infinite frequency; when that limit is
        # the infimum stability_margins finds no minimum and returns inf.
        sm = min(float(sm), abs(1.0 + float(np.asarray(loop.D)[0, 0])))
    pm = float(pm)
    wgc = float(wgc)
    delay_margin = math.radians(pm) / wgc if wgc > 0.0 and math.isfinite(pm) else math.nan
    return {
        "gain_margin": gm,
        "gain_margin_db": 20.0 * math.log10(gm) if math.isfinite(gm) else math.inf,
        "phase_margin_deg": pm,
        "crossover_rad_s": wgc,
        "phase_crossover_rad_s": wpc,
        "stability_margin": float(sm),
        "delay_margin_s": delay_margin,
    }


def loop_margins(
    kp: Any, kv: Any, period: float | None = None, delay_steps: int = 0
) -> list[dict[str, float]]:
    """Gain and phase margins of each axis's loop broken at the plant input.

    From :func:`control.stability_margins` on :func:`loop_transfer`. Phase
    crossings below ``1e-3 sqrt(Kp)`` rad/s are excluded (``epsw``): they are
    the double integrator's -180 deg asymptote at DC, not a margin. For a
    discrete loop the Nyquist frequency is checked too (see the code).

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    period : float, optional
        Control period (s); None for the continuous loop, whose gain margin
        is infinite.
    delay_steps : int, optional
        Steps of delay in the discrete loop.

    Returns
    -------
    list of dict
        Per axis: ``gain_margin`` (absolute, inf when none), ``gain_margin_db``,
        ``phase_margin_deg``, ``crossover_rad_s`` (gain crossover, where the
        phase margin is read), ``phase_crossover_rad_s`` (NaN when none),
        ``stability_margin`` (least distance of the Nyquist curve to -1) and
        ``delay_margin_s`` (phase margin / crossover).
    """
    kp, kv = _validate_gains(kp, kv)
    delay_steps = _validate_delay(delay_steps)
    if period is not None:
        period = _validate_positive(period, "control period", "(s)")
    return [
        dict(_axis_margins(float(p), float(v), period, delay_steps))
        for p, v in zip(kp, kv, strict=True)
    ]


def _frequency_grid(kp: np.ndarray, kv: np.ndarray, period: float | None) -> np.ndarray:
    w_lo = 1e-2 * float(np.min(np.sqrt(kp)))
    w_hi = 1e2 * float(np.max(np.concatenate([np.sqrt(kp), kv])))
    if period is not None:
        w_hi = math.pi / period
    return np.logspace(math.log10(w_lo), math.log10(w_hi), 600)


def _loop_responses(
    kp: Any,
    kv: Any,
    period: float | None,
    delay_steps: int,
    axes: Sequence[int] | None,
    omega: np.ndarray | None,
) -> tuple[np.ndarray, list[tuple[str, np.ndarray]]]:
    kp, kv = _validate_gains(kp, kv)
    if period is not None:
        period = _validate_positive(period, "control period", "(s)")
    w = _frequency_grid(kp, kv, period) if omega is None else np.asarray(omega, dtype=float)
    selected = range(N_DOF) if axes is None else axes
    curves = []
    for i in selected:
        loop = loop_transfer(kp[i], kv[i], period, delay_steps)
        z = 1j * w if period is None else np.exp(1j * w * period)
        curves.append((AXIS_NAMES[i], _evaluate_siso(loop, z)))
    return w, curves


def plot_bode(
    axes: Sequence[Any],
    kp: Any,
    kv: Any,
    period: float | None = None,
    delay_steps: int = 0,
    task_axes: Sequence[int] | None = None,
    omega: np.ndarray | None = None,
) -> list[Any]:
    """Draw the Bode plot of each axis's loop transfer on two matplotlib Axes.

    Parameters
    ----------
    axes : pair of matplotlib.axes.Axes
        Magnitude (dB) and phase (deg) axes, frequency in rad/s.
    kp, kv, period, delay_steps
        As in :func:`loop_transfer`.
    task_axes : sequence of int, optional
        Indices into :data:`AXIS_NAMES` to draw; all six by default.
    omega : ndarray, optional
        Frequencies (rad/s); by default 600 points from ``0.01 min(wn)`` to
        ``100 max(wn, Kv)`` (continuous) or the Nyquist frequency (discrete).

    Returns
    -------
    list of matplotlib.lines.Line2D
        The magnitude and phase lines, in drawing order.
    """
    if len(axes) != 2:
        msg = f"plot_bode needs two Axes (magnitude, phase), got {len(axes)}"
        raise ConfigurationError(msg)
    ax_mag, ax_phase = axes
    w, curves = _loop_responses(kp, kv, period, delay_steps, task_axes, omega)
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
) -> list[Any]:
    """Draw the Nyquist curve of each axis's loop transfer on a matplotlib Axes.

    The positive-frequency branch is solid, its mirror dashed; the critical
    point -1 is marked. Points farther than ``radius`` from the origin are
    clipped to the view (the double integrator's curve starts at infinity).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes (real and imaginary part of L).
    kp, kv, period, delay_steps, task_axes, omega
        As in :func:`plot_bode`.
    radius : float, optional
        Half-width of the view around the origin.

    Returns
    -------
    list of matplotlib.lines.Line2D
    """
    radius = _validate_positive(radius, "radius", "")
    w, curves = _loop_responses(kp, kv, period, delay_steps, task_axes, omega)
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


# --------------------------------------------------------------------------- linearisation


def linearize(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x0: Any,
    u0: Any,
    step: float = DEFAULT_LINEARIZATION_STEP,
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians of ``y = f(x, u)`` at ``(x0, u0)`` by central differences.

    Column ``j`` of ``A`` is ``(f(x0 + h_j e_j, u0) - f(x0 - h_j e_j, u0)) / (2 h_j)``
    with ``h_j = step * max(1, |x0_j|)``, and likewise for ``B``. The
    truncation error is ``O(h^2)``; the default 1e-6 balances it against
    round-off for O(1) states in SI units. ``f`` is called ``1 + 2 (n + m)``
    times and need not be smooth away from the operating point (the
    ``|nu| nu`` damping is fine). For a vector field ``x_dot = f(x, u)``
    (``p = n``) this is the state-space pair ``(A, B)``; for an output or a
    control law it is the pair of feedthrough gains.

    Parameters
    ----------
    f : callable
        ``f(x, u) -> ndarray (p,)``.
    x0 : array_like, shape (n,)
        State (or first argument) at the operating point.
    u0 : array_like, shape (m,)
        Input (or second argument) at the operating point; may be empty.
    step : float, optional
        Relative perturbation.

    Returns
    -------
    A : ndarray, shape (p, n)
    B : ndarray, shape (p, m)

    Raises
    ------
    ConfigurationError
        If ``step`` is not positive, or ``f`` returns a value of changing
        shape or a non-finite value.
    """
    step = _validate_positive(step, "linearisation step", "")
    x0 = np.array(x0, dtype=float).ravel()
    u0 = np.array(u0, dtype=float).ravel()
    n, m = x0.size, u0.size
    y0 = np.asarray(f(x0, u0), dtype=float)
    if y0.ndim != 1 or not np.all(np.isfinite(y0)):
        msg = f"f(x0, u0) must return a 1-D array of finite values, got {y0!r}"
        raise ConfigurationError(msg)
    p = y0.size

    def evaluate(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        value = np.asarray(f(x, u), dtype=float)
        if value.shape != (p,) or not np.all(np.isfinite(value)):
            msg = f"f(x, u) must return {p} finite values near the operating point, got {value!r}"
            raise ConfigurationError(msg)
        return value

    a = np.empty((p, n))
    b = np.empty((p, m))
    for j in range(n):
        h = step * max(1.0, abs(x0[j]))
        dx = np.zeros(n)
        dx[j] = h
        a[:, j] = (evaluate(x0 + dx, u0) - evaluate(x0 - dx, u0)) / (2.0 * h)
    for j in range(m):
        h = step * max(1.0, abs(u0[j]))
        du = np.zeros(m)
        du[j] = h
        b[:, j] = (evaluate(x0, u0 + du) - evaluate(x0, u0 - du)) / (2.0 * h)
    return a, b


def linearize_python_plant(
    eta0: Any,
    nu0: Any,
    thrust0: Any,
    params: OdinParameters | None = None,
    step: float = DEFAULT_LINEARIZATION_STEP,
) -> control.StateSpace:
    """Linearise the Python ODIN plant (true model, healthy thrusters).

    The vector field is :func:`ftc_component.reference_plant.plant_derivative`
    (the one the :class:`~ftc_component.reference_plant.ReferencePlant`
    integrates, saturation included), differentiated by :func:`linearize`.
    Keep ``thrust0`` inside ``+-thrust_max``: the clip is not differentiable
    at the limit.

    Parameters
    ----------
    eta0 : array_like, shape (6,)
        Pose (NED m, rad).
    nu0 : array_like, shape (6,)
        Body velocity (m/s, rad/s).
    thrust0 : array_like, shape (8,)
        Commanded thruster forces (N).
    params : OdinParameters, optional
        Plant parameters. With ``thrust_tau > 0`` the 8 thruster efforts are
        states too, at equilibrium with ``thrust0``.
    step : float, optional
        Relative central-difference step.

    Returns
    -------
    control.StateSpace
        States ``[eta, nu]`` (12, plus 8 efforts with a lag), inputs the 8
        commanded forces (N), outputs ``[eta, nu]`` (12), ``D = 0``.

    Raises
    ------
    KinematicSingularityError
        If ``|theta0|`` is at the Euler singularity.
    ConfigurationError
        On wrong shapes or non-finite values.
    """
    params = params or OdinParameters()
    eta0 = np.asarray(eta0, dtype=float)
    nu0 = np.asarray(nu0, dtype=float)
    thrust0 = np.asarray(thrust0, dtype=float)
    for name, value, size in (("eta0", eta0, N_DOF), ("nu0", nu0, N_DOF)):
        if value.shape != (size,) or not np.all(np.isfinite(value)):
            msg = f"{name} must be {size} finite values, got {value.tolist()}"
            raise ConfigurationError(msg)
    if thrust0.shape != (N_THRUSTERS,) or not np.all(np.isfinite(thrust0)):
        msg = f"thrust0 must be {N_THRUSTERS} finite forces (N), got {thrust0.tolist()}"
        raise ConfigurationError(msg)
    check_pitch(float(eta0[4]))
    model = OdinModel(params)
    fault = np.zeros(N_THRUSTERS, dtype=np.int64)
    efficiency = np.ones(N_THRUSTERS)
    parts = [eta0, nu0]
    if params.thrust_tau > 0.0:
        parts.append(np.clip(thrust0, -params.thrust_max, params.thrust_max))
    x0 = np.concatenate(parts)

    def field(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return plant_derivative(x, u, fault, efficiency, model)

    a, b = linearize(field, x0, thrust0, step)
    c = np.zeros((2 * N_DOF, x0.size))
    c[:, : 2 * N_DOF] = np.eye(2 * N_DOF)
    d = np.zeros((2 * N_DOF, N_THRUSTERS))
    return control.ss(a, b, c, d, name="odin_plant")


# --------------------------------------------------------------------------- model error


def _task_space_thrust(
    y: np.ndarray, x_d: np.ndarray, kp: np.ndarray, kv: np.ndarray, model: OdinModel
) -> np.ndarray:
    """Eq. 12 (``Psi = I``, S = I) for a constant set-point ``x_d``, with ``model``.

    ``F = mu^T (mu mu^T)^-1 [-beta + Kv (0 - x_dot) + Kp (x_d - x)]`` with
    ``mu = B M^-1 E`` and ``beta = B_dot nu - B M^-1 zeta`` of the controller's
    model; angle errors wrapped to (-pi, pi].
    """
    eta, nu = y[:N_DOF], y[N_DOF : 2 * N_DOF]
    b = kinematics_matrix(eta)
    b_dot = kinematics_matrix_dot(eta, nu)
    b_minv = b @ model.mass_inv
    mu = b_minv @ model.thruster_config
    beta = b_dot @ nu - b_minv @ model.nonlinear_forces(eta, nu)
    error = x_d - eta
    error[3:] = wrap_angle(error[3:])
    accel = kp * error - kv * (b @ nu)
    return mu.T @ np.linalg.solve(mu @ mu.T, accel - beta)


def model_error_closed_loop(
    kp: Any,
    kv: Any,
    hydro_scale: float,
    params: OdinParameters | None = None,
    eta0: Any = None,
    step: float = DEFAULT_LINEARIZATION_STEP,
) -> control.StateSpace:
    """Linearised closed loop of the true plant under Eq. 12 with a scaled model.

    The controller's model has ``M_A``, ``C_A`` and ``D`` multiplied by
    ``hydro_scale`` (k); the plant is exact. Both are linearised numerically
    (:func:`linearize`, central differences of relative step ``step``) about
    the vehicle at rest on a constant reference ``x_d = eta0``, where the
    controller's thrust balances the net weight. The plant comes from
    :func:`linearize_python_plant`, the controller's output ``F(y, x_d)`` is
    linearised into static gains and the loop is closed with
    :func:`control.feedback` (positive sign: the gains already carry theirs).
    Thrusters are ideal (``thrust_tau`` is set to 0), as in the paper.

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    hydro_scale : float
        Model-error factor k (> 0; 1 is the exact model, 1.25 Case 2).
    params : OdinParameters, optional
        The plant's (true) parameters.
    eta0 : array_like, optional
        Operating point (NED m, rad); :data:`DEFAULT_OPERATING_POINT` by default.
    step : float, optional
        Relative central-difference step.

    Returns
    -------
    control.StateSpace
        12 states ``[eta, nu]``, inputs: the set-point deviation (6, m and
        rad), outputs ``[eta, nu]``.
    """
    kp, kv = _validate_gains(kp, kv)
    k = _validate_positive(hydro_scale, "hydro_scale", "")
    eta0 = _validate_operating_point(eta0)
    params = _ideal_thruster_params(params)
    ctrl_model = OdinModel(params, hydro_scale=k)
    y0 = np.concatenate([eta0, np.zeros(N_DOF)])

    def controller(y: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        return _task_space_thrust(y, x_d, kp, kv, ctrl_model)

    thrust0 = controller(y0, eta0)
    plant = linearize_python_plant(eta0, np.zeros(N_DOF), thrust0, params, step)
    # linearize() treats its first argument as a state: here it is the
    # controller's measurement y, and the "input" is the set-point.
    gain_y, gain_r = linearize(controller, y0, eta0, step)
    closed = control.feedback(plant, control.ss([], [], [], gain_y), sign=1)
    return control.series(control.ss([], [], [], gain_r), closed)


def model_error_eigenvalues(
    kp: Any,
    kv: Any,
    factors: Any,
    params: OdinParameters | None = None,
    eta0: Any = None,
) -> np.ndarray:
    """Eigenvalues (1/s) of :func:`model_error_closed_loop` for each factor k.

    Returns
    -------
    ndarray of complex, shape (len(factors), 12)
        Each row sorted by real part (most stable first) then imaginary part.
    """
    factors = np.atleast_1d(np.asarray(factors, dtype=float))
    return np.array(
        [np.sort_complex(model_error_closed_loop(kp, kv, k, params, eta0).poles()) for k in factors]
    )


def _axis_blocks(a_cl: np.ndarray, eta0: np.ndarray) -> np.ndarray:
    """Per-axis 2x2 blocks of the closed loop in task coordinates ``[x - x0, x_dot]``.

    ``x_dot = B(eta0) nu`` at rest, so ``T = blockdiag(I, B(eta0))`` maps
    ``[deta, dnu]`` to ``[dx, dx_dot]``; block i is rows and columns
    ``(i, 6 + i)`` of ``T A T^-1``.
    """
    t = np.eye(2 * N_DOF)
    t[N_DOF:, N_DOF:] = kinematics_matrix(eta0)
    a_task = t @ a_cl[: 2 * N_DOF, : 2 * N_DOF] @ np.linalg.inv(t)
    blocks = np.empty((N_DOF, 2, 2))
    for i in range(N_DOF):
        rows = [i, N_DOF + i]
        blocks[i] = a_task[np.ix_(rows, rows)]
    return blocks


def model_error_axis_coefficients(
    kp: Any,
    kv: Any,
    hydro_scale: float,
    params: OdinParameters | None = None,
    eta0: Any = None,
) -> np.ndarray:
    """Per-axis characteristic polynomial ``s^2 + a1 s + a0`` of the linearised loop.

    Numerically from :func:`model_error_closed_loop`: the diagonal 2x2 block
    of each task axis in coordinates ``[x - x0, x_dot]`` (the cross-axis
    couplings, which come from ``zG`` between sway and roll and between surge
    and pitch, are left out; :func:`critical_model_factor_coupled` keeps them).

    Returns
    -------
    ndarray, shape (6, 2)
        ``[a1, a0]`` per axis: the effective ``Kv`` (1/s) and ``Kp`` (1/s^2).
    """
    eta0 = _validate_operating_point(eta0)
    closed = model_error_closed_loop(kp, kv, hydro_scale, params, eta0)
    blocks = _axis_blocks(np.asarray(closed.A), eta0)
    # block = [[0, 1], [-a0, -a1]]: trace = -a1, det = a0.
    return np.column_stack([-np.trace(blocks, axis1=1, axis2=2), np.linalg.det(blocks)])


def _closed_form_coefficients(
    kp: np.ndarray, kv: np.ndarray, k: float, params: OdinParameters
) -> np.ndarray:
    """``[a1, a0]`` per axis of the decoupled closed form (see the module's functions)."""
    mt = params.m + params.added_mass
    gain = (params.m + k * params.added_mass) / mt
    coeff = np.empty((N_DOF, 2))
    coeff[:3, 0] = gain * kv[:3] - (k - 1.0) * params.dt2 / mt
    coeff[:3, 1] = gain * kp[:3]
    coeff[3:, 0] = kv[3:] - (k - 1.0) * params.d2 / params.inertia
    coeff[3:, 1] = kp[3:]
    return coeff


def model_error_axis_poles(
    kp: Any, kv: Any, hydro_scale: float, params: OdinParameters | None = None
) -> np.ndarray:
    """Closed-form poles (1/s) of each axis with a model-error factor k.

    Decoupled axes at rest: translation
    ``(m + m_a) x_ddot = (m + k m_a) a + (k - 1) dt2 x_dot``, rotation
    ``I x_ddot = I a + (k - 1) d2 x_dot`` with ``a = -Kp x - Kv x_dot``
    (``M_RB``'s ``zG`` couplings and the quadratic terms, zero at rest, left
    out).

    Returns
    -------
    ndarray of complex, shape (6, 2)
    """
    kp, kv = _validate_gains(kp, kv)
    k = _validate_positive(hydro_scale, "hydro_scale", "")
    coeff = _closed_form_coefficients(kp, kv, k, params or OdinParameters())
    return np.array([np.sort_complex(np.roots([1.0, a1, a0])) for a1, a0 in coeff])


def critical_model_factor_closed_form(
    kp: Any, kv: Any, params: OdinParameters | None = None
) -> np.ndarray:
    """Closed-form critical factor k per axis (SPEC sec. 5).

    Rotation: ``1 + I Kv / d2``. Translation:
    ``(m Kv + dt2) / (dt2 - m_a Kv)`` when ``dt2 > m_a Kv``, else +inf (the
    over-estimated added mass raises the feedback gain faster than the
    over-estimated damping eats it).

    Returns
    -------
    ndarray, shape (6,)
    """
    kp, kv = _validate_gains(kp, kv)
    p = params or OdinParameters()
    out = np.empty(N_DOF)
    for i in range(3):
        denom = p.dt2 - p.added_mass * kv[i]
        out[i] = (p.m * kv[i] + p.dt2) / denom if denom > 0.0 else math.inf
    out[3:] = 1.0 + p.inertia * kv[3:] / p.d2 if p.d2 > 0.0 else math.inf
    return out


def _first_unstable_factor(is_stable: Callable[[float], bool], cap: float) -> float:
    """Smallest k in (1, cap] with ``is_stable(k)`` false; +inf if none on the scan.

    A geometric scan of ``k - 1`` from 1e-3 to ``cap - 1`` (40 points)
    brackets the first loss of stability, then bisection narrows it to a
    relative 1e-6.
    """
    if not is_stable(1.0):
        msg = "the closed loop is unstable with an exact model (k = 1): check the gains"
        raise ConfigurationError(msg)
    lo = 1.0
    hi = math.nan
    for dk in np.geomspace(_FACTOR_START, cap - 1.0, _FACTOR_SCAN_POINTS):
        k = 1.0 + float(dk)
        if not is_stable(k):
            hi = k
            break
        lo = k
    if math.isnan(hi):
        return math.inf
    while hi - lo > _FACTOR_RTOL * hi:
        mid = 0.5 * (lo + hi)
        if is_stable(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _validate_cap(cap: Any) -> float:
    cap = _validate_positive(cap, "model-factor cap", "")
    if cap <= 1.0 + _FACTOR_START:
        msg = f"model-factor cap must exceed {1.0 + _FACTOR_START}, got {cap!r}"
        raise ConfigurationError(msg)
    return cap


def critical_model_factor(
    kp: Any,
    kv: Any,
    params: OdinParameters | None = None,
    eta0: Any = None,
    cap: float = DEFAULT_MODEL_FACTOR_CAP,
) -> np.ndarray:
    """Critical model-error factor k per axis, from the numerical linearisation.

    For each axis, the smallest ``k >= 1`` at which the axis's block of the
    linearised closed loop (:func:`model_error_axis_coefficients`: the
    effective ``Kv`` or ``Kp``) stops being positive, by scan and bisection
    (relative 1e-6). +inf when the axis is still stable at ``cap``.

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    params : OdinParameters, optional
        The plant's parameters.
    eta0 : array_like, optional
        Operating point; :data:`DEFAULT_OPERATING_POINT` by default.
    cap : float, optional
        Largest factor searched.

    Returns
    -------
    ndarray, shape (6,)
    """
    kp, kv = _validate_gains(kp, kv)
    eta0 = _validate_operating_point(eta0)
    cap = _validate_cap(cap)

    @functools.cache
    def coefficients(k: float) -> np.ndarray:
        return model_error_axis_coefficients(kp, kv, k, params, eta0)

    return np.array(
        [
            _first_unstable_factor(lambda k, i=i: bool(np.all(coefficients(k)[i] > 0.0)), cap)
            for i in range(N_DOF)
        ]
    )


def critical_model_factor_coupled(
    kp: Any,
    kv: Any,
    params: OdinParameters | None = None,
    eta0: Any = None,
    cap: float = DEFAULT_MODEL_FACTOR_CAP,
) -> float:
    """Smallest ``k >= 1`` at which the full 12-state linearised loop loses stability.

    Like :func:`critical_model_factor` but on every eigenvalue of
    :func:`model_error_closed_loop`, cross-axis couplings included. +inf when
    still stable at ``cap``.
    """
    kp, kv = _validate_gains(kp, kv)
    eta0 = _validate_operating_point(eta0)
    cap = _validate_cap(cap)

    def is_stable(k: float) -> bool:
        poles = model_error_closed_loop(kp, kv, k, params, eta0).poles()
        return bool(np.max(poles.real) < 0.0)

    return _first_unstable_factor(is_stable, cap)


# --------------------------------------------------------------------------- report


def _json_number(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _per_axis(values: Sequence[Any], convert: Callable[[Any], Any] = _json_number) -> dict:
    return {axis: convert(v) for axis, v in zip(AXIS_NAMES, values, strict=True)}


def _complex_pairs(poles: Sequence[complex]) -> list[list[float]]:
    return [[float(np.real(p)), float(np.imag(p))] for p in poles]


def _json_margins(margins: list[dict[str, float]]) -> dict[str, dict[str, float | None]]:
    return _per_axis(margins, lambda m: {key: _json_number(v) for key, v in m.items()})


def analyze(
    kp: Any,
    kv: Any,
    period: float,
    params: OdinParameters | None = None,
    hydro_scale: float = 1.25,
    eta0: Any = None,
    model_factor_cap: float = DEFAULT_MODEL_FACTOR_CAP,
) -> dict[str, Any]:
    """The whole linear analysis of a gain set, as a JSON-ready dict.

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values (x, y, z, roll, pitch, yaw) or one scalar.
    period : float
        Control period h (s).
    params : OdinParameters, optional
        The plant's parameters (paper values by default).
    hydro_scale : float, optional
        Model-error factor k to assess (Case 2: 1.25).
    eta0 : array_like, optional
        Operating point of the model-error linearisation (NED m, rad);
        :data:`DEFAULT_OPERATING_POINT` by default.
    model_factor_cap : float, optional
        Largest factor searched; null in the result means "stable up to it".

    Returns
    -------
    dict
        ``axes``; ``gains`` (``Kp``, ``Kv``); ``error_poles`` (per axis,
        ``[re, im]`` pairs, 1/s), ``natural_frequency_rad_s``, ``damping``,
        ``step_response``; ``period_s``, ``max_period_s`` (``no_delay``,
        ``one_step_delay``, per axis), ``spectral_radius`` at ``period``
        (per axis, both delays), ``sampled_stable``; ``margins`` (the sampled
        loop at ``period``), ``margins_one_step_delay``,
        ``margins_continuous`` (per axis: gain margin, dB, phase margin deg,
        crossover rad/s, ...); ``critical_model_factor`` (numeric, per axis,
        null for above the cap), ``critical_model_factor_closed_form``,
        ``critical_model_factor_coupled``, ``model_factor_cap``;
        ``model_error`` at ``hydro_scale`` (its per-axis coefficients and
        poles, the 12 coupled eigenvalues, ``stable``). Infinite or undefined
        numbers are null.

    Raises
    ------
    ConfigurationError
        Gains <= 0, a period or ``hydro_scale`` <= 0, or bad shapes.
    KinematicSingularityError
        An operating point with ``|theta|`` at 90 deg.
    """
    kp, kv = _validate_gains(kp, kv)
    period = _validate_positive(period, "control period", "(s)")
    k = _validate_positive(hydro_scale, "hydro_scale", "")
    eta0 = _validate_operating_point(eta0)
    cap = _validate_cap(model_factor_cap)
    params = params or OdinParameters()

    wn, zeta = natural_frequency_damping(kp, kv)
    h_max = max_stable_period(kp, kv, 0)
    h_max_delay = max_stable_period(kp, kv, 1)
    rho = [sampled_spectral_radius(p, v, period, 0) for p, v in zip(kp, kv, strict=True)]
    rho_delay = [sampled_spectral_radius(p, v, period, 1) for p, v in zip(kp, kv, strict=True)]
    closed = model_error_closed_loop(kp, kv, k, params, eta0)
    coupled_poles = np.sort_complex(closed.poles())
    coefficients = model_error_axis_coefficients(kp, kv, k, params, eta0)
    axis_poles = [np.sort_complex(np.roots([1.0, a1, a0])) for a1, a0 in coefficients]
    return {
        "axes": list(AXIS_NAMES),
        "gains": {"Kp": kp.tolist(), "Kv": kv.tolist()},
        "error_poles": _per_axis(error_poles(kp, kv), _complex_pairs),
        "natural_frequency_rad_s": _per_axis(wn),
        "damping": _per_axis(zeta),
        "step_response": _per_axis(
            step_response_info(kp, kv), lambda d: {key: _json_number(v) for key, v in d.items()}
        ),
        "period_s": period,
        "max_period_s": {"no_delay": _per_axis(h_max), "one_step_delay": _per_axis(h_max_delay)},
        "spectral_radius": {"no_delay": _per_axis(rho), "one_step_delay": _per_axis(rho_delay)},
        "sampled_stable": {
            "no_delay": bool(np.all(np.asarray(rho) < 1.0)),
            "one_step_delay": bool(np.all(np.asarray(rho_delay) < 1.0)),
        },
        "margins": _json_margins(loop_margins(kp, kv, period, 0)),
        "margins_one_step_delay": _json_margins(loop_margins(kp, kv, period, 1)),
        "margins_continuous": _json_margins(loop_margins(kp, kv, None)),
        "model_factor_cap": cap,
        "critical_model_factor": _per_axis(critical_model_factor(kp, kv, params, eta0, cap)),
        "critical_model_factor_closed_form": _per_axis(
            critical_model_factor_closed_form(kp, kv, params)
        ),
        "critical_model_factor_coupled": _json_number(
            critical_model_factor_coupled(kp, kv, params, eta0, cap)
        ),
        "model_error": {
            "hydro_scale": k,
            "operating_point": eta0.tolist(),
            "axis_coefficients": _per_axis(
                coefficients, lambda c: {"Kv_eff": float(c[0]), "Kp_eff": float(c[1])}
            ),
            "axis_poles": _per_axis(axis_poles, _complex_pairs),
            "coupled_eigenvalues": _complex_pairs(coupled_poles),
            "stable": bool(np.max(coupled_poles.real) < 0.0),
        },
    }
