"""``ftc-cosim run``: co-simulate scenarios and write summary, log and figures."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from co_sim.cli.types import (
    add_ki_option,
    add_vehicle_option,
    axis_values,
    int_at_least,
    seconds,
)
from co_sim.errors import ScenarioError, UsageError
from co_sim.osp.formats import SSP_SUFFIX
from co_sim.outputs import fresh_dir, os_error_text
from co_sim.run.directory import OSP_DIR, plot_runs_together, run_to_directory
from co_sim.run.live import DEFAULT_LIVE_PORT, DEFAULT_PACE, LIVE_HOST, LiveView
from co_sim.run.names import (
    ALL_MASTERS,
    DEFAULT_SSP_MASTER,
    FMU_PLANT,
    NATIVE_MASTER,
    PLANT_KINDS,
    SSP_MASTERS,
)
from co_sim.scenario.spec import BUILTIN_SCENARIOS, FAULT_BELIEFS, Scenario, load_scenario
from ftc_component.allocation import ALLOCATOR_NAMES

__all__ = ["configure", "run", "add_scenario_options", "read_scenario", "resolve_scenario"]

_RUNS_DIR = Path("runs")
"""Where runs go without ``--out``: ``runs/<scenario>``, a fresh one each time."""


def add_scenario_options(parser: argparse.ArgumentParser) -> None:
    """The scenario overrides shared by ``run`` and other commands."""
    parser.add_argument(
        "--seed", type=int_at_least(0, "seed"), help="noise seed (overrides the scenario's)"
    )
    parser.add_argument(
        "--allocator",
        choices=ALLOCATOR_NAMES,
        help="thrust allocator (overrides the scenario's)",
    )
    parser.add_argument(
        "--duration", type=seconds(allow_zero=False), metavar="S", help="duration (s)"
    )
    parser.add_argument(
        "--period", type=seconds(allow_zero=False), metavar="S", help="control period (s)"
    )
    parser.add_argument(
        "--fault-belief",
        choices=FAULT_BELIEFS,
        help="where Psi comes from: the true faults (the paper) or the current-based detector",
    )
    add_vehicle_option(parser, "overrides the scenario's; its plant FMU is built on first use")
    add_ki_option(parser, "overrides the scenario's")


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ftc-cosim run``."""
    parser.add_argument(
        "scenarios",
        nargs="+",
        metavar="SCENARIO",
        help=f"built-in name ({', '.join(BUILTIN_SCENARIOS)}) or a scenario TOML file;"
        " several run in turn",
    )
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="output directory (default: runs/<scenario>, a fresh one each time)",
    )
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2)
    parser.add_argument("--plant", choices=PLANT_KINDS, default=FMU_PLANT)
    parser.add_argument(
        "--master",
        choices=ALL_MASTERS,
        default=None,
        help=f"native (default): this package's loop; libcosim: the exported OSP system "
        f"(plant FMU + controller FMU, in DIR/{OSP_DIR}) stepped by libcosim (needs the "
        f"'osp' extra); for an SSP package: {', '.join(SSP_MASTERS)} "
        f"(default {DEFAULT_SSP_MASTER})",
    )
    parser.add_argument(
        "--parameter-set",
        metavar="NAME",
        help="for an SSP package: the parameter set to run (default: the package's first)",
    )
    add_scenario_options(parser)
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    parser.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 2) before running a scenario whose reference demands more thrust "
        "than its thrusters give, healthy or after its faults (without it: a warning)",
    )
    parser.add_argument(
        "--force", action="store_true", help="replace the outputs of an earlier run in DIR"
    )
    parser.add_argument(
        "--live",
        action="store_true",
        help=f"serve the run to Foxglove as it goes (a Foxglove WebSocket server on "
        f"{LIVE_HOST}; needs the 'live' extra); the run starts when Foxglove subscribes",
    )
    parser.add_argument(
        "--port",
        type=int_at_least(0, "port"),
        default=DEFAULT_LIVE_PORT,
        help=f"--live: the server's TCP port (default {DEFAULT_LIVE_PORT}; 0: any free one)",
    )
    parser.add_argument(
        "--pace",
        type=float,
        default=DEFAULT_PACE,
        metavar="X",
        help=f"--live: simulated seconds per wall-clock second (default {DEFAULT_PACE}; "
        f"0: as fast as possible)",
    )


def read_scenario(spec: str) -> Scenario:
    """:func:`~co_sim.scenario.spec.load_scenario`, with an OS error (a directory
    the user may not enter) as a :class:`~co_sim.errors.ScenarioError` naming the file."""
    try:
        return load_scenario(spec)
    except OSError as exc:
        msg = f"cannot read scenario file {spec!r}: {os_error_text(exc)}"
        raise ScenarioError(msg) from None


def resolve_scenario(spec: str, args: argparse.Namespace) -> Scenario:
    """Load a scenario and apply the command-line overrides (validated again)."""
    scenario = read_scenario(spec)
    changes: dict = {}
    if getattr(args, "seed", None) is not None:
        changes["seed"] = args.seed
    if getattr(args, "duration", None) is not None:
        changes["duration_s"] = args.duration
    if getattr(args, "period", None) is not None:
        changes["control_period_s"] = args.period
    if getattr(args, "vehicle", None) is not None:
        changes["vehicle"] = args.vehicle
    controller = scenario.controller.model_dump(mode="json")
    if getattr(args, "allocator", None) is not None:
        controller["allocator"] = args.allocator
    if getattr(args, "fault_belief", None) is not None:
        controller["fault_belief"] = args.fault_belief
    if getattr(args, "ki", None) is not None:
        controller["ki"] = axis_values(args.ki, "--ki")
    if controller != scenario.controller.model_dump(mode="json"):
        changes["controller"] = controller
    return scenario.with_overrides(**changes) if changes else scenario


def _report(result, out_dir: Path) -> None:
    s = result.summary
    # the status's first word here; a stopped run's full reason goes to stderr
    line = f"{s['scenario']}: {result.status.split(':')[0]}, {result.steps} steps"
    if s.get("position_error_rms_m") is not None and s.get("attitude_error_rms_deg") is not None:
        line += (
            f", position error RMS {s['position_error_rms_m'] * 1e3:.2f} mm"
            f" (max {s['position_error_max_m'] * 1e3:.2f} mm),"
            + (
                f" steady {s['position_error_steady_m'] * 1e3:.2f} mm in the current,"
                if any(s.get("current_ned_mean_mps") or ())
                else ""
            )
            + f" attitude RMS {s['attitude_error_rms_deg']:.3f} deg,"
            f" real-time factor {s['real_time_factor']:.0f}"
        )
    print(line)
    print(f"  results in {out_dir}")


def run(args: argparse.Namespace) -> int:
    """Run ``ftc-cosim run``; exit 0 when every run completed, 1 otherwise."""
    if any(_is_package(spec) for spec in args.scenarios):
        _check_package_options(args)  # before a live view is announced
    if not args.live:
        return _run_scenarios(args, None)
    if len(args.scenarios) > 1:
        msg = f"--live serves one scenario, got {len(args.scenarios)}"
        raise UsageError(msg)
    if args.master not in (None, NATIVE_MASTER):
        msg = "--live serves the native master's run (--master native)"
        raise UsageError(msg)
    with LiveView(port=args.port, pace=args.pace) as live:
        print(
            f"ftc-cosim run: live view on {live.url} (Foxglove: Open connection > "
            f"Foxglove WebSocket > {live.url}); the run starts when Foxglove subscribes",
            file=sys.stderr,
        )
        return _run_scenarios(args, live)


_SCENARIO_OVERRIDES = ("seed", "allocator", "duration", "period", "fault_belief", "vehicle", "ki")
"""``run`` options that change the scenario (:func:`resolve_scenario`): a package's
parameter set is a fixed, checked scenario, so each is refused for a package."""

_PACKAGE_DEFAULTS = {"plant": FMU_PLANT, "fmi_version": 2, "port": DEFAULT_LIVE_PORT}
"""``run`` options whose only value a package run honours is the default: it runs the
package's FMI 2.0 plant FMU and serves no live view (``--pace`` is checked apart)."""


def _option(dest: str) -> str:
    return f"--{dest.replace('_', '-')}"


def _check_package_options(args: argparse.Namespace) -> None:
    """Refuse every option a run of an SSP package cannot honour, naming each.

    Raises
    ------
    UsageError
    """
    given = [_option(name) for name in _SCENARIO_OVERRIDES if getattr(args, name) is not None]
    if given:
        msg = f"{', '.join(given)} change a scenario; an SSP package's parameter set is fixed"
        raise UsageError(msg)
    if args.live:
        msg = (
            "--live serves the native master's run; an SSP package runs in "
            f"{', '.join(SSP_MASTERS)}, which serve no live view"
        )
        raise UsageError(msg)
    fixed = [
        f"{_option(name)} {getattr(args, name)}"
        for name, default in _PACKAGE_DEFAULTS.items()
        if getattr(args, name) != default
    ]
    if args.pace != DEFAULT_PACE:
        fixed.append(f"--pace {args.pace}")
    if fixed:
        msg = (
            f"{', '.join(fixed)}: an SSP package runs the FMI 2.0 plant FMU it holds and "
            "serves no live view, so these cannot apply"
        )
        raise UsageError(msg)


def _is_package(spec: str) -> bool:
    return spec.endswith(SSP_SUFFIX)


def _resolve(args: argparse.Namespace) -> tuple[list[Scenario], Path | None]:
    """The runs asked for: scenarios, or one SSP package's parameter set."""
    packages = [spec for spec in args.scenarios if _is_package(spec)]
    if not packages:
        if args.parameter_set is not None:
            msg = "--parameter-set chooses a parameter set of an SSP package (PACKAGE.ssp)"
            raise UsageError(msg)
        return [resolve_scenario(spec, args) for spec in args.scenarios], None
    if len(args.scenarios) != 1:
        msg = f"an SSP package runs alone, got {len(args.scenarios)} scenarios and packages"
        raise UsageError(msg)
    _check_package_options(args)
    from co_sim.run.ssp import ssp_scenario

    package = Path(packages[0])
    if not package.is_file():
        msg = f"SSP package {str(package)!r} does not exist"
        raise UsageError(msg)
    return [ssp_scenario(package, args.parameter_set)], package


def _check_authority(scenarios: list[Scenario], *, strict: bool) -> None:
    """Warn of (or, ``strict``, refuse) every reference beyond its vehicle's authority.

    Each scenario's reference is checked before any run
    (:func:`co_sim.run.authority_check.scenario_authority`): the thrust it demands of
    the controller's model, healthy and after each of its faults, against the limits.

    Raises
    ------
    UsageError
        With ``strict``, naming each scenario and where its reference exceeds them.
    """
    from co_sim.run.authority_check import authority_messages, scenario_authority

    refused = []
    for scenario in scenarios:
        lines = authority_messages(scenario_authority(scenario))
        for line in lines:
            level = "error" if strict else "warning"
            print(f"ftc-cosim run: {level}: {scenario.name}: {line}", file=sys.stderr)
        if lines:
            refused.append(scenario.name)
    if strict and refused:
        msg = (
            f"--strict: the reference of {', '.join(refused)} exceeds the thrusters' "
            "authority (above); lower the speed or the acceleration limits, or run without "
            "--strict"
        )
        raise UsageError(msg)


def _run_scenarios(args: argparse.Namespace, live: LiveView | None) -> int:
    scenarios, package = _resolve(args)
    if args.master is None:
        args.master = NATIVE_MASTER if package is None else DEFAULT_SSP_MASTER
    for scenario in scenarios:
        for note in scenario.notices():
            print(f"ftc-cosim run: warning: {scenario.name}: {note}", file=sys.stderr)
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        msg = f"scenario names must differ to share an output directory: {names}"
        raise UsageError(msg)
    _check_authority(scenarios, strict=getattr(args, "strict", False))
    results = {}
    code = 0
    if len(scenarios) > 1:  # one directory for them all, chosen once
        base = args.out if args.out is not None else fresh_dir(_RUNS_DIR / "-".join(names))
    for scenario in scenarios:
        if len(scenarios) == 1:
            out_dir = args.out if args.out is not None else fresh_dir(_RUNS_DIR / scenario.name)
        else:
            out_dir = base / scenario.name
        result = run_to_directory(
            scenario,
            out_dir,
            plant=args.plant,
            fmi_version=args.fmi_version,
            figures=not args.no_figures,
            force=args.force,
            master=args.master,
            live=live,
            package=package,
        )
        results[scenario.name] = result
        _report(result, out_dir)
        if result.status == "interrupted":
            return 130
        if not result.completed:
            print(f"  run stopped: {result.status}", file=sys.stderr)
            code = 1
    if len(scenarios) > 1 and not args.no_figures:
        plot_runs_together(results, out_dir.parent)
    return code
