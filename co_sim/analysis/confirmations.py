"""Co-simulation confirmation of stability bounds: just inside is stable, just outside diverges."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from co_sim.analysis.plant_loop import AXIS_GROUPS, ScenarioLoop, with_controller
from co_sim.scenario.spec import MISSION_KEYS, ORACLE_BELIEF, Scenario
from ftc_component.axes import N_DOF
from ftc_component.errors import ConfigurationError
from ftc_component.kinematics import kinematics_matrix

__all__ = [
    "BOUND_KINDS",
    "DELAY_BOUND_KIND",
    "PERIOD_BOUND_DELAYS",
    "INSIDE_FACTOR",
    "OUTSIDE_FACTOR",
    "GROWTH_LIMIT",
    "DECAY_LIMIT",
    "CONFIRMATION_THRUST_MAX_N",
    "GROUP_OFFSETS",
    "METHOD",
    "Bound",
    "probe_values",
    "other_group",
    "scale_group_wn",
    "Isolation",
    "isolate",
    "confirmation_scenario",
    "error_norm",
    "run_verdict",
    "confirm",
]

BOUND_KINDS = ("max_period_no_delay", "critical_model_factor")
"""What a bound limits: the control period h (s), or the model-error factor k."""

DELAY_BOUND_KIND = "max_period_one_step_delay"
"""A bound on the control period h (s) with one step of command delay: confirmed by
co-simulations with ``command_delay_steps=1`` (:func:`co_sim.run.master.simulate`),
when asked for (``ftc-cosim analyze --delay-bounds``)."""

PERIOD_BOUND_DELAYS = {BOUND_KINDS[0]: 0, DELAY_BOUND_KIND: 1}
"""Steps of command delay of each kind of period bound (s)."""

_KNOWN_KINDS = (*BOUND_KINDS, DELAY_BOUND_KIND)

INSIDE_FACTOR = 0.8
"""A period bound h is probed at 0.8 h; a factor bound k at ``1 + 0.8 (k - 1)``."""

OUTSIDE_FACTOR = 1.25
"""A period bound h is probed at 1.25 h; a factor bound k at ``1 + 1.25 (k - 1)``."""

GROWTH_LIMIT = 10.0
"""A run whose error norm reaches this multiple of its initial value is unstable."""

DECAY_LIMIT = 0.5
"""A run is stable when its error norm over the last fifth stays below this fraction."""

CONFIRMATION_THRUST_MAX_N = 1.0e4
"""Thrust limit (N per thruster, both ways) of the confirmation runs, far above ODIN's
40 N (and any vehicle's own), so that saturation does not mask the linear behaviour
under test."""

GROUP_OFFSETS = {"translation": 0.002, "rotation": 0.2}
"""Initial offset per axis of the group under test (m for translation, deg for
rotation): small, so that the loop stays linear while the error grows 10x."""

_ISOLATION_TRIES = 10
_ISOLATION_MARGIN = 1.5  # the other group must be stable up to 1.5x the outside probe
_MIN_STEPS = 20
_MAX_STEPS = 3000
_PREDICTED_DECAY = 1e-2  # inside runs last until the linear prediction decays to 1 %
_PREDICTED_GROWTH = 1e3  # outside runs last until it grows 1000x
_FINAL_FRACTION = 0.2
_TRACE_POINTS = 200

METHOD = {
    "inside": "0.8 h for a period bound h; 1 + 0.8 (k - 1) for a model-factor bound k",
    "outside": "1.25 h for a period bound h; 1 + 1.25 (k - 1) for a model-factor bound k",
    "error_norm": (
        "sqrt(sum over the group's axes of e_i^2 + (e_dot_i / wn_i)^2), e = x - x_d "
        "(angles wrapped, rad), e_dot = B(eta) nu - x_d_dot"
    ),
    "unstable": "the run stops early, or the error norm reaches 10x its initial value",
    "stable": "the run completes, the norm stays below 10x and ends (last fifth) below 0.5x",
    "scenario": (
        "hold trajectory at the scenario's depth and attitude, noise off, no faults, no "
        "current, oracle fault belief, thrust_max raised to 1e4 N, initial offset 2 mm "
        "(translation) or 0.2 deg (rotation) on each axis of the group under test only; "
        "period bounds with the exact model (k = 1), model-factor bounds at the scenario's "
        "control period"
    ),
    "isolation": (
        "the other group's wn is scaled (x0.5 per try for a period bound, x2 for a "
        "factor bound, zeta kept, its integral term dropped) until the linearised sampled "
        "loop is stable at the "
        "inside probe and, with the group under test held well inside its bound, still "
        "stable at 1.5x the outside probe; the gains used are recorded per bound"
    ),
    "duration": (
        "per run, the steps after which the linearised prediction has decayed to 1 % "
        "(inside) or grown 1000x (outside), within [20, 3000]"
    ),
}
"""The confirmation protocol, as recorded in ``analysis.json``."""


@dataclass(frozen=True)
class Bound:
    """One stability bound to confirm.

    Attributes
    ----------
    kind : str
        ``"max_period_no_delay"`` (a control period, s),
        ``"max_period_one_step_delay"`` (the same with one step of command delay) or
        ``"critical_model_factor"`` (a factor k on ``M_A``, ``C_A``, ``D``).
    group : str
        ``"translation"`` or ``"rotation"``.
    model : str
        The analysis that predicts it (e.g. ``"double_integrator"``).
    value : float
        The bound (s or 1), finite.
    variant : Scenario
        The scenario the runs use (the other group's gains possibly scaled, see
        :func:`isolate`).
    """

    kind: str
    group: str
    model: str
    value: float
    variant: Scenario

    def __post_init__(self) -> None:
        if self.kind not in _KNOWN_KINDS:
            msg = f"bound kind must be one of {_KNOWN_KINDS}, got {self.kind!r}"
            raise ConfigurationError(msg)
        if self.group not in AXIS_GROUPS:
            msg = f"group must be one of {sorted(AXIS_GROUPS)}, got {self.group!r}"
            raise ConfigurationError(msg)
        if not (math.isfinite(self.value) and self.value > 0.0):
            msg = f"a bound to confirm must be finite and > 0, got {self.value!r}"
            raise ConfigurationError(msg)
        if self.kind == "critical_model_factor" and self.value <= 1.0:
            msg = f"a model-factor bound must exceed 1, got {self.value!r}"
            raise ConfigurationError(msg)


def probe_values(kind: str, value: float, factor: float) -> float:
    """The probe ``factor`` times inside/outside a bound (see :data:`INSIDE_FACTOR`)."""
    if kind in PERIOD_BOUND_DELAYS:
        return factor * value
    return 1.0 + factor * (value - 1.0)


def other_group(group: str) -> str:
    """The axis group that is not ``group``."""
    return next(name for name in AXIS_GROUPS if name != group)


def scale_group_wn(scenario: Scenario, group: str, scale: float) -> Scenario:
    """``scenario`` with the natural frequencies of ``group``'s axes times ``scale``.

    ``zeta`` is kept; an integral term on ``group``'s axes is dropped (``Ki = 0``
    there): these are the gains of a group *not* under test (see :func:`isolate`),
    and its integral modes cannot be kept stable by scaling. Where the plant's
    damping is fast against the period (ODIN's rotation, ``I / d2 = 0.02 s``),
    the law cancels the damping only at ``t_k`` and the integral loop of the
    linearised plant is unstable at long periods whatever the gains (measured at
    h = 0.4 s: spectral radius above 1 for every scale of ``wn`` from 1 to 1/512
    with ``Ki / wn^3`` kept, below 1 without the integral term).
    """
    wn = list(scenario.controller.wn)
    ki = list(scenario.controller.ki)
    for i in AXIS_GROUPS[group]:
        wn[i] *= scale
        ki[i] = 0.0
    if not any(scenario.controller.ki):
        return with_controller(scenario, wn=wn)
    return with_controller(scenario, wn=wn, ki=ki)


def _delay_steps(kind: str) -> int:
    """Steps of command delay of a bound's runs (0 but for :data:`DELAY_BOUND_KIND`)."""
    return PERIOD_BOUND_DELAYS.get(kind, 0)


def _probe_config(bound_kind: str, variant: Scenario, value: float) -> tuple[Scenario, float]:
    """The controller variant and control period of a probe at ``value``."""
    if bound_kind in PERIOD_BOUND_DELAYS:
        return with_controller(variant, hydro_scale=1.0), value
    return with_controller(variant, hydro_scale=value), variant.control_period_s


def _predicted_radius(
    loop: ScenarioLoop, kind: str, variant: Scenario, value: float, group: str | None
) -> float:
    config, period = _probe_config(kind, variant, value)
    return loop.radius(config, period, group, _delay_steps(kind))


def _neutralised(kind: str, variant: Scenario, group: str) -> Scenario:
    """``variant`` with ``group`` moved well inside its bound (for checking the other group).

    A period bound scales roughly as ``1 / wn`` (double integrator) or faster
    (damping-dominated), so ``wn`` is divided by ``2 x 1.25 x 1.5``; a factor
    bound grows with ``Kv``, so ``wn`` is multiplied by the same 3.75.
    """
    factor = 2.0 * OUTSIDE_FACTOR * _ISOLATION_MARGIN
    return scale_group_wn(variant, group, 1.0 / factor if kind in PERIOD_BOUND_DELAYS else factor)


def _isolated(loop: ScenarioLoop, kind: str, group: str, variant: Scenario, value: float) -> bool:
    inside = probe_values(kind, value, INSIDE_FACTOR)
    margin = probe_values(kind, value, _ISOLATION_MARGIN * OUTSIDE_FACTOR)
    try:
        # Every mode is stable at the inside probe, and the other group's modes
        # stay stable beyond the outside probe once this group is kept well
        # inside its own bound (so its divergence cannot be taken for theirs).
        return (
            _predicted_radius(loop, kind, variant, inside, None) < 1.0
            and _predicted_radius(loop, kind, _neutralised(kind, variant, group), margin, None)
            < 1.0
        )
    except ConfigurationError:
        return False


@dataclass(frozen=True)
class Isolation:
    """Outcome of :func:`isolate`.

    Attributes
    ----------
    variant : Scenario or None
        The scenario to probe with; None when the bound could not be
        computed or no try isolates the group.
    value : float
        The bound for ``variant`` (+inf: nothing to confirm; NaN: not computed).
    scale : float
        The factor applied to the other group's ``wn``.
    reason : str
        Why ``variant`` is None (empty otherwise).
    """

    variant: Scenario | None
    value: float
    scale: float
    reason: str = ""


def isolate(
    loop: ScenarioLoop,
    kind: str,
    group: str,
    bound_of: Callable[[Scenario], float],
) -> Isolation:
    """Find gains of the other group under which a co-simulation probes ``group`` alone.

    Starting from the scenario's gains, the other group's ``wn`` is scaled
    (x0.5 per try for a period bound, x2 for a factor bound, ``zeta`` kept)
    until, in the linearised sampled loop, (1) every mode is stable at the
    inside probe and (2) with ``group`` kept well inside its own bound, every
    mode is still stable at 1.5x the outside probe (so the other group cannot
    diverge on its own in the outside run). ``bound_of(variant)`` gives the
    bound for each candidate (recomputed: the groups couple through ``zG``).
    """
    other = other_group(group)
    step = 0.5 if kind in PERIOD_BOUND_DELAYS else 2.0
    scale = 1.0
    value = math.nan
    for _ in range(_ISOLATION_TRIES):
        variant = scale_group_wn(loop.scenario, other, scale) if scale != 1.0 else loop.scenario
        try:
            value = float(bound_of(variant))
        except ConfigurationError as exc:
            return Isolation(None, math.nan, scale, f"the bound could not be computed: {exc}")
        if not math.isfinite(value) or _isolated(loop, kind, group, variant, value):
            return Isolation(variant, value, scale)
        scale *= step
    reason = (
        f"no scaling of the {other} group's wn (x1 to x{scale / step:g}) keeps that group "
        "stable up to 1.5x the outside probe, so a co-simulation could not probe this "
        "bound alone"
    )
    return Isolation(None, value, scale / step, reason)


def confirmation_scenario(
    scenario: Scenario, group: str, period: float, hydro_scale: float, steps: int
) -> Scenario:
    """The co-simulation that probes ``group`` at one (period, k) point.

    Hold at the scenario's depth and attitude, no noise, no faults, no ocean
    current (the linearisation is at rest in still water), the oracle fault
    belief, every thrust limit at :data:`CONFIRMATION_THRUST_MAX_N` (ODIN's
    ``thrust_max``, a vehicle's ``max_forward`` and ``max_reverse``; the
    controller's limit following it), and an initial offset of
    :data:`GROUP_OFFSETS` on each axis of ``group``; ``steps`` control periods.
    """
    offset = [0.0] * N_DOF
    for i in AXIS_GROUPS[group]:
        offset[i] = GROUP_OFFSETS[group]
    data = scenario.to_dict()
    controller = dict(data["controller"])
    controller.update(hydro_scale=hydro_scale, thrust_limit_N=None, fault_belief=ORACLE_BELIEF)
    # a mission's keys mean nothing to a hold (the scenario refuses keys its kind does not read)
    trajectory = {k: v for k, v in data["trajectory"].items() if k not in MISSION_KEYS}
    trajectory["kind"] = "hold"
    zero_noise = {key: 0.0 for key in data["noise"]}
    return scenario.with_overrides(
        name=f"{scenario.name}-confirm-{group}",
        duration_s=steps * period,
        control_period_s=period,
        trajectory=trajectory,
        noise=zero_noise,
        faults=[],
        current={},
        initial={"eta_offset": offset, "nu_offset": [0.0] * N_DOF},
        controller=controller,
        **_raised_thrust_limits(scenario, data),
    )


def _raised_thrust_limits(scenario: Scenario, data: dict[str, Any]) -> dict[str, Any]:
    """The scenario fields that set every thrust limit to :data:`CONFIRMATION_THRUST_MAX_N`.

    The vehicle's table gets ``max_forward`` and ``max_reverse`` on each thruster
    (its deadband and lag stay: they are part of the plant the linearisation describes).
    A thruster on a measured curve keeps it and the curve's range (its limits are the
    curve's ends; a curve is the thruster, not a setting): its confirmations run within
    the thrust it really has, which the report says.
    """
    vehicle = dict(data["vehicle"])
    limit = CONFIRMATION_THRUST_MAX_N
    vehicle["thrusters"] = [
        t if t.get("curve") is not None else {**t, "max_forward": limit, "max_reverse": limit}
        for t in vehicle["thrusters"]
    ]
    return {"vehicle": vehicle}


def error_norm(arrays: dict[str, np.ndarray], steps: int, axes: tuple[int, ...], wn) -> np.ndarray:
    """Per step, ``sqrt(sum_i e_i^2 + (e_dot_i / wn_i)^2)`` over ``axes`` (m and rad).

    ``e = x - x_d`` with angle errors wrapped to (-pi, pi], ``e_dot = B(eta) nu -
    x_d_dot``; ``wn`` (rad/s, per axis of the six) makes position and velocity
    errors commensurate.
    """
    eta = arrays["eta_true"][:steps]
    error = eta - arrays["x_d"][:steps]
    error[:, 3:] = np.mod(error[:, 3:] + np.pi, 2.0 * np.pi) - np.pi
    x_dot = np.array(
        [kinematics_matrix(e) @ n for e, n in zip(eta, arrays["nu_true"][:steps], strict=True)]
    ).reshape(-1, N_DOF)
    rate = x_dot - arrays["x_d_dot"][:steps]
    cols = list(axes)
    w = np.asarray(wn, dtype=float)[cols]
    return np.sqrt(np.sum(error[:, cols] ** 2 + (rate[:, cols] / w) ** 2, axis=1))


def run_verdict(result, axes: tuple[int, ...], wn) -> dict[str, Any]:
    """Stability verdict of one confirmation run (see :data:`METHOD`).

    Returns
    -------
    dict
        ``verdict`` (``"stable"``, ``"unstable"`` or ``"undecided"``),
        ``peak_ratio`` and ``final_ratio`` (error norm over its initial value:
        the maximum over the run, and over its last fifth), ``status``,
        ``steps``, and a decimated trace (``trace_t_s``, ``trace_ratio``).
    """
    n = result.steps
    if n == 0:
        return {
            "verdict": "unstable",
            "status": result.status,
            "steps": 0,
            "peak_ratio": None,
            "final_ratio": None,
            "trace_t_s": [],
            "trace_ratio": [],
        }
    norm = error_norm(result.arrays, n, axes, wn)
    ratio = norm / norm[0]
    tail = ratio[-max(1, int(round(_FINAL_FRACTION * n))) :]
    peak = float(np.max(ratio)) if np.all(np.isfinite(ratio)) else math.inf
    final = float(np.max(tail)) if np.all(np.isfinite(tail)) else math.inf
    if not result.completed or peak >= GROWTH_LIMIT:
        verdict = "unstable"
    elif final <= DECAY_LIMIT:
        verdict = "stable"
    else:
        verdict = "undecided"
    keep = np.unique(np.linspace(0, n - 1, min(n, _TRACE_POINTS)).round().astype(int))
    return {
        "verdict": verdict,
        "status": result.status,
        "steps": n,
        "peak_ratio": peak if math.isfinite(peak) else None,
        "final_ratio": final if math.isfinite(final) else None,
        "trace_t_s": [float(t) for t in result.arrays["t"][keep]],
        "trace_ratio": [float(r) if math.isfinite(r) else None for r in ratio[keep]],
    }


def _steps_for(radius: float) -> int:
    if radius < 1.0:
        steps = math.log(_PREDICTED_DECAY) / math.log(max(radius, 1e-12))
    elif radius > 1.0:
        steps = math.log(_PREDICTED_GROWTH) / math.log(radius)
    else:
        steps = _MAX_STEPS
    return int(min(_MAX_STEPS, max(_MIN_STEPS, math.ceil(steps))))


def _probe(
    bound: Bound,
    loop: ScenarioLoop,
    value: float,
    simulate_run: Callable[[Scenario], Any],
) -> dict[str, Any]:
    config, period = _probe_config(bound.kind, bound.variant, value)
    delay = _delay_steps(bound.kind)
    radius = loop.radius(config, period, bound.group, delay)
    steps = _steps_for(radius)
    run_scenario = confirmation_scenario(
        config, bound.group, period, config.controller.hydro_scale, steps
    )
    result = (
        simulate_run(run_scenario, command_delay_steps=delay)
        if delay
        else (simulate_run(run_scenario))
    )
    verdict = run_verdict(result, AXIS_GROUPS[bound.group], run_scenario.controller.wn)
    predicted = radius < 1.0
    expected = "stable" if predicted else "unstable"
    return {
        "value": value,
        "control_period_s": period,
        "hydro_scale": config.controller.hydro_scale,
        "wn": list(run_scenario.controller.wn),
        "zeta": list(run_scenario.controller.zeta),
        "duration_s": run_scenario.duration_s,
        "predicted_spectral_radius": radius,
        "predicted_stable": predicted,
        **verdict,
        "agrees_with_linearised_plant": verdict["verdict"] == expected,
    }


def confirm(
    bound: Bound,
    loop: ScenarioLoop,
    simulate_run: Callable[[Scenario], Any],
) -> dict[str, Any]:
    """Co-simulate just inside and just outside ``bound`` and compare with the prediction.

    Parameters
    ----------
    bound : Bound
        The bound and the scenario variant to probe it with.
    loop : ScenarioLoop
        The linearised sampled loop, which predicts each run's stability
        (``predicted_spectral_radius`` of the group's modes) and sets its length.
    simulate_run : callable
        ``simulate_run(scenario) -> RunResult``, e.g. :func:`co_sim.run.master.simulate`
        on the FMU; for a :data:`DELAY_BOUND_KIND` bound it is called with
        ``command_delay_steps=1`` too.

    Returns
    -------
    dict
        ``bound`` (kind), ``group``, ``model``, ``value``, ``inside_value``,
        ``outside_value``, ``inside_stable``, ``outside_stable``, ``confirmed``
        (inside stable and outside unstable), ``wn`` of the variant,
        ``isolation_check`` (the loop with this group held well inside its
        bound, at 1.5x the outside probe: its spectral radius is below 1 when
        the other group cannot diverge on its own), and the two runs in
        ``inside_run`` and ``outside_run``.
    """
    inside = _probe(bound, loop, probe_values(bound.kind, bound.value, INSIDE_FACTOR), simulate_run)
    outside = _probe(
        bound, loop, probe_values(bound.kind, bound.value, OUTSIDE_FACTOR), simulate_run
    )
    margin = probe_values(bound.kind, bound.value, _ISOLATION_MARGIN * OUTSIDE_FACTOR)
    check = _neutralised(bound.kind, bound.variant, bound.group)
    inside_stable = inside["verdict"] == "stable"
    outside_stable = outside["verdict"] == "stable"
    return {
        "bound": bound.kind,
        "group": bound.group,
        "model": bound.model,
        "value": bound.value,
        "unit": "s" if bound.kind in PERIOD_BOUND_DELAYS else "1",
        "inside_value": inside["value"],
        "outside_value": outside["value"],
        "inside_stable": inside_stable,
        "outside_stable": outside_stable,
        "outside_unstable": outside["verdict"] == "unstable",
        "confirmed": inside_stable and outside["verdict"] == "unstable",
        "wn": list(bound.variant.controller.wn),
        "isolation_check": {
            "probe": margin,
            "wn": list(check.controller.wn),
            "spectral_radius": _predicted_radius(loop, bound.kind, check, margin, None),
        },
        "inside_run": inside,
        "outside_run": outside,
    }
