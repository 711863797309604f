"""``ftc-cosim export-system``: plant and controller FMUs as an OSP system or an SSP package."""

from __future__ import annotations

import argparse
from pathlib import Path

from co_sim.cli.run import add_scenario_options, resolve_scenario
from co_sim.errors import UsageError

__all__ = ["configure", "run"]

_FORMATS = ("osp", "ssp")


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ftc-cosim export-system``."""
    parser.add_argument(
        "scenarios",
        nargs="*",
        metavar="SCENARIO",
        help="built-in names or scenario TOML files (ssp: one parameter set each)",
    )
    parser.add_argument(
        "--format",
        choices=_FORMATS,
        default="osp",
        help="osp: OspSystemStructure.xml for libcosim in --out DIR (one scenario); "
        "ssp: one SSP 1.0 package (-o FILE.ssp) that libcosim, Ecos and FMPy load",
    )
    parser.add_argument(
        "--scenario", metavar="S", help="the scenario (same as one SCENARIO; kept for osp)"
    )
    parser.add_argument("--out", type=Path, metavar="DIR", help="osp: output directory")
    parser.add_argument("-o", "--output", type=Path, metavar="FILE", help="ssp: the .ssp file")
    parser.add_argument(
        "--force", action="store_true", help="replace the system or package of an earlier export"
    )
    add_scenario_options(parser)


def _scenario_specs(args: argparse.Namespace) -> list[str]:
    specs = list(args.scenarios) + ([args.scenario] if args.scenario else [])
    if not specs:
        msg = "name at least one scenario (SCENARIO or --scenario)"
        raise UsageError(msg)
    return specs


def run(args: argparse.Namespace) -> int:
    """Write the system or package; exit 0, or 2 on bad input or a missing extra."""
    scenarios = [resolve_scenario(spec, args) for spec in _scenario_specs(args)]
    if args.format == "ssp":
        return _export_ssp(scenarios, args)
    return _export_osp(scenarios, args)


def _export_ssp(scenarios, args: argparse.Namespace) -> int:
    from co_sim.osp.ssp import export_ssp

    if args.output is None:
        msg = "--format ssp writes one file: give it with -o FILE.ssp"
        raise UsageError(msg)
    if args.output.exists() and not args.force:
        msg = f"{str(args.output)!r} exists; choose another -o or pass --force to replace it"
        raise UsageError(msg)
    package = export_ssp(scenarios, args.output)
    sets = ", ".join(package.parameter_sets)
    print(f"SSP package {package.path} with parameter sets {sets}")
    print(
        f"  run it: ftc-cosim run {package.path} [--parameter-set NAME] "
        "[--master libcosim|ecos|fmpy]"
    )
    return 0


def _export_osp(scenarios, args: argparse.Namespace) -> int:
    from co_sim.osp.system import SYSTEM_FILE, export_system

    if len(scenarios) != 1:
        msg = f"--format osp exports one scenario, got {len(scenarios)}"
        raise UsageError(msg)
    if args.out is None:
        msg = "--format osp writes a directory: give it with --out DIR"
        raise UsageError(msg)
    scenario = scenarios[0]
    if (args.out / SYSTEM_FILE).exists() and not args.force:
        msg = (
            f"{str(args.out)!r} already holds an exported system; choose another --out "
            "or pass --force to replace it"
        )
        raise UsageError(msg)
    system = export_system(scenario, args.out)
    print(
        f"OSP system for scenario {scenario.name!r} ({scenario.vehicle_name}, "
        f"{scenario.n_thrusters} thrusters) in {system.directory}"
    )
    for path in (system.system_file, system.faults_file, system.plant_fmu, system.controller_fmu):
        print(f"  {path.name}")
    print(
        f"  run it: ftc-cosim run SCENARIO --master libcosim, or load {SYSTEM_FILE} in "
        "libcosim and faults.json in its scenario manager"
    )
    return 0
