"""``ftc-cosim bench --json`` runs and reports every figure (the figures are not asserted)."""

import json

from co_sim.cli import main

_STATS = ("median_us", "q25_us", "q75_us")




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
    assert result["machine"]["python"]
