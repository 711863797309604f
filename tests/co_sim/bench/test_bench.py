"""The benchmarks: the timing helper's statistics, every benchmark's command, ``ftc-cosim bench``.

The timing figures themselves are not asserted (they are one machine's); their
statistics, their report and that every benchmark runs are.
"""

import importlib
import json
import platform

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.bench import timing
from co_sim.cli import main

_STATS = ("median_us", "q25_us", "q75_us", "min_us", "max_us")


# --- the timing helper ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        # numpy.percentile's linear interpolation between order statistics
        ([5.0, 1.0, 4.0, 2.0, 3.0], {"median": 3.0, "q25": 2.0, "q75": 4.0, "min": 1.0,
                                     "max": 5.0, "n": 5}),
        ([4.0, 1.0, 3.0, 2.0], {"median": 2.5, "q25": 1.75, "q75": 3.25, "min": 1.0,
                                "max": 4.0, "n": 4}),
        ([10.0, 0.0, 1000.0], {"median": 10.0, "q25": 5.0, "q75": 505.0, "min": 0.0,
                               "max": 1000.0, "n": 3}),
        ([7.5], {"median": 7.5, "q25": 7.5, "q75": 7.5, "min": 7.5, "max": 7.5, "n": 1}),
    ],
)
def test_spread_of_known_samples(values, expected):
    result = timing.spread(values)
    assert result.keys() == expected.keys()
    for key, value in expected.items():
        assert_allclose(result[key], value, rtol=0, atol=1e-12, err_msg=key)
    assert isinstance(result["n"], int)


def test_spread_names_the_unit_in_every_key_but_the_count():
    result = timing.spread(np.array([3.0, 1.0, 2.0]), suffix="_us")
    assert set(result) == {*_STATS, "n"}
    assert_allclose(
        [result[k] for k in _STATS], [2.0, 1.5, 2.5, 1.0, 3.0], rtol=0, atol=1e-12
    )


def test_spread_of_nothing_is_an_error():
    with pytest.raises(ValueError, match="empty sample"):
        timing.spread([])


def test_time_call_times_batches_after_one_warm_up_call():
    calls = []
    result = timing.time_call(lambda: calls.append(1), number=3, repeat=4)
    assert len(calls) == 1 + 3 * 4
    assert (result["number"], result["repeat"], result["n"]) == (3, 4, 4)
    assert 0 < result["min_us"] <= result["q25_us"] <= result["median_us"]
    assert result["median_us"] <= result["q75_us"] <= result["max_us"]


@pytest.mark.parametrize(
    ("cpuinfo", "processor", "expected"),
    [
        ("processor\t: 0\nmodel name\t: Test CPU 9000 @ 3.00GHz\nflags\t: fpu\n", "",
         "Test CPU 9000 @ 3.00GHz"),
        ("processor\t: 0\nflags\t: fpu\n", "Generic", "Generic"),
        (None, "", "riscv64"),
    ],
)
def test_cpu_name(tmp_path, monkeypatch, cpuinfo, processor, expected):
    path = tmp_path / "cpuinfo"
    if cpuinfo is not None:
        path.write_text(cpuinfo, encoding="utf-8")
    monkeypatch.setattr(timing, "_CPUINFO", path)
    monkeypatch.setattr(platform, "processor", lambda: processor)
    monkeypatch.setattr(platform, "machine", lambda: "riscv64")
    assert timing.cpu_name() == expected


def test_machine_description_of_recorded_fields():
    info = {
        "processor": "Test CPU", "architecture": "x86_64", "cpus": 4, "usable_cpus": 2,
        "system": "Linux 6.1", "python": "3.11.7", "numpy": "2.0.0",
    }
    assert timing.machine_description(info) == (
        "Test CPU (x86_64), 4 CPUs (2 usable), Linux 6.1, Python 3.11.7, numpy 2.0.0"
    )
    here = timing.machine_info()
    assert here.keys() == info.keys()
    assert here["python"] == platform.python_version()
    assert timing.machine_description().startswith(f"{timing.cpu_name()} (")


@pytest.mark.parametrize(
    ("argv", "expected"),
    [(["--rounds", "3"], "python -m co_sim.bench.fmu --rounds 3"),
     ([], "python -m co_sim.bench.fmu")],
)
def test_command_line(argv, expected):
    assert timing.command_line("python -m co_sim.bench.fmu", argv) == expected


# --- every benchmark runs -------------------------------------------------------------


@pytest.mark.parametrize(
    "name", ["campaign", "control", "fault_detection", "fmu", "osp", "startup"]
)
def test_every_benchmark_has_a_command(name, capsys):
    module = importlib.import_module(f"co_sim.bench.{name}")
    with pytest.raises(SystemExit) as exc:
        module.main(["--help"])
    assert exc.value.code == 0
    assert f"usage: python -m co_sim.bench.{name}" in capsys.readouterr().out


def test_fault_detection_update_benchmark():
    from co_sim.bench.fault_detection import bench_update

    per_update = bench_update(n_updates=200, repeats=3)
    assert per_update.shape == (3,)
    assert np.all(per_update > 0)


def test_bench_json_reports_every_figure(fmu_env, capsys):
    assert main(["bench", "--json", "--quick"]) == 0
    result = json.loads(capsys.readouterr().out)
    for key in (
        "bare_exchange_small_fmu_us",
        "bare_exchange_odin_plant_us",
        "controller_step_us",
        "sensors_us",
        "logging_per_step_us",
        "cosim_step_us",
        "cosim_step_1ms_us",
    ):
        for stat in _STATS:
            assert result[key][stat] > 0, (key, stat)
        assert result[key]["q25_us"] <= result[key]["median_us"] <= result[key]["q75_us"]
    assert {"pinv", "pinv_fast_cached", "redistributed_within", "box_qp_within"} <= set(
        result["allocators_us"]
    )
    paired = result["ratio_step_to_small_exchange_paired"]
    assert result["ratio_step_to_small_exchange"] == paired["median"]
    assert 1.0 < paired["q25"] <= paired["median"] <= paired["q75"]
    assert paired["n"] >= 3
    assert result["real_time_factor_10ms"] > 0 and result["real_time_factor_1ms"] > 0
    assert result["replay"]["replay_verify_s"] > 0
    assert result["machine"] == timing.machine_info()
    assert set(result["controller_step_by_vehicle_us"]) == {"odin", "bluerov2_heavy"}
    assert result["loop_bluerov2_case2_over_case2"]["ratio"]["median"] > 0
    curve = result["loop_bluerov2_t200_case2_over_bluerov2_case2_logged"]
    assert curve["ratio"]["median"] > 0 and curve["ratio"]["n"] == 3


def test_bench_report_names_the_machine(capsys, monkeypatch):
    """``ftc-cosim bench`` prints the recorded machine through the helper's description."""
    import co_sim.bench.step as step

    canned = _canned_figures()
    monkeypatch.setattr(step, "run_benchmarks", lambda quick=False: canned)
    assert main(["bench"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == (
        "machine: Test CPU (x86_64), 2 CPUs (2 usable), Linux 6.1, Python 3.11.7, numpy 2.0.0"
    )
    paired = "ratio whole step / small-FMU exchange, measured in alternation: 12.0 "
    assert f"{paired}(IQR 11.5-12.5, 3 pairs)" in lines
    loops = "loop of bluerov2_case2 / loop of case2, measured in alternation: 1.05 "
    assert f"{loops}(IQR 1.02-1.08, 3 pairs)" in lines
    curves = "loop of bluerov2_t200_case2 / loop of bluerov2_case2, logged, in alternation: "
    assert f"{curves}1.07 (IQR 1.06-1.08, 3 pairs)" in lines


def _canned_figures() -> dict:
    stats = timing.spread([1.0, 2.0, 3.0], suffix="_us")
    return {
        "machine": {
            "processor": "Test CPU", "architecture": "x86_64", "cpus": 2, "usable_cpus": 2,
            "system": "Linux 6.1", "python": "3.11.7", "numpy": "2.0.0",
        },
        "bare_exchange_small_fmu_us": stats,
        "bare_exchange_odin_plant_us": stats,
        "controller_step_us": stats,
        "controller_step_by_vehicle_us": {"odin_params": stats, "bluerov2_heavy": stats},
        "loop_bluerov2_case2_over_case2": {"ratio": timing.spread([1.0, 1.05, 1.1])},
        "loop_bluerov2_t200_case2_over_bluerov2_case2_logged": {
            "ratio": timing.spread([1.06, 1.07, 1.08])
        },
        "allocators_us": {"pinv": stats},
        "sensors_us": stats,
        "logging_per_step_us": stats,
        "cosim_step_us": stats,
        "cosim_step_1ms_us": stats,
        "ratio_step_to_small_exchange_paired": timing.spread([11.0, 12.0, 13.0]),
        "real_time_factor_10ms": 70.0,
        "real_time_factor_1ms": 12.0,
        "replay": {"run_s": 0.5, "replay_verify_s": 0.5, "ratio": 1.0},
    }


# --- start-up ------------------------------------------------------------------------
def test_own_import_times_sum_each_packages_modules():
    from co_sim.bench.startup import own_import_times

    output = "\n".join(
        [
            "import time: self [us] | cumulative | imported package",
            "import time:       100 |        100 |     numpy._core",
            "import time:        50 |        150 |   numpy",
            "import time:        20 |        170 | co_sim.run",
            "some other line",
        ]
    )
    assert_allclose(
        [own_import_times(output)[k] for k in ("numpy", "co_sim")], [150e-6, 20e-6], rtol=1e-12
    )


def test_startup_benchmark_times_both_commands(fmu_env):
    from co_sim.bench.startup import COMMANDS, bench_startup

    result = bench_startup(rounds=1)
    assert set(result["this"]) == set(COMMANDS)
    for stats in result["this"].values():
        assert stats["n"] == 1 and 0.0 < stats["median_s"] < 60.0
    # a run does more than print the help: imports, the FMU, 3000 steps, the log
    assert result["this"]["run_case2"]["median_s"] > result["this"]["help"]["median_s"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--rounds", "0"], "--rounds must be >= 1, got 0"),
        (["--against", "/"], "is not a checkout"),
    ],
)
def test_startup_benchmark_refuses_bad_options(argv, message, capsys):
    from co_sim.bench.startup import main as startup_main

    with pytest.raises(SystemExit) as exc:
        startup_main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
