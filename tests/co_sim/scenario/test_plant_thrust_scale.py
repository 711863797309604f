"""``[plant] thrust_scale`` (SPEC sec. 10) and the T200 scenarios: the plant's factor on every
thruster curve's thrust, refused where it cannot act; the three ``bluerov2_t200_*`` built-ins."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from co_sim.cli import main
from co_sim.errors import ScenarioError
from co_sim.fmu.plant import PythonPlant
from co_sim.scenario.spec import (
    BUILTIN_SCENARIOS,
    MAX_THRUST_SCALE,
    builtin_scenario,
    load_scenario,
    scenario_from_dict,
)

T200 = "bluerov2_heavy_t200"


def _t200_scenario(**plant) -> dict:
    return {"name": "sag", "vehicle": T200, "plant": plant}


def test_thrust_scale_is_one_by_default_and_round_trips():
    assert builtin_scenario("bluerov2_case2").plant.thrust_scale == 1.0
    scenario = scenario_from_dict(_t200_scenario(thrust_scale=0.85))
    assert scenario.plant.thrust_scale == 0.85
    again = scenario_from_dict(scenario.to_dict())
    assert again.plant.thrust_scale == 0.85
    assert again.to_dict() == scenario.to_dict()


@pytest.mark.parametrize(
    ("value", "reason"),
    [
        (0.0, "greater than 0"),
        (-0.85, "greater than 0"),
        (float("nan"), "finite number"),
        (float("inf"), "finite number"),
        (2.5, "not plausible: need |x| <= 2"),
        ("0.85", "valid number"),
        (True, "valid number"),
    ],
)
def test_a_bad_thrust_scale_is_refused_naming_the_key(value, reason):
    with pytest.raises(ScenarioError, match=r"plant\.thrust_scale") as info:
        scenario_from_dict(_t200_scenario(thrust_scale=value))
    assert reason in str(info.value)


def test_the_largest_thrust_scale_is_accepted():
    assert scenario_from_dict(_t200_scenario(thrust_scale=MAX_THRUST_SCALE)).plant.thrust_scale == 2


@pytest.mark.parametrize("vehicle", ["odin", "bluerov2_heavy"])
def test_thrust_scale_is_refused_for_ideal_thrusters(vehicle):
    with pytest.raises(ScenarioError, match=r"plant\.thrust_scale: 0\.85 scales the thrust of"):
        scenario_from_dict({"name": "x", "vehicle": vehicle, "plant": {"thrust_scale": 0.85}})
    assert scenario_from_dict({"name": "x", "vehicle": vehicle, "plant": {"thrust_scale": 1.0}})


def test_thrust_scale_is_no_vehicle_parameter():
    with pytest.raises(ScenarioError, match=r"it is a key of \[plant\] itself"):
        scenario_from_dict(_t200_scenario(parameters={"thrust_scale": 0.85}))


@pytest.mark.parametrize(
    ("text", "reason"),
    [("thrust_scale = 0.0", "greater than 0"), ("thrust_scale = inf", "finite number"),
     ("thrust_scale = 3.0", "not plausible")],
)  # fmt: skip
def test_a_scenario_file_with_a_bad_thrust_scale_exits_2(tmp_path, capsys, text, reason):
    path = tmp_path / "sag.toml"
    path.write_text(f'vehicle = "{T200}"\n[plant]\n{text}\n', encoding="utf-8")
    out = tmp_path / "out"
    assert main(["run", str(path), "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "plant.thrust_scale" in err
    assert reason in err
    assert "Traceback" not in err
    assert not out.exists()


def test_a_scenario_files_thrust_scale_reaches_its_plant(tmp_path):
    path = tmp_path / "sag.toml"
    path.write_text(f'vehicle = "{T200}"\n[plant]\nthrust_scale = 0.85\n', encoding="utf-8")
    scenario = load_scenario(path)
    plant = PythonPlant(
        scenario.vehicle_description(),
        np.zeros(6),
        np.zeros(6),
        thrust_scale=scenario.plant.thrust_scale,
    )
    plant.set_thrust_cmd(np.full(8, 1900.0))
    assert_array_equal(plant.sample()[12:20], 0.85 * 51.48)


# --- the T200 scenarios ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "like", "scale"),
    [
        ("bluerov2_t200_case1", "bluerov2_case1", 1.0),
        ("bluerov2_t200_case2", "bluerov2_case2", 1.0),
        ("bluerov2_t200_sag", "bluerov2_case2", 0.85),
    ],
)
def test_the_t200_scenarios_are_the_bluerov2_cases_on_t200_thrusters(name, like, scale):
    assert name in BUILTIN_SCENARIOS
    scenario, model = builtin_scenario(name), builtin_scenario(like)
    assert scenario.name == name
    assert scenario.vehicle_name == T200
    assert scenario.plant.thrust_scale == scale
    vehicle = scenario.vehicle_description()  # simulatable: curves on every thruster
    assert all(c is not None for c in vehicle.curves)
    mine, theirs = scenario.to_dict(), model.to_dict()
    for key in ("duration_s", "control_period_s", "seed", "trajectory", "noise", "faults",
                "initial", "controller", "current"):  # fmt: skip
        assert mine[key] == theirs[key], key
    assert mine["plant"] == {**theirs["plant"], "thrust_scale": scale}


def test_case2_loses_thrusters_1_and_5_at_12_s_with_the_model_25_percent_off():
    scenario = builtin_scenario("bluerov2_t200_case2")
    assert [(f.thruster, f.time_s, f.mode) for f in scenario.faults] == [
        (1, 12.0, "lost_propeller"),
        (5, 12.0, "lost_propeller"),
    ]
    assert scenario.controller.hydro_scale == 1.25
