"""The allocators' asymmetric box (SPEC sec. 10): ``lower_i <= F_i <= upper_i``, each side apart."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from scipy.optimize import lsq_linear

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.allocation import (
    ThrustBox,
    allocate_box_qp,
    allocate_pinv,
    allocate_redistributed,
)
from ftc_component.errors import ConfigurationError
from ftc_component.vehicle import VehicleModel

T200_LOWER, T200_UPPER = -39.91, 51.48
"""The T200 table's ends (SPEC sec. 10), typed here from the table, not read from the code."""


def _config(name: str) -> np.ndarray:
    return VehicleModel(load_vehicle(name)).thruster_config


E_BLUEROV2 = _config("bluerov2_heavy")
N = E_BLUEROV2.shape[1]
T200_BOX = ThrustBox(np.full(N, T200_LOWER), np.full(N, T200_UPPER))

ALLOCATORS = (allocate_box_qp, allocate_redistributed)


def _random_box(rng, n, around_zero: bool) -> ThrustBox:
    """A random box inside the T200 range; ``around_zero=False``: a slew window anywhere."""
    if around_zero:
        return ThrustBox(-rng.uniform(1.0, 40.0, n), rng.uniform(1.0, 52.0, n))
    centre = rng.uniform(T200_LOWER, T200_UPPER, n)
    half = rng.uniform(0.0, 5.0, n)
    return ThrustBox(np.maximum(T200_LOWER, centre - half), np.minimum(T200_UPPER, centre + half))


def _inside(thrust, box) -> bool:
    return bool(np.all(thrust >= box.lower) and np.all(thrust <= box.upper))


@settings(max_examples=150, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    scale=st.sampled_from([1.0, 30.0, 300.0]),
    around_zero=st.booleans(),
    failed=st.sampled_from([None, 0, 4]),
)
@pytest.mark.parametrize("allocate", ALLOCATORS, ids=lambda f: f.__name__)
def test_the_allocators_never_leave_an_asymmetric_box(allocate, seed, scale, around_zero, failed):
    rng = np.random.default_rng(seed)
    box = _random_box(rng, N, around_zero)
    psi = np.ones(N)
    if failed is not None:
        psi[failed] = 0.0
        # a failed thruster keeps a box with 0 in it (the controller's rule)
        box.lower[failed], box.upper[failed] = T200_LOWER, T200_UPPER
    wrench = rng.normal(0.0, scale, 6)
    res = allocate(E_BLUEROV2, wrench, psi, box)
    assert _inside(res.thrust, box), (res.thrust, box)
    if failed is not None:
        assert res.thrust[failed] == 0.0
    assert_allclose(res.unallocated, wrench - E_BLUEROV2 @ res.thrust, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("allocate", ALLOCATORS, ids=lambda f: f.__name__)
def test_a_demand_that_needs_the_forward_side_is_met_exactly(allocate):
    # Eq. 15's answer for thruster 1's wrench of 60 N is (45, -15, -15, -15, 0, 0, 0, 0) N
    # (the horizontal thrusters' null space takes a quarter): within the T200's +51.48 N
    # forward side but beyond its 39.91 N reverse side, which the symmetric box of the
    # smaller side would apply to both
    wrench = E_BLUEROV2 @ np.array([60.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    eq15 = allocate_pinv(E_BLUEROV2, wrench, np.ones(N)).thrust
    assert eq15.max() > 39.91 and eq15.max() < T200_UPPER and eq15.min() >= T200_LOWER
    asymmetric = allocate(E_BLUEROV2, wrench, np.ones(N), T200_BOX)
    assert not asymmetric.saturated
    assert_array_equal(asymmetric.thrust, eq15)
    symmetric = allocate(E_BLUEROV2, wrench, np.ones(N), 39.91)
    assert symmetric.saturated and np.abs(symmetric.thrust).max() <= 39.91


def test_the_box_qp_reaches_the_bounded_least_squares_optimum():
    rng = np.random.default_rng(7)
    for _ in range(40):
        box = _random_box(rng, N, around_zero=bool(rng.integers(2)))
        wrench = rng.normal(0.0, 200.0, 6)
        res = allocate_box_qp(E_BLUEROV2, wrench, np.ones(N), box)
        best = lsq_linear(E_BLUEROV2, wrench, bounds=(box.lower, box.upper), tol=1e-12)
        residual = np.linalg.norm(res.unallocated)
        assert residual <= np.linalg.norm(best.fun) * (1.0 + 1e-6) + 1e-9


def test_the_redistributed_pseudoinverse_clips_each_side_at_its_own_limit():
    # a strong forward and a strong reverse demand on the same vehicle: the thrusters
    # pushed beyond the box end at the bound of their own side, exactly
    lower = np.full(N, -10.0)
    upper = np.full(N, 25.0)
    box = ThrustBox(lower, upper)
    wrench = E_BLUEROV2 @ np.array([60.0, -60.0, 5.0, -5.0, 3.0, -3.0, 1.0, -1.0])
    first = allocate_pinv(E_BLUEROV2, wrench, np.ones(N)).thrust
    assert first.max() > 25.0 and first.min() < -10.0
    res = allocate_redistributed(E_BLUEROV2, wrench, np.ones(N), box)
    assert res.saturated and _inside(res.thrust, box)
    assert np.any(res.thrust == 25.0) and np.any(res.thrust == -10.0)
    # the thruster furthest above the box on Eq. 15 is fixed at its upper bound, the one
    # furthest below at its lower bound (the first round)
    assert res.thrust[np.argmax(first)] == 25.0
    assert res.thrust[np.argmin(first)] == -10.0


@pytest.mark.parametrize("allocate", ALLOCATORS, ids=lambda f: f.__name__)
@pytest.mark.parametrize("per_thruster", [False, True])
def test_a_symmetric_box_gives_bit_for_bit_the_plain_limit(allocate, per_thruster):
    rng = np.random.default_rng(3)
    for _ in range(60):
        limit = rng.uniform(5.0, 40.0, N) if per_thruster else float(rng.uniform(5.0, 40.0))
        bound = np.broadcast_to(limit, (N,)).copy()
        psi = np.ones(N)
        psi[rng.integers(N)] = rng.choice([0.0, 0.5])
        wrench = rng.normal(0.0, 80.0, 6)
        plain = allocate(E_BLUEROV2, wrench, psi, limit)
        boxed = allocate(E_BLUEROV2, wrench, psi, ThrustBox(-bound, bound))
        assert plain.thrust.tobytes() == boxed.thrust.tobytes()
        assert plain.saturated == boxed.saturated


def test_pinv_flags_saturation_against_each_side():
    wrench = E_BLUEROV2 @ np.array([60.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert not allocate_pinv(E_BLUEROV2, wrench, np.ones(N), limit=T200_BOX).saturated
    assert allocate_pinv(E_BLUEROV2, -wrench, np.ones(N), limit=T200_BOX).saturated


@pytest.mark.parametrize(
    ("lower", "upper", "match"),
    [
        ([-1.0] * N, [1.0] * (N - 1) + [-2.0], r"thruster\(s\) \[8\]"),
        ([np.nan] + [-1.0] * (N - 1), [1.0] * N, r"thruster\(s\) \[1\]"),
        ([-1.0] * N, [np.inf] * N, r"thruster\(s\) \[1, 2, 3, 4, 5, 6, 7, 8\]"),
    ],
)
@pytest.mark.parametrize("allocate", ALLOCATORS, ids=lambda f: f.__name__)
def test_a_bad_box_is_refused_naming_the_thruster(allocate, lower, upper, match):
    box = ThrustBox(np.array(lower), np.array(upper))
    with pytest.raises(ConfigurationError, match=match):
        allocate(E_BLUEROV2, np.ones(6), np.ones(N), box)
