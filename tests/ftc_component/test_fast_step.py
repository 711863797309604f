"""The controller's plain-float six-axis fast step, built from any vehicle's matrices (issue 22).

Its outputs must equal the numpy generic path (``_step_direct``: ``mu``, ``beta`` and the
allocation of Eq. 16 from :class:`~ftc_component.vehicle.VehicleModel`) and, for ODIN's
vehicle file, ODIN's own fast step of SPEC sec. 2, over Case 1 and Case 2 trajectories.
"""

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.controller import TaskSpaceController, _model_wrench_source
from ftc_component.errors import ConfigurationError
from ftc_component.trajectory import CircleTrajectory
from ftc_component.vehicle import VehicleModel


def _offset_bluerov():
    """The BlueROV2 Heavy with its centres of gravity and buoyancy off every axis, so ``M``
    couples every translation with every rotation and every restoring arm is non-zero; and
    with no quadratic damping in pitch and yaw (pitch: linear only, yaw: none at all)."""
    rov = load_vehicle("bluerov2_heavy")
    return dataclasses.replace(
        rov,
        name="bluerov2_offset",
        r_G=(0.012, -0.008, 0.02),
        r_B=(-0.004, 0.006, -0.01),
        D_quad=(141.0, 217.0, 190.0, 1.19, 0.0, 0.0),
    )


VEHICLES = {
    "odin": lambda: load_vehicle("odin"),
    "bluerov2_heavy": lambda: load_vehicle("bluerov2_heavy"),
    "bluerov2_offset": _offset_bluerov,
}
CASE2_FAILED = {"odin": (1, 8), "bluerov2_heavy": (1, 5), "bluerov2_offset": (1, 5)}
"""Each vehicle's Case 2 fault (1-based thrusters, lost from 12 s)."""


def _trajectory(seed: int, count: int = 40):
    """States near the Case 1/2 circle (t in 0-30 s) with seeded offsets, and their references;
    every third reference has its angles a turn off (the angle errors must wrap alike)."""
    rng = np.random.default_rng(seed)
    traj = CircleTrajectory()
    for i, t in enumerate(np.linspace(0.0, 30.0, count)):
        eta, nu = traj.initial_state(float(t))
        eta = eta + rng.normal(0.0, [0.05, 0.05, 0.05, 0.1, 0.1, 0.2])
        nu = nu + rng.normal(0.0, [0.1, 0.1, 0.1, 0.3, 0.3, 0.3])
        x_d, x_d_dot, x_d_ddot = traj.reference(float(t))
        if i % 3 == 2:
            x_d = x_d + np.array([0.0, 0.0, 0.0, 2.0, -2.0, 4.0]) * np.pi
        yield float(t), eta, nu, (x_d, x_d_dot, x_d_ddot)


def _psi(name: str, n: int, t: float, case: int) -> np.ndarray:
    psi = np.ones(n)
    if case == 2 and t >= 12.0:
        psi[[i - 1 for i in CASE2_FAILED[name]]] = 0.0
    return psi


def _relative_gap(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


CASES = [(name, case, hs) for name in VEHICLES for case, hs in ((1, 1.0), (2, 1.25))]


@pytest.mark.parametrize(("name", "case", "hydro_scale"), CASES)
# box_qp is left out: on an unattainable demand its regularised least squares moves by
# far more than 1e-12 (seen: 1e-10 to 1e-2 relative) for a 1e-16 change of the demand
@pytest.mark.parametrize("allocator", ["pinv_fast", "redistributed"])
def test_the_fast_step_equals_the_numpy_path(name, case, hydro_scale, allocator):
    vehicle = VEHICLES[name]()
    # a low limit, so that some steps saturate and the allocators re-allocate
    limit = 12.0 if allocator != "pinv_fast" else None
    ctl = TaskSpaceController(
        vehicle=vehicle, hydro_scale=hydro_scale, allocator=allocator, thrust_limit=limit
    )
    saturated = 0
    for t, eta, nu, (x_d, x_d_dot, x_d_ddot) in _trajectory(case):
        psi = _psi(name, ctl.n_thrusters, t, case)
        fast = ctl.step(t, eta, nu, x_d, x_d_dot, x_d_ddot, psi)
        direct = ctl._step_direct(eta, nu, x_d, x_d_dot, x_d_ddot)
        saturated += fast.saturated
        assert _relative_gap(fast.thrust_cmd, direct.thrust_cmd) < 1e-12
        assert_allclose(fast.beta, direct.beta, rtol=1e-12, atol=1e-12)
        assert_allclose(fast.mu, direct.mu, rtol=1e-12, atol=1e-15)
        assert fast.saturated == direct.saturated
        assert fast.held_dofs == direct.held_dofs
    if limit is not None:
        assert saturated > 0, "no step saturated: the re-allocation was not exercised"


@pytest.mark.parametrize("name", list(VEHICLES))
def test_the_fast_step_does_not_evaluate_the_numpy_model(name, monkeypatch):
    ctl = TaskSpaceController(vehicle=VEHICLES[name](), hydro_scale=1.25)
    t, eta, nu, ref = next(_trajectory(3))

    def refuse(*args, **kwargs):
        msg = "the six-axis fast step evaluated the numpy model"
        raise AssertionError(msg)

    monkeypatch.setattr(VehicleModel, "nonlinear_forces", refuse)
    out = ctl.step(t, eta, nu, *ref, np.ones(ctl.n_thrusters))
    assert np.all(np.isfinite(out.thrust_cmd))


@pytest.mark.parametrize(("name", "products"), [("bluerov2_heavy", 1), ("bluerov2_offset", 3)])
def test_the_unrolled_terms_follow_the_sparsity_of_the_matrices(name, products):
    """Each row of ``M nu`` has one product per non-zero entry of the row (the BlueROV2's
    ``M`` is diagonal; with ``r_G`` off every axis each row couples three entries)."""
    source = _model_wrench_source(VehicleModel(VEHICLES[name](), 1.25))
    assert "0.0 *" not in source and "* 0.0" not in source
    rows = [line.split(" = ")[1] for line in source.splitlines() if line[4:6] in ("a1", "b3")]
    assert [row.count("*") for row in rows] == [products, products]
    if name == "bluerov2_heavy":
        # no linear sway damping (D_lin[1] = 0): the quadratic term alone
        assert "271.25 * abs(v) * v" in source


def test_a_non_finite_model_coefficient_is_refused():
    rov = load_vehicle("bluerov2_heavy")
    model = VehicleModel(rov, 1.0)
    model.mass = model.mass.copy()
    model.mass[0, 0] = np.inf
    with pytest.raises(ConfigurationError, match="non-finite coefficient"):
        _model_wrench_source(model)


def test_the_benchmark_times_the_fast_step_of_each_vehicle():
    """``co_sim.bench.control.bench_vehicle_controller_step``: one entry per model, each a
    spread of positive per-call times (the figures themselves are not tested)."""
    from co_sim.bench.control import bench_vehicle_controller_step

    result = bench_vehicle_controller_step(("odin", "bluerov2_heavy"), number=5, repeat=3)
    assert set(result) == {"odin", "bluerov2_heavy"}
    for stats in result.values():
        assert stats["n"] == 3 and stats["number"] == 5
        assert 0.0 < stats["q25_us"] <= stats["median_us"] <= stats["q75_us"]


@pytest.mark.slow
def test_the_benchmark_alternates_the_two_case2_loops(fmu_cache):
    from co_sim.bench.step import bench_vehicle_loop_ratio

    result = bench_vehicle_loop_ratio(repeat=2)
    assert set(result) == {"bluerov2_case2_loop_s", "case2_loop_s", "ratio"}
    assert result["ratio"]["n"] == 2
    assert result["bluerov2_case2_loop_s"]["median"] > 0 < result["case2_loop_s"]["median"]


@pytest.mark.slow
def test_the_benchmark_alternates_the_curve_and_ideal_loops_with_their_logs(fmu_cache):
    from co_sim.bench.step import CURVE_LOOP_PAIR, bench_vehicle_loop_ratio

    result = bench_vehicle_loop_ratio(CURVE_LOOP_PAIR, repeat=2, logged=True)
    assert set(result) == {"bluerov2_t200_case2_loop_s", "bluerov2_case2_loop_s", "ratio"}
    assert result["ratio"]["n"] == 2 and result["ratio"]["median"] > 0
