"""Benchmark: C time of one Co-Simulation ``doStep`` of the plant FMU (10 ms, 10 RK4 substeps).

The timing is taken in C: a small harness is compiled together with the FMU's
own sources (same optimisation and floating-point flags as the FMU build) and
times ``fmi2DoStep`` / ``fmi3DoStep`` with ``clock_gettime(CLOCK_MONOTONIC)``
around a batch of calls, so no Python or ctypes overhead is included. Each
round restores the same FMU state first (outside the timed region).

Run ``python -m co_sim.bench.fmu`` (options: ``--fmi-version``, ``--rounds``,
``--steps``). It prints the machine, the command, and the median and spread
over rounds of the time per call.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from co_sim.bench.timing import command_line, machine_description, spread
from co_sim.errors import FmuBuildError
from co_sim.fmu.build import include_dirs, source_dir, source_files, source_path

__all__ = ["bench_do_step", "format_report", "main"]

_PROG = "python -m co_sim.bench.fmu"

# The harness: argv = fmi_version rounds steps step_size. Prints one line per
# round: "<ns per doStep> <ns per set-inputs + doStep + get-outputs>".
_HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "config.h"
#if ODIN_BENCH_FMI == 2
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env, (void)name, (void)category;
    if (status != fmi2OK) fprintf(stderr, "FMU: %s\n", message);
}
#else
#include "fmi3Functions.h"
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    (void)env, (void)category;
    if (status != fmi3OK) fprintf(stderr, "FMU: %s\n", message);
}
#endif

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 4) return 2;
    const int rounds = atoi(argv[1]), steps = atoi(argv[2]);
    const double h = atof(argv[3]);
    unsigned in_vr[8], out_vr[28];
    double cmd[8] = {12.0, -7.5, 3.0, 9.0, -4.0, 6.5, -2.0, 5.0}, out[28];
    for (int i = 0; i < 8; i++) in_vr[i] = VR_THRUST_CMD + i;
    for (int i = 0; i < 28; i++) out_vr[i] = VR_ETA + i;
#if ODIN_BENCH_FMI == 2
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("bench", fmi2CoSimulation, INSTANTIATION_TOKEN, "",
                                      &cb, fmi2False, fmi2False);
    if (!c) return 3;
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    fmi2ExitInitializationMode(c);
    fmi2SetReal(c, in_vr, 8, cmd);
    fmi2FMUstate start = NULL;
    if (fmi2GetFMUstate(c, &start) != fmi2OK) return 4;
#define DO_STEP(t) fmi2DoStep(c, (t), h, fmi2True)
#define SET_INPUTS() fmi2SetReal(c, in_vr, 8, cmd)
#define GET_OUTPUTS() fmi2GetReal(c, out_vr, 28, out)
#define RESTORE() fmi2SetFMUstate(c, start)
#else
    fmi3Instance c = fmi3InstantiateCoSimulation("bench", INSTANTIATION_TOKEN, "", fmi3False,
                                                 fmi3False, fmi3False, fmi3False, NULL, 0,
                                                 NULL, logger, NULL);
    if (!c) return 3;
    fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0);
    fmi3ExitInitializationMode(c);
    fmi3SetFloat64(c, in_vr, 8, cmd, 8);
    fmi3FMUState start = NULL;
    if (fmi3GetFMUState(c, &start) != fmi3OK) return 4;
    fmi3Boolean ev, term, early;
    fmi3Float64 last;
#define DO_STEP(t) fmi3DoStep(c, (t), h, fmi3True, &ev, &term, &early, &last)
#define SET_INPUTS() fmi3SetFloat64(c, in_vr, 8, cmd, 8)
#define GET_OUTPUTS() fmi3GetFloat64(c, out_vr, 28, out, 28)
#define RESTORE() fmi3SetFMUState(c, start)
#endif
    double checksum = 0.0;
    for (int r = 0; r < rounds; r++) {
        if (RESTORE() != 0) return 5;
        double t0 = now_ns();
        for (int k = 0; k < steps; k++) {
            if (DO_STEP(k * h) != 0) return 6;
        }
        double t1 = now_ns();
        if (RESTORE() != 0) return 5;
        double t2 = now_ns();
        for (int k = 0; k < steps; k++) {
            cmd[0] = 12.0 + 1e-3 * (k % 7);
            if (SET_INPUTS() != 0 || DO_STEP(k * h) != 0 || GET_OUTPUTS() != 0) return 7;
            checksum += out[0];
        }
        double t3 = now_ns();
        printf("%.3f %.3f\n", (t1 - t0) / steps, (t3 - t2) / steps);
    }
    fprintf(stderr, "checksum %.17g\n", checksum);
    return 0;
}
"""


def _fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def _compile_harness(fmi_version: int, workdir: Path) -> Path:
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        msg = "no C compiler found (set CC)"
        raise FmuBuildError(msg)
    src = source_dir()
    harness = workdir / "bench_harness.c"
    harness.write_text(_HARNESS)
    exe = workdir / "bench_harness"
    command = [
        compiler,
        "-O3",
        "-DNDEBUG",
        "-std=gnu99",
        "-ffp-contract=off",
        "-fno-math-errno",
        "-fvisibility=hidden",
        f"-DODIN_BENCH_FMI={fmi_version}",
        *(f"-I{d}" for d in include_dirs(src)),
        f"-I{_fmi_headers()}",
        str(harness),
        *(str(source_path(src, name)) for name in source_files(fmi_version)),
        "-lm",
        "-o",
        str(exe),
    ]
    proc = subprocess.run(command, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        msg = f"compiling the benchmark harness failed:\n{' '.join(command)}\n{proc.stderr}"
        raise FmuBuildError(msg)
    return exe


def bench_do_step(
    fmi_version: int = 2, rounds: int = 15, steps: int = 2000, step_size: float = 0.01
) -> dict[str, object]:
    """Time one CS ``doStep`` of ``step_size`` seconds in C.

    Parameters
    ----------
    fmi_version : {2, 3}
        Which FMI layer to time.
    rounds : int
        Independent rounds; the statistics are over rounds.
    steps : int
        Calls per round (each round starts from the same FMU state).
    step_size : float
        Communication step (s); 0.01 s is 10 internal RK4 substeps at 1 ms.

    Returns
    -------
    dict
        ``do_step_ns`` and ``exchange_ns`` (set 8 inputs + doStep + get 28
        outputs), each :func:`co_sim.bench.timing.spread` over the rounds
        (median, q25, q75, min, max, n) in nanoseconds per call, plus the
        configuration.
    """
    with tempfile.TemporaryDirectory(prefix="odin-bench-") as tmp:
        exe = _compile_harness(fmi_version, Path(tmp))
        proc = subprocess.run(
            [str(exe), str(rounds), str(steps), repr(float(step_size))],
            capture_output=True,
            text=True,
            check=False,
        )
    if proc.returncode != 0:
        msg = f"the benchmark harness failed (exit {proc.returncode}): {proc.stderr}"
        raise FmuBuildError(msg)
    rows = [tuple(float(v) for v in line.split()) for line in proc.stdout.split("\n") if line]
    return {
        "fmi_version": fmi_version,
        "rounds": rounds,
        "steps": steps,
        "step_size": step_size,
        "do_step_ns": spread([r[0] for r in rows]),
        "exchange_ns": spread([r[1] for r in rows]),
    }


def format_report(result: dict[str, object], command: str | None = None) -> str:
    """A human-readable report of :func:`bench_do_step`'s result.

    ``command`` is the command line to print (by default this process's).
    """
    if command is None:
        command = command_line(_PROG)
    lines = [
        f"machine: {machine_description()}",
        f"command: {command}",
        f"FMI {result['fmi_version']} CS, step {result['step_size']} s, "
        f"{result['rounds']} rounds x {result['steps']} calls, timed in C (clock_gettime)",
    ]
    for key, label in (
        ("do_step_ns", "doStep"),
        ("exchange_ns", "setReal(8) + doStep + getReal(28)"),
    ):
        s = result[key]
        lines.append(
            f"  {label}: median {s['median'] / 1e3:.3f} us  "
            f"(IQR {s['q25'] / 1e3:.3f}-{s['q75'] / 1e3:.3f} us, "
            f"min {s['min'] / 1e3:.3f}, max {s['max'] / 1e3:.3f} us)"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark for the requested FMI versions and print the report."""
    parser = argparse.ArgumentParser(prog=_PROG, description=__doc__)
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), action="append")
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--step-size", type=float, default=0.01)
    args = parser.parse_args(argv)
    command = command_line(_PROG, argv)
    for version in args.fmi_version or [2, 3]:
        result = bench_do_step(version, args.rounds, args.steps, args.step_size)
        print(format_report(result, command))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
