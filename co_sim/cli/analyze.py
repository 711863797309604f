"""``ftc-cosim analyze``: linear stability analysis of a scenario, confirmed by co-simulation."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from co_sim.cli.types import add_ki_option, axis_values, positive_float, seconds
from co_sim.run.names import PLANT_KINDS
from co_sim.scenario.vehicle_file import BUILTIN_VEHICLES
from ftc_component.axes import N_DOF

if TYPE_CHECKING:
    import numpy as np

    from co_sim.scenario.spec import Scenario

__all__ = ["configure", "run", "resolve_analysis_scenario"]

# The analysis (co_sim.analysis, ftc_component.analysis, python-control) is
# imported in run() only: building the command line imports every command's
# module, and a co-simulation run must not pay for the analysis.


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
        choices=PLANT_KINDS,
        default="fmu",
        help="plant to linearise and co-simulate: the FMU (default) or the Python model",
    )
    parser.add_argument(
        "--vehicle",
        metavar="NAME|FILE",
        help=(
            f"the vehicle to analyse: a built-in ({', '.join(BUILTIN_VEHICLES)}) or a vehicle "
            "TOML file (overrides the scenario's vehicle)"
        ),
    )
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2)
    parser.add_argument(
        "--period",
        type=seconds(allow_zero=False),
        metavar="S",
        help="control period h (s; overrides the scenario's)",
    )
    parser.add_argument(
        "--hydro-scale",
        type=positive_float("hydro_scale (model-error factor k)"),
        metavar="K",
        help="model-error factor k on M_A, C_A, D (overrides controller.hydro_scale)",
    )
    parser.add_argument(
        "--kp", type=float, nargs=N_DOF, metavar="KP", help="6 position gains (1/s^2)"
    )
    parser.add_argument(
        "--kv", type=float, nargs=N_DOF, metavar="KV", help="6 velocity gains (1/s)"
    )
    add_ki_option(parser, "overrides the scenario's controller.ki")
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
    parser.add_argument(
        "--delay-bounds",
        action="store_true",
        help=(
            "also find the period bounds with one step of command delay (a Jacobi master's "
            "coupling) and confirm them by co-simulation with command_delay_steps = 1"
        ),
    )


def resolve_analysis_scenario(args: argparse.Namespace) -> tuple[Scenario, np.ndarray]:
    """The scenario and operating point (NED m, rad) that ``args`` asks to analyse.

    ``--vehicle`` replaces the scenario's vehicle first (``Scenario.with_overrides``:
    a bad name or file raises ``ScenarioError`` naming the key, exit 2); then
    :func:`co_sim.analysis.analyze.analysis_scenario` applies the other overrides
    (``--ki``: one value for every axis or six, :func:`co_sim.cli.types.axis_values`).
    """
    from co_sim.analysis.analyze import analysis_scenario
    from co_sim.scenario.spec import load_scenario

    scenario = load_scenario(args.scenario)
    vehicle_option = getattr(args, "vehicle", None)
    if vehicle_option is not None:
        scenario = scenario.with_overrides(vehicle=vehicle_option)
    ki = getattr(args, "ki", None)
    return analysis_scenario(
        scenario,
        kp=getattr(args, "kp", None),
        kv=getattr(args, "kv", None),
        period=args.period,
        hydro_scale=args.hydro_scale,
        pose_deg=getattr(args, "operating_point", None),
        ki=None if ki is None else axis_values(ki, "--ki"),
    )


def _fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "inf"
    return f"{value:.{digits}g}"


def _tracking_lines(analysis: dict[str, Any]) -> list[str]:
    """The tracking error of the reference (Eq. 13 driven by the model error) and its check."""
    dynamics = analysis.get("tracking_error_dynamics")
    if not dynamics:
        return []
    text = (
        f"  tracking error along the {dynamics['kind']} (Eq. 13 driven by the model error): "
        f"position RMS {_fmt(1e3 * dynamics['position_error_rms_m'], 3)} mm, max "
        f"{_fmt(1e3 * dynamics['position_error_max_m'], 3)} mm"
    )
    if "cross_track_rms_m" in dynamics:
        text += f", cross-track RMS {_fmt(1e3 * dynamics['cross_track_rms_m'], 3)} mm"
    lines = [text]
    if not dynamics["within_authority"]:
        lines.append(
            "    the reference exceeds the thrusters' authority (analysis.json: "
            "tracking_error_dynamics.authority): the real run saturates there, the prediction "
            "assumes it does not"
        )
    check = analysis.get("tracking_confirmation")
    if check and "ratio" in check:
        ratios = ", ".join(
            f"{key.replace('_rms_m', '')} {'-' if value is None else _fmt(value, 4)}"
            for key, value in check["ratio"].items()
        )
        verdict = "confirmed" if check["confirmed"] else "NOT confirmed"
        lines.append(
            f"    co-sim (noise off, limits raised): predicted / co-simulated RMS {ratios} "
            f"(within {_fmt(check['factor'])}x or 0.1 mm): {verdict}"
        )
    elif check:
        lines.append(f"    co-sim: {check['status']}: NOT confirmed")
    return lines


def _print_summary(analysis: dict[str, Any], out_dir: Path) -> None:
    lines = [f"{analysis['scenario']}: linear analysis at h = {analysis['period_s']} s"]
    gains = analysis["gains"]
    if "Ki" in gains:
        lines.append(f"  integral gains Ki (1/s^3): {', '.join(_fmt(k) for k in gains['Ki'])}")
        for axis, poles in analysis["error_poles"].items():
            if len(poles) == 3:
                text = ", ".join(f"{re:.4g}{im:+.4g}j" if im else f"{re:.4g}" for re, im in poles)
                lines.append(f"  poles {axis:<5} {text} (1/s)")
    for b in analysis["bounds"]:
        unit = " s" if b["kind"].startswith("max_period") else ""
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
    tracking = analysis.get("tracking_prediction")
    if tracking:
        lines.append(
            f"  tracking error left by k = {_fmt(tracking['hydro_scale'])}: position RMS "
            f"{_fmt(1e3 * tracking['position_error_rms_m'], 3)} mm, max "
            f"{_fmt(1e3 * tracking['position_error_max_m'], 3)} mm"
        )
    lines += _tracking_lines(analysis)
    motion = analysis.get("model_error_in_motion")
    if motion:
        lines.append(
            f"  critical k moving at {_fmt(motion['speed_m_s'], 3)} m/s: "
            f"{_fmt(motion['critical_model_factor_coupled'])} (coupled)"
        )
    near = analysis.get("deadband", {}).get("thrusters")
    if near:
        lines.append(
            f"  warning: thruster(s) {', '.join(map(str, near))} hover within "
            f"{_fmt(analysis['deadband']['distance_N'])} N of their curve's deadband: the "
            "linear bounds do not apply to them (report.md, Note)"
        )
    lines.append(f"  results in {out_dir}")
    print("\n".join(lines))


def run(args: argparse.Namespace) -> int:
    """Run ``ftc-cosim analyze``.

    Exit 0 when every confirmation run behaved as the linearised sampled loop
    predicts (or none was asked for), 1 otherwise, 2 on bad input.
    """
    from co_sim.analysis.analyze import (
        OUTPUT_FILES,
        analyze_scenario,
        disagreements,
        write_analysis,
    )
    from co_sim.outputs import fresh_dir, output_lock, prepare_output_dir

    scenario, eta0 = resolve_analysis_scenario(args)
    out_dir = (
        args.out if args.out is not None else fresh_dir(Path("runs") / f"analyze-{scenario.name}")
    )
    with output_lock(out_dir, "analyze"):
        prepare_output_dir(out_dir, OUTPUT_FILES, args.force, "analysis")
        analysis = analyze_scenario(
            scenario,
            eta0,
            plant=args.plant,
            fmi_version=args.fmi_version,
            confirm_bounds=not args.no_confirm,
            delay_bounds=getattr(args, "delay_bounds", False),
        )
        write_analysis(analysis, out_dir)
    _print_summary(analysis, out_dir)
    disagreeing = disagreements(analysis)
    if disagreeing:
        print(
            "  co-simulation disagrees with the linearised sampled loop for: "
            + ", ".join(disagreeing),
            file=sys.stderr,
        )
        return 1
    return 0
