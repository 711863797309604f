"""Fossen's third-order reference model with saturation, and the trajectory it smooths."""

from __future__ import annotations

import math

import numpy as np

from ..axes import N_DOF
from ..errors import ConfigurationError, KinematicSingularityError
from ..kinematics import check_pitch
from ..trajectory import Trajectory

__all__ = [
    "DEFAULT_OMEGA_REF",
    "DEFAULT_VELOCITY_LIMIT",
    "DEFAULT_ACCELERATION_LIMIT",
    "MAX_OMEGA_PERIOD",
    "ReferenceFilter",
    "FilteredTrajectory",
    "axis_values",
    "piecewise_linear",
]

DEFAULT_OMEGA_REF = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
"""Natural frequency ``omega_ref`` of each axis (rad/s): x, y, z, phi, theta, psi."""

DEFAULT_VELOCITY_LIMIT = (1.0, 1.0, 1.0, 0.5, 0.5, 0.5)
"""Velocity saturation of each axis: m/s for x, y, z; rad/s for phi, theta, psi."""

DEFAULT_ACCELERATION_LIMIT = (0.5, 0.5, 0.5, 0.5, 0.5, 0.5)
"""Acceleration saturation of each axis: m/s^2 for x, y, z; rad/s^2 for the angles."""

MAX_OMEGA_PERIOD = 0.5
"""Largest ``omega_ref * period``: the fixed-grid integration resolves the filter's
time constant ``1 / omega_ref`` with at least two steps (and the velocity funnel of
:class:`ReferenceFilter` needs ``3 omega_ref period <= 2``)."""

_SETTLE_TIME_CONSTANTS = 16.0
# Samples computed past the setpoint's last knot at construction, in units of the slowest
# 1/omega_ref: the unsaturated residual is then e^-16 (1 + 16 + 128) ~ 2e-5 of the last move.
_MIN_CHUNK = 1024
_ON_GRID = 1e-9  # |t/period - k| below this is sample k exactly


def axis_values(value, name: str, *, allow_inf: bool = False) -> np.ndarray:
    """``value`` (a number or six numbers) as six positive numbers, or a message naming it.

    Raises
    ------
    ConfigurationError
        If ``value`` is not one or six numbers > 0 (finite unless ``allow_inf``).
    """
    vec = np.array(value, dtype=float).reshape(-1)
    if vec.size == 1:
        vec = np.full(N_DOF, vec[0])
    ok = vec.shape == (N_DOF,) and not np.any(np.isnan(vec)) and np.all(vec > 0.0)
    if ok and not allow_inf:
        ok = bool(np.all(np.isfinite(vec)))
    if not ok:
        what = "positive numbers (inf for no limit)" if allow_inf else "finite positive numbers"
        msg = f"{name} must be one or {N_DOF} {what}, got {value!r}"
        raise ConfigurationError(msg)
    return vec


def _flow_coefficients(omega: float, period: float) -> np.ndarray:
    """Row of ``expm(A h)`` giving the linear model's acceleration after one period.

    The state is ``(e, v, a, r_dot)`` with ``e = x - r`` and the setpoint ``r``
    moving at the constant rate ``r_dot`` over the period (a first-order hold).
    """
    w = omega
    a_aug = np.zeros((5, 5))
    a_aug[0, 1] = 1.0
    a_aug[1, 2] = 1.0
    a_aug[2, :4] = [-(w**3), -3.0 * w * w, -3.0 * w, w**3]
    a_aug[3, 4] = 1.0
    # imported here: scipy takes ~0.14 s to import, and every run imports this module
    from scipy.linalg import expm

    row = expm(a_aug * period)[2]
    # translation invariance: the coefficient of r is minus that of x (exactly, in theory)
    return np.array([row[0], row[1], row[2], row[4]])


class ReferenceFilter:
    """Fossen's third-order reference model per axis, with velocity and acceleration limits.

    The linear model is Fossen (2021), *Handbook of Marine Craft Hydrodynamics and
    Motion Control*, 2nd ed., sec. 12.1, eqs. 12.11-12.12:
    ``x_d''' + (2 zeta + 1) omega x_d'' + (2 zeta + 1) omega^2 x_d' + omega^3 x_d
    = omega^3 r``, i.e. the state space ``d/dt [x_d, v_d, a_d] = A_d [x_d, v_d, a_d]
    + B_d r`` with ``A_d = [[0, I, 0], [0, 0, I], [-Omega^3, -(2 Delta + I) Omega^2,
    -(2 Delta + I) Omega]]`` and ``B_d = [0, 0, Omega^3]``. Here ``Delta = I``
    (critically damped, as SPEC sec. 11 asks): each axis is the cascade
    ``omega^3 / (s + omega)^3``, whose step response is
    ``1 - exp(-omega t) (1 + omega t + (omega t)^2 / 2)`` and whose impulse response
    ``omega^3 t^2 exp(-omega t) / 2`` is never negative, so the unsaturated reference
    is a positively weighted average of the past setpoint: it never overshoots a
    waypoint and, the three position axes sharing ``omega``, stays on a straight leg.

    Integration, on the fixed grid ``t_k = k h`` (``h`` the control period): over each
    step the jerk is held constant, so ``x_d`` is a piecewise cubic whose first and
    second derivatives are exactly the ``x_d_dot`` and ``x_d_ddot`` states
    (``x_d`` is C2; the samples are exact evaluations of that curve). The jerk of
    step ``k`` is the mean jerk of the exact (matrix-exponential) solution of the
    linear model over the step, with the setpoint on a first-order hold between its
    samples ``r_k`` and ``r_{k+1}``; the sampled acceleration then follows the linear
    model to second order in ``h`` (the step response matches the closed form to
    ``O((omega h)^2)``).

    Saturation (Fossen's "velocity and acceleration saturation elements", here as a
    bound on that constant jerk, so that nothing jumps): the jerk is clipped to the
    interval that keeps, at the end of the step, ``|a| <= a_max``, ``|v| <= v_max``
    and the velocity funnel ``-lambda (v_max + v) <= a <= lambda (v_max - v)`` with
    ``lambda = 3 omega``: near the velocity limit the acceleration fades
    continuously instead of chattering. The interval is never empty (the jerk that
    ends the step at zero acceleration lies in it whenever the bounds held at its
    start and ``lambda h <= 2``), so the limits hold at every sample, by induction
    from a start at rest. Between samples the cubic may exceed ``v_max`` by at most
    ``a_max h / 4``; the controller only ever sees samples.

    Parameters
    ----------
    period : float
        The grid step ``h`` (s), the control period; ``omega * period`` at most
        :data:`MAX_OMEGA_PERIOD` on every axis.
    omega : float or sequence of 6 floats, optional
        ``omega_ref`` per axis (rad/s), > 0.
    velocity_limit, acceleration_limit : float or sequence of 6 floats, optional
        Saturation per axis (m/s, rad/s; m/s^2, rad/s^2), > 0; ``inf`` for none.
    """

    def __init__(
        self,
        period: float,
        omega=DEFAULT_OMEGA_REF,
        velocity_limit=DEFAULT_VELOCITY_LIMIT,
        acceleration_limit=DEFAULT_ACCELERATION_LIMIT,
    ):
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0.0):
            msg = f"period must be a finite number > 0 (s), got {period!r}"
            raise ConfigurationError(msg)
        self.period = float(period)
        self.omega = axis_values(omega, "omega")
        self.velocity_limit = axis_values(velocity_limit, "velocity_limit", allow_inf=True)
        self.acceleration_limit = axis_values(
            acceleration_limit, "acceleration_limit", allow_inf=True
        )
        worst = float(np.max(self.omega)) * self.period
        if worst > MAX_OMEGA_PERIOD:
            msg = (
                f"omega * period = {worst:.4g} is above {MAX_OMEGA_PERIOD}: the reference "
                f"filter needs at least {1 / MAX_OMEGA_PERIOD:g} control periods per time "
                "constant 1/omega; lower omega or the control period"
            )
            raise ConfigurationError(msg)
        coeffs = np.array([_flow_coefficients(w, self.period) for w in self.omega])
        self._c_e, self._c_v, self._c_a, self._c_rd = coeffs.T.copy()
        self.funnel_rate = 3.0 * self.omega
        """``lambda`` of the velocity funnel (1/s), per axis."""

    def run(self, setpoints: np.ndarray, state=None) -> tuple[np.ndarray, ...]:
        """Integrate from ``state`` through the samples ``setpoints`` of ``r``.

        Parameters
        ----------
        setpoints : numpy.ndarray, shape (n + 1, 6)
            ``r_k`` at ``t_0 .. t_n`` (the grid from the start state's instant).
        state : tuple of 3 arrays of shape (6,), optional
            ``(x, v, a)`` at ``t_0``; by default at rest on ``setpoints[0]``. It must
            respect the limits (``|v| <= v_max``, ``|a| <= a_max`` and the funnel).

        Returns
        -------
        x, v, a : numpy.ndarray, shape (n + 1, 6)
            ``x_d``, ``x_d_dot`` and ``x_d_ddot`` at ``t_0 .. t_n``.
        jerk : numpy.ndarray, shape (n, 6)
            The constant jerk over each step (what evaluates the cubic between samples).
        """
        r = np.asarray(setpoints, dtype=float)
        if r.ndim != 2 or r.shape[1] != N_DOF or r.shape[0] < 1 or not np.all(np.isfinite(r)):
            msg = f"setpoints must be a finite array of shape (n + 1, {N_DOF}), got {r.shape}"
            raise ConfigurationError(msg)
        n = r.shape[0] - 1
        if state is None:
            x, v, a = r[0].copy(), np.zeros(N_DOF), np.zeros(N_DOF)
        else:
            x, v, a = (np.array(s, dtype=float).reshape(N_DOF) for s in state)
        xs, vs, as_ = np.empty((n + 1, N_DOF)), np.empty((n + 1, N_DOF)), np.empty((n + 1, N_DOF))
        js = np.empty((n, N_DOF))
        xs[0], vs[0], as_[0] = x, v, a
        h = self.period
        h2, h3 = h * h, h * h * h
        c_e, c_v, c_a, c_rd = self._c_e, self._c_v, self._c_a, self._c_rd
        v_max, a_max, lam = self.velocity_limit, self.acceleration_limit, self.funnel_rate
        funnel_den = h * (1.0 + 0.5 * lam * h)
        rate = np.diff(r, axis=0) / h
        for k in range(n):
            a_lin = c_e * (x - r[k]) + c_v * v + c_a * a + c_rd * rate[k]
            jerk = (a_lin - a) / h
            coast = v + a * h  # velocity at the step's end with zero jerk
            hi = np.minimum(
                np.minimum((a_max - a) / h, 2.0 * (v_max - coast) / h2),
                (lam * (v_max - coast) - a) / funnel_den,
            )
            lo = np.maximum(
                np.maximum((-a_max - a) / h, 2.0 * (-v_max - coast) / h2),
                (-lam * (v_max + coast) - a) / funnel_den,
            )
            jerk = np.minimum(np.maximum(jerk, lo), hi)
            x = x + v * h + a * (0.5 * h2) + jerk * (h3 / 6.0)
            v = coast + jerk * (0.5 * h2)
            a = a + jerk * h
            js[k] = jerk
            xs[k + 1], vs[k + 1], as_[k + 1] = x, v, a
        return xs, vs, as_, js


def piecewise_linear(times, knot_times: np.ndarray, knot_values: np.ndarray) -> np.ndarray:
    """A right-continuous piecewise-linear signal through knots, held beyond its ends.

    Parameters
    ----------
    times : array_like, shape (n,)
        Where to evaluate (s).
    knot_times : numpy.ndarray, shape (K,)
        Non-decreasing knot instants (s); two equal instants make a jump, the
        signal taking the later knot's value from that instant on.
    knot_values : numpy.ndarray, shape (K, d)
        The signal at each knot.

    Returns
    -------
    numpy.ndarray, shape (n, d)
    """
    t = np.asarray(times, dtype=float).reshape(-1)
    kt = np.asarray(knot_times, dtype=float)
    kv = np.asarray(knot_values, dtype=float)
    out = np.empty((t.size, kv.shape[1]))
    before, after = t < kt[0], t >= kt[-1]
    out[before] = kv[0]
    out[after] = kv[-1]
    inside = ~(before | after)
    if np.any(inside):
        ti = t[inside]
        i = np.clip(np.searchsorted(kt, ti, side="right") - 1, 0, kt.size - 2)
        frac = ((ti - kt[i]) / (kt[i + 1] - kt[i]))[:, None]
        out[inside] = kv[i] + frac * (kv[i + 1] - kv[i])
    return out


class FilteredTrajectory(Trajectory):
    """A piecewise-linear setpoint through pose knots, smoothed by :class:`ReferenceFilter`.

    The setpoint ``r(t)`` is linear between knots (:func:`piecewise_linear`;
    angles unwrapped along the knots first, so each change of angle takes the
    short way round), sampled on the grid ``t_k = k h`` and filtered from rest on
    ``r(0)``. The reference is computed on that grid ahead of use: at construction
    through the last knot plus 16 slowest time constants, and further (before the
    first call that needs it) when :meth:`sample` or :meth:`reference` asks for a
    later time, so a run's ``sample`` over all its steps before the loop leaves the
    loop nothing to compute. ``reference(k h)`` is sample ``k`` exactly; between
    samples it evaluates the step's cubic (consistent: ``x_d_dot`` is the derivative
    of ``x_d`` everywhere). Before ``t = 0`` the start state is returned.

    Parameters
    ----------
    knot_times : sequence of floats, shape (K,)
        Non-decreasing, finite, >= 0 (s); equal neighbours make a jump.
    knot_poses : array_like, shape (K, 6)
        ``(x, y, z, phi, theta, psi)`` at each knot (NED m, rad).
    period : float
        The control period ``h`` (s).
    omega, velocity_limit, acceleration_limit
        As for :class:`ReferenceFilter`.
    """

    def __init__(
        self,
        knot_times,
        knot_poses,
        *,
        period: float,
        omega=DEFAULT_OMEGA_REF,
        velocity_limit=DEFAULT_VELOCITY_LIMIT,
        acceleration_limit=DEFAULT_ACCELERATION_LIMIT,
    ):
        self.filter = ReferenceFilter(period, omega, velocity_limit, acceleration_limit)
        kt = np.array(knot_times, dtype=float).reshape(-1)
        kx = np.array(knot_poses, dtype=float)
        if kx.ndim != 2 or kx.shape != (kt.size, N_DOF) or kt.size < 1:
            msg = f"knot_poses must have shape ({kt.size}, {N_DOF}), got {kx.shape}"
            raise ConfigurationError(msg)
        if not (np.all(np.isfinite(kt)) and np.all(np.isfinite(kx))):
            msg = "knot times and poses must be finite numbers"
            raise ConfigurationError(msg)
        if kt[0] < 0.0 or np.any(np.diff(kt) < 0.0):
            msg = "knot times must be >= 0 and non-decreasing"
            raise ConfigurationError(msg)
        kx[:, 3:] = np.unwrap(kx[:, 3:], axis=0)
        for i, theta in enumerate(kx[:, 4]):
            _check_knot_pitch(float(theta), i)
        self.knot_times = kt
        self.knot_poses = kx
        self.period = self.filter.period
        n = _MIN_CHUNK
        self._x = np.empty((n, N_DOF))
        self._v = np.empty((n, N_DOF))
        self._a = np.empty((n, N_DOF))
        self._j = np.zeros((n, N_DOF))
        self._x[0] = self.setpoint([0.0])[0]
        self._v[0] = 0.0
        self._a[0] = 0.0
        self._count = 1
        settle = _SETTLE_TIME_CONSTANTS / float(np.min(self.filter.omega))
        self._extend(math.ceil((kt[-1] + settle) / self.period))

    @property
    def end_time(self) -> float:
        """When the setpoint stops moving (s): its last knot."""
        return float(self.knot_times[-1])

    @property
    def computed_until(self) -> float:
        """The last grid instant computed so far (s)."""
        return (self._count - 1) * self.period

    def setpoint(self, times) -> np.ndarray:
        """The unfiltered setpoint ``r`` at ``times`` (s), shape (n, 6)."""
        return piecewise_linear(times, self.knot_times, self.knot_poses)

    def _extend(self, last: int) -> None:
        """Compute the grid through sample ``last`` (if not done yet)."""
        if last < self._count:
            return
        last = max(last, self._count - 1 + _MIN_CHUNK)
        if last >= self._x.shape[0]:
            size = max(last + 1, 2 * self._x.shape[0])
            for name in ("_x", "_v", "_a", "_j"):
                old = getattr(self, name)
                new = np.zeros((size, N_DOF))
                new[: self._count] = old[: self._count]
                setattr(self, name, new)
        k0 = self._count - 1
        grid = np.arange(k0, last + 1) * self.period
        state = (self._x[k0], self._v[k0], self._a[k0])
        x, v, a, j = self.filter.run(self.setpoint(grid), state)
        self._x[k0 : last + 1], self._v[k0 : last + 1], self._a[k0 : last + 1] = x, v, a
        self._j[k0:last] = j
        self._count = last + 1

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x_d, x_d_dot, x_d_ddot)`` at each of ``times`` (s), arrays of shape (n, 6)."""
        t = np.asarray(times, dtype=float).reshape(-1)
        if t.size == 0:
            empty = np.zeros((0, N_DOF))
            return empty, empty.copy(), empty.copy()
        if not np.all(np.isfinite(t)):
            msg = "reference times must be finite"
            raise ConfigurationError(msg)
        h = self.period
        steps = np.maximum(t, 0.0) / h
        k = np.floor(steps + _ON_GRID)
        tau = (steps - k) * h
        tau[tau < _ON_GRID * h] = 0.0
        k = k.astype(np.int64)
        self._extend(int(k.max()) + 1)
        x, v, a, j = self._x[k], self._v[k], self._a[k], self._j[k]
        tau = tau[:, None]
        x_d = x + tau * (v + tau * (0.5 * a + tau * (j / 6.0)))
        x_d_dot = v + tau * (a + tau * (0.5 * j))
        x_d_ddot = a + tau * j
        return x_d, x_d_dot, x_d_ddot

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x_d, x_d_dot, x_d_ddot)`` at ``t`` (s), each of shape (6,)."""
        x_d, x_d_dot, x_d_ddot = self.sample([t])
        return x_d[0], x_d_dot[0], x_d_ddot[0]

    def grid(self, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The first ``steps`` samples ``(x_d, x_d_dot, x_d_ddot)``, ``t_k = k h`` (copies)."""
        self._extend(int(steps))
        return (
            self._x[:steps].copy(),
            self._v[:steps].copy(),
            self._a[:steps].copy(),
        )


def _check_knot_pitch(theta: float, index: int) -> None:
    try:
        check_pitch(theta)
    except KinematicSingularityError as exc:
        msg = f"pose {index}: {exc}"
        raise ConfigurationError(msg) from None
