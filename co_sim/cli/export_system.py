"""``ftc-cosim export-system``: plant and controller FMUs as an OSP system for libcosim."""

from __future__ import annotations

import argparse
from pathlib import Path

from co_sim.cli.run import add_scenario_options, resolve_scenario
from co_sim.errors import UsageError

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ftc-cosim export-system``."""
    parser.add_argument(
        "--scenario", required=True, metavar="S", help="built-in name or scenario TOML file"
    )
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    parser.add_argument(
        "--force", action="store_true", help="replace the system of an earlier export in DIR"
    )
    add_scenario_options(parser)


def run(args: argparse.Namespace) -> int:
    """Write the system; exit 0, or 2 on bad input or a missing extra."""
    from co_sim.osp.system import SYSTEM_FILE, export_system

    scenario = resolve_scenario(args.scenario, args)
    if (args.out / SYSTEM_FILE).exists() and not args.force:
        msg = (
            f"{str(args.out)!r} already holds an exported system; choose another --out "
            "or pass --force to replace it"
        )
        raise UsageError(msg)
    system = export_system(scenario, args.out)
    print(f"OSP system for scenario {scenario.name!r} in {system.directory}")
    for path in (system.system_file, system.faults_file, system.plant_fmu, system.controller_fmu):
        print(f"  {path.name}")
    print(
        f"  run it: ftc-cosim run SCENARIO --master libcosim, or load {SYSTEM_FILE} in "
        "libcosim and faults.json in its scenario manager"
    )
    return 0
