"""Which fault sets a vehicle tolerates: the counts SPEC sec. 2 and 8 state, per vehicle.

``tolerable_fault_sets`` lives in the vehicle room and works on any vehicle file; its
answers are held to the counts the SPEC gives for ODIN and the BlueROV2 Heavy and to an
independent rank check (numpy's SVD of the rows of ``E`` over the working thrusters).
"""

import itertools

import numpy as np
import pytest

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.errors import ConfigurationError
from ftc_component.vehicle import thruster_config_matrix, tolerable_fault_sets

HORIZONTAL = {1, 2, 3, 4}
VERTICAL = {5, 6, 7, 8}
ALL_SETS = [c for k in (1, 2, 3) for c in itertools.combinations(range(1, 9), k)]
WITHOUT_ROLL_PITCH = (0, 1, 2, 5)

# (vehicle, task axes, sets of 1/2/3 lost thrusters tolerated): SPEC sec. 2 (ODIN) and
# sec. 8 (BlueROV2 Heavy: 8 singles, 16 of 28 pairs, no triple; 8 + 22 + 28 = 58 of 92).
COUNTS = [
    ("odin", tuple(range(6)), (8, 16, 0)),
    ("odin", WITHOUT_ROLL_PITCH, (8, 22, 28)),
    ("bluerov2_heavy", tuple(range(6)), (8, 16, 0)),
    ("bluerov2_heavy", WITHOUT_ROLL_PITCH, (8, 22, 28)),
]


def _independent(vehicle, axes) -> list[tuple[int, ...]]:
    """Sets whose loss keeps the rows ``axes`` of E at full rank (SVD, relative 1e-9)."""
    config = thruster_config_matrix(vehicle)[list(axes)]
    found = []
    for failed in ALL_SETS:
        working = [i for i in range(8) if i + 1 not in failed]
        s = np.linalg.svd(config[:, working], compute_uv=False)
        if s.size >= len(axes) and s[len(axes) - 1] > 1e-9 * s[0]:
            found.append(failed)
    return found


@pytest.mark.parametrize(("name", "axes", "counts"), COUNTS)
def test_tolerable_sets_have_the_stated_counts(name, axes, counts):
    vehicle = load_vehicle(name)
    found = tolerable_fault_sets(vehicle, 3, axes)
    assert tuple(len([s for s in found if len(s) == k]) for k in (1, 2, 3)) == counts
    assert found == _independent(vehicle, axes)


@pytest.mark.parametrize("name", ["odin", "bluerov2_heavy"])
def test_six_dof_pairs_are_one_horizontal_and_one_vertical(name):
    """Both vehicles lose six-axis authority with two thrusters of the same group."""
    found = tolerable_fault_sets(load_vehicle(name), 2, min_faults=2)
    assert found == [(h, v) for h in sorted(HORIZONTAL) for v in sorted(VERTICAL)]


def test_odin_without_roll_pitch_keeps_one_horizontal_loss_and_a_vertical():
    """ODIN exactly: x, y and yaw need three horizontals, z a vertical (SPEC sec. 2)."""
    found = tolerable_fault_sets(load_vehicle("odin"), 3, WITHOUT_ROLL_PITCH)
    expected = [
        s for s in ALL_SETS if len(HORIZONTAL & set(s)) <= 1 and len(VERTICAL - set(s)) >= 1
    ]
    assert found == expected
    assert set(tolerable_fault_sets(load_vehicle("odin"), 2)) <= set(found)


@pytest.mark.parametrize(
    ("max_faults", "min_faults", "match"),
    [(9, 1, "max_faults <= 8"), (1, 2, "min_faults <= max_faults"), (2, -1, "0 <= min_faults")],
)
def test_tolerable_fault_sets_rejects_bad_counts(max_faults, min_faults, match):
    with pytest.raises(ConfigurationError, match=match):
        tolerable_fault_sets(load_vehicle("odin"), max_faults, min_faults=min_faults)
