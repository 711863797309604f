"""The paper's Fig. 6 panels: their grid and what they say of each thruster."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from repo_paths import HEXA

from co_sim.plotting import pyplot
from co_sim.run.figures import ThrusterPanels, thruster_axes
from co_sim.scenario.spec import builtin_scenario

# HEXA (repo_paths): six thrusters (4 horizontal, 2 vertical) whose limits differ.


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


@pytest.mark.parametrize(
    ("name", "on_curves", "forward", "reverse"),
    [("bluerov2_t200_case2", True, 51.48, 39.91), ("bluerov2_case2", False, 30.4, 30.4)],
)
def test_fig6_draws_a_curve_vehicles_commands_beside_its_thrust(
    tmp_path, monkeypatch, name, on_curves, forward, reverse
):
    """On curves each panel gets a second axis with the command (PWM us); the limits drawn
    are the curve's asymmetric ends."""
    from co_sim.run import figures

    scenario = builtin_scenario(name)
    panels = ThrusterPanels.of_vehicle(
        scenario.vehicle_description(), scenario.plant_thrust_bounds()
    )
    assert panels.on_curves is on_curves
    assert_allclose(panels.max_forward, [forward] * 8, rtol=0, atol=0)
    assert_allclose(panels.max_reverse, [reverse] * 8, rtol=0, atol=0)
    t = np.linspace(0.0, 1.0, 11)
    thrust = np.outer(np.sin(t), np.arange(1.0, 9.0))
    command = 1500.0 + 10.0 * thrust
    arr = {"t": t, "thrust": thrust, "thrust_cmd": thrust, "command": command}
    drawn = []
    real_close = figures.pyplot().close

    def keep(fig):  # look at the figure before it is closed
        drawn.append([[line.get_label() for line in a.get_lines()] for a in fig.axes])
        real_close(fig)

    monkeypatch.setattr(figures.pyplot(), "close", keep)
    assert figures.plot_thruster_forces(name, arr, tmp_path / "f6.png", None, panels).is_file()
    (axes,) = drawn
    with_command = [labels for labels in axes if "command" in labels]
    assert len(with_command) == (8 if on_curves else 0)


def test_panels_refuse_bounds_of_another_thruster_count():
    vehicle = builtin_scenario("case1").vehicle_description()
    limit = np.full(6, 40.0)
    with pytest.raises(ValueError, match=r"bounds must hold 8 lower and 8 upper limits"):
        ThrusterPanels.of_vehicle(vehicle, (-limit, limit))


@pytest.mark.parametrize("n", [5, 6, 8])
def test_thruster_axes_fill_the_left_column_first_top_to_bottom(n):
    plt = pyplot()
    fig, axes = thruster_axes(plt, n)
    try:
        rows = -(-n // 2)
        assert len(axes) == n
        assert all(ax.get_visible() for ax in axes)
        spare = [ax for ax in fig.axes if all(ax is not a for a in axes)]
        assert len(spare) == 2 * rows - n
        assert not any(ax.get_visible() for ax in spare)
        boxes = [ax.get_position() for ax in axes]
        left, right = boxes[:rows], boxes[rows:]
        # one column each, to the left and to the right, each filled top to bottom
        assert len({round(b.x0, 9) for b in left}) == 1
        assert len({round(b.x0, 9) for b in right}) == 1
        assert left[0].x0 < right[0].x0
        for column in (left, right):
            tops = [b.y0 for b in column]
            assert tops == sorted(tops, reverse=True) and len(set(tops)) == len(tops)
        # the right column's panels sit level with the left column's first rows
        assert_allclose([b.y0 for b in right], [b.y0 for b in left[: len(right)]], atol=1e-12)
        # each column's last panel carries the time axis: its label and its tick labels
        fig.canvas.draw()
        for i, ax in enumerate(axes):
            last = i in (rows - 1, n - 1)
            assert (ax.get_xlabel() == "time (s)") is last
            assert any(label.get_visible() for label in ax.get_xticklabels()) is last
    finally:
        plt.close(fig)


def test_thruster_axes_refuse_no_thrusters():
    with pytest.raises(ValueError, match=r"at least one thruster, got 0"):
        thruster_axes(pyplot(), 0)
