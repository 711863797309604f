"""Numerical linearisation of the ODIN plant FMU through its Model Exchange interface."""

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
from co_sim.fmu.plant_parameters import fmu_parameter_values
from ftc_component.analysis import DEFAULT_LINEARIZATION_STEP, linearize
from ftc_component.errors import ConfigurationError
from ftc_component.kinematics import check_pitch
from ftc_component.parameters import N_DOF, N_THRUSTERS, OdinParameters

__all__ = ["FmuModelExchange", "linearize_fmu"]


def _vector(value: Any, size: int, name: str, unit: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        msg = f"{name} must be {size} finite values ({unit}), got {np.asarray(value).tolist()}"
        raise ConfigurationError(msg)
    return arr


class FmuModelExchange:
    """One Model Exchange instance of the plant FMU (FMI 2.0 or 3.0), for evaluation.

    The instance is initialised with ``params`` and healthy thrusters
    (``fault = 0``, ``efficiency = 1``, the FMU's start values) and left in
    Continuous-Time Mode, where :meth:`derivative` sets the continuous states
    and the continuous inputs ``thrust_cmd`` and reads the state derivatives.
    Use it as a context manager, or call :meth:`close`.

    Parameters
    ----------
    fmu_path : Path
        The ``.fmu`` file (it must offer Model Exchange, as the ODIN FMU does).
    params : OdinParameters, optional
        Plant parameters, set before initialisation.

    Raises
    ------
    PlantError
        If the FMU cannot be read, instantiated or initialised.
    """

    def __init__(self, fmu_path: Path, params: OdinParameters | None = None):
        self.fmu_path = Path(fmu_path)
        self.params = params or OdinParameters()
        self._fmu = None
        self._unzipdir = tempfile.mkdtemp(prefix="odin-fmu-me-")
        try:
            extract(str(self.fmu_path), self._unzipdir)
            md = read_model_description(self._unzipdir)
            if md.modelExchange is None:
                msg = f"FMU {str(self.fmu_path)!r} has no Model Exchange interface"
                raise PlantError(msg)
            self.fmi_version = int(md.fmiVersion[0])
            self._open(md)
        except FMICallException as exc:
            self.close()
            msg = f"FMU {str(self.fmu_path)!r}: Model Exchange set-up failed: {exc}"
            raise PlantError(msg) from None
        except BaseException:
            self.close()
            raise
        self._x = np.zeros(fv.N_STATES)
        self._dx = np.zeros(fv.N_STATES)
        self._x_ptr = self._x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._dx_ptr = self._dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def _open(self, md) -> None:
        physical = fmu_parameter_values(self.params)
        vrs = [fv.PARAMETERS[name] for name in physical]
        values = list(physical.values())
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
        state : ndarray, shape (12,) or (20,)
            ``[eta, nu]`` (NED m, rad; body m/s, rad/s), optionally followed by
            the 8 thruster efforts (N); missing lag states are set to 0.
        thrust_cmd : ndarray, shape (8,)
            Commanded thruster forces (N).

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
            self._set_states(self._x_ptr, fv.N_STATES)
            self._set_real(list(fv.THRUST_CMD), [float(f) for f in thrust_cmd])
            self._get_derivatives(self._dx_ptr, fv.N_STATES)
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
    params: OdinParameters | None = None,
    step: float = DEFAULT_LINEARIZATION_STEP,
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
    with which it agrees to round-off (the same equations in C).

    Parameters
    ----------
    fmu_path : Path
        The ODIN plant FMU (FMI 2.0 or 3.0).
    eta0 : array_like, shape (6,)
        Pose (NED m, rad).
    nu0 : array_like, shape (6,)
        Body velocity (m/s, rad/s).
    thrust0 : array_like, shape (8,)
        Commanded thruster forces (N); keep them inside ``+-thrust_max`` (the
        clip is not differentiable at the limit). With a thruster lag the
        efforts start in equilibrium with them.
    params : OdinParameters, optional
        Plant parameters (the paper's by default).
    step : float, optional
        Relative central-difference step.

    Returns
    -------
    control.StateSpace
        States ``[eta, nu]`` (12, plus the 8 efforts when ``thrust_tau > 0``),
        inputs the 8 commanded forces (N), outputs ``[eta, nu]``, ``D = 0``.

    Raises
    ------
    KinematicSingularityError
        If ``|theta0|`` is at the Euler singularity.
    ConfigurationError
        On wrong shapes or non-finite values.
    PlantError
        If the FMU fails.
    """
    params = params or OdinParameters()
    eta0 = _vector(eta0, N_DOF, "eta0", "m, rad")
    nu0 = _vector(nu0, N_DOF, "nu0", "m/s, rad/s")
    thrust0 = _vector(thrust0, N_THRUSTERS, "thrust0", "N")
    check_pitch(float(eta0[4]))
    parts = [eta0, nu0]
    if params.thrust_tau > 0.0:
        parts.append(np.clip(thrust0, -params.thrust_max, params.thrust_max))
    x0 = np.concatenate(parts)
    with FmuModelExchange(fmu_path, params) as fmu:
        a, b = linearize(fmu.derivative, x0, thrust0, step)
    n_out = 2 * N_DOF
    c = np.zeros((n_out, x0.size))
    c[:, :n_out] = np.eye(n_out)
    d = np.zeros((n_out, N_THRUSTERS))
    return control.ss(a, b, c, d, name="odin_fmu")
