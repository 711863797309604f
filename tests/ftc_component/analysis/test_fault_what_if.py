"""The fault what-if on a dive's thrusts, held to an independent bounded least-squares check."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import lsq_linear

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.allocation import ALLOCATOR_NAMES
from ftc_component.analysis.fault_what_if import (
    ATTAINABLE_RTOL,
    demanded_wrench,
    fault_what_if,
)
from ftc_component.errors import ConfigurationError
from ftc_component.thrusters import linear_thrusts
from ftc_component.vehicle import held_task_axes, thruster_config_matrix


@pytest.fixture(scope="module")
def heavy():
    return load_vehicle("bluerov2_heavy")


def _dive(vehicle, seed=3, n=60):
    """A feasible dive: outputs within [-1, 1] (mostly gentle, some at full command)."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-0.35, 0.35, (n, vehicle.n_thrusters))
    u[::7] = rng.uniform(-1.0, 1.0, (len(u[::7]), vehicle.n_thrusters))
    u[::11] = 0.0  # idle instants, identical demands
    return linear_thrusts(u, vehicle.max_forward, vehicle.max_reverse)


def _independent_attainable(vehicle, thrusts, failed) -> np.ndarray:
    """Per instant: does a bounded least-squares solve over the working thrusters meet
    the six-axis demand to the stated tolerance (scipy's lsq_linear, not the allocators)?"""
    config = np.column_stack([t.wrench_direction for t in vehicle.thrusters])
    limit = np.minimum(vehicle.max_forward, vehicle.max_reverse)
    working = [i for i in range(vehicle.n_thrusters) if i + 1 not in failed]
    tol = ATTAINABLE_RTOL * (np.abs(config) @ limit)
    out = []
    for tau in thrusts @ config.T:
        sol = lsq_linear(
            config[:, working],
            tau,
            bounds=(-limit[working], limit[working]),
            method="bvls",
            tol=1e-14,
        )
        out.append(bool(np.all(np.abs(config[:, working] @ sol.x - tau) <= tol)))
    return np.array(out)


def test_attainable_shares_equal_an_independent_bounded_least_squares_check(heavy):
    thrusts = _dive(heavy)
    result = fault_what_if(heavy, thrusts, max_faults=2, allocators=("box_qp",))
    assert len(result.rows) == 1 + 8 + 28
    shares = set()
    for row in result.rows:
        check = _independent_attainable(heavy, thrusts, row.failed)
        assert row.attainable_share == pytest.approx(np.mean(check), abs=1e-15), row.failed
        misses = np.flatnonzero(~check)
        assert row.first_unattainable == (int(misses[0]) if misses.size else None)
        # the per-instant flags the timeline draws are the same check, instant by instant
        assert np.array_equal(result.attainable[row.failed], check), row.failed
        shares.add(row.attainable_share)
    assert set(result.attainable) == {row.failed for row in result.rows}
    assert len(shares) > 2  # the dive tells the sets apart (not all 0 or 1)


def test_the_no_fault_set_is_attainable_all_the_time_by_every_allocator(heavy):
    """Every instant of a feasible dive is attainable (the flown forces are a solution).
    The box-constrained QP meets each; Eq. 15's minimum-norm answer exceeds 30.4 N at
    some full-command instants, which the pinv rows show (checked with numpy's pinv)."""
    thrusts = _dive(heavy)
    result = fault_what_if(heavy, thrusts, max_faults=1)
    for name in ALLOCATOR_NAMES:
        row = result.row([], name)
        assert (row.attainable_share, row.first_unattainable, row.given_up) == (1.0, None, ())
    box = result.row([], "box_qp")
    assert (box.met_share, box.first_unmet) == (1.0, None)
    assert box.worst_thrust_ratio <= 1.0 + 1e-12
    config = thruster_config_matrix(heavy)
    min_norm = (np.linalg.pinv(config) @ (config @ thrusts.T)).T
    within = np.all(np.abs(min_norm) <= 30.4, axis=1)
    assert not within.all()
    for name in ("pinv", "pinv_fast"):
        row = result.row([], name)
        assert row.met_share == pytest.approx(np.mean(within), abs=1e-15)
        assert row.worst_thrust_ratio == pytest.approx(np.max(np.abs(min_norm)) / 30.4, rel=1e-9)


def test_rank_deficient_sets_report_the_axes_given_up(heavy):
    config = thruster_config_matrix(heavy)
    result = fault_what_if(heavy, _dive(heavy), max_faults=2, allocators=("pinv", "box_qp"))
    deficient = 0
    for k in (1, 2):
        for combo in itertools.combinations(range(1, 9), k):
            working = [i - 1 for i in range(1, 9) if i not in combo]
            rank = np.linalg.matrix_rank(config[:, working])
            psi = np.ones(8)
            psi[[i - 1 for i in combo]] = 0.0
            for name in ("pinv", "box_qp"):
                row = result.row(combo, name)
                if rank == 6:
                    assert row.given_up == (), combo
                    continue
                deficient += 1
                held = held_task_axes(heavy, psi)
                assert row.held == held
                assert row.given_up == tuple(a for a in range(6) if a not in held)
                assert row.given_up
    # SPEC sec. 8: 16 of the 28 pairs keep six axes, so 12 pairs (x 2 allocators) do not
    assert deficient == 12 * 2


def test_rows_are_sorted_most_fragile_first(heavy):
    rows = fault_what_if(heavy, _dive(heavy), max_faults=2).rows
    keys = [(r.attainable_share, r.met_share) for r in rows]
    assert keys == sorted(keys)
    assert rows[-1].attainable_share == 1.0


def test_a_hand_computed_share_from_arrays(heavy):
    """Thruster 1 lost; instants: idle, pure surge at 10 % (attainable: an exact
    solution over thrusters 2-8 within 30.4 N), and at full command on all four
    horizontals (X = 4 * 30.4 / sqrt 2 N, beyond the 3 * 30.4 / sqrt 2 N thrusters 2-4 can
    give): shares 2 / 4 with the first miss at instant 2."""
    surge = np.array([1.0, 1.0, -1.0, -1.0, 0, 0, 0, 0]) * 30.4
    thrusts = np.array([np.zeros(8), 0.1 * surge, surge, surge])
    config = thruster_config_matrix(heavy)
    witness = np.linalg.lstsq(config[:, 1:], config @ thrusts[1], rcond=None)[0]
    assert np.max(np.abs(witness)) <= 30.4
    result = fault_what_if(heavy, thrusts, time=[0.0, 0.5, 1.0, 1.5], max_faults=1)
    for name in ALLOCATOR_NAMES:
        row = result.row([1], name)
        assert row.attainable_share == 0.5
        assert (row.first_unattainable, row.first_unattainable_time) == (2, 1.0)
        assert row.met_share <= 0.5
    pinv = result.row([1], "pinv")
    # Eq. 15 on seven thrusters asks more than 30.4 N for the full surge
    assert pinv.worst_thrust_ratio > 1.0
    assert result.row([1], "box_qp").worst_thrust_ratio <= 1.0 + 1e-9


def test_linear_thrusts_use_each_side_s_limit():
    u = np.array([[0.5, -0.5, 1.0]])
    assert_allclose(
        linear_thrusts(u, [10.0, 10.0, 40.0], [5.0, 5.0, 30.0], sign=-1.0),
        [[-2.5, 5.0, -30.0]],
        rtol=0,
        atol=0,
    )
    assert_allclose(
        linear_thrusts(u, [10.0, 10.0, 40.0], [5.0, 5.0, 30.0], sign=1.0),
        [[5.0, -2.5, 40.0]],
        rtol=0,
        atol=0,
    )


def test_demanded_wrench_is_e_times_f(heavy):
    config = thruster_config_matrix(heavy)
    thrusts = _dive(heavy, n=5)
    assert_allclose(
        demanded_wrench(config, thrusts), (config @ thrusts.T).T, rtol=1e-15, atol=1e-12
    )


@pytest.mark.parametrize(
    ("thrusts", "kwargs", "match"),
    [
        (np.zeros((3, 7)), {}, r"thrusts must be N x 8"),
        (np.full((2, 8), np.nan), {}, r"thrusts must be finite, instant 0"),
        (np.zeros((3, 8)), {"time": [0.0, 1.0]}, r"time must hold 3 finite values"),
        (np.zeros((3, 8)), {"max_faults": 9}, r"max_faults must be an integer in 0..8"),
        (np.zeros((3, 8)), {"allocators": ("nope",)}, r"allocator must be one of"),
        (np.zeros((3, 8)), {"rtol": 0.0}, r"rtol must be a float in \(0, 1\)"),
    ],
)
def test_bad_inputs_are_refused(heavy, thrusts, kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        fault_what_if(heavy, thrusts, **kwargs)
