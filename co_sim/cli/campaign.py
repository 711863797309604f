"""``ftc-cosim campaign``: every fault set under each method, on a local pool or Dask."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from co_sim.campaign.plan import (
    DEFAULT_FAULT_MODE,
    DEFAULT_FAULT_TIME_S,
    DEFAULT_METHODS,
    METHODS,
    SURVIVAL_CROSS_TRACK_M,
    SURVIVAL_POSITION_M,
    SURVIVAL_YAW_DEG,
    campaign_fmu,
    check_fault_times,
    fault_set_count,
    plan_campaign,
)
from co_sim.campaign.rows import ROWS_FILE
from co_sim.campaign.runner import FIGURE_FILE, CampaignResult, run_campaign
from co_sim.cli.run import read_scenario
from co_sim.cli.types import add_vehicle_option, int_at_least, seconds
from co_sim.errors import UsageError
from ftc_component.faults import FAILURE_MODE_NAMES
from ftc_component.vehicle import MAX_COUNTED_FAULT_SETS

__all__ = ["configure", "run", "DEFAULT_OUT"]

DEFAULT_OUT = Path("runs") / "campaign"
"""Default output directory (fixed, so that running the command again resumes)."""


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ftc-cosim campaign``."""
    parser.epilog = (
        "methods: "
        + "; ".join(f"{name}: {spec.description}" for name, spec in METHODS.items())
        + f". Survival: the run completes and, after the fault, the position error stays "
        f"under {SURVIVAL_POSITION_M * 100:g} cm and the yaw error under "
        f"{SURVIVAL_YAW_DEG:g} deg; on a mission (waypoints, lawnmower, file) the cross-track "
        f"error (distance to the path) stays under {SURVIVAL_CROSS_TRACK_M:g} m instead, and every "
        "waypoint is reached. Rerunning on the same --out resumes an interrupted campaign."
    )
    parser.add_argument(
        "--scenario",
        default="case2",
        metavar="SCENARIO",
        help="base scenario, built-in name or TOML file; its faults are replaced (default case2)",
    )
    parser.add_argument(
        "--max-faults",
        type=int_at_least(1, "--max-faults"),
        default=3,
        metavar="N",
        help="every set of 1..N faulty thrusters, N at most the vehicle's thrusters, "
        f"at most {MAX_COUNTED_FAULT_SETS:,} sets (default 3: 92 sets of ODIN's 8)",
    )
    add_vehicle_option(parser, "overrides the base scenario's; fault sets over its thrusters")
    parser.add_argument(
        "--seeds",
        type=int_at_least(1, "--seeds"),
        default=1,
        metavar="N",
        help="noise seeds per fault set and method: the scenario's seed + 0..N-1 (default 1)",
    )
    parser.add_argument(
        "--methods",
        nargs="+",
        choices=tuple(METHODS),
        default=list(DEFAULT_METHODS),
        metavar="METHOD",
        help=f"methods to run, of {', '.join(METHODS)} (default: {' '.join(DEFAULT_METHODS)})",
    )
    parser.add_argument(
        "--workers",
        type=int_at_least(1, "--workers"),
        metavar="N",
        help="local worker processes (default: all CPUs); with --dask local, the cluster's",
    )
    parser.add_argument(
        "--dask",
        metavar="ADDRESS|local",
        help="run on a dask.distributed scheduler at ADDRESS, or on a LocalCluster ('local'); "
        "needs the dask extra",
    )
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        default=DEFAULT_OUT,
        help=f"output directory (default {DEFAULT_OUT})",
    )
    onset = parser.add_mutually_exclusive_group()
    onset.add_argument(
        "--fault-time",
        type=seconds(allow_zero=True),
        default=DEFAULT_FAULT_TIME_S,
        metavar="S",
        help=f"fault onset (default {DEFAULT_FAULT_TIME_S:g} s)",
    )
    onset.add_argument(
        "--fault-times",
        nargs="+",
        type=_instant,
        metavar="S",
        help="several fault onsets (s), e.g. one on a leg and one in a turn: every fault set "
        "is run at each, and survival is counted per instant; each in [0, duration), once",
    )
    parser.add_argument(
        "--fault-mode",
        choices=FAILURE_MODE_NAMES,
        default=DEFAULT_FAULT_MODE,
        help=f"plant fault mode of the faulty thrusters (default {DEFAULT_FAULT_MODE})",
    )
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2)
    parser.add_argument(
        "--fmu",
        type=Path,
        metavar="PATH",
        help="the plant FMU to use (default: build or reuse the cached one); on a cluster, "
        "a path every worker can read",
    )
    parser.add_argument("--no-figure", action="store_true", help=f"skip {FIGURE_FILE}")
    parser.add_argument(
        "--force", action="store_true", help="discard a campaign already in DIR and run afresh"
    )


def _instant(text: str) -> float:
    """An argparse type: a number of seconds (its range is checked against the scenario)."""
    try:
        return float(text)
    except ValueError:
        msg = f"{text!r} is not a number of seconds"
        raise argparse.ArgumentTypeError(msg) from None


def _progress_bar(label: str):
    from tqdm import tqdm

    state: dict = {}

    def update(done: int, total: int) -> None:
        if "bar" not in state:
            state["bar"] = tqdm(
                total=total,
                desc=label,
                unit="run",
                disable=not sys.stderr.isatty(),
                leave=False,
                file=sys.stderr,
            )
        state["bar"].update(1)

    def close() -> None:
        if "bar" in state:
            state["bar"].close()

    return update, close


def _report(result: CampaignResult, out_dir: Path) -> None:
    """The survival table on stdout; lost runs are counted apart, never as failures."""
    lost = f", {len(result.lost)} lost" if result.lost else ""
    print(
        f"campaign: {len(result.rows)} runs ({result.executed} run now, "
        f"{result.resumed} resumed{lost}) in {result.wall_time_s:.1f} s"
    )
    for method, total in result.totals.items():
        counts = ", ".join(
            f"{n} fault{'s' if n != '1' else ''}: {v['survived']}/{v['runs']}"
            + (f" + {v['lost']} lost" if v["lost"] else "")
            for n, v in total["by_fault_count"].items()
        )
        print(
            f"  {method}: survived {total['survived']}/{total['runs']} ({counts})"
            + (f"; {total['lost']} lost" if total["lost"] else "")
        )
        for instant, sub in total.get("by_fault_time", {}).items():
            counts = ", ".join(
                f"{n} fault{'s' if n != '1' else ''}: {v['survived']}/{v['runs']}"
                + (f" + {v['lost']} lost" if v["lost"] else "")
                for n, v in sub["by_fault_count"].items()
            )
            print(f"    faults at {instant} s: survived {sub['survived']}/{sub['runs']} ({counts})")
        if not (total["declared_holdable"] or total["declared_holdable_lost"]):
            continue  # a method without degradation
        failed = total["declared_holdable_failed"]
        held_lost = total["declared_holdable_lost"]
        print(
            f"    declared holdable by the degradation rule: {total['declared_holdable']} runs, "
            f"{len(failed)} failed"
            + (f" ({', '.join(failed)})" if failed else "")
            + (f"; {len(held_lost)} lost" if held_lost else "")
        )
    if result.lost:
        print(
            f"  {len(result.lost)} run(s) lost by the executor, not counted above; run the "
            "same command again to retry them",
            file=sys.stderr,
        )
    print(f"  results in {out_dir}")


def run(args: argparse.Namespace) -> int:
    """Run ``ftc-cosim campaign``; exit 0 when every run has a row, 1 if some were lost."""
    from co_sim.campaign.executors import campaign_executor

    base = read_scenario(args.scenario)
    if args.vehicle is not None:
        # the campaign replaces the base's faults, which may name thrusters the vehicle lacks
        base = base.with_overrides(vehicle=args.vehicle, faults=[])
    if args.max_faults > base.n_thrusters:
        msg = (
            f"--max-faults must be <= {base.n_thrusters} ({base.vehicle_name} has "
            f"{base.n_thrusters} thrusters)"
        )
        raise UsageError(msg)
    fault_set_count(args.max_faults, n_thrusters=base.n_thrusters)  # before the FMU's build
    check_fault_times(
        [args.fault_time] if args.fault_times is None else args.fault_times, base.duration_s
    )
    executor = campaign_executor(args.dask, args.workers)
    fmu = campaign_fmu(args.fmu, args.fmi_version, base.vehicle_description())
    plan = plan_campaign(
        base,
        max_faults=args.max_faults,
        seeds=args.seeds,
        methods=args.methods,
        fault_time_s=args.fault_time,
        fault_times=args.fault_times,
        fault_mode=args.fault_mode,
        plant="fmu",
        fmu_path=fmu.path,
        fmi_version=fmu.fmi_version,
        fmu_sha256=fmu.sha256,
    )
    update, close = _progress_bar("campaign")
    try:
        result = run_campaign(
            plan,
            args.out,
            executor=executor,
            force=args.force,
            figure=not args.no_figure,
            progress=update,
        )
    except KeyboardInterrupt:
        close()
        print(
            f"ftc-cosim campaign: interrupted; the finished runs are in "
            f"{args.out / ROWS_FILE}: run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    finally:
        close()
    _report(result, args.out)
    return 0 if result.complete else 1
