"""``ftc-cosim bench``: what a co-simulation step costs, piece by piece, in one process."""

from __future__ import annotations

import argparse

__all__ = ["configure", "run"]


def _fmt(stats: dict) -> str:
    return f"{stats['median_us']:8.2f} us  (IQR {stats['q25_us']:.2f}-{stats['q75_us']:.2f})"


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ftc-cosim bench``."""
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")


def run(args: argparse.Namespace) -> int:
    """Run every benchmark and print it."""
    from co_sim.bench.step import run_benchmarks
    from co_sim.bench.timing import machine_description
    from co_sim.outputs import json_text

    result = run_benchmarks(quick=args.quick)
    if args.json:
        print(json_text(result, indent=2))
        return 0
    print(f"machine: {machine_description(result['machine'])}")
    print("per step, median (IQR) over repeated batches in this one process:")
    rows = [
        ("bare exchange, small FMU (8 in, 12 out, 1 RK4)", result["bare_exchange_small_fmu_us"]),
        ("bare exchange, ODIN plant (28 out, 10 RK4)", result["bare_exchange_odin_plant_us"]),
        ("controller step (pinv_fast)", result["controller_step_us"]),
        *(
            (f"six-axis fast step, Case 2 model, {name}", stats)
            for name, stats in result["controller_step_by_vehicle_us"].items()
        ),
        *((f"allocator {name}", stats) for name, stats in result["allocators_us"].items()),
        ("sensor noise", result["sensors_us"]),
        ("MCAP logging", result["logging_per_step_us"]),
        ("whole co-simulation step, Case 2, 10 ms", result["cosim_step_us"]),
        ("whole co-simulation step, Case 2, 1 ms", result["cosim_step_1ms_us"]),
    ]
    for label, stats in rows:
        print(f"  {label:48s} {_fmt(stats)}")
    r = result["ratio_step_to_small_exchange_paired"]
    print(
        f"ratio whole step / small-FMU exchange, measured in alternation: {r['median']:.1f} "
        f"(IQR {r['q25']:.1f}-{r['q75']:.1f}, {r['n']} pairs)"
    )
    lr = result["loop_bluerov2_case2_over_case2"]["ratio"]
    print(
        f"loop of bluerov2_case2 / loop of case2, measured in alternation: {lr['median']:.2f} "
        f"(IQR {lr['q25']:.2f}-{lr['q75']:.2f}, {lr['n']} pairs)"
    )
    cr = result["loop_bluerov2_t200_case2_over_bluerov2_case2_logged"]["ratio"]
    print(
        f"loop of bluerov2_t200_case2 / loop of bluerov2_case2, logged, in alternation: "
        f"{cr['median']:.2f} (IQR {cr['q25']:.2f}-{cr['q75']:.2f}, {cr['n']} pairs)"
    )
    print(
        f"real-time factor with logging: {result['real_time_factor_10ms']:.0f} at 10 ms, "
        f"{result['real_time_factor_1ms']:.0f} at 1 ms"
    )
    rp = result["replay"]
    print(
        f"replay --verify of a 30 s log: {rp['replay_verify_s']:.3f} s vs the run's "
        f"{rp['run_s']:.3f} s (ratio {rp['ratio']:.2f})"
    )
    return 0
