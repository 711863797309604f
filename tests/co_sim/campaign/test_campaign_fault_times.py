"""Campaigns at several fault instants; on a mission, survival judged by the cross-track error."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.campaign.executors import InlineExecutor
from co_sim.campaign.plan import (
    SURVIVAL_CROSS_TRACK_M,
    check_fault_times,
    plan_campaign,
    row_key,
)
from co_sim.campaign.rows import CSV_COLUMNS
from co_sim.campaign.runner import CSV_FILE, campaign_totals, run_campaign
from co_sim.campaign.task import run_task
from co_sim.cli import main
from co_sim.errors import UsageError
from co_sim.run.result import RunResult
from co_sim.scenario.build import build_trajectory
from co_sim.scenario.spec import builtin_scenario
from ftc_component.mission import DEFAULT_REACH_RADIUS_M


def _survey_plan(tmp_path, times, **options):
    return plan_campaign(
        builtin_scenario("bluerov2_survey"),
        max_faults=1,
        methods=["paper"],
        fmu_path=tmp_path / "x.fmu",
        fault_times=times,
        **options,
    )


def test_every_fault_set_runs_at_every_instant(tmp_path):
    plan = _survey_plan(tmp_path, [60.0, 75.0])
    assert len(plan.tasks) == 2 * 8
    keys = set(plan.keys)
    assert len(keys) == len(plan.tasks)
    assert {row_key([1], "paper", 4, 60.0), row_key([1], "paper", 4, 75.0)} <= keys
    assert row_key([1], "paper", 4, 60.0) == "1|paper|4|60"
    for task in plan.tasks:
        onsets = {event["time_s"] for event in task["scenario"]["faults"]}
        assert onsets == {task["fault_time_s"]}
        assert task["key"].endswith(f"|{task['fault_time_s']:g}")
    assert plan.identity["fault_times_s"] == [60.0, 75.0]
    assert plan.identity["survival"]["cross_track_max_m"] == SURVIVAL_CROSS_TRACK_M


def test_one_instant_keeps_the_keys_and_identity_of_before(tmp_path):
    base = builtin_scenario("case2")
    plan = plan_campaign(base, max_faults=1, methods=["paper"], fmu_path=tmp_path / "x.fmu")
    assert plan.keys[0] == f"1|paper|{base.seed}"
    assert "fault_times_s" not in plan.identity
    assert plan.identity["survival"] == {"position_error_max_m": 0.05, "yaw_error_max_deg": 5.0}


def test_the_mission_bound_is_the_reach_radius():
    assert SURVIVAL_CROSS_TRACK_M == DEFAULT_REACH_RADIUS_M == 0.5


@pytest.mark.parametrize(
    ("times", "match"),
    [
        ([-1.0], r"fault time -1\.0 s must lie in \[0, 360\.0\) s"),
        ([360.0], r"fault time 360\.0 s must lie in"),
        ([60.0, 1e9], r"fault time 1000000000\.0 s must lie in"),
        ([float("nan")], "fault time 1 .nan. must be a finite number"),
        ([60.0, float("inf")], "fault time 2 .inf. must be a finite number"),
        ([60.0, 75.0, 60.0], r"fault time 60\.0 s is given twice"),
        ([], "give at least one instant"),
    ],
)
def test_bad_fault_times_are_refused(times, match, tmp_path):
    with pytest.raises(UsageError, match=match):
        check_fault_times(times, 360.0)
    with pytest.raises(UsageError, match=match):
        _survey_plan(tmp_path, times)


@pytest.mark.parametrize(
    ("words", "message"),
    [
        (["-5"], "fault time -5.0 s must lie in [0, 360.0) s"),
        (["60", "400"], "fault time 400.0 s must lie in [0, 360.0) s"),
        (["nan"], "fault time 1 (nan) must be a finite number of seconds"),
        (["inf"], "fault time 1 (inf) must be a finite number of seconds"),
        (["60", "60"], "fault time 60.0 s is given twice"),
        (["soon"], "'soon' is not a number of seconds"),
    ],
)
def test_cli_bad_fault_times_exit_2_with_a_message(words, message, tmp_path, capsys):
    argv = ["campaign", "--scenario", "bluerov2_survey", "--max-faults", "1",
            "--out", str(tmp_path / "c"), "--fault-times", *words]  # fmt: skip
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusal
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_cli_takes_one_of_fault_time_and_fault_times(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["campaign", "--fault-time", "10", "--fault-times", "10", "20"])
    assert exc.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


# --- survival on a mission: the cross-track error, not the distance from a moving point ----


def _mission_result(scenario, *, lag_s=0.0, offset=(0.0, 0.0, 0.0), yaw_error=0.0):
    """A run whose vehicle flies the reference's path ``lag_s`` late (its attitude on time),
    displaced by ``offset`` (m), its yaw off by ``yaw_error`` (rad)."""
    trajectory = build_trajectory(scenario)
    n = scenario.steps
    t = np.arange(n) * scenario.control_period_s
    x_d, x_d_dot, _ = trajectory.sample(t)
    late, _, _ = trajectory.sample(np.maximum(t - lag_s, 0.0))
    eta = x_d.copy()
    eta[:, :3] = late[:, :3] + np.asarray(offset)
    eta[:, 5] += yaw_error
    arrays = {
        "t": t,
        "eta_true": eta,
        "x_d": x_d,
        "x_d_dot": x_d_dot,
        "thrust_cmd": np.full((n, scenario.n_thrusters), 3.0),
        "saturated": np.zeros(n, dtype=bool),
        "held_dofs": np.ones((n, 6), dtype=np.int64),
    }
    return RunResult(status="completed", steps=n, wall_time_s=0.0, arrays=arrays, summary={})


@pytest.mark.parametrize(
    ("run", "survived", "reason"),
    [
        # 2 s behind at 0.2 m/s: 0.4 m from the moving point, but on the track
        ({"lag_s": 2.0}, True, "^$"),
        ({"offset": (0.0, 0.0, 0.3)}, True, "^$"),
        ({"offset": (0.0, 0.0, 0.6)}, False, r"cross-track error 0\.\d+ m >= 0\.5 m"),
        ({"yaw_error": np.radians(6.0)}, False, r"yaw error 6 deg >= 5\.0 deg"),
    ],
)
def test_a_mission_survives_on_its_track(monkeypatch, tmp_path, run, survived, reason):
    base = builtin_scenario("odin_waypoints")
    plan = plan_campaign(
        base, max_faults=1, methods=["paper"], fmu_path=tmp_path / "x.fmu", fault_times=[52.0]
    )

    def fake(scenario, plant, fmu_path):
        return _mission_result(scenario, **run)

    monkeypatch.setattr("co_sim.campaign.task._simulate", fake)
    row = run_task(plan.tasks[0])
    assert row["survived"] is survived, row["reason"]
    assert __import__("re").search(reason, row["reason"])
    assert row["fault_time_s"] == 52.0
    assert row["waypoints"] == 5
    if run.get("lag_s"):
        assert row["position_error_max_m"] > 0.3  # what the circle's bound would have failed
        assert row["cross_track_max_m"] < 0.02
    if run.get("offset"):
        # the reference itself rounds the box's corners by a few mm
        assert_allclose(row["cross_track_max_m"], run["offset"][2], rtol=0, atol=5e-3)
        assert_allclose(row["cross_track_rms_m"], run["offset"][2], rtol=0, atol=5e-3)
        assert row["all_waypoints_reached"] is (run["offset"][2] < 0.5)


def test_a_mission_that_misses_a_waypoint_does_not_survive(monkeypatch, tmp_path):
    base = builtin_scenario("odin_waypoints").with_overrides(duration_s=60.0)
    plan = plan_campaign(
        base, max_faults=1, methods=["paper"], fmu_path=tmp_path / "x.fmu", fault_times=[10.0]
    )
    monkeypatch.setattr(
        "co_sim.campaign.task._simulate", lambda s, plant, fmu_path: _mission_result(s)
    )
    row = run_task(plan.tasks[0])
    assert not row["survived"]
    assert row["waypoints_reached"] == 3  # the run ends before the box is closed
    assert "3 of 5 waypoints reached" in row["reason"]


def test_totals_and_the_table_per_instant(monkeypatch, tmp_path, capsys):
    def fake(scenario, plant, fmu_path):
        onset = scenario.faults[0].time_s
        faults = tuple(e.thruster for e in scenario.faults)
        off = 0.6 if (onset == 75.0 and faults == (1,)) else 0.1
        return _mission_result(scenario, offset=(0.0, 0.0, off))

    monkeypatch.setattr("co_sim.campaign.task._simulate", fake)
    plan = _survey_plan(tmp_path, [60.0, 75.0])
    result = run_campaign(plan, tmp_path / "out", executor=InlineExecutor(), figure=False)
    total = result.totals["paper"]
    assert total["survived"] == 15
    assert total["by_fault_time"]["60"]["survived"] == 8
    assert total["by_fault_time"]["75"] == {
        "runs": 8, "lost": 0, "survived": 7, "completed": 8,
        "by_fault_count": {"1": {"runs": 8, "survived": 7, "lost": 0}},
    }  # fmt: skip
    with open(tmp_path / "out" / CSV_FILE, newline="") as f:
        table = list(csv.DictReader(f))
    assert tuple(table[0]) == CSV_COLUMNS
    failed = [r for r in table if r["survived"] == "false"]
    assert [(r["faults"], r["fault_time_s"]) for r in failed] == [("1", "75.0")]
    assert float(failed[0]["cross_track_max_m"]) == pytest.approx(0.6, abs=5e-3)
    assert {r["waypoints"] for r in table} == {"12"}


def test_totals_without_several_instants_are_as_before():
    rows = [
        {"method": "paper", "n_faults": 1, "survived": True, "status": "completed",
         "fault_time_s": 12.0},
    ]  # fmt: skip
    assert "by_fault_time" not in campaign_totals(rows, ["paper"])["paper"]
