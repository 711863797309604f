"""``ftc-cosim analyze``: linear stability analysis of a scenario, confirmed by co-simulation."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from co_sim import __version__
from co_sim.analysis.confirmations import METHOD, Bound, confirm, isolate
from co_sim.analysis.plant_loop import (
    AXIS_GROUPS,
    ScenarioLoop,
    controller_gain,
    linearize_scenario_plant,
    mode_groups,
    operating_point,
    with_controller,
)
from co_sim.errors import UsageError
from co_sim.fmu import variables as fv
from co_sim.outputs import fresh_dir, prepare_output_dir
from co_sim.scenario.spec import Scenario, load_scenario
from ftc_component import analysis as la
from ftc_component.kinematics import check_pitch
from ftc_component.parameters import AXIS_NAMES, N_DOF

__all__ = [
    "OUTPUT_FILES",
    "configure",
    "run",
    "resolve_analysis_scenario",
    "analyze_scenario",
    "write_analysis",
]

OUTPUT_FILES = (
    "analysis.json",
    "report.md",
    "pole_map.png",
    "margins.png",
    "root_locus_k.png",
    "period_sweep.png",
    "confirmations.png",
)
"""Files ``ftc-cosim analyze`` writes; an existing one is never overwritten silently."""

_PERIOD_SWEEP_POINTS = 60
_FACTOR_SWEEP_POINTS = 41
_FACTOR_SWEEP_MAX = 10.0


# --------------------------------------------------------------------------- CLI


def _six_floats(values: list[float] | None, name: str) -> np.ndarray | None:
    if values is None:
        return None
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        msg = f"{name} must be finite, got {values}"
        raise UsageError(msg)
    return arr


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ftc-cosim analyze``."""
    parser.add_argument(
        "scenario",
        nargs="?",
        default="case1",
        metavar="SCENARIO",
        help="built-in name (case1, case2) or a scenario TOML file (default: case1)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="output directory (default: runs/analyze-<scenario>, a fresh one each time)",
    )
    parser.add_argument(
        "--force", action="store_true", help="replace the outputs of an earlier analysis in DIR"
    )
    parser.add_argument(
        "--plant",
        choices=("fmu", "python"),
        default="fmu",
        help="plant to linearise and co-simulate: the FMU (default) or the Python model",
    )
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2)
    parser.add_argument(
        "--period", type=float, metavar="S", help="control period h (s; overrides the scenario's)"
    )
    parser.add_argument(
        "--hydro-scale",
        type=float,
        metavar="K",
        help="model-error factor k on M_A, C_A, D (overrides controller.hydro_scale)",
    )
    parser.add_argument(
        "--kp", type=float, nargs=N_DOF, metavar="KP", help="6 position gains (1/s^2)"
    )
    parser.add_argument(
        "--kv", type=float, nargs=N_DOF, metavar="KV", help="6 velocity gains (1/s)"
    )
    parser.add_argument(
        "--operating-point",
        type=float,
        nargs=N_DOF,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="linearisation pose (m, deg); default: the scenario's depth and attitude",
    )
    parser.add_argument(
        "--no-confirm",
        action="store_true",
        help="skip the confirmation co-simulations (linear analysis only)",
    )


def _validate_gains(kp: np.ndarray, kv: np.ndarray) -> None:
    for name, gains, unit in (("Kp", kp, "1/s^2"), ("Kv", kv, "1/s")):
        if np.any(gains <= 0.0):
            msg = f"{name} must be > 0 ({unit}) on every axis, got {gains.tolist()}"
            raise UsageError(msg)


def resolve_analysis_scenario(args: argparse.Namespace) -> tuple[Scenario, np.ndarray]:
    """The scenario to analyse, with the command line's overrides, and its operating point.

    ``--kp``/``--kv`` become ``wn = sqrt(Kp)``, ``zeta = Kv / (2 sqrt(Kp))``;
    ``--period`` also sets the duration to a whole number of periods; the
    operating point's depth and attitude become the trajectory's (its x and y
    do not matter: the dynamics are invariant under horizontal translation).

    Raises
    ------
    UsageError
        Gains <= 0, a period <= 0, a factor <= 0.
    KinematicSingularityError
        An operating point with ``|pitch|`` at 90 deg.
    """
    scenario = load_scenario(args.scenario)
    spec = scenario.controller
    kp = _six_floats(getattr(args, "kp", None), "Kp")
    kv = _six_floats(getattr(args, "kv", None), "Kv")
    wn = np.array(spec.wn)
    zeta = np.array(spec.zeta)
    kp = wn**2 if kp is None else kp
    kv = 2.0 * zeta * wn if kv is None else kv
    _validate_gains(kp, kv)
    period = scenario.control_period_s if args.period is None else float(args.period)
    if not (math.isfinite(period) and period > 0.0):
        msg = f"control period must be a finite number > 0 s, got {args.period!r}"
        raise UsageError(msg)
    k = spec.hydro_scale if args.hydro_scale is None else float(args.hydro_scale)
    if not (math.isfinite(k) and k > 0.0):
        msg = f"hydro_scale (model-error factor k) must be a finite number > 0, got {k!r}"
        raise UsageError(msg)
    point = _six_floats(getattr(args, "operating_point", None), "operating point")
    if point is None:
        eta0 = operating_point(scenario)
    else:
        eta0 = np.concatenate([point[:3], np.radians(point[3:])])
    check_pitch(float(eta0[4]))
    controller = spec.model_dump(mode="json")
    wn_new = np.sqrt(kp)
    controller.update(wn=wn_new.tolist(), zeta=(kv / (2.0 * wn_new)).tolist(), hydro_scale=k)
    steps = max(1, round(scenario.duration_s / period))
    trajectory = scenario.trajectory.model_dump(mode="json")
    trajectory.update(depth_m=float(eta0[2]), attitude_deg=np.degrees(eta0[3:]).tolist())
    resolved = scenario.with_overrides(
        controller=controller,
        control_period_s=period,
        duration_s=steps * period,
        trajectory=trajectory,
    )
    return resolved, eta0


def _fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "inf"
    return f"{value:.{digits}g}"


def _print_summary(analysis: dict[str, Any], out_dir: Path) -> None:
    lines = [f"{analysis['scenario']}: linear analysis at h = {analysis['period_s']} s"]
    for b in analysis["bounds"]:
        unit = " s" if b["kind"] == "max_period_no_delay" else ""
        lines.append(
            f"  {b['kind']:<22} {b['group']:<11} {b['model']:<26} {_fmt(b['value'])}{unit}"
        )
    for c in analysis["confirmations"]:
        verdict = "confirmed" if c["confirmed"] else "NOT confirmed"
        lines.append(
            f"  co-sim {c['bound']} {c['group']} ({c['model']}): inside "
            f"{_fmt(c['inside_value'])} {c['inside_run']['verdict']}, outside "
            f"{_fmt(c['outside_value'])} {c['outside_run']['verdict']}: {verdict}"
        )
    lines.append(f"  results in {out_dir}")
    print("\n".join(lines))


def run(args: argparse.Namespace) -> int:
    """Run ``ftc-cosim analyze``.

    Exit 0 when every confirmation run behaved as the linearised sampled loop
    predicts (or none was asked for), 1 otherwise, 2 on bad input.
    """
    scenario, eta0 = resolve_analysis_scenario(args)
    out_dir = (
        args.out if args.out is not None else fresh_dir(Path("runs") / f"analyze-{scenario.name}")
    )
    prepare_output_dir(out_dir, OUTPUT_FILES, args.force, "analysis")
    analysis = analyze_scenario(
        scenario,
        eta0,
        plant=args.plant,
        fmi_version=args.fmi_version,
        confirm_bounds=not args.no_confirm,
    )
    write_analysis(analysis, out_dir)
    _print_summary(analysis, out_dir)
    disagreeing = [
        f"{c['bound']}/{c['group']}/{c['model']}"
        for c in analysis["confirmations"]
        if not (
            c["inside_run"]["agrees_with_linearised_plant"]
            and c["outside_run"]["agrees_with_linearised_plant"]
        )
    ]
    if disagreeing:
        print(
            "  co-simulation disagrees with the linearised sampled loop for: "
            + ", ".join(disagreeing),
            file=sys.stderr,
        )
        return 1
    return 0


# --------------------------------------------------------------------------- analysis


def _jsonable(value: Any) -> Any:
    """``value`` with numpy types converted and non-finite floats as None."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, complex):
        return [value.real, value.imag]
    return value


def _pairs(values: Any) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.asarray(values).ravel()]


def _group_min(per_axis: dict[str, float | None], group: str) -> float:
    values = [per_axis[AXIS_NAMES[i]] for i in AXIS_GROUPS[group]]
    return min(math.inf if v is None else float(v) for v in values)


def _relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    scale = float(np.max(np.abs(b)))
    return float(np.max(np.abs(a - b))) / scale if scale > 0.0 else float(np.max(np.abs(a)))


def _plant_record(scenario, eta0, thrust0, gain, plant_ss, plant, fmu_path, fmi_version):
    n = plant_ss.nstates
    states = list(fv.STATE_NAMES[:n])
    record = {
        "source": plant,
        "fmi_version": fmi_version if plant == "fmu" else None,
        "fmu": str(fmu_path) if fmu_path is not None else None,
        "operating_point": eta0.tolist(),
        "operating_point_units": "m, m, m, rad, rad, rad",
        "thrust0_N": thrust0.tolist(),
        "step_relative": la.DEFAULT_LINEARIZATION_STEP,
        "step_rule": "central differences, h_j = 1e-6 * max(1, |x0_j|) per state and input",
        "states": states,
        "inputs": list(fv.THRUST_CMD_NAMES),
        "A": np.asarray(plant_ss.A).tolist(),
        "B": np.asarray(plant_ss.B).tolist(),
        "open_loop_poles": _pairs(plant_ss.poles()),
        "controller_gain": np.asarray(gain).tolist(),
        "controller_gain_units": "N per (m, rad, m/s, rad/s) of y = [eta, nu]",
    }
    if plant == "fmu":
        python_ss = la.linearize_python_plant(
            eta0, np.zeros(N_DOF), thrust0, scenario.plant_parameters()
        )
        record["python_agreement"] = {
            "A_max_abs_diff_over_max_abs": _relative_difference(
                np.asarray(plant_ss.A), np.asarray(python_ss.A)
            ),
            "B_max_abs_diff_over_max_abs": _relative_difference(
                np.asarray(plant_ss.B), np.asarray(python_ss.B)
            ),
        }
    return record


def _bound_entry(kind: str, group: str, model: str, value: float, variant, scale) -> dict:
    return {
        "kind": kind,
        "group": group,
        "model": model,
        "value": value,
        "other_group_wn_scale": scale,
        "wn": list(variant.controller.wn) if variant is not None else None,
    }


def _period_sweep(analysis_gains, loop, variants, bounds_h) -> dict[str, Any]:
    kp, kv = analysis_gains
    finite = [h for h in bounds_h if math.isfinite(h)]
    h_hi = 2.0 * max(finite) if finite else 10.0
    h_lo = max(1e-3, 0.05 * min(finite)) if finite else 1e-3
    grid = np.geomspace(h_lo, h_hi, _PERIOD_SWEEP_POINTS)
    ideal = {}
    plant = {}
    for group, axes in AXIS_GROUPS.items():
        ideal[group] = [
            max(la.sampled_spectral_radius(kp[i], kv[i], h) for i in axes) for h in grid
        ]
        variant = variants.get(group) or loop.scenario
        config = with_controller(variant, hydro_scale=1.0)
        plant[group] = [loop.radius(config, h, group) for h in grid]
    return {"period_s": grid.tolist(), "double_integrator": ideal, "linearised_plant": plant}


def _factor_sweep(scenario, eta0, kp, kv, loop, variants, bounds_k) -> dict[str, Any]:
    finite = [k for k in bounds_k if math.isfinite(k)]
    k_hi = min(_FACTOR_SWEEP_MAX, max(2.0, 1.0 + 1.6 * (max(finite) - 1.0))) if finite else 2.0
    ks = np.linspace(1.0, k_hi, _FACTOR_SWEEP_POINTS)
    eig = la.model_error_eigenvalues(kp, kv, ks, scenario.plant_parameters(), eta0)
    sampled = {}
    for group in AXIS_GROUPS:
        variant = variants.get(group) or loop.scenario
        sampled[group] = [
            loop.radius(
                with_controller(variant, hydro_scale=float(k)), scenario.control_period_s, group
            )
            for k in ks
        ]
    return {
        "hydro_scale": ks.tolist(),
        "continuous_eigenvalues": [_pairs(row) for row in eig],
        "sampled_spectral_radius": sampled,
    }


def analyze_scenario(
    scenario: Scenario,
    eta0: Any = None,
    *,
    plant: str = "fmu",
    fmi_version: int = 2,
    fmu_path: Path | None = None,
    confirm_bounds: bool = True,
    simulate_run: Callable[[Scenario], Any] | None = None,
) -> dict[str, Any]:
    """The whole analysis of a scenario's loop, as a JSON-ready dict.

    1. :func:`ftc_component.linear_analysis.analyze` of the scenario's gains,
       control period and ``hydro_scale``: Eq. 13 poles, the double-integrator
       sampled bounds (SPEC sec. 6), loop margins, critical model factors.
    2. The plant linearised at the operating point (the FMU's Model Exchange
       interface, or the Python model) and the control block linearised
       there (:mod:`co_sim.analysis.plant_loop`); their zero-order-hold sampled loop
       gives the largest stable period per axis group (exact model) and the
       critical factor per group at the scenario's period.
    3. For every finite bound, a co-simulation just inside and just outside
       (:func:`co_sim.analysis.confirmations.confirm`).

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario (:func:`resolve_analysis_scenario`).
    eta0 : array_like, optional
        Operating point (NED m, rad); the scenario's hold pose by default.
    plant : {"fmu", "python"}
        Plant to linearise and to co-simulate.
    fmi_version : {2, 3}
        FMI version of the FMU when ``fmu_path`` is not given.
    fmu_path : Path, optional
        The plant FMU; built or taken from the cache by default.
    confirm_bounds : bool, optional
        Run the confirmation co-simulations.
    simulate_run : callable, optional
        ``simulate_run(scenario) -> RunResult``; :func:`co_sim.run.master.simulate`
        on ``plant`` by default.
    """
    from co_sim.run.master import simulate

    eta0 = operating_point(scenario) if eta0 is None else np.asarray(eta0, dtype=float)
    spec = scenario.controller
    wn = np.array(spec.wn)
    kp = wn**2
    kv = 2.0 * np.array(spec.zeta) * wn
    period = scenario.control_period_s
    params = scenario.plant_parameters()
    base = la.analyze(kp, kv, period, params=params, hydro_scale=spec.hydro_scale, eta0=eta0)

    if plant == "fmu" and fmu_path is None:
        from co_sim.fmu.build import ensure_fmu

        fmu_path = ensure_fmu(fmi_version)
    if simulate_run is None:

        def simulate_run(run_scenario: Scenario):
            return simulate(run_scenario, plant=plant, fmu_path=fmu_path)

    thrust0, gain = controller_gain(scenario, eta0)
    if np.any(np.abs(thrust0) >= params.thrust_max):
        msg = (
            f"the hold thrust {np.round(thrust0, 3).tolist()} N reaches thrust_max "
            f"{params.thrust_max} N: the plant cannot be linearised there"
        )
        raise UsageError(msg)
    plant_ss = linearize_scenario_plant(scenario, eta0, thrust0, plant=plant, fmu_path=fmu_path)
    version = None
    if plant == "fmu":
        from fmpy import read_model_description

        version = int(read_model_description(str(fmu_path)).fmiVersion[0])
    loop = ScenarioLoop(scenario, plant_ss, eta0)

    # --- the sampled loop of the linearised plant at the scenario's period
    closed = loop.loop(None, period)
    poles, pole_groups = mode_groups(closed.A)
    radius = {g: loop.radius(None, period, g) for g in AXIS_GROUPS}
    radius_all = float(np.max(np.abs(poles)))

    # --- bounds per group, each with the gains that isolate its group
    bounds: list[dict[str, Any]] = []
    to_confirm: list[Bound] = []
    period_variants: dict[str, Scenario] = {}
    factor_variants: dict[str, Scenario] = {}
    plant_period: dict[str, float] = {}
    plant_factor: dict[str, float] = {}
    notes: list[str] = []

    def add(kind: str, group: str, model: str, bound_of) -> tuple[Scenario | None, float]:
        found = isolate(loop, kind, group, bound_of)
        bounds.append(_bound_entry(kind, group, model, found.value, found.variant, found.scale))
        if found.variant is None:
            notes.append(f"{kind} of {group} ({model}): {found.reason}; not co-simulated")
        elif math.isfinite(found.value):
            to_confirm.append(Bound(kind, group, model, found.value, found.variant))
        return found.variant, found.value

    ideal_h = base["max_period_s"]["no_delay"]
    cont_k = base["critical_model_factor"]
    for group in AXIS_GROUPS:
        h_ideal = _group_min(ideal_h, group)
        add("max_period_no_delay", group, "double_integrator", lambda v, h=h_ideal: h)
        variant, value = add(
            "max_period_no_delay",
            group,
            "linearised_plant",
            lambda v, g=group: loop.max_period(with_controller(v, hydro_scale=1.0), g),
        )
        plant_period[group] = value
        if variant is not None:
            period_variants[group] = variant
    for group in AXIS_GROUPS:
        k_cont = _group_min(cont_k, group)
        add("critical_model_factor", group, "continuous_linearisation", lambda v, k=k_cont: k)
        variant, value = add(
            "critical_model_factor",
            group,
            "linearised_plant_sampled",
            lambda v, g=group: loop.critical_factor(v, g),
        )
        plant_factor[group] = value
        if variant is not None:
            factor_variants[group] = variant

    coupled_period = loop.max_period(with_controller(scenario, hydro_scale=1.0))
    coupled_factor = loop.critical_factor(scenario)
    confirmations = []
    if confirm_bounds:
        confirmations = [confirm(b, loop, simulate_run) for b in to_confirm]

    analysis = {
        "scenario": scenario.name,
        "package_version": __version__,
        "scenario_config": scenario.to_dict(),
        **base,
        "plant_linearization": _plant_record(
            scenario, eta0, thrust0, gain, plant_ss, plant, fmu_path, version
        ),
        "linearised_plant_loop": {
            "period_s": period,
            "hydro_scale": spec.hydro_scale,
            "poles": _pairs(poles),
            "pole_groups": pole_groups,
            "spectral_radius": {"all": radius_all, **radius},
            "stable": radius_all < 1.0,
            "max_period_s": {"scenario_gains": coupled_period, **plant_period},
            "critical_model_factor": {"scenario_gains": coupled_factor, **plant_factor},
            "model": (
                "plant linearised at rest at the operating point, discretised exactly under "
                "the zero-order hold of the thrust command, closed with the linearised "
                "control block; no measurement delay (as in the co-simulation)"
            ),
        },
        "bounds": bounds,
        "confirmation_method": {
            **METHOD,
            "plant": plant,
            "fmi_version": version,
        },
        "confirmations": confirmations,
        "notes": notes,
        "sweeps": {
            "period": _period_sweep(
                (kp, kv),
                loop,
                period_variants,
                [_group_min(ideal_h, g) for g in AXIS_GROUPS] + list(plant_period.values()),
            ),
            "factor": _factor_sweep(
                scenario,
                eta0,
                kp,
                kv,
                loop,
                factor_variants,
                [_group_min(cont_k, g) for g in AXIS_GROUPS] + list(plant_factor.values()),
            ),
        },
    }
    return _jsonable(analysis)


def write_analysis(analysis: dict[str, Any], out_dir: Path) -> list[Path]:
    """Write ``analysis.json``, the figures and ``report.md`` into ``out_dir``.

    Returns
    -------
    list of Path
        The files written.
    """
    from co_sim.analysis.figures import write_analysis_figures
    from co_sim.analysis.report import write_report

    out_dir = Path(out_dir)
    figures = write_analysis_figures(analysis, out_dir)
    analysis["figures"] = [p.name for p in figures]
    json_path = out_dir / "analysis.json"
    with open(json_path, "w", encoding="utf-8") as f:
        json.dump(analysis, f, indent=2, allow_nan=False)
        f.write("\n")
    report = write_report(analysis, out_dir / "report.md")
    return [json_path, report, *figures]
