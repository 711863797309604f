"""Thruster fault detection and isolation from the motor currents (paper Sec. 2.3, SPEC sec. 2).

The detector compares each measured motor current with the current a healthy
thruster draws for the effort it was commanded, ``I_idle + k_I |sat(u)|``, and
runs, per thruster, two one-sided CUSUM tests on the normalised residual
``r = (I_meas - I_expected) / sigma``: one for a lost propeller (mode 1, the
current falls to ``I_idle``: ``r`` shifts by ``-k_I |u| / sigma``) and one for a
jam (mode 2, the current rises to ``I_stall``: ``r`` shifts by
``(I_stall - I_idle - k_I |u|) / sigma``). Both shifts are known at every sample
from the command, so each test accumulates the exact Gaussian log-likelihood
ratio of its fault against health; the test that crosses the threshold first
isolates the mode, and the declaration latches (``psi = 0``) until ``reset``.

Decision rule and false-alarm reasoning
---------------------------------------
For a shift ``delta_k`` (in sigmas) the per-sample log-likelihood ratio of a
residual ``r_k`` is ``l_k = delta_k r_k - delta_k**2 / 2`` (nats). Each test keeps
``S_k = max(0, S_{k-1} + min(l_k, c))`` and declares the fault when
``S_k >= h``, with ``h = threshold`` (25 nats by default) and the per-sample cap
``c = h / window`` (``window = 3``): no fault is declared on fewer than
``window`` samples of evidence, so fewer than ``window`` gross outliers (one or
two spikes) cannot latch a thruster off, whatever their size.

Under health ``exp(sum l_k)`` over any stretch of samples is a non-negative
martingale of mean 1 (the shift is fixed by the command before the noise of the
sample is drawn), so by Ville's inequality a stretch that starts at a given
sample ever reaches ``h`` with probability at most ``exp(-h)``. The CUSUM alarms
only if one of the ``n`` stretches starting before sample ``n`` does, and the cap
only lowers ``S``, hence ``P(false alarm within n samples) <= n exp(-h)`` per
test, for any command history. The nominal target run (1000 s at 10 ms, 8
thrusters, two tests each: ``n = 1.6e6`` test-samples) gives
``1.6e6 * exp(-25) = 2.2e-5``. The bound is loose: the jam test's shift is at
least 76 sigma at default parameters, so its ``l_k`` under health is below
``-2800`` nats per sample and it never drifts up; and Siegmund's approximation of
the lost-propeller test's in-control run length, ``ARL0 ~ 2 exp(h + 1.166 d) / d**2``
at a constant shift ``d``, is shortest near ``d = 1.7`` where it is about
``3.6e11`` samples, i.e. ``8e5 / 3.6e11 = 2e-6`` for the whole run.

Detection latency follows from Wald's identity: at a constant command the
expected number of post-onset samples to the declaration is about
``max(window, h / E[min(l, c)])`` with ``l ~ N(delta**2/2, delta**2)``, see
:func:`expected_detection_latency`. Any jam takes exactly ``window = 3`` samples
(30 ms at 10 ms), a lost propeller at 3 N (``delta = 6``) 3.05 expected (3.1
measured), at 1 N (``delta = 2``) about 13.

Observability: a lost propeller changes the current by ``k_I |u|`` only, so at
a near-zero command it is invisible. ``FdiOutput.observable`` is False for a
sample in which either fault mode would shift the residual by less than
``min_snr`` sigmas (default 3, i.e. ``|u| < 1.5 N`` at sigma = 0.05 A); such a
thruster is "not seen faulty", not "seen healthy". The tests still use whatever
evidence a weak sample carries (its log-likelihood ratio is small, not wrong).
A partial loss (``efficiency < 1``) leaves the current unchanged and is not
detectable here.

Any vehicle (SPEC sec. 8): the detector watches its vehicle's
``n`` thrusters, each against its own current model (``I_idle_i``, ``k_I_i``,
``I_stall_i``), its own command rule (deadband, then ``[-max_reverse_i,
max_forward_i]``, as the plant FMU applies it) and its own lag ``tau_i``; the
figures above are those of ODIN's vehicle file and scale with each thruster's ``k_I_i / sigma``.

Thrusters on measured curves (SPEC sec. 10)
-------------------------------------------
For a vehicle whose thrusters carry curves, the command a thruster held is its
ESC command (us for a PWM table, the master passes ``ControlOutput.command``) and
the healthy expectation is the believed curve's current at that command,
``I_h = curve.current(c)`` (the plant draws the table's current at the held
command, without lag). A lost propeller draws ``lost_current_fraction * I_h``
(``r`` shifts by ``-(1 - f) I_h / sigma``); a jammed rotor ``I_stall`` while the
command lies outside the deadband (``curve.thrust(c) != 0``; shift ``(I_stall -
I_h) / sigma``), and the table's current inside it (no shift). The tests, their
threshold and the false-alarm bound are the ones above: the bound rests only on
the per-sample shifts being fixed by the command before the noise is drawn and on
the healthy expectation being the plant's current, which holds as long as the
believed curve's current column is the plant's (``thrust_scale``, a sagging
battery, changes the thrust, not the current).

Near neutral the T200's current is tiny: 0 A over the deadband, 0.05 A at
+-0.4..0.8 N, 0.40 A at 3.9 N. A thruster commanded into the deadband gives no
evidence at all (it is unobservable: a lost propeller and a healthy one both draw
0 A), and one at 1 N (I_h = 0.075 A) shifts by 1.35 sigma at sigma = 0.05 A: about
0.9 nats per sample, 28 samples to the threshold. The threshold is not lowered for
that (it is what bounds the false alarms); the latency is reported by
:func:`expected_detection_latency`, which takes a thrust (N) and evaluates the
signature at the command the believed inverse gives for it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .errors import ConfigurationError
from .faults import FAULT_JAMMED, FAULT_LOST_PROPELLER
from .thrusters import limit_command, limit_command_values
from .vehicle.description import Vehicle
from .vehicle.thruster_curve import ThrusterCurve

__all__ = [
    "DEFAULT_THRESHOLD",
    "DEFAULT_WINDOW",
    "DEFAULT_MIN_SNR",
    "FdiOutput",
    "ThrusterCurrentModel",
    "thruster_current_models",
    "CurrentFaultDetector",
    "fault_signature",
    "false_alarm_bound",
    "in_control_run_length",
    "expected_detection_latency",
]

DEFAULT_THRESHOLD = 25.0
"""CUSUM threshold ``h`` (nats): ``P(false alarm in n test-samples) <= n exp(-h)``."""

DEFAULT_WINDOW = 3
"""Fewest samples of evidence before a fault is declared (caps the per-sample increment)."""

DEFAULT_MIN_SNR = 3.0
"""Smallest fault signature (in noise sigmas) for which a sample counts as observable."""


class FdiOutput(NamedTuple):
    """The detector's belief after one update; immutable.

    Attributes
    ----------
    t : float
        Time of the measurement (s).
    psi : ndarray, shape (n,), read-only
        Diagonal of the thruster fault matrix ``Psi`` (Eq. 15): 0.0 for a
        declared (latched) fault, 1.0 otherwise.
    mode : ndarray, shape (n,), int, read-only
        Isolated fault mode: 0 none, 1 lost propeller, 2 jammed.
    detected_at : tuple of (float or None)
        Time (s) of the update that declared each fault, None if none.
    observable : tuple of n bool
        False where, at this sample, a fault would shift the residual by less
        than ``min_snr`` sigmas (a lost propeller at a near-zero command).
    residual : tuple of n float
        ``(I_meas - I_idle - k_I |u|) / sigma`` (dimensionless, noise sigmas), with
        each thruster's own ``I_idle`` and ``k_I``; on measured curves
        ``(I_meas - curve.current(command)) / sigma``.
    evidence : tuple of n float
        Larger of the two CUSUM statistics divided by the threshold: a fault is
        declared when it reaches 1 (frozen once a fault is declared).
    changed : bool
        True if this update declared at least one new fault (the allocation's
        pseudoinverse must be recomputed).

    Notes
    -----
    ``psi``, ``mode`` and ``detected_at`` change only when a fault is declared:
    successive outputs share the same read-only objects until then. The
    per-sample fields are tuples, which are cheaper to build than arrays;
    ``numpy.asarray`` turns any of them into an (n,) array (n the vehicle's thrusters).
    """

    t: float
    psi: np.ndarray
    mode: np.ndarray
    detected_at: tuple
    observable: tuple
    residual: tuple
    evidence: tuple
    changed: bool

    def as_dict(self) -> dict:
        """JSON-ready copy: plain lists, ``None`` for undetected faults, no NaN."""
        return {
            "t": self.t,
            "psi": self.psi.tolist(),
            "mode": self.mode.tolist(),
            "detected_at": list(self.detected_at),
            "observable": list(self.observable),
            "residual": list(self.residual),
            "evidence": list(self.evidence),
            "changed": self.changed,
        }


def _frozen(values: list, dtype: type) -> np.ndarray:
    array = np.array(values, dtype=dtype)
    array.flags.writeable = False
    return array


def _check_positive(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        msg = f"{name} must be a finite number > 0, got {value!r}"
        raise ConfigurationError(msg)
    return float(value)


def _check_window(window: int) -> int:
    if isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 1:
        msg = f"window must be an integer >= 1 (samples), got {window!r}"
        raise ConfigurationError(msg)
    return int(window)


class ThrusterCurrentModel(NamedTuple):
    """What the detector knows of one thruster: how a command becomes effort and current.

    Attributes
    ----------
    max_forward, max_reverse : float
        Thrust limits along ``+d_i`` and ``-d_i`` (N, > 0): the effort is the command
        clipped to ``[-max_reverse, max_forward]``.
    deadband : float
        Commands with ``|u| < deadband`` (N) give zero effort.
    tau : float
        First-order lag time constant (s); 0 is an ideal thruster.
    I_idle, k_I, I_stall : float
        Current model (A, A/N, A): ``I_idle + k_I |u|`` healthy, ``I_idle`` with a
        lost propeller, ``I_stall`` jammed under a non-zero effort.
    curve : ThrusterCurve or None
        The believed measured curve (SPEC sec. 10): the held command is then the
        ESC command, the healthy current ``curve.current(command)``; None for an
        ideal thruster.
    lost_current_fraction : float
        With a curve: the fraction of the curve's current a lost propeller draws.
    """

    max_forward: float
    max_reverse: float
    deadband: float
    tau: float
    I_idle: float
    k_I: float
    I_stall: float
    curve: ThrusterCurve | None = None
    lost_current_fraction: float = 0.0

    def effort(self, command: float) -> float:
        """The effort (N) a held command settles to: for an ideal thruster (command in
        N) its deadband, then its limits (:func:`ftc_component.thrusters.limit_command`);
        on a curve the curve's thrust at the command."""
        if self.curve is not None:
            return float(self.curve.thrust(float(command)))
        return float(limit_command(command, self.max_forward, self.max_reverse, self.deadband))

    def currents(self, command: float) -> tuple[float, float, float | None]:
        """A curve thruster's currents (A) at a held ``command``: healthy, lost propeller,
        jammed (None where a jam draws what a healthy thruster does: in the deadband)."""
        curve = self.curve
        healthy = curve.current(command)
        jammed = self.I_stall if curve.thrust(command) != 0.0 else None
        return healthy, self.lost_current_fraction * healthy, jammed


def thruster_current_models(vehicle: Vehicle) -> tuple[ThrusterCurrentModel, ...]:
    """One :class:`ThrusterCurrentModel` per thruster of ``vehicle``: each thruster's
    limits, deadband, lag and current model.

    Raises
    ------
    ConfigurationError
        If ``vehicle`` is not a :class:`~ftc_component.vehicle.Vehicle`.
    """
    if not isinstance(vehicle, Vehicle):
        msg = f"the thrusters come from a Vehicle, got {type(vehicle).__name__}"
        raise ConfigurationError(msg)
    return tuple(
        ThrusterCurrentModel(
            t.max_forward,
            t.max_reverse,
            t.deadband,
            t.tau,
            t.I_idle,
            t.k_I,
            t.I_stall,
            t.curve,
            t.lost_current_fraction if t.curve is not None else 0.0,
        )
        for t in vehicle.thrusters
    )


def _curve_models(models: tuple[ThrusterCurrentModel, ...], name: str) -> bool:
    """True when every thruster has a curve, False when none has; else raise."""
    if all(m.curve is None for m in models):
        return False
    missing = [i + 1 for i, m in enumerate(models) if m.curve is None]
    if missing:
        msg = (
            f"vehicle {name!r}: thruster(s) {missing} have no curve while the others do; a "
            "vehicle's thrusters are all ideal or all on measured curves (SPEC sec. 10)"
        )
        raise ConfigurationError(msg)
    return True


def _thruster_of(models: tuple[ThrusterCurrentModel, ...], thruster: int) -> ThrusterCurrentModel:
    """The model of ``thruster`` (1-based) among ``models``, or raise."""
    n = len(models)
    if (
        isinstance(thruster, bool)
        or not isinstance(thruster, (int, np.integer))
        or not (1 <= thruster <= n)
    ):
        msg = f"thruster must be a thruster number in 1..{n}, got {thruster!r}"
        raise ConfigurationError(msg)
    return models[int(thruster) - 1]


def _signature(effort: float, mode: int, model: ThrusterCurrentModel, sigma: float) -> float:
    """Shift of the normalised residual (sigmas) that ``mode`` causes at a held ``effort`` (N).

    On a curve the thrust ``effort`` is first taken to its command by the believed
    curve's inverse (what the controller sends for it).
    """
    if model.curve is not None and mode in (FAULT_LOST_PROPELLER, FAULT_JAMMED):
        healthy, lost, jammed = model.currents(model.curve.command(effort))
        if mode == FAULT_LOST_PROPELLER:
            return (lost - healthy) / sigma
        return 0.0 if jammed is None else (jammed - healthy) / sigma
    effort = abs(model.effort(effort))
    if mode == FAULT_LOST_PROPELLER:
        return -model.k_I * effort / sigma
    if mode == FAULT_JAMMED:
        if effort == 0.0:
            return 0.0
        return (model.I_stall - model.I_idle - model.k_I * effort) / sigma
    msg = (
        f"mode must be {FAULT_LOST_PROPELLER} (lost propeller) or {FAULT_JAMMED} (jammed), "
        f"got {mode!r}"
    )
    raise ConfigurationError(msg)


def fault_signature(
    thrust: float,
    mode: int = FAULT_LOST_PROPELLER,
    *,
    vehicle: Vehicle,
    thruster: int = 1,
    current_noise_sigma: float = 0.05,
) -> float:
    """Shift of thruster ``thruster``'s normalised current residual (sigmas) under a fault.

    ``-k_I |u| / sigma`` for a lost propeller (mode 1), ``(I_stall - I_idle -
    k_I |u|) / sigma`` for a jam (mode 2, 0 at zero effort), where ``u`` is the
    effort the held command ``thrust`` (N) gives that thruster (its deadband and
    limits) and the current model is that thruster's own. On a measured curve:
    ``-(1 - f) I_h / sigma`` and ``(I_stall - I_h) / sigma`` (0 in the deadband), with
    ``I_h`` the curve's current at the command its inverse gives for ``thrust``.

    Parameters
    ----------
    thrust : float
        Held command (N).
    mode : int
        1 lost propeller or 2 jammed.
    vehicle : Vehicle
        The thrusters, as for :class:`CurrentFaultDetector`.
    thruster : int
        Which thruster (1-based).
    current_noise_sigma : float
        Standard deviation of the current noise (A).
    """
    sigma = _check_positive("current_noise_sigma", current_noise_sigma)
    model = _thruster_of(thruster_current_models(vehicle), thruster)
    thrust = float(thrust)
    if not math.isfinite(thrust):
        msg = f"thrust must be a finite force (N), got {thrust!r}"
        raise ConfigurationError(msg)
    return _signature(thrust, mode, model, sigma)


def false_alarm_bound(n_samples: float, threshold: float = DEFAULT_THRESHOLD) -> float:
    """Upper bound on the probability of any false alarm in ``n_samples`` test-samples.

    ``min(1, n exp(-h))`` (Ville's inequality applied to each CUSUM restart,
    see the module docstring). Count one test-sample per thruster, per test
    (lost, jammed) and per update: a 1000 s run at 10 ms with 8 thrusters is
    ``n_samples = 1.6e6``.
    """
    n = float(n_samples)
    if not (math.isfinite(n) and n >= 0.0):
        msg = f"n_samples must be a finite number >= 0, got {n_samples!r}"
        raise ConfigurationError(msg)
    _check_positive("threshold", threshold)
    return min(1.0, n * math.exp(-threshold))


def in_control_run_length(shift: float, threshold: float = DEFAULT_THRESHOLD) -> float:
    """Siegmund's approximation of a test's mean run length to a false alarm (samples).

    For a CUSUM of the log-likelihood ratio of a residual shift ``d`` (sigmas)
    against health, i.e. a CUSUM of ``r`` with reference ``d / 2`` and threshold
    ``h / d``, Siegmund's formula gives
    ``ARL0 = (exp(x) - x - 1) / (d**2 / 2)`` with ``x = h + 1.166 d``. It ignores
    the per-sample cap (``window = 1``); the cap can only lengthen the run.
    Returns ``math.inf`` where ``exp(x)`` overflows or ``d = 0`` (no evidence).
    At ``h = 25`` the shortest value, near ``d = 1.7``, is about ``3.6e11``.
    """
    d = abs(float(shift))
    h = _check_positive("threshold", threshold)
    if not math.isfinite(d):
        msg = f"shift must be a finite number of sigmas, got {shift!r}"
        raise ConfigurationError(msg)
    x = h + 1.166 * d
    if d == 0.0 or x > 700.0:
        return math.inf
    return (math.exp(x) - x - 1.0) / (0.5 * d * d)


def expected_detection_latency(
    thrust: float,
    mode: int = FAULT_LOST_PROPELLER,
    *,
    vehicle: Vehicle,
    thruster: int = 1,
    current_noise_sigma: float = 0.05,
    period: float = 0.01,
    threshold: float = DEFAULT_THRESHOLD,
    window: int = DEFAULT_WINDOW,
) -> float:
    """Expected time (s) from a fault's onset to its declaration at a constant command.

    The count starts with the first measurement taken after the onset (one
    ``period`` after it when the fault starts at a sample instant). With the
    shift ``delta`` of the residual that the fault causes at the held effort
    (:func:`fault_signature`: the effort of ``thrust`` after the thruster's deadband and
    limits), each sample adds
    ``min(l, h / window)`` with ``l ~ N(delta**2 / 2, delta**2)`` nats, and by
    Wald's identity the expected number of samples is
    ``max(window, h / E[min(l, h / window)])``. Neglecting the overshoot of
    ``h`` and the reflections at zero makes this a slight underestimate: in
    simulation (``co_sim/bench/fault_detection.py``) the mean is at most about
    0.7 sample longer for ``delta >= 2`` (1 N at the defaults). Returns
    ``math.inf`` when the fault leaves the current unchanged (zero command).

    Parameters
    ----------
    thrust : float
        Commanded force (N) held during the fault.
    mode : int
        1 lost propeller or 2 jammed.
    vehicle, current_noise_sigma, period, threshold, window
        As for :class:`CurrentFaultDetector`.
    thruster : int
        Which thruster (1-based).

    Returns
    -------
    float
        Expected latency (s); ``window * period`` at best.
    """
    model = _thruster_of(thruster_current_models(vehicle), thruster)
    sigma = _check_positive("current_noise_sigma", current_noise_sigma)
    period = _check_positive("period", period)
    h = _check_positive("threshold", threshold)
    window = _check_window(window)
    thrust = float(thrust)
    if not math.isfinite(thrust):
        msg = f"thrust must be a finite force (N), got {thrust!r}"
        raise ConfigurationError(msg)
    delta = abs(_signature(thrust, mode, model, sigma))
    if delta == 0.0:
        return math.inf
    cap = h / window
    mean = 0.5 * delta * delta
    z = (mean - cap) / delta
    normal_cdf = 0.5 * math.erfc(-z / math.sqrt(2.0))
    normal_pdf = math.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)
    # E[min(l, c)] = E[l] - E[(l - c)^+] for a Gaussian l.
    mean_increment = mean - (mean - cap) * normal_cdf - delta * normal_pdf
    if mean_increment <= 0.0:
        return math.inf
    return max(float(window), h / mean_increment) * period


class CurrentFaultDetector:
    """Per-thruster CUSUM fault detection and isolation from motor currents.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle whose ``n`` thrusters are watched, each with its own
        ``max_forward``/``max_reverse`` (N), deadband (N), lag ``tau`` (s) and
        current model (``I_idle``, ``k_I``, ``I_stall``; see
        :func:`thruster_current_models`).
    current_noise_sigma : float
        Standard deviation of the current measurement noise (A), 0.05 A.
    period : float
        Time between updates (s), the control period, 10 ms.
    window : int
        Fewest samples of evidence before a declaration (3): the per-sample
        log-likelihood increment is capped at ``threshold / window``.
    threshold : float
        CUSUM threshold ``h`` (nats), 25: see :func:`false_alarm_bound`.
    min_snr : float
        Fault signature (sigmas) below which a sample is reported unobservable, 3.

    Attributes
    ----------
    vehicle : Vehicle
        The vehicle.
    thrusters : tuple of ThrusterCurrentModel
        What the detector knows of each thruster.
    n_thrusters : int
        ``n``, the vehicle's thrusters.

    Notes
    -----
    Timing: ``update(t, thrust_cmd, current)`` takes the current measured at
    ``t`` and the command the plant held while that current was produced, i.e.
    the command applied over ``[t - period, t)``, which is the previous control
    step's command; the master passes it. (With an ideal thruster the current is
    a direct function of the held command; a master that reads the current
    after setting a new command on a direct-feedthrough plant must pass that new
    command instead.) ``t`` must increase from update to update.

    Each command is taken to the effort the thruster settles to (its deadband,
    then its limits: :func:`~ftc_component.thrusters.limit_command`); a thruster with a
    lag ``tau > 0``
    is tracked with the exact discretisation of the first-order lag over one
    ``period`` (from zero effort at reset).

    The update is scalar Python over the thrusters with the state kept in
    preallocated lists (cheaper than NumPy on 8-element arrays), after one
    :func:`~ftc_component.thrusters.limit_command` of the commands. See the module
    docstring for the decision rule and its false-alarm bound.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        *,
        current_noise_sigma: float = 0.05,
        period: float = 0.01,
        window: int = DEFAULT_WINDOW,
        threshold: float = DEFAULT_THRESHOLD,
        min_snr: float = DEFAULT_MIN_SNR,
    ):
        self.thrusters = thruster_current_models(vehicle)
        self._on_curves = _curve_models(self.thrusters, vehicle.name)
        self.vehicle = vehicle
        self.n_thrusters = n = len(self.thrusters)
        self.current_noise_sigma = _check_positive("current_noise_sigma", current_noise_sigma)
        self.period = _check_positive("period", period)
        self.window = _check_window(window)
        self.threshold = _check_positive("threshold", threshold)
        if not (isinstance(min_snr, (int, float)) and math.isfinite(min_snr) and min_snr >= 0.0):
            msg = f"min_snr must be a finite number >= 0 (sigmas), got {min_snr!r}"
            raise ConfigurationError(msg)
        self.min_snr = float(min_snr)
        inv_sigma = 1.0 / self.current_noise_sigma
        self._inv_sigma = inv_sigma
        self._cap = self.threshold / self.window
        # Constants of the per-thruster loop, the shifts in residual units (sigmas):
        # (I_idle, k_I, lost gain, jam offset, lag); and each thruster's
        # (max_forward, max_reverse, deadband) for limit_command_values.
        self._effort_limits = [
            (float(m.max_forward), float(m.max_reverse), float(m.deadband)) for m in self.thrusters
        ]
        self._constants = [
            (
                m.I_idle,
                m.k_I,
                m.k_I * inv_sigma,
                (m.I_stall - m.I_idle) * inv_sigma,
                math.exp(-self.period / m.tau) if m.tau > 0.0 else None,
            )
            for m in self.thrusters
        ]
        self._effort = [0.0] * n
        self._s_lost = [0.0] * n
        self._s_jam = [0.0] * n
        self._mode = [0] * n
        self._detected: list[float | None] = [None] * n
        self._residual = [0.0] * n
        self._observable = [False] * n
        self._evidence = [0.0] * n
        self.reset()

    def reset(self) -> None:
        """Forget every declared fault and all accumulated evidence; zero the lag state."""
        for i in range(self.n_thrusters):
            self._effort[i] = 0.0
            self._s_lost[i] = 0.0
            self._s_jam[i] = 0.0
            self._mode[i] = 0
            self._detected[i] = None
            self._evidence[i] = 0.0
        self._t_last = -math.inf
        self._publish_latched()

    def _publish_latched(self) -> None:
        """Rebuild the shared read-only snapshots of what only changes on a declaration."""
        self._psi_out = _frozen([0.0 if m else 1.0 for m in self._mode], float)
        self._mode_out = _frozen(self._mode, np.int64)
        self._detected_out = tuple(self._detected)

    def _as_list(self, name: str, values, unit: str) -> list[float]:
        n = self.n_thrusters
        if isinstance(values, np.ndarray):
            if values.shape != (n,) or values.dtype.kind not in "fiu":
                msg = (
                    f"{name} must be a real array of shape ({n},) ({unit}), "
                    f"got shape {values.shape} dtype {values.dtype}"
                )
                raise ConfigurationError(msg)
            out = values.tolist()
        else:
            try:
                out = [float(v) for v in values]
            except (TypeError, ValueError) as exc:
                msg = f"{name} must be {n} numbers ({unit}), got {values!r}"
                raise ConfigurationError(msg) from exc
            if len(out) != n:
                msg = f"{name} must hold {n} values, got {len(out)}"
                raise ConfigurationError(msg)
        if not math.isfinite(sum(out)):
            bad = [i + 1 for i, v in enumerate(out) if not math.isfinite(v)]
            msg = f"{name} must be finite ({unit}); thruster(s) {bad or 'all'} are not: {out}"
            raise ConfigurationError(msg)
        return out

    def update(self, t: float, thrust_cmd, current) -> FdiOutput:
        """Take one current measurement and return the updated fault belief.

        Parameters
        ----------
        t : float
            Time of the current measurement (s); strictly increasing.
        thrust_cmd : array_like, shape (n,)
            Command the plant held while ``current`` was produced (the
            previous control step's command): N for ideal thrusters, whose
            deadband and limits are applied here; for a vehicle on measured
            curves the ESC commands (``ControlOutput.command``, the curves'
            command unit), whose believed curves give the expected currents.
        current : array_like, shape (n,)
            Measured motor currents (A).

        Returns
        -------
        FdiOutput

        Raises
        ------
        ConfigurationError
            On a wrong shape, a non-finite value or a time that does not increase;
            the detector's state is then unchanged.
        """
        try:
            t = float(t)
        except (TypeError, ValueError) as exc:
            msg = f"t must be a time in seconds, got {t!r}"
            raise ConfigurationError(msg) from exc
        if not (math.isfinite(t) and t > self._t_last):
            msg = f"t must be a finite time (s) after the previous update {self._t_last}, got {t!r}"
            raise ConfigurationError(msg)
        cmd = self._as_list("thrust_cmd", thrust_cmd, "N")
        cur = self._as_list("current", current, "A")
        if self._on_curves:
            self._t_last = t
            return self._update_curves(cmd, cur)
        held = limit_command_values(cmd, self._effort_limits)
        self._t_last = t

        constants = self._constants
        inv_sigma = self._inv_sigma
        effort = self._effort
        shifts = []
        for i in range(self.n_thrusters):
            idle, k_i, lost_gain, jam_offset, lag = constants[i]
            u = held[i]
            if lag is not None:
                u = u + (effort[i] - u) * lag
                effort[i] = u
            a = u if u >= 0.0 else -u
            d_lost = lost_gain * a  # lost propeller shifts r by -d_lost
            d_jam = jam_offset - d_lost if a != 0.0 else 0.0  # a jam shifts r by +d_jam
            shifts.append(((cur[i] - idle - k_i * a) * inv_sigma, d_lost, d_jam))
        return self._accumulate(shifts)

    def _update_curves(self, cmd: list[float], cur: list[float]) -> FdiOutput:
        """:meth:`update` of a vehicle on measured curves: each thruster's held ESC command
        ``cmd[i]`` against its believed curve's currents (:meth:`ThrusterCurrentModel.currents`)."""
        inv_sigma = self._inv_sigma
        shifts = []
        for i, model in enumerate(self.thrusters):
            healthy, lost, jammed = model.currents(cmd[i])
            d_lost = (healthy - lost) * inv_sigma  # a lost propeller shifts r by -d_lost
            d_jam = 0.0 if jammed is None else (jammed - healthy) * inv_sigma
            shifts.append(((cur[i] - healthy) * inv_sigma, d_lost, d_jam))
        return self._accumulate(shifts)

    def _accumulate(self, shifts: list[tuple[float, float, float]]) -> FdiOutput:
        """The two CUSUMs of every thruster, its latch and the output, from each thruster's
        ``(r, d_lost, d_jam)``: the normalised residual and the shifts a lost propeller
        (``-d_lost``) and a jam (``+d_jam``) would make in it (both current models)."""
        cap = self._cap
        h = self.threshold
        min_snr = self.min_snr
        s_lost, s_jam, mode = self._s_lost, self._s_jam, self._mode
        residual, observable, evidence = self._residual, self._observable, self._evidence
        changed = False
        for i, (r, d_lost, d_jam) in enumerate(shifts):
            residual[i] = r
            observable[i] = d_lost >= min_snr and abs(d_jam) >= min_snr
            if mode[i]:
                continue
            inc = -d_lost * (r + 0.5 * d_lost)
            s = s_lost[i] + (inc if inc < cap else cap)
            s_lost[i] = s if s > 0.0 else 0.0
            inc = d_jam * (r - 0.5 * d_jam)
            s = s_jam[i] + (inc if inc < cap else cap)
            s_jam[i] = s if s > 0.0 else 0.0
            s = s_lost[i] if s_lost[i] > s_jam[i] else s_jam[i]
            evidence[i] = s / h
            if s >= h:
                mode[i] = FAULT_JAMMED if s_jam[i] >= s_lost[i] else FAULT_LOST_PROPELLER
                self._detected[i] = self._t_last
                changed = True
        if changed:
            self._publish_latched()
        return FdiOutput(
            self._t_last,
            self._psi_out,
            self._mode_out,
            self._detected_out,
            tuple(observable),
            tuple(residual),
            tuple(evidence),
            changed,
        )

    def fault_signature(
        self, thrust: float, mode: int = FAULT_LOST_PROPELLER, thruster: int = 1
    ) -> float:
        """:func:`fault_signature` (sigmas) of thruster ``thruster`` (1-based) for this detector."""
        model = _thruster_of(self.thrusters, thruster)
        thrust = float(thrust)
        if not math.isfinite(thrust):
            msg = f"thrust must be a finite force (N), got {thrust!r}"
            raise ConfigurationError(msg)
        return _signature(thrust, mode, model, self.current_noise_sigma)

    def expected_latency(
        self, thrust: float, mode: int = FAULT_LOST_PROPELLER, thruster: int = 1
    ) -> float:
        """:func:`expected_detection_latency` (s) with this detector's settings."""
        return expected_detection_latency(
            thrust,
            mode,
            vehicle=self.vehicle,
            thruster=thruster,
            current_noise_sigma=self.current_noise_sigma,
            period=self.period,
            threshold=self.threshold,
            window=self.window,
        )
