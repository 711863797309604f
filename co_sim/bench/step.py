"""The figures of ``ftc-cosim bench``: what a co-simulation step costs, piece by piece."""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from co_sim.bench.control import (
    bench_allocators,
    bench_controller_step,
    bench_vehicle_controller_step,
)
from co_sim.bench.timing import machine_info, spread
from co_sim.fmu import variables as fv
from co_sim.scenario.spec import builtin_scenario
from co_sim.scenario.vehicle_file import DEFAULT_VEHICLE, load_vehicle

__all__ = [
    "bench_bare_exchange",
    "bench_logging",
    "bench_sensors",
    "bench_cosim_step",
    "bench_step_ratio",
    "bench_vehicle_loop_ratio",
    "CURVE_LOOP_PAIR",
    "bench_replay",
    "run_benchmarks",
]


def bench_bare_exchange(
    fmu_path: Path, *, internal_step: float, n_outputs: int, steps: int = 3000, repeat: int = 9
) -> dict[str, float]:
    """Set 8 inputs, ``doStep`` (10 ms), get ``n_outputs`` outputs: the bare FMU exchange.

    Goes through the ODIN FMU's FMI 2 functions as fmpy loads them, with value
    references and ctypes buffers prepared once: the fastest correct fmpy path.
    ``internal_step = 0.01`` makes one ``doStep`` a single RK4 step, which with
    ``n_outputs = 12`` is the "small FMU of the same size" (8 real inputs, 12
    outputs, one RK4 step) that issue 8 measures the master against.
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    unzipdir = tempfile.mkdtemp(prefix="odin-bench-")
    try:
        extract(str(fmu_path), unzipdir)
        md = read_model_description(unzipdir)
        vrs = {v.name: v.valueReference for v in md.modelVariables}
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="bench",
        )
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setReal([vrs["internal_step"]], [internal_step])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        in_vr = (ctypes.c_uint32 * len(fv.THRUST_CMD_NAMES))(*[vrs[n] for n in fv.THRUST_CMD_NAMES])
        names = fv.ETA_NAMES + fv.NU_NAMES + fv.THRUST_NAMES + fv.CURRENT_NAMES
        out_vr = (ctypes.c_uint32 * n_outputs)(*[vrs[n] for n in names[:n_outputs]])
        in_buf = (ctypes.c_double * 8)(*([1.0] * 8))
        out_buf = (ctypes.c_double * n_outputs)()
        set_real, get_real, do_step = fmu.dll.fmi2SetReal, fmu.dll.fmi2GetReal, fmu.dll.fmi2DoStep
        comp = fmu.component
        h = 0.01
        per_step = []
        k = 0
        for _ in range(repeat):
            start = time.perf_counter()
            for _ in range(steps):
                set_real(comp, in_vr, 8, in_buf)
                do_step(comp, k * h, h, 1)
                get_real(comp, out_vr, n_outputs, out_buf)
                k += 1
            per_step.append((time.perf_counter() - start) / steps * 1e6)
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    return spread(per_step, suffix="_us")


def bench_logging(steps: int = 3000, repeat: int = 9) -> dict[str, float]:
    """MCAP logging per step: the step message, ``/tf`` at 20 Hz, a chunk each second.

    Logs as the co-simulation loop does: the finished rows of the step records
    handed over once per simulated second, the file finished at the end. The
    records hold seeded random values (full-precision floats compress and format
    as a run's do; constant rows would flatter both).
    """
    from co_sim.log import STEP_FIELDS, RunLogWriter, new_step_records

    rng = np.random.default_rng(2)
    records = new_step_records(steps, load_vehicle(DEFAULT_VEHICLE).n_thrusters)
    for name, ros_type, count in STEP_FIELDS:
        if ros_type == "float64":
            records[name] = rng.standard_normal((steps, count) if count > 1 else steps)
    records["step"] = np.arange(steps)
    records["t"] = np.arange(steps) * 0.01
    per_step = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeat):
            log = RunLogWriter(Path(tmp) / f"{r}.mcap", {}, 10_000_000)
            start = time.perf_counter()
            log.open()
            try:
                for done in range(log.flush_every, steps + 1, log.flush_every):
                    log.write_steps(records, done)
            finally:
                log.close({"status": "completed"}, records=records, stop=steps)
            per_step.append((time.perf_counter() - start) / steps * 1e6)
    return spread(per_step, suffix="_us")


def bench_sensors(steps: int = 3000, repeat: int = 9) -> dict[str, float]:
    """Seeded sensor noise per step (pose, velocity, current), as the loop applies it.

    The noise of the whole run is written into the measurement rows at once and
    each step adds the truth in place; the figure is that total over the steps.
    """
    from co_sim.scenario.sensors import SensorModel

    scenario = builtin_scenario("case2")
    n = scenario.n_thrusters
    truth, current = np.zeros(12), np.zeros(n)
    per_step = []
    for r in range(repeat):
        sensors = SensorModel(scenario.noise, seed=r, n_thrusters=n)
        meas, current_meas = np.zeros((steps, 12)), np.zeros((steps, n))
        start = time.perf_counter()
        sensors.noise_into(meas, current_meas)
        for k in range(steps):
            row = meas[k]
            row += truth
            row = current_meas[k]
            row += current
        per_step.append((time.perf_counter() - start) / steps * 1e6)
    return spread(per_step, suffix="_us")


def bench_cosim_step(
    fmu_path: Path, *, period: float = 0.01, repeat: int = 7, log: bool = True
) -> dict[str, float]:
    """The whole co-simulation step of Case 2 (sensors, controller, FMU, logging).

    Times ``simulate`` as ``summary.json`` does (SPEC sec. 7); also gives the
    real-time factor.
    """
    from co_sim.run.master import simulate

    scenario = builtin_scenario("case2").with_overrides(control_period_s=period)
    per_step, rtf = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeat):
            log_path = Path(tmp) / f"{r}.mcap" if log else None
            result = simulate(scenario, fmu_path=fmu_path, log_path=log_path)
            per_step.append(result.wall_time_s / result.steps * 1e6)
            rtf.append(result.summary["real_time_factor"])
    stats = spread(per_step, suffix="_us")
    factor = spread(rtf)
    stats.update(
        real_time_factor=factor["median"], rtf_q25=factor["q25"], rtf_q75=factor["q75"]
    )
    return stats


def bench_step_ratio(fmu_path: Path, repeat: int = 7) -> dict[str, float]:
    """Whole Case 2 step over the bare small-FMU exchange, measured in alternation.

    Each repeat times a batch of bare exchanges and then a Case 2 run, so both
    see the same state of a shared machine; the ratio of each pair is taken and
    the median and quartiles of those ratios are reported.
    """
    ratios = []
    for _ in range(repeat):
        bare = bench_bare_exchange(fmu_path, internal_step=0.01, n_outputs=12, repeat=1)
        whole = bench_cosim_step(fmu_path, repeat=1)
        ratios.append(whole["median_us"] / bare["median_us"])
    return spread(ratios)


CURVE_LOOP_PAIR = ("bluerov2_t200_case2", "bluerov2_case2")
"""The BlueROV2 Heavy on measured T200 curves against the same vehicle's ideal thrusters."""


def bench_vehicle_loop_ratio(
    names: tuple[str, str] = ("bluerov2_case2", "case2"), repeat: int = 7, logged: bool = False
) -> dict[str, dict[str, float]]:
    """The loop time of one built-in scenario over another's, measured in alternation.

    Each repeat runs ``names[0]`` then ``names[1]`` (3000 steps each; with ``logged``
    each writes its MCAP log, as SPEC sec. 7's loop does), each on its own vehicle's
    plant FMU (FMI 2), and takes the ratio of their ``wall_time_s`` (the loop, as
    ``summary.json`` times it); the medians and quartiles of the two loops (s) and of
    the ratios are reported. By default the BlueROV2 Heavy's Case 2 over ODIN's (issue
    22's criterion: within 1.15); ``("bluerov2_t200_case2", "bluerov2_case2")`` is what
    measured thruster curves cost (issue 23's criterion: within 1.10).
    """
    from co_sim.fmu.build import scenario_fmu
    from co_sim.run.master import simulate

    scenarios = [builtin_scenario(name) for name in names]
    fmus = [scenario_fmu(scenario, 2) for scenario in scenarios]
    loops: list[list[float]] = [[], []]
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeat):
            for i, (scenario, fmu) in enumerate(zip(scenarios, fmus, strict=True)):
                log = Path(tmp) / f"{r}-{i}.mcap" if logged else None
                loops[i].append(simulate(scenario, fmu_path=fmu, log_path=log).wall_time_s)
    ratios = np.array(loops[0]) / np.array(loops[1])
    return {
        f"{names[0]}_loop_s": spread(loops[0]),
        f"{names[1]}_loop_s": spread(loops[1]),
        "ratio": spread(ratios),
    }


def bench_replay(fmu_path: Path, repeat: int = 5) -> dict[str, float]:
    """``replay --verify`` of a fresh 30 s, 10 ms Case 2 log against the run that wrote it."""
    from co_sim.log import read_run_log
    from co_sim.run.master import simulate
    from co_sim.run.replay import replay_commands

    run_s, replay_s = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeat):
            path = Path(tmp) / f"{r}.mcap"
            start = time.perf_counter()
            simulate(builtin_scenario("case2"), fmu_path=fmu_path, log_path=path)
            run_s.append(time.perf_counter() - start)
            start = time.perf_counter()
            result = replay_commands(read_run_log(path), verify=True)
            replay_s.append(time.perf_counter() - start)
            if result.mismatch is not None or result.error is not None:
                msg = "replay --verify failed on a fresh log during the benchmark"
                raise RuntimeError(msg)
    return {
        "run_s": float(np.median(run_s)),
        "replay_verify_s": float(np.median(replay_s)),
        "ratio": float(np.median(np.array(replay_s) / np.array(run_s))),
    }


def run_benchmarks(quick: bool = False) -> dict:
    """Every figure of ``ftc-cosim bench``, as a JSON-ready dict."""
    from co_sim.fmu.build import ensure_fmu

    fmu = ensure_fmu(2, vehicle=load_vehicle(DEFAULT_VEHICLE))
    repeat = 3 if quick else 9
    small = bench_bare_exchange(fmu, internal_step=0.01, n_outputs=12, repeat=repeat)
    plant = bench_bare_exchange(fmu, internal_step=0.001, n_outputs=28, repeat=repeat)
    controller = bench_controller_step(("pinv_fast",), number=2000, repeat=repeat)["pinv_fast"]
    by_vehicle = bench_vehicle_controller_step(number=2000, repeat=repeat)
    loop_ratio = bench_vehicle_loop_ratio(repeat=3 if quick else 7)
    curve_ratio = bench_vehicle_loop_ratio(CURVE_LOOP_PAIR, repeat=3 if quick else 9, logged=True)
    whole = bench_cosim_step(fmu, repeat=3 if quick else 7)
    whole_1ms = bench_cosim_step(fmu, period=0.001, repeat=1 if quick else 3)
    ratio = bench_step_ratio(fmu, repeat=3 if quick else 9)
    return {
        "machine": machine_info(),
        "seed": builtin_scenario("case2").seed,
        "bare_exchange_small_fmu_us": small,
        "bare_exchange_odin_plant_us": plant,
        "controller_step_us": controller,
        "controller_step_by_vehicle_us": by_vehicle,
        "loop_bluerov2_case2_over_case2": loop_ratio,
        "loop_bluerov2_t200_case2_over_bluerov2_case2_logged": curve_ratio,
        "allocators_us": bench_allocators(number=200 if quick else 500, repeat=repeat),
        "sensors_us": bench_sensors(repeat=repeat),
        "logging_per_step_us": bench_logging(repeat=repeat),
        "cosim_step_us": whole,
        "cosim_step_1ms_us": whole_1ms,
        "ratio_step_to_small_exchange": ratio["median"],
        "ratio_step_to_small_exchange_paired": ratio,
        "real_time_factor_10ms": whole["real_time_factor"],
        "real_time_factor_1ms": whole_1ms["real_time_factor"],
        "replay": bench_replay(fmu, repeat=2 if quick else 5),
    }
