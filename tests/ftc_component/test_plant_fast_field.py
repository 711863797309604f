"""The reference plant's plain-float vector field and RK4 loop against its numpy reference.

:class:`~ftc_component.reference_plant.ReferencePlant` integrates on a field compiled from
the vehicle's matrices (``_FastField``); :meth:`PlantField.derivative_toward` stays the
readable numpy reference. Both must give the same numbers: the derivative to rounding at
random states of every kind of vehicle (ideal and curve thrusters, lags, slew limits,
faults, efficiencies, a current), whole closed-loop runs to 1e-9 m, and the same pitch
singularity error at the same stage.
"""

import dataclasses
import functools

import numpy as np
import pytest
from numpy.testing import assert_allclose
from repo_paths import HEXA
from vehicle_fixtures import hexa

import co_sim.fmu.plant as plant_module
from co_sim.run.master import simulate
from co_sim.scenario.spec import builtin_scenario
from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.errors import KinematicSingularityError
from ftc_component.faults import FAULT_HEALTHY, FAULT_JAMMED, FAULT_LOST_PROPELLER
from ftc_component.reference_plant import ReferencePlant, _FastField

CURRENT = np.array([0.35, -0.2, 0.08])  # NED m/s


def _odd_lagged(vehicle, tau=0.08, slew=None):
    """``vehicle`` with a lag ``tau`` (s), and on curves a slew limit ``slew`` (N/s), on
    its odd thrusters (1-based even: 2, 4, ...)."""
    thrusters = tuple(
        dataclasses.replace(t, tau=tau, slew=slew) if i % 2 else t
        for i, t in enumerate(vehicle.thrusters)
    )
    return dataclasses.replace(vehicle, thrusters=thrusters)


def _all_lagged(vehicle, tau=0.05):
    thrusters = tuple(dataclasses.replace(t, tau=tau) for t in vehicle.thrusters)
    return dataclasses.replace(vehicle, thrusters=thrusters)


VEHICLES = {
    "odin": lambda: load_vehicle("odin"),
    "odin_lagged": lambda: _all_lagged(load_vehicle("odin")),
    "bluerov2_heavy": lambda: load_vehicle("bluerov2_heavy"),
    "bluerov2_heavy_half_lagged": lambda: _odd_lagged(load_vehicle("bluerov2_heavy")),
    "hexa": hexa,
    "hexa_file": lambda: load_vehicle(HEXA),
    "bluerov2_heavy_t200": lambda: load_vehicle("bluerov2_heavy_t200"),
    "bluerov2_heavy_t200_slewed": lambda: _odd_lagged(
        load_vehicle("bluerov2_heavy_t200"), slew=40.0
    ),
}


def _inputs(rng, n):
    """Fault modes (a lost propeller, a jam, the rest healthy) and efficiencies (< 1)."""
    fault = np.full(n, FAULT_HEALTHY, dtype=np.int64)
    fault[rng.choice(n, 2, replace=False)] = (FAULT_LOST_PROPELLER, FAULT_JAMMED)
    efficiency = rng.uniform(0.4, 1.0, n)
    return fault, efficiency


def _random_state(rng, plant):
    eta = np.concatenate([rng.normal(0.0, 3.0, 3), rng.uniform(-1.2, 1.2, 3)])
    eta[5] = rng.uniform(-4.0, 4.0)
    nu = np.concatenate([rng.normal(0.0, 0.6, 3), rng.normal(0.0, 0.8, 3)])
    lags = rng.normal(0.0, 30.0, plant.field.n_states - 12)
    return np.concatenate([eta, nu, lags])


def _random_command(rng, plant):
    curves = plant.field.curves
    if curves is None:
        return rng.normal(0.0, 40.0, plant.n_thrusters)  # beyond the limits at times
    return np.array(
        [rng.uniform(c.command_range[0] - 50.0, c.command_range[1] + 50.0) for c in curves]
    )


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("current", [None, CURRENT], ids=["still", "current"])
@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_the_fast_derivative_is_the_numpy_one(name, current, seed):
    plant = ReferencePlant(VEHICLES[name]())
    field, fast = plant.field, plant._fast
    rng = np.random.default_rng([seed, len(name)])
    fault, efficiency = _inputs(rng, plant.n_thrusters)
    clipped = 0
    for _ in range(20):
        state = _random_state(rng, plant)
        target = field.commanded_effort(_random_command(rng, plant))
        expected = field.derivative_toward(state, target, fault, efficiency, current)
        got = fast.derivative(state, target, fault, efficiency, current)
        assert isinstance(got, tuple) and len(got) == field.n_states
        assert_allclose(np.array(got), expected, rtol=1e-13, atol=1e-12)
        slew = field._slew
        clipped += int(np.sum((slew > 0.0) & (np.abs(expected[12:]) == slew)))
    if np.any(field._slew > 0.0):
        assert clipped > 0  # the random lags drive some rate into its slew limit


def test_the_fields_cover_every_kind_of_thruster():
    """The vehicles above hold unlagged and lagged thrusters, curves and slew limits."""
    fields = {name: ReferencePlant(make()).field for name, make in VEHICLES.items()}
    assert fields["hexa"].lagged.size == 1 and not fields["odin"].lagged.size
    assert fields["odin_lagged"]._all_lagged
    assert fields["bluerov2_heavy_t200"].curves is not None
    assert fields["bluerov2_heavy_half_lagged"].lagged.tolist() == [1, 3, 5, 7]
    assert fields["bluerov2_heavy_t200_slewed"]._slewed


@pytest.mark.parametrize("current", [None, CURRENT], ids=["still", "current"])
@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_the_fast_rk4_loop_follows_the_numpy_one(name, current):
    """Forty 10 ms steps of changing commands under faults: the states agree to rounding,
    and the public outputs are the numpy arrays they were."""
    vehicle = VEHICLES[name]()
    rng = np.random.default_rng(len(name))
    eta0 = np.array([1.0, -2.0, 3.0, 0.2, -0.3, 2.5])
    nu0 = np.array([0.3, -0.1, 0.2, 0.1, -0.2, 0.3])
    plants = [ReferencePlant(vehicle, 2e-3, eta0, nu0, _fast=fast) for fast in (False, True)]
    assert plants[0]._fast is None and plants[1]._fast is not None
    fault, efficiency = _inputs(rng, plants[0].n_thrusters)
    for k in range(40):
        command = _random_command(rng, plants[0])
        for plant in plants:
            plant.set_inputs(command, fault if k >= 10 else None, efficiency)
            plant.set_current(current)
            plant.do_step(0.01)
    reference, fast = plants
    assert type(fast.state) is np.ndarray and fast.state.dtype == np.float64
    assert_allclose(fast.state, reference.state, rtol=1e-12, atol=1e-12)
    for output in ("eta", "nu", "thrust", "current"):
        assert_allclose(getattr(fast, output), getattr(reference, output), rtol=1e-12, atol=1e-12)
    assert np.any(fast.state[:12] != eta0.tolist() + nu0.tolist())


def test_the_fast_loop_stops_at_the_pitch_singularity_as_the_numpy_one():
    """A pitch rate that crosses 89.5 deg mid-step raises the same error (the same theta:
    the same RK4 stage) from both loops, and leaves the state as it was."""
    eta0 = np.array([0.0, 0.0, 0.0, 0.0, 1.55, 0.0])
    nu0 = np.array([0.0, 0.0, 0.0, 0.0, 3.0, 0.0])
    messages = []
    for fast in (False, True):
        plant = ReferencePlant(load_vehicle("odin"), eta0=eta0, nu0=nu0, _fast=fast)
        with pytest.raises(KinematicSingularityError, match="Euler singularity") as info:
            plant.do_step(0.01)
        assert_allclose(plant.eta, eta0, rtol=0, atol=0)
        messages.append(str(info.value))
    assert messages[0] == messages[1]


def test_only_numbers_enter_the_compiled_source():
    """A vehicle's name and description never reach the compiled text."""
    vehicle = dataclasses.replace(
        hexa(), name="Quaggy 7", description="x = __import__('os')  # Quaggy"
    )
    sources = _FastField(ReferencePlant(vehicle).field).sources
    assert all("import" not in source and "Quaggy" not in source for source in sources)


def _positions(scenario_name, monkeypatch, fast: bool):
    scenario = builtin_scenario(scenario_name)
    with monkeypatch.context() as patch:
        if not fast:
            plain = functools.partial(plant_module.ReferencePlant, _fast=False)
            patch.setattr(plant_module, "ReferencePlant", plain)
        result = simulate(scenario, plant="python")
    assert result.completed
    return result.arrays["eta_true"]


@pytest.mark.parametrize("scenario_name", ["case2", "case2_current", "bluerov2_case2"])
def test_a_whole_run_on_the_fast_plant_is_the_numpy_run(scenario_name, monkeypatch):
    reference = _positions(scenario_name, monkeypatch, fast=False)
    eta = _positions(scenario_name, monkeypatch, fast=True)
    assert eta.shape == reference.shape and len(eta) > 1000
    assert_allclose(eta[:, :3], reference[:, :3], rtol=0, atol=1e-9)
    assert_allclose(eta[:, 3:], reference[:, 3:], rtol=0, atol=1e-9)
