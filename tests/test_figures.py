"""The paper's Fig. 6 panels: what they say of each thruster."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.run.figures import ThrusterPanels
from co_sim.scenario.spec import builtin_scenario

HEXA = Path(__file__).parent / "data" / "vehicles" / "hexa.toml"
"""Six thrusters (4 horizontal, 2 vertical) whose forward and reverse limits differ."""


@pytest.mark.parametrize(
    ("scenario", "kinds", "forward", "reverse"),
    [
        pytest.param(
            builtin_scenario("case1").with_overrides(plant={"parameters": {"thrust_max": 35.0}}),
            ("horizontal",) * 4 + ("vertical",) * 4,
            [35.0] * 8,
            [35.0] * 8,
            id="odin-thrust_max-35",
        ),
        pytest.param(
            builtin_scenario("case1").with_overrides(vehicle=str(HEXA)),
            ("horizontal",) * 4 + ("vertical",) * 2,
            [40.0, 41.0, 42.0, 43.0, 25.0, 26.0],
            [30.0, 31.0, 32.0, 33.0, 20.0, 21.0],
            id="hexa",
        ),
    ],
)
def test_panels_draw_the_plants_limits(scenario, kinds, forward, reverse):
    panels = ThrusterPanels.of_vehicle(
        scenario.vehicle_description(), scenario.plant_thrust_bounds()
    )
    assert panels.kinds == kinds
    assert_allclose(panels.max_forward, forward, rtol=0, atol=0)
    assert_allclose(panels.max_reverse, reverse, rtol=0, atol=0)


def test_panels_refuse_bounds_of_another_thruster_count():
    vehicle = builtin_scenario("case1").vehicle_description()
    limit = np.full(6, 40.0)
    with pytest.raises(ValueError, match=r"bounds must hold 8 lower and 8 upper limits"):
        ThrusterPanels.of_vehicle(vehicle, (-limit, limit))
