"""``ftc-cosim log``: ``info``, ``recover``, ``export`` of run logs; ``import`` of ArduSub dives."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from co_sim.cli.types import add_vehicle_option
from co_sim.errors import UsageError
from co_sim.log.foxglove_layout import FOXGLOVE_LAYOUT, foxglove_layout
from co_sim.log.tools import export_csv, log_info, recover_log
from co_sim.outputs import json_text, write_file

__all__ = ["configure", "run", "FOXGLOVE_LAYOUT"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ftc-cosim log``."""
    sub = parser.add_subparsers(dest="log_command", metavar="ACTION", required=True)
    info = sub.add_parser("info", help="topics, message counts, duration, scenario, status")
    info.add_argument("log", type=Path, metavar="LOG")
    info.add_argument("--json", action="store_true", help="print JSON")
    recover = sub.add_parser("recover", help="rebuild a cut-off log into a new indexed file")
    recover.add_argument("log", type=Path, metavar="LOG")
    recover.add_argument("-o", "--output", type=Path, required=True, metavar="OUT")
    export = sub.add_parser("export", help="one CSV per topic")
    export.add_argument("log", type=Path, metavar="LOG")
    export.add_argument("--csv", type=Path, required=True, metavar="DIR")
    dive = sub.add_parser(
        "import",
        help="an ArduSub dive log (.tlog, .BIN) as a run log (thrusts by the vehicle's "
        "thruster curves, or by the linear map on ideal thrusters)",
    )
    dive.add_argument("dive", type=Path, metavar="DIVE.tlog|DIVE.BIN")
    add_vehicle_option(dive, "required: its ardusub_motor keys map the log's motors")
    dive.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.mcap")
    dive.add_argument("--force", action="store_true", help="replace an existing OUT.mcap")
    layout = sub.add_parser(
        "layout", help="write the Foxglove layout for run logs (one series per thruster)"
    )
    layout.add_argument("-o", "--output", type=Path, required=True, metavar="FILE")
    source = layout.add_mutually_exclusive_group()
    add_vehicle_option(source, "its thruster count; default odin")
    source.add_argument("--log", type=Path, metavar="LOG", help="the thruster count of a run log")


def _imported_dive_run(path: Path) -> dict | None:
    """The ``run`` record of an imported dive at ``path``; None for a run log."""
    from co_sim.log.dive_import import is_imported_dive
    from co_sim.log.reader import read_run_log

    run = read_run_log(path).run
    return run if is_imported_dive(run) else None


def _layout_thrusters(args: argparse.Namespace) -> int:
    """The thruster count ``log layout`` draws: the vehicle's, the log's, or the default's."""
    if args.log is not None:
        from co_sim.log.reader import read_run_log

        return read_run_log(args.log).n_thrusters
    from co_sim.scenario.vehicle_file import DEFAULT_VEHICLE, load_vehicle

    return load_vehicle(args.vehicle or DEFAULT_VEHICLE).n_thrusters


def _import(args: argparse.Namespace) -> int:
    """``log import``: the dive written as a run log; the reader's warnings printed."""
    from co_sim.log.dive_import import THRUST_MODEL_TEXT, import_dive
    from co_sim.scenario.vehicle_file import load_vehicle

    if args.vehicle is None:
        msg = "log import needs --vehicle NAME|FILE (whose thrusters give ardusub_motor)"
        raise UsageError(msg)
    done = import_dive(args.dive, load_vehicle(args.vehicle), args.output, force=args.force)
    for warning in done.warnings:
        print(f"ftc-cosim log import: warning: {warning}", file=sys.stderr)
    how = THRUST_MODEL_TEXT[done.thrust_model]
    print(
        f"imported {args.dive} ({done.kind}) into {done.output}: {done.steps} instants, "
        f"{done.duration_s:.3f} s; thrusts by the {done.thrust_model} of the ArduSub outputs "
        f"({how}); x, y and velocities are not in the log (NaN)"
    )
    return 0


def _print_dive_info(info: dict, run: dict) -> None:
    dive = run.get("dive") or {}
    print(
        f"{info['file']}: imported ArduSub dive {dive.get('file')} ({dive.get('kind')}), "
        f"vehicle {run.get('scenario', {}).get('vehicle', {}).get('name')}, "
        f"status {info['status']}"
    )
    print(f"  {info['steps']} instants over {info['duration_s']:.3f} s of the dive")
    print(f"  t = 0 at {dive.get('time_origin_us')} us of its time base: {dive.get('time_base')}")
    print(f"  thrusts: {dive.get('thrust_model')} of the motor outputs; not a simulation")


def run(args: argparse.Namespace) -> int:
    """Run the chosen log action; errors are ``LogError`` (exit 2)."""
    if args.log_command == "import":
        return _import(args)
    if args.log_command == "info":
        info = log_info(args.log)
        dive = _imported_dive_run(args.log)
        if dive is not None:
            info["source"] = dive.get("source")
            info["dive"] = dive.get("dive")
        if args.json:
            print(json_text(info, indent=2))
        elif dive is not None:
            _print_dive_info(info, dive)
            for topic, count in info["topics"].items():
                print(f"  {topic}: {count} messages")
        else:
            print(
                f"{info['file']}: scenario {info['scenario']} (seed {info['seed']}), "
                f"plant {info['plant']}, status {info['status']}"
            )
            print(f"  {info['steps']} steps, {info['duration_s']:.3f} s simulated")
            build = info["linear_algebra"]
            written = f"  written by package {info['package_version']}"
            if isinstance(build, dict):
                from co_sim.run.provenance import describe_linear_algebra

                written += f" with {describe_linear_algebra(build)}"
            print(written)
            for topic, count in info["topics"].items():
                print(f"  {topic}: {count} messages")
            recovery = info["recovery"]
            if recovery is not None:
                dropped = recovery.get("dropped_chunks") or []
                print(
                    f"  recovered from {recovery.get('source')} (scan stopped at "
                    f"{recovery.get('scan_stopped_at')}; {len(dropped)} damaged chunk(s) dropped)"
                )
        return 0
    if args.log_command == "recover":
        info = recover_log(args.log, args.output)
        print(
            f"recovered {info['steps']} steps ({info['messages']} messages, last step at "
            f"t = {info['last_step_time_s']} s) into {args.output}; scan stopped at "
            f"{info['scan_stopped_at']}"
        )
        for problem in info["damage"]:
            print(f"ftc-cosim log recover: warning: {problem}", file=sys.stderr)
        if info["dropped_chunks"]:
            print(
                f"ftc-cosim log recover: warning: dropped {len(info['dropped_chunks'])} damaged "
                f"chunk(s): {', '.join(info['dropped_chunks'])}",
                file=sys.stderr,
            )
        return 0
    if args.log_command == "layout":
        if args.output.exists():
            msg = f"{str(args.output)!r} exists; choose another file name"
            raise UsageError(msg)
        write_file(args.output, foxglove_layout(_layout_thrusters(args)))
        print(args.output)
        return 0
    written = export_csv(args.log, args.csv)
    for path in written:
        print(path)
    return 0
