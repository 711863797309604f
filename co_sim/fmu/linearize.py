"""Numerical linearisation of the plant FMU of any vehicle through its Model Exchange."""

from __future__ import annotations

import contextlib
import ctypes
import shutil
import tempfile
from pathlib import Path
from typing import Any

import control
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from co_sim.errors import PlantError
from co_sim.fmu import variables as fv
from co_sim.fmu.vehicle_parameters import vehicle_parameter_values
from ftc_component.analysis import (
    DEFAULT_LINEARIZATION_STEP,
    checked_vehicle,
    lag_thrusters,
    linearize,
    plant_state0,
)
from ftc_component.analysis.plant import PLANT_INPUTS, hover_commands
from ftc_component.axes import N_DOF
from ftc_component.errors import ConfigurationError
from ftc_component.kinematics import check_pitch
from ftc_component.vehicle import Vehicle, curve_commands

__all__ = ["FmuModelExchange", "linearize_fmu"]


def _vector(value: Any, size: int, name: str, unit: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        msg = f"{name} must be {size} finite values ({unit}), got {np.asarray(value).tolist()}"
        raise ConfigurationError(msg)
    return arr


def _fmu_thruster_count(md, base: str) -> int:
    """How many ``base[i]`` inputs (``thrust_cmd`` or ``command``) the model description
    declares."""
    return sum(
        1 for v in md.modelVariables if v.causality == "input" and v.name.startswith(f"{base}[")
    )


class FmuModelExchange:
    """One Model Exchange instance of the plant FMU (FMI 2.0 or 3.0), for evaluation.

    The instance is initialised with ``vehicle``'s parameters and healthy thrusters
    (``fault = 0``, ``efficiency = 1``, the FMU's start values) and left in
    Continuous-Time Mode, where :meth:`derivative` sets the continuous states
    and the continuous inputs ``thrust_cmd`` and reads the state derivatives.
    Use it as a context manager, or call :meth:`close`.

    Parameters
    ----------
    fmu_path : Path
        The ``.fmu`` file (it must offer Model Exchange, as the plant FMU does).
    vehicle : Vehicle
        The plant whose parameters (:func:`~co_sim.fmu.vehicle_parameters.vehicle_parameter_values`)
        are set before initialisation; its FMU
        (``co_sim.fmu.build.ensure_fmu(vehicle=...)``) has its number of thrusters.

    Attributes
    ----------
    n_thrusters : int
        Thrusters of the FMU (its ``thrust_cmd`` inputs).
    n_states : int
        Its continuous states, ``12 + n_thrusters``.

    Raises
    ------
    PlantError
        If the FMU cannot be read, instantiated or initialised, or has another
        number of thrusters than ``vehicle``.
    """

    def __init__(self, fmu_path: Path, vehicle: Vehicle, thrust_scale: float = 1.0):
        self.fmu_path = Path(fmu_path)
        self.vehicle = checked_vehicle(vehicle)
        self.n_thrusters = self.vehicle.n_thrusters
        self._input_base = fv.thruster_input_base(self.vehicle)
        self._thrust_scale = float(thrust_scale)
        lay = fv.layout(self.n_thrusters)
        self.n_states = lay.n_states
        self._thrust_cmd_vrs = list(lay.block("thrust_cmd"))
        self._fmu = None
        self._unzipdir = tempfile.mkdtemp(prefix="odin-fmu-me-")
        try:
            extract(str(self.fmu_path), self._unzipdir)
            md = read_model_description(self._unzipdir)
            if md.modelExchange is None:
                msg = f"FMU {str(self.fmu_path)!r} has no Model Exchange interface"
                raise PlantError(msg)
            self.fmi_version = int(md.fmiVersion[0])
            found = _fmu_thruster_count(md, self._input_base)
            if found != self.n_thrusters:
                msg = (
                    f"FMU {str(self.fmu_path)!r} has {found} thrusters, the plant "
                    f"{self.vehicle.name} has {self.n_thrusters}"
                )
                raise PlantError(msg)
            self._open(md)
        except FMICallException as exc:
            self.close()
            msg = f"FMU {str(self.fmu_path)!r}: Model Exchange set-up failed: {exc}"
            raise PlantError(msg) from None
        except BaseException:
            self.close()
            raise
        self._x = np.zeros(self.n_states)
        self._dx = np.zeros(self.n_states)
        self._x_ptr = self._x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._dx_ptr = self._dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def _open(self, md) -> None:
        physical = vehicle_parameter_values(self.vehicle)
        by_name = {v.name: v.valueReference for v in md.modelVariables}
        vrs = [by_name[name] for name in physical]
        values = list(physical.values())
        if fv.THRUST_SCALE in by_name:
            vrs.append(by_name[fv.THRUST_SCALE])
            values.append(self._thrust_scale)
        elif self._thrust_scale != 1.0:
            msg = (
                f"FMU {str(self.fmu_path)!r} has no thrust_scale (its vehicle has no thruster "
                f"curves), so it cannot take {self._thrust_scale!r}"
            )
            raise PlantError(msg)
        kwargs = {
            "guid": md.guid,
            "unzipDirectory": self._unzipdir,
            "modelIdentifier": md.modelExchange.modelIdentifier,
            "instanceName": "odin_me",
        }
        if self.fmi_version == 2:
            from fmpy.fmi2 import FMU2Model

            fmu = FMU2Model(**kwargs)
            self._fmu = fmu
            fmu.instantiate(loggingOn=False)
            fmu.setupExperiment(startTime=0.0)
            fmu.setReal(vrs, values)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.newDiscreteStates()
            fmu.enterContinuousTimeMode()
            self._set_real = fmu.setReal
            self._get_derivatives = fmu.getDerivatives
        else:
            from fmpy.fmi3 import FMU3Model

            fmu = FMU3Model(**kwargs)
            self._fmu = fmu
            fmu.instantiate(loggingOn=False)
            fmu.setFloat64(vrs, values)
            fmu.enterInitializationMode(startTime=0.0)
            fmu.exitInitializationMode()
            fmu.updateDiscreteStates()
            fmu.enterContinuousTimeMode()
            self._set_real = fmu.setFloat64
            self._get_derivatives = fmu.getContinuousStateDerivatives
        self._set_states = fmu.setContinuousStates

    def derivative(self, state: np.ndarray, thrust_cmd: np.ndarray) -> np.ndarray:
        """The FMU's state derivative at ``state`` under ``thrust_cmd``.

        Parameters
        ----------
        state : ndarray, shape (12,) or (12 + n,)
            ``[eta, nu]`` (NED m, rad; body m/s, rad/s), optionally followed by
            the n thruster efforts (N); missing lag states are set to 0.
        thrust_cmd : ndarray, shape (n,)
            The thruster inputs: commanded forces (N), or a curve vehicle's ESC commands.

        Returns
        -------
        ndarray
            The derivative of the states given, same shape as ``state``.

        Raises
        ------
        PlantError
            If the FMU refuses the state (e.g. the pitch singularity) or the call.
        """
        n = len(state)
        self._x[:] = 0.0
        self._x[:n] = state
        try:
            self._set_states(self._x_ptr, self.n_states)
            self._set_real(self._thrust_cmd_vrs, [float(f) for f in thrust_cmd])
            self._get_derivatives(self._dx_ptr, self.n_states)
        except FMICallException as exc:
            msg = f"FMU {str(self.fmu_path)!r} refused a derivative evaluation: {exc}"
            raise PlantError(msg) from None
        return self._dx[:n].copy()

    def close(self) -> None:
        """Free the instance and remove the extracted FMU."""
        fmu, self._fmu = self._fmu, None
        if fmu is not None and getattr(fmu, "component", None) is not None:
            with contextlib.suppress(FMICallException):
                fmu.terminate()
            fmu.freeInstance()
        shutil.rmtree(self._unzipdir, ignore_errors=True)

    def __enter__(self) -> FmuModelExchange:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def linearize_fmu(
    fmu_path: Path,
    eta0: Any,
    nu0: Any,
    thrust0: Any,
    vehicle: Vehicle,
    step: float = DEFAULT_LINEARIZATION_STEP,
    *,
    thrust_scale: float = 1.0,
    inputs: str = "thrust",
) -> control.StateSpace:
    """Linearise the plant FMU (healthy thrusters) at an operating point.

    The FMU's Model Exchange derivatives are differentiated by central
    differences with :func:`ftc_component.analysis.linearize`: column
    ``j`` is ``(f(x0 + h_j e_j) - f(x0 - h_j e_j)) / (2 h_j)`` with
    ``h_j = step * max(1, |x0_j|)``. The default relative step
    (``DEFAULT_LINEARIZATION_STEP``, 1e-6) makes the
    truncation error ``O(h^2) ~ 1e-12`` and the round-off ``eps / h ~ 1e-10``
    relative to the entries, for O(1) states in SI units. The result has the
    layout of :func:`ftc_component.analysis.linearize_python_plant`,
    with which it agrees to round-off (the same equations in C): the lag
    states are the efforts of the thrusters with a lag only (the FMU's other
    lag states are constant and left out).

    Parameters
    ----------
    fmu_path : Path
        The plant FMU (FMI 2.0 or 3.0) with the vehicle's n thrusters.
    eta0 : array_like, shape (6,)
        Pose (NED m, rad).
    nu0 : array_like, shape (6,)
        Body velocity (m/s, rad/s).
    thrust0 : array_like, shape (n,)
        Commanded thruster forces (N); keep them inside their limits and off a
        deadband's edge (the clip and the deadband are not differentiable
        there). With a thruster lag the efforts start in equilibrium with them.
    vehicle : Vehicle
        The plant, whose parameters are set in the FMU.
    step : float, optional
        Relative central-difference step.
    thrust_scale : float, optional
        A curve vehicle's plant factor on every curve's thrust (the FMU's ``thrust_scale``).
    inputs : {"thrust", "command"}, optional
        For a curve vehicle (whose FMU takes ESC commands): differentiate with respect to
        the thrust demanded of each thruster (N), turned into the FMU's command by the
        inverse of the vehicle's curves (``"thrust"``, the default, as the Python plant's
        :func:`ftc_component.analysis.linearize_python_plant`), or with respect to the
        commands themselves at the hover commands (``"command"``: the curves' local
        slopes there). An ideal vehicle's inputs are forces either way.

    Returns
    -------
    control.StateSpace
        States ``[eta, nu]`` (12, plus one effort per lagged thruster), inputs
        the n commanded forces (N) or commands, outputs ``[eta, nu]``, ``D = 0``.

    Raises
    ------
    KinematicSingularityError
        If ``|theta0|`` is at the Euler singularity.
    ConfigurationError
        On wrong shapes or non-finite values.
    PlantError
        If the FMU fails, or has another number of thrusters than ``vehicle``.
    """
    plant = checked_vehicle(vehicle)
    n = plant.n_thrusters
    eta0 = _vector(eta0, N_DOF, "eta0", "m, rad")
    nu0 = _vector(nu0, N_DOF, "nu0", "m/s, rad/s")
    thrust0 = _vector(thrust0, n, "thrust0", "N")
    check_pitch(float(eta0[4]))
    if inputs not in PLANT_INPUTS:
        msg = f"inputs must be one of {PLANT_INPUTS}, got {inputs!r}"
        raise ConfigurationError(msg)
    x0 = plant_state0(plant, eta0, nu0, thrust0, thrust_scale=thrust_scale)
    curves = plant.curves if plant.has_curves else None
    by_command = curves is not None and inputs == "command"
    u0 = hover_commands(plant, thrust0) if by_command else thrust0
    # The FMU's state is [eta, nu, effort of every thruster]; only the lagged
    # thrusters' efforts are states of the linearisation.
    columns = np.r_[np.arange(2 * N_DOF), 2 * N_DOF + np.array(lag_thrusters(plant), dtype=int)]
    with FmuModelExchange(fmu_path, plant, thrust_scale) as fmu:
        full = np.zeros(fmu.n_states)

        def field(x: np.ndarray, u: np.ndarray) -> np.ndarray:
            full[columns] = x
            if curves is not None and not by_command:
                u = curve_commands(curves, u)
            return fmu.derivative(full, u)[columns]

        a, b = linearize(field, x0, u0, step)
    n_out = 2 * N_DOF
    c = np.zeros((n_out, x0.size))
    c[:, :n_out] = np.eye(n_out)
    d = np.zeros((n_out, n))
    return control.ss(a, b, c, d, name=f"{plant.name}_fmu")
