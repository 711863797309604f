"""Linear analysis of the task-space loop with python-control (SPEC sec. 5-6).

One module per topic, as python-control splits ``statesp``, ``margins`` and
``freqplot``:

- :mod:`.error_dynamics`: Eq. 13 per axis (poles, frequency, damping, step response),
  third order with the integral term of SPEC sec. 9;
- :mod:`.sampled`: the loop under a zero-order hold, largest stable control period
  with and without one step of delay (with the controller's rectangle-rule integral);
- :mod:`.margins`: gain, phase and delay margins, and the loop's frequency response
  as numbers (drawing it is ``co_sim.analysis.figures``' job);
- :mod:`.plant`: the plant analysed, a vehicle (its model, thrusters, vector field);
- :mod:`.linearization`: central-difference Jacobians of the plant model and of the
  control block;
- :mod:`.model_error`: the loop with the controller's ``M_A``, ``C_A``, ``D`` scaled
  by k, and the critical k;
- :mod:`.tracking`: the tracking error a model error leaves along a trajectory:
  quasi-static, and Eq. 13 driven by it along any sampled reference;
- :mod:`.boundary`: the bisection every stability bound ends with;
- :mod:`.report`: all of it for one gain set as a JSON-ready dict.

Importing this package imports python-control: only the analysis does, never a run.
"""

from __future__ import annotations

from .boundary import bisect_stability_boundary
from .error_dynamics import (
    check_integral_gains,
    error_dynamics,
    error_poles,
    natural_frequency_damping,
    step_response_info,
)
from .linearization import (
    DEADBAND_DISTANCE_N,
    DEFAULT_LINEARIZATION_STEP,
    DEFAULT_OPERATING_POINT,
    checked_operating_point,
    checked_velocity,
    curve_input_gain,
    deadband_note,
    deadband_thrusters,
    linearization_step_rule,
    linearize,
    linearize_python_plant,
    linearize_task_space_law,
    task_space_acceleration_gain,
)
from .margins import loop_frequency_responses, loop_margins, loop_transfer
from .model_error import (
    DEFAULT_MODEL_FACTOR_CAP,
    axis_polynomial_roots,
    axis_polynomial_stable,
    critical_model_factor,
    critical_model_factor_closed_form,
    critical_model_factor_coupled,
    decoupled_axis_terms,
    first_unstable_factor,
    integral_axes,
    model_error_axis_coefficients,
    model_error_axis_poles,
    model_error_closed_loop,
    model_error_eigenvalues,
    validate_model_factor_cap,
)
from .plant import (
    checked_vehicle,
    ideal_thrusters,
    lag_thrusters,
    plant_model,
    plant_state0,
    plant_vector_field,
)
from .report import analyze
from .sampled import max_stable_period, sampled_closed_loop, sampled_spectral_radius
from .tracking import error_dynamics_along, steady_tracking_error, trajectory_tracking_error

__all__ = [
    "bisect_stability_boundary",
    "DEFAULT_OPERATING_POINT",
    "DEFAULT_LINEARIZATION_STEP",
    "DEFAULT_MODEL_FACTOR_CAP",
    "check_integral_gains",
    "error_dynamics",
    "error_poles",
    "natural_frequency_damping",
    "step_response_info",
    "sampled_closed_loop",
    "sampled_spectral_radius",
    "max_stable_period",
    "loop_transfer",
    "loop_margins",
    "loop_frequency_responses",
    "checked_operating_point",
    "checked_velocity",
    "linearization_step_rule",
    "linearize",
    "linearize_python_plant",
    "linearize_task_space_law",
    "task_space_acceleration_gain",
    "DEADBAND_DISTANCE_N",
    "curve_input_gain",
    "deadband_thrusters",
    "deadband_note",
    "model_error_closed_loop",
    "model_error_eigenvalues",
    "model_error_axis_coefficients",
    "model_error_axis_poles",
    "critical_model_factor",
    "critical_model_factor_coupled",
    "critical_model_factor_closed_form",
    "decoupled_axis_terms",
    "first_unstable_factor",
    "integral_axes",
    "axis_polynomial_roots",
    "axis_polynomial_stable",
    "validate_model_factor_cap",
    "checked_vehicle",
    "plant_model",
    "lag_thrusters",
    "ideal_thrusters",
    "plant_vector_field",
    "plant_state0",
    "steady_tracking_error",
    "trajectory_tracking_error",
    "error_dynamics_along",
    "analyze",
]
