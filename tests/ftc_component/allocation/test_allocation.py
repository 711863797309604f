"""Tests of thrust allocation: Eq. 15, its fast path, saturation-aware allocators, degradation."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.allocation import (
    RANK_RTOL,
    AllocationResult,
    WeightedPseudoinverse,
    allocate_box_qp,
    allocate_pinv,
    allocate_redistributed,
    is_feasible,
    task_rank,
    validate_psi,
)
from ftc_component.axes import FULL_TASK
from ftc_component.errors import ConfigurationError, InfeasibleTaskError
from ftc_component.kinematics import kinematics_matrix
from ftc_component.vehicle import (
    DEGRADATION_ORDER,
    held_task_axes_by_rank,
    thruster_config_matrix,
)
from ftc_component.vehicle.model import mass_matrix

P = load_vehicle("odin")
E = thruster_config_matrix(P)
MINV_E = np.linalg.solve(mass_matrix(P), E)
ALL_SETS = [c for k in (1, 2, 3) for c in itertools.combinations(range(1, 9), k)]


def task_map(eta) -> np.ndarray:
    """``mu = B(eta) M^-1 E`` (6x8) of the exact model."""
    return kinematics_matrix(np.asarray(eta, dtype=float)) @ MINV_E


def psi_for(failed, weights=None) -> np.ndarray:
    psi = np.ones(8) if weights is None else np.array(weights, dtype=float)
    psi[[i - 1 for i in failed]] = 0.0
    return psi


def literal_eq15(mu, a, psi):
    """``Psi mu^T (mu Psi mu^T)^-1 a`` exactly as printed."""
    big_psi = np.diag(psi)
    return big_psi @ mu.T @ np.linalg.inv(mu @ big_psi @ mu.T) @ a


MU0 = task_map([1.0, -0.5, 0.3, 0.05, -0.08, math.pi / 2])
ETAS = [
    np.zeros(6),
    np.array([1.0, -0.5, 0.3, 0.05, -0.08, math.pi / 2]),
    np.array([0.0, 0.0, 0.0, -0.3, 0.25, -2.0]),
]


# --------------------------------------------------------------------------- feasibility


@pytest.mark.parametrize("eta", ETAS)
def test_six_dof_feasibility_on_e_equals_feasibility_on_mu(eta):
    # mu = T E with T = B M^-1 invertible: the rank of mu Psi mu^T is that of E Psi E^T.
    mu = task_map(eta)
    for failed in ALL_SETS:
        psi = psi_for(failed)
        assert is_feasible(mu, psi) == is_feasible(E, psi), failed


def test_coupled_mu_rank_overstates_degraded_feasibility():
    # Why feasibility of a reduced task is decided on E: through M^-1 (m zG couples
    # surge-pitch and sway-roll) every one of the 92 sets gives a full-rank 4-row mu,
    # although a vertical thruster cannot sustain a horizontal force. In closed loop
    # those extra sets diverge (see test_closed_loop_python).
    mu = task_map(np.zeros(6))[[0, 1, 2, 5]]
    assert all(is_feasible(mu, psi_for(s)) for s in ALL_SETS)


@pytest.mark.parametrize(
    ("failed", "held"),
    [
        ((), FULL_TASK),
        ((1, 8), FULL_TASK),
        ((5, 6, 7), (0, 1, 2, 5)),
        ((1, 5, 6), (0, 1, 2, 5)),
        ((1, 2), (0, 1, 2)),
        ((1, 2, 8), (0, 1, 2)),
        ((5, 6, 7, 8), (0, 1, 5)),
        ((1, 3), (2, 5)),
        ((1, 2, 3), (2, 5)),
        ((1, 2, 3, 4), (2,)),
        ((1, 3, 5, 6, 7, 8), (5,)),
    ],
)
def test_degradation_order(failed, held):
    assert held_task_axes_by_rank(E, psi_for(failed)) == held


def test_degradation_order_starts_full_and_drops_roll_pitch_first():
    assert DEGRADATION_ORDER[0] == FULL_TASK
    assert DEGRADATION_ORDER[1] == (0, 1, 2, 5)


def test_no_task_left_raises():
    with pytest.raises(InfeasibleTaskError, match=r"failed thrusters \[1, 2, 3, 4, 5, 6, 7, 8\]"):
        held_task_axes_by_rank(E, np.zeros(8))


# --------------------------------------------------------------------------- Eq. 15


@pytest.mark.parametrize(
    "psi",
    [np.ones(8), psi_for((1, 8)), psi_for((3,)), psi_for((2, 6)),
     np.array([1.0, 0.5, 0.2, 1.0, 0.9, 0.1, 1.0, 0.7]), psi_for((4,), [0.3] * 8)],
)
@pytest.mark.parametrize("eta", ETAS)
def test_pinv_is_eq15_as_printed(psi, eta):
    mu = task_map(eta)
    a = np.array([0.05, -0.02, 0.01, 0.3, -0.2, 0.4])
    res = allocate_pinv(mu, a, psi)
    assert isinstance(res, AllocationResult)
    assert_allclose(res.thrust, literal_eq15(mu, a, psi), rtol=1e-9, atol=1e-9)
    assert_allclose(mu @ res.thrust, a, rtol=0, atol=1e-12)
    assert np.all(res.thrust[psi == 0.0] == 0.0)
    assert not np.any(res.unallocated)
    assert res.held_dofs == FULL_TASK


def test_pinv_with_identity_is_the_moore_penrose_eq11():
    a = np.array([0.1, 0.0, -0.03, 0.2, 0.1, -0.5])
    assert_allclose(allocate_pinv(MU0, a, np.ones(8)).thrust, np.linalg.pinv(MU0) @ a,
                    rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(
    "psi", [np.ones(8), psi_for((1, 8)), np.array([1.0, 0.5, 0.2, 1.0, 0.9, 0.1, 1.0, 0.7])]
)
def test_pinv_minimizes_the_weighted_norm(psi):
    a = np.array([0.05, -0.02, 0.01, 0.3, -0.2, 0.4])
    thrust = allocate_pinv(MU0, a, psi).thrust
    work = psi > 0.0
    # Any other solution on the working thrusters: F + z with mu z = 0.
    _, _, vt = np.linalg.svd(MU0[:, work])
    null = vt[6:].T
    cost = np.sum(thrust[work] ** 2 / psi[work])
    rng = np.random.default_rng(3)
    for _ in range(20):
        other = thrust[work] + null @ rng.normal(size=null.shape[1])
        assert np.sum(other**2 / psi[work]) >= cost - 1e-12


def test_pinv_gives_a_degraded_thruster_less():
    a = np.array([0.05, 0.02, 0.0, 0.0, 0.0, 0.1])
    full = allocate_pinv(MU0, a, np.ones(8)).thrust
    weights = np.ones(8)
    weights[1] = 0.2
    degraded = allocate_pinv(MU0, a, weights).thrust
    assert abs(degraded[1]) < abs(full[1])


@pytest.mark.parametrize("failed", [(1, 2), (5, 6), (1, 2, 8), (5, 6, 7), (1, 3, 5)])
def test_pinv_raises_a_typed_error_naming_the_fault_set(failed):
    psi = psi_for(failed)
    expected = r"failed thrusters \[" + ", ".join(str(i) for i in failed) + r"\]"
    with pytest.raises(InfeasibleTaskError, match=expected):
        allocate_pinv(MU0, np.ones(6), psi)
    assert task_rank(MU0, psi) < 6


def test_pinv_rank_test_uses_the_stated_tolerance():
    mu = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    assert is_feasible(mu, np.array([1.0, 1.0, 0.0]))
    # A column scaled below the tolerance (weight = ratio^2) no longer counts.
    ratio = RANK_RTOL / 10
    tiny = np.array([[1.0, 0.0, 0.0], [0.0, ratio, 0.0]])
    assert not is_feasible(tiny, np.ones(3))
    with pytest.raises(InfeasibleTaskError, match="sigma_min/sigma_max = 1.0e-09"):
        allocate_pinv(tiny, np.ones(2), np.ones(3))
    assert is_feasible(np.array([[1.0, 0.0, 0.0], [0.0, 10 * RANK_RTOL, 0.0]]), np.ones(3))


def test_pinv_reduced_task():
    mu = MU0[[0, 1, 2, 5]]
    a = np.array([0.05, -0.02, 0.01, 0.4])
    res = allocate_pinv(mu, a, psi_for((5, 6, 7)), task_axes=(0, 1, 2, 5))
    assert_allclose(mu @ res.thrust, a, rtol=0, atol=1e-12)
    assert res.held_dofs == (0, 1, 2, 5)


def test_pinv_flags_but_does_not_clip():
    a = MU0 @ np.full(8, 100.0)
    res = allocate_pinv(MU0, a, np.ones(8), limit=40.0)
    assert res.saturated
    assert np.max(np.abs(res.thrust)) > 40.0
    assert not allocate_pinv(MU0, 1e-3 * a, np.ones(8), limit=40.0).saturated


@pytest.mark.parametrize(
    ("psi", "match"),
    [
        (np.ones(7), r"psi must hold 8"),
        (np.array([1.0] * 7 + [1.5]), r"psi weights must lie in \[0, 1\]"),
        (np.array([1.0] * 7 + [-0.1]), r"psi weights must lie in \[0, 1\]"),
        (np.array([1.0] * 7 + [np.nan]), r"psi weights must lie in \[0, 1\]"),
    ],
)
def test_bad_psi_is_refused(psi, match):
    with pytest.raises(ConfigurationError, match=match):
        validate_psi(psi, 8)
    with pytest.raises(ConfigurationError, match=match):
        allocate_pinv(MU0, np.ones(6), psi)


@pytest.mark.parametrize(
    ("mu", "a", "match"),
    [
        (np.ones((9, 8)), np.ones(9), "m <= n"),
        (np.full((6, 8), np.inf), np.ones(6), "finite m x n"),
        (MU0, np.ones(5), "demand must hold 6"),
        (MU0, np.array([np.nan] * 6), "demand must hold 6 finite"),
    ],
)
def test_bad_problem_is_refused(mu, a, match):
    with pytest.raises(ConfigurationError, match=match):
        allocate_pinv(mu, a, np.ones(8))


# --------------------------------------------------------------------------- fast path


@pytest.mark.parametrize("eta", ETAS)
@pytest.mark.parametrize(
    "psi", [np.ones(8), psi_for((1, 8)), psi_for((6,)), np.array([1, 0.4, 1, 1, 0.8, 1, 0, 1.0])]
)
def test_constant_e_fast_path_equals_direct_eq15(eta, psi):
    # SPEC sec. 4: min-norm mu F = a equals min-norm E F = tau with tau = T^-1 a.
    mu = task_map(eta)
    t = kinematics_matrix(eta) @ np.linalg.inv(mass_matrix(P))
    a = np.array([0.05, -0.02, 0.01, 0.3, -0.2, 0.4])
    tau = np.linalg.solve(t, a)
    fast = WeightedPseudoinverse(E).solve(tau, psi)
    assert_allclose(fast, allocate_pinv(mu, a, psi).thrust, rtol=1e-9, atol=1e-9)
    assert_allclose(E @ fast, tau, rtol=0, atol=1e-12)


def test_fast_path_recomputes_only_when_psi_changes():
    wp = WeightedPseudoinverse(E)
    first = wp.pinv(np.ones(8))
    assert wp.pinv(np.ones(8)) is first  # equal values in a new array: cached
    assert wp.recomputations == 1
    faulty = wp.pinv(psi_for((1, 8)))
    assert wp.recomputations == 2
    assert np.all(faulty[[0, 7]] == 0.0)
    wp.pinv(psi_for((1, 8)))
    assert wp.recomputations == 2
    assert_allclose(E @ faulty, np.eye(6), rtol=0, atol=1e-12)


def test_fast_path_raises_for_an_infeasible_fault_set():
    with pytest.raises(InfeasibleTaskError, match=r"failed thrusters \[1, 2\]"):
        WeightedPseudoinverse(E).pinv(psi_for((1, 2)))


# --------------------------------------------------------------------------- saturation


SATURATING = [allocate_redistributed, allocate_box_qp]


@pytest.mark.parametrize("allocate", SATURATING)
@pytest.mark.parametrize("psi", [np.ones(8), psi_for((1, 8)), psi_for((5,), [0.5] * 8)])
def test_within_limits_returns_eq15_exactly(allocate, psi):
    a = MU0 @ np.array([5.0, -3.0, 2.0, 4.0, -6.0, 1.0, 3.0, -2.0])
    res = allocate(MU0, a, psi, 40.0)
    assert_allclose(res.thrust, allocate_pinv(MU0, a, psi).thrust, rtol=0, atol=1e-12)
    assert not res.saturated
    assert not np.any(res.unallocated)


@pytest.mark.parametrize("allocate", SATURATING)
def test_saturated_allocation_respects_the_limits(allocate):
    a = MU0 @ np.array([60.0, -50.0, 45.0, -40.0, 30.0, 70.0, -55.0, 20.0])
    psi = psi_for((8,))
    res = allocate(MU0, a, psi, 40.0)
    assert res.saturated
    assert np.max(np.abs(res.thrust)) <= 40.0
    assert res.thrust[7] == 0.0
    assert_allclose(res.unallocated, a - MU0 @ res.thrust, rtol=0, atol=1e-12)
    assert np.linalg.norm(res.unallocated) > 0.0


@pytest.mark.parametrize("allocate", SATURATING)
def test_rank_deficient_task_gives_a_best_effort(allocate):
    psi = psi_for((1, 2, 3))
    a = np.array([0.05, -0.02, 0.01, 0.3, -0.2, 0.4])
    res = allocate(MU0, a, psi, 40.0)
    assert np.all(res.thrust[:3] == 0.0)
    assert np.max(np.abs(res.thrust)) <= 40.0
    assert_allclose(res.unallocated, a - MU0 @ res.thrust, rtol=0, atol=1e-12)
    assert np.linalg.norm(res.unallocated) > 1e-3


def test_box_qp_meets_an_attainable_demand_that_eq15_does_not():
    rng = np.random.default_rng(5)
    psi = np.ones(8)
    for _ in range(100):
        target = rng.uniform(-40.0, 40.0, 8)
        a = MU0 @ target
        if np.max(np.abs(allocate_pinv(MU0, a, psi).thrust)) > 40.0:
            break
    res = allocate_box_qp(MU0, a, psi, 40.0)
    assert res.saturated
    assert_allclose(MU0 @ res.thrust, a, rtol=0, atol=1e-9)
    assert np.max(np.abs(res.thrust)) <= 40.0
    # ...and it is the least-norm such F: no worse than the target that generated a.
    assert res.thrust @ res.thrust <= target @ target + 1e-9


def test_box_qp_axis_weights_trade_the_residual():
    a = MU0 @ np.full(8, 90.0)
    plain = allocate_box_qp(MU0, a, np.ones(8), 40.0).unallocated
    weights = np.array([1, 1, 1, 1, 1, 100.0])
    yaw_first = allocate_box_qp(MU0, a, np.ones(8), 40.0, axis_weights=weights).unallocated
    assert abs(yaw_first[5]) < abs(plain[5])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"limit": 0.0}, "thrust limits must be finite and > 0"),
        ({"limit": np.array([40.0] * 7 + [np.inf])}, "thrust limits must be finite and > 0"),
        ({"limit": 40.0, "regularization": 0.0}, "regularization must be > 0"),
        ({"limit": 40.0, "axis_weights": np.array([1.0] * 5 + [0.0])}, "axis_weights must be 6"),
    ],
)
def test_box_qp_rejects_bad_options(kwargs, match):
    a = MU0 @ np.full(8, 90.0)
    with pytest.raises(ConfigurationError, match=match):
        allocate_box_qp(MU0, a, np.ones(8), **kwargs)


# --------------------------------------------------------------------------- properties


@st.composite
def problems(draw):
    """A random ODIN allocation: attitude, fault set, weights, limits, demand."""
    angles = draw(st.lists(st.floats(-0.6, 0.6), min_size=3, max_size=3))
    eta = np.array([0.0, 0.0, 0.0, *angles])
    mu = task_map(eta)
    failed = draw(st.sampled_from([(), *ALL_SETS]))
    degraded = draw(st.lists(st.floats(0.05, 1.0), min_size=8, max_size=8))
    psi = psi_for(failed, degraded if draw(st.booleans()) else None)
    if draw(st.booleans()):
        limit = draw(st.floats(5.0, 60.0))
    else:
        limit = np.array(draw(st.lists(st.floats(5.0, 60.0), min_size=8, max_size=8)))
    kind = draw(st.sampled_from(["attainable", "free"]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    lim = np.broadcast_to(limit, (8,))
    if kind == "attainable":
        demand = mu @ (rng.uniform(-1.0, 1.0, 8) * lim * (psi > 0.0))
    else:
        demand = mu @ rng.normal(0.0, draw(st.floats(1.0, 200.0)), 8)
    return mu, demand, psi, limit, failed, kind


@settings(max_examples=150, deadline=None)
@given(problems())
def test_property_pinv_solves_every_feasible_task(problem):
    mu, demand, psi, _, failed, _ = problem
    if is_feasible(mu, psi):
        res = allocate_pinv(mu, demand, psi)
        scale = max(1.0, float(np.max(np.abs(demand))))
        assert_allclose(mu @ res.thrust, demand, rtol=0, atol=1e-9 * scale)
        assert np.all(res.thrust[psi == 0.0] == 0.0)
        assert np.all(np.isfinite(res.thrust))
    else:
        with pytest.raises(InfeasibleTaskError, match="failed thrusters"):
            allocate_pinv(mu, demand, psi)


@settings(max_examples=150, deadline=None)
@given(problems())
def test_property_saturating_allocators(problem):
    mu, demand, psi, limit, failed, kind = problem
    lim = np.broadcast_to(limit, (8,))
    feasible = is_feasible(mu, psi)
    eq15 = allocate_pinv(mu, demand, psi).thrust if feasible else None
    results = {f.__name__: f(mu, demand, psi, limit) for f in SATURATING}
    for res in results.values():
        # Bounds always hold; failed thrusters are exactly 0; the report is honest.
        assert np.all(np.abs(res.thrust) <= lim)
        assert np.all(res.thrust[psi == 0.0] == 0.0)
        assert_allclose(res.unallocated, demand - mu @ res.thrust, rtol=0, atol=1e-12)
        if eq15 is not None and np.all(np.abs(eq15) <= lim):
            assert_allclose(res.thrust, eq15, rtol=0, atol=1e-12)
            assert not res.saturated
    qp = results["allocate_box_qp"]
    scale = max(1.0, float(np.max(np.abs(demand))))
    if kind == "attainable":
        # Some in-box F meets the demand exactly: the exact allocator finds one.
        assert_allclose(mu @ qp.thrust, demand, rtol=0, atol=1e-9 * scale)
    # The exact least squares is never beaten by the heuristic.
    redistributed = results["allocate_redistributed"]
    assert (np.linalg.norm(qp.unallocated)
            <= np.linalg.norm(redistributed.unallocated) + 1e-7 * scale)
    if feasible and not results["allocate_redistributed"].saturated:
        assert_allclose(mu @ redistributed.thrust, demand, rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("seed", range(4))
def test_box_qp_is_the_least_squares_optimum(seed):
    # Against scipy's bounded-variable least squares (the unregularized problem),
    # with per-thruster limits so that upper and lower bounds mix in any order.
    from scipy.optimize import lsq_linear

    rng = np.random.default_rng(100 + seed)
    for _ in range(50):
        mu = task_map(np.concatenate([np.zeros(3), rng.uniform(-0.6, 0.6, 3)]))
        psi = psi_for(ALL_SETS[rng.integers(len(ALL_SETS))], rng.uniform(0.05, 1.0, 8))
        lim = rng.uniform(5.0, 60.0, 8)
        demand = mu @ rng.normal(0.0, rng.uniform(1.0, 200.0), 8)
        res = allocate_box_qp(mu, demand, psi, lim)
        work = psi > 0.0
        ref = lsq_linear(mu[:, work], demand, bounds=(-lim[work], lim[work]), method="bvls",
                         tol=1e-14)
        best = np.linalg.norm(mu[:, work] @ ref.x - demand)
        scale = max(1.0, float(np.max(np.abs(demand))))
        assert np.all(np.abs(res.thrust) <= lim)
        assert np.all(res.thrust[~work] == 0.0)
        assert np.linalg.norm(res.unallocated) <= best + 1e-8 * scale
