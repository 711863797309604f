"""analyze on a vehicle on measured curves: it runs, and says where the deadband voids it.

SPEC sec. 10: the linearisation goes through each curve's local slope at the hover
command; a thruster whose hover thrust lies within ``DEADBAND_DISTANCE_N`` of its curve's
deadband is named, since the curve is far from linear there. The BlueROV2 Heavy on T200s
hovers with its horizontal thrusters at 0 N and its verticals near 0.25 N, so all eight are.
"""

import numpy as np
import pytest

from co_sim.analysis.analyze import analyze_scenario
from co_sim.analysis.confirmations import confirmation_scenario
from co_sim.scenario.spec import builtin_scenario
from ftc_component.analysis import DEADBAND_DISTANCE_N

pytestmark = pytest.mark.slow  # two linear analyses, about 16 s


@pytest.fixture(scope="module")
def analyses():
    """The linear analysis (no co-simulation) of the T200 Case 2 and of its ideal twin."""
    return {
        name: analyze_scenario(builtin_scenario(name), plant="python", confirm_bounds=False)
        for name in ("bluerov2_t200_case2", "bluerov2_case2")
    }


@pytest.mark.parametrize(
    ("name", "near"),
    [("bluerov2_t200_case2", list(range(1, 9))), ("bluerov2_case2", [])],
)
def test_the_analysis_names_the_thrusters_near_their_deadband(analyses, name, near):
    analysis = analyses[name]
    assert analysis["deadband"] == {"distance_N": DEADBAND_DISTANCE_N, "thrusters": near}
    notes = [n for n in analysis["notes"] if "deadband of its curve" in n]
    assert len(notes) == (1 if near else 0)
    if near:
        assert "the linear bounds do not apply" in notes[0]


def test_the_curve_vehicles_bounds_equal_its_ideal_twins(analyses):
    """With the belief equal to the plant's curve, thrust in = thrust out: the linear loop
    of bluerov2_t200_case2 is bluerov2_case2's (same body, gains and model error)."""
    curve, ideal = analyses["bluerov2_t200_case2"], analyses["bluerov2_case2"]
    values = {(b["kind"], b["group"], b["model"]): b["value"] for b in curve["bounds"]}
    assert len(values) == len(ideal["bounds"]) > 0
    for b in ideal["bounds"]:
        got = values[(b["kind"], b["group"], b["model"])]
        if b["value"] is None:  # no finite bound
            assert got is None
        else:
            assert got == pytest.approx(b["value"], rel=1e-6)


def test_a_confirmation_keeps_a_curves_range_and_raises_an_ideal_thrusters_limits():
    data = confirmation_scenario(
        builtin_scenario("bluerov2_t200_case2"), "translation", 0.01, 1.0, 10
    ).to_dict()
    thrusters = data["vehicle"]["thrusters"]
    assert all(t["curve"] is not None for t in thrusters)
    described = confirmation_scenario(
        builtin_scenario("bluerov2_t200_case2"), "translation", 0.01, 1.0, 10
    ).vehicle_description()
    assert np.all(np.asarray(described.max_forward) == 51.48)
    ideal = confirmation_scenario(builtin_scenario("bluerov2_case2"), "translation", 0.01, 1.0, 10)
    assert np.all(np.asarray(ideal.vehicle_description().max_forward) == 1.0e4)
