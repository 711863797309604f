"""The ``ftc-cosim`` command line: one entry point, one module per subcommand."""

from __future__ import annotations

import argparse
import importlib
import sys

from co_sim import __version__
from ftc_component.errors import FtcError

__all__ = ["main", "build_parser"]

# Subcommand name -> (module, one-line help). Each module defines
# ``configure(parser)`` and ``run(args) -> int``; modules are imported lazily so
# that ``ftc-cosim --help`` stays fast.
_COMMANDS: dict[str, tuple[str, str]] = {
    "build-fmu": ("co_sim.cli.build_fmu", "build the ODIN plant FMU and print its path"),
    "run": ("co_sim.cli.run", "co-simulate scenarios; write summary.json, log.mcap, figures"),
    "replay": ("co_sim.cli.replay", "re-run the controller from a log: verify, what-if"),
    "log": ("co_sim.cli.log", "inspect, recover and export run logs"),
    "analyze": ("co_sim.cli.analyze", "linear stability bounds, confirmed by co-simulation"),
    "export-controller": (
        "co_sim.cli.export_controller",
        "export the control block as an FMI 2.0 FMU",
    ),
    "export-system": ("co_sim.cli.export_system", "write plant + controller as an OSP system"),
    "campaign": ("co_sim.cli.campaign", "every fault set x method: survival table, CSV, grid"),
    "bench": ("co_sim.cli.bench", "time the co-simulation step and its parts on this machine"),
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand configured."""
    parser = argparse.ArgumentParser(
        prog="ftc-cosim",
        description="Fault-tolerant control of the ODIN AUV in FMI co-simulation.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module_name, help_text) in _COMMANDS.items():
        module = importlib.import_module(module_name)
        sub_parser = sub.add_parser(name, help=help_text, description=help_text)
        module.configure(sub_parser)
        sub_parser.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``ftc-cosim``; returns the process exit code.

    Exit codes: 0 success, 1 a run that did not complete (or a failed check),
    2 bad input (usage, scenario, log), 130 interrupted.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args))
    except FtcError as exc:  # UsageError, ScenarioError, LogError, ... : bad input
        print(f"ftc-cosim {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ftc-cosim {args.command}: interrupted", file=sys.stderr)
        return 130

