"""The plant side of the loop: a vehicle's plant FMU through fmpy, or the Python reference plant."""

from __future__ import annotations

import contextlib
import ctypes
import itertools
from functools import partial
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from co_sim.errors import PlantError, UsageError
from co_sim.fmu import variables as fv
from co_sim.fmu.unpack import unpacked_fmu
from co_sim.fmu.vehicle_parameters import vehicle_parameter_values
from co_sim.hashing import file_sha256
from ftc_component.errors import FtcError
from ftc_component.reference_plant import ReferencePlant
from ftc_component.vehicle import Vehicle

__all__ = [
    "N_OUTPUTS",
    "ETA_NU",
    "THRUST_CURRENT",
    "CURRENT",
    "FmuPlant",
    "PythonPlant",
]

_STATUS_LABELS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


# fmpy's FMI 2 logger proxy (which formats the printf-style varargs) keeps a
# single Python logger for the whole process, so every instance gets the same
# logger function and the message is routed to its plant by componentEnvironment.
_FMI2_ROUTES: dict[int, FmuPlant] = {}
_FMI2_NEXT_KEY = itertools.count(1)


def _fmi2_dispatch(env, instance_name, status, category, message) -> None:
    plant = _FMI2_ROUTES.get(int(env or 0))
    if plant is not None:
        plant._log(status, message)


_FMI2_LOGGER = None


def _fmi2_callbacks(plant: FmuPlant):
    global _FMI2_LOGGER
    from fmpy import fmi2

    if _FMI2_LOGGER is None:
        _FMI2_LOGGER = fmi2.fmi2CallbackLoggerTYPE(_fmi2_dispatch)
    key = next(_FMI2_NEXT_KEY)
    _FMI2_ROUTES[key] = plant
    plant._route_key = key
    callbacks = fmi2.fmi2CallbackFunctions()
    callbacks.logger = _FMI2_LOGGER
    callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
    callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
    callbacks.componentEnvironment = key
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks


# FMUs are unpacked once into the user cache, keyed by their SHA-256, and the
# directory is shared by every instance and process (each instance has its own
# FMI component): a campaign or a test session does not unzip per run, and
# nothing is left to clean up at exit. co_sim.fmu.unpack checks the directory
# against the manifest written when it was unpacked before every load, and
# unpacks it again if it is damaged.
_FMU_SHA: dict[tuple[str, int, int], str] = {}
"""SHA-256 of the FMUs loaded by this process, by (path, size, mtime)."""
_DESCRIPTIONS: dict[str, object] = {}
"""Model descriptions by FMU SHA-256 (the same bytes describe the same model)."""


def _extracted(fmu_path: Path) -> tuple[str, object]:
    """``(unzip directory, model description)`` of an FMU, unpacked once and verified."""
    try:
        stat = fmu_path.stat()
    except OSError as exc:
        msg = f"cannot read FMU {str(fmu_path)!r}: {exc}"
        raise PlantError(msg) from None
    key = (str(fmu_path.resolve()), stat.st_size, stat.st_mtime_ns)
    try:
        sha = _FMU_SHA.get(key) or file_sha256(fmu_path)
    except OSError as exc:
        msg = f"cannot read FMU {str(fmu_path)!r}: {exc}"
        raise PlantError(msg) from None
    target = unpacked_fmu(fmu_path, sha)
    md = _DESCRIPTIONS.get(sha)
    if md is None:
        try:
            md = read_model_description(str(target))
        except Exception as exc:
            msg = f"{str(fmu_path)!r} is not a readable FMU: {exc}"
            raise PlantError(msg) from None
        _DESCRIPTIONS[sha] = md
    _FMU_SHA[key] = sha
    return str(target), md


_OUTPUT_NAMES = fv.ETA_NAMES + fv.NU_NAMES + fv.THRUST_NAMES + fv.CURRENT_NAMES
"""The FMU outputs a plant sample holds, in order."""

N_OUTPUTS = len(_OUTPUT_NAMES)
"""Length of a plant sample: ``eta`` (6), ``nu`` (6), ``thrust`` (8), ``current`` (8)."""

_N_ETA_NU = len(fv.ETA_NAMES) + len(fv.NU_NAMES)
ETA_NU = slice(0, _N_ETA_NU)
"""``eta`` then ``nu`` within a sample."""
THRUST_CURRENT = slice(_N_ETA_NU, N_OUTPUTS)
"""``thrust`` then ``current`` within a sample."""
CURRENT = slice(N_OUTPUTS - len(fv.CURRENT_NAMES), N_OUTPUTS)
"""``current`` within a sample."""


def _sample_slices(n_thrusters: int) -> tuple[slice, slice, slice]:
    """``(eta_nu, thrust_current, current)`` within a sample of a plant of ``n_thrusters``."""
    n_out = _N_ETA_NU + 2 * n_thrusters
    return slice(0, _N_ETA_NU), slice(_N_ETA_NU, n_out), slice(n_out - n_thrusters, n_out)


class FmuPlant:
    """A vehicle's plant FMU (FMI 2.0 or 3.0 Co-Simulation) driven through fmpy.

    Value references are resolved once from the model description; inputs and
    outputs go through ctypes buffers allocated once, calling the FMU's functions
    as fmpy loaded them. A ``Discard`` or ``Error`` from the FMU raises
    :class:`PlantError` carrying the FMU's logged messages.

    Parameters
    ----------
    fmu_path : Path
        The ``.fmu`` file (``co_sim.fmu.build.ensure_fmu``); its thruster count ``n``
        is read from the model description.
    vehicle : Vehicle
        The plant's vehicle: its parameters
        (:func:`~co_sim.fmu.vehicle_parameters.vehicle_parameter_values`) are set
        before initialisation, so the FMU runs it whatever its start values.
    eta0, nu0 : array_like
        Initial state (NED m, rad; body m/s, rad/s).
    internal_step : float
        The FMU's RK4 step (s).
    start_time : float, optional
        The time the FMU starts at (s).
    thrust_scale : float, optional
        A curve vehicle's plant factor on every curve's thrust (SPEC sec. 10; the FMU
        parameter ``thrust_scale``), 1 by default; an ideal vehicle's FMU has none, so
        any other value is refused for it.

    Notes
    -----
    The thruster inputs are the FMU's ``thrust_cmd[1..n]`` (N) for a vehicle with ideal
    thrusters and ``command[1..n]`` (ESC commands, the curves' units) for a curve vehicle
    (:func:`co_sim.fmu.variables.thruster_input_base`): :meth:`set_thrust_cmd` and
    :meth:`exchange` write what they are given to those. A curve vehicle's tables are
    compiled into its FMU, so its FMU must be the vehicle's own (same instantiation token).
    """

    def __init__(
        self,
        fmu_path: Path,
        vehicle: Vehicle,
        eta0: np.ndarray,
        nu0: np.ndarray,
        internal_step: float = 1e-3,
        start_time: float = 0.0,
        *,
        thrust_scale: float = 1.0,
    ):
        self.fmu_path = Path(fmu_path)
        self.messages: list[str] = []
        self._unzipdir, md = _extracted(self.fmu_path)
        self.fmi_version = int(md.fmiVersion[0])
        vrs = {v.name: v.valueReference for v in md.modelVariables}
        self._check_curves(md, vrs, vehicle, thrust_scale)
        self._thrust_scale = float(thrust_scale)
        self._open(md, vrs, vehicle, eta0, nu0, internal_step, start_time)

    def _check_curves(self, md, vrs, vehicle: Vehicle, thrust_scale: float) -> None:
        """Refuse an FMU whose thruster inputs or curves are not ``vehicle``'s."""
        base = fv.thruster_input_base(vehicle)
        fmu_base = fv.COMMAND_BASE if f"{fv.COMMAND_BASE}[1]" in vrs else fv.THRUST_CMD_BASE
        if fmu_base != base:
            kind = {fv.COMMAND_BASE: "ESC commands (thruster curves)",
                    fv.THRUST_CMD_BASE: "forces (ideal thrusters)"}  # fmt: skip
            msg = (
                f"the plant FMU {self.fmu_path} takes {kind[fmu_base]} but {vehicle.name}'s "
                f"thrusters take {kind[base]}: build its FMU with ftc-cosim build-fmu --vehicle"
            )
            raise UsageError(msg)
        if base == fv.COMMAND_BASE and md.guid != fv.instantiation_token(vehicle):
            msg = (
                f"the plant FMU {self.fmu_path} was built for another vehicle than "
                f"{vehicle.name}, whose thruster curves are compiled into its own FMU: build "
                "it with ftc-cosim build-fmu --vehicle"
            )
            raise UsageError(msg)
        if thrust_scale != 1.0 and fv.THRUST_SCALE not in vrs:
            msg = (
                f"thrust_scale {thrust_scale!r} applies to a vehicle with thruster curves; "
                f"the plant FMU {self.fmu_path} of {vehicle.name} has none"
            )
            raise UsageError(msg)

    # --- set-up ---------------------------------------------------------------
    def _log(self, status: int, message: bytes | str) -> None:
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        label = _STATUS_LABELS[status] if 0 <= status < len(_STATUS_LABELS) else str(status)
        self.messages.append(f"[{label}] {text}")

    def _open(self, md, vrs, vehicle, eta0, nu0, internal_step, start_time) -> None:
        def vr_list(names) -> list[int]:
            missing = [n for n in names if n not in vrs]
            if missing:
                msg = f"FMU {self.fmu_path} lacks variables {missing[:3]}..."
                raise PlantError(msg)
            return [vrs[n] for n in names]

        base = fv.thruster_input_base(vehicle)
        n = sum(1 for name in vrs if name.startswith(f"{base}["))
        self.n_thrusters = n
        if vehicle.n_thrusters != n:
            msg = (
                f"the plant FMU {self.fmu_path} has {n} thrusters but {vehicle.name} has "
                f"{vehicle.n_thrusters}: build its FMU with ftc-cosim build-fmu --vehicle"
            )
            raise UsageError(msg)
        real_in = vr_list(fv.indexed_names(base, n))
        eff_in = vr_list(fv.indexed_names("efficiency", n))
        fault_in = vr_list(fv.indexed_names("fault", n))
        out_vrs = vr_list(fv.ETA_NAMES + fv.NU_NAMES + fv.indexed_names("thrust", n)
                          + fv.indexed_names("current", n))
        # an FMU built before ocean currents lacks them; it runs without a current
        self._has_current_inputs = all(name in vrs for name in fv.CURRENT_NED_NAMES)
        current_in = vr_list(fv.CURRENT_NED_NAMES) if self._has_current_inputs else []
        self.eta_nu, self.thrust_current, self.current = _sample_slices(n)
        physical = vehicle_parameter_values(vehicle)
        par_names = [*physical, "internal_step"]
        par_values = [*physical.values(), float(internal_step)]
        par_names += [*fv.ETA0_NAMES, *fv.NU0_NAMES]
        par_values += [float(x) for x in eta0] + [float(x) for x in nu0]
        if fv.THRUST_SCALE in vrs:
            par_names.append(fv.THRUST_SCALE)
            par_values.append(self._thrust_scale)
        par_vrs = vr_list(par_names)

        vr_t = ctypes.c_uint32
        self._cmd_vr = (vr_t * n)(*real_in)
        self._eff_vr = (vr_t * n)(*eff_in)
        self._fault_vr = (vr_t * n)(*fault_in)
        self._out_vr = (vr_t * len(out_vrs))(*out_vrs)
        self._current_vr = (vr_t * len(current_in))(*current_in)
        self._cmd_buf = (ctypes.c_double * n)()
        self._eff_buf = (ctypes.c_double * n)()
        self._fault_buf = (ctypes.c_int32 * n)()
        self._out_buf = (ctypes.c_double * len(out_vrs))()
        self._current_buf = (ctypes.c_double * len(current_in))()
        # a numpy view of the output buffer: one copy per sample, no Python lists
        self._out_view = np.ctypeslib.as_array(self._out_buf)
        self._cmd_view = np.ctypeslib.as_array(self._cmd_buf)
        self._n_out = len(out_vrs)

        if self.fmi_version == 2:
            self._open_fmi2(md, par_vrs, par_values, start_time)
        else:
            self._open_fmi3(md, par_vrs, par_values, start_time)

    def _open_fmi2(self, md, par_vrs, par_values, start_time) -> None:
        from fmpy import fmi2

        self._callbacks = _fmi2_callbacks(self)
        fmu = fmi2.FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="odin",
        )
        self._fmu = fmu
        self._call_fmi(lambda: fmu.instantiate(callbacks=self._callbacks, loggingOn=False))
        self._call_fmi(lambda: fmu.setupExperiment(startTime=start_time))
        self._call_fmi(lambda: fmu.setReal(par_vrs, par_values))
        self._call_fmi(fmu.enterInitializationMode)
        self._call_fmi(fmu.exitInitializationMode)
        dll = fmu.dll
        self._bind_exchange(
            fmu.component,
            dll.fmi2SetReal,
            dll.fmi2SetInteger,
            dll.fmi2GetReal,
            dll.fmi2DoStep,
            sized=False,
            step_tail=(1,),
        )

    def _open_fmi3(self, md, par_vrs, par_values, start_time) -> None:
        from fmpy import fmi3

        self._log_cb = fmi3.fmi3LogMessageCallback(
            lambda env, status, cat, msg: self._log(status, msg)
        )
        fmu = fmi3.FMU3Slave(
            guid=md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="odin",
        )
        self._fmu = fmu
        self._call_fmi(lambda: fmu.instantiate(loggingOn=False, logMessage=self._log_cb))
        self._call_fmi(lambda: fmu.setFloat64(par_vrs, par_values))
        self._call_fmi(lambda: fmu.enterInitializationMode(startTime=start_time))
        self._call_fmi(fmu.exitInitializationMode)
        # doStep's four output arguments, allocated once
        outs = (fmi3.fmi3Boolean(), fmi3.fmi3Boolean(), fmi3.fmi3Boolean(), fmi3.fmi3Float64())
        self._fmi3_step_outputs = outs
        dll = fmu.dll
        self._bind_exchange(
            fmu.component,
            dll.fmi3SetFloat64,
            dll.fmi3SetInt32,
            dll.fmi3GetFloat64,
            dll.fmi3DoStep,
            sized=True,
            step_tail=(True, *(ctypes.byref(o) for o in outs)),
        )

    def _bind_exchange(self, comp, set_real, set_int, get_real, do_step, *, sized, step_tail):
        """Bind the per-step FMU calls to the buffers allocated once.

        FMI 2 and 3 differ only in names, in FMI 3's value-count argument
        (``sized``) and in what follows ``doStep``'s step size (``step_tail``).
        """
        n8, nout = self.n_thrusters, self._n_out

        def sized_args(vr, n, buf):
            return (comp, vr, n, buf, n) if sized else (comp, vr, n, buf)

        cmd = sized_args(self._cmd_vr, n8, self._cmd_buf)
        eff = sized_args(self._eff_vr, n8, self._eff_buf)
        fault = sized_args(self._fault_vr, n8, self._fault_buf)
        out = sized_args(self._out_vr, nout, self._out_buf)
        current = sized_args(self._current_vr, len(self._current_vr), self._current_buf)
        # partials of the ctypes functions: called without a Python frame of their own
        self._raw_set_cmd = partial(set_real, *cmd)
        self._raw_set_faults = lambda: set_real(*eff) or set_int(*fault)
        self._raw_set_current = partial(set_real, *current)
        self._raw_step = partial(do_step, comp)
        self._step_tail = step_tail
        self._raw_get = partial(get_real, *out)

    def _call_fmi(self, call) -> None:
        from fmpy.fmi1 import FMICallException

        try:
            call()
        except FMICallException as exc:
            msg = f"FMU call failed during set-up: {exc}; FMU said: {self._last_messages()}"
            raise PlantError(msg) from None

    def _last_messages(self) -> str:
        return " | ".join(self.messages[-3:]) or "(no message)"

    def _check(self, status: int, what: str, t: float) -> None:
        if status > 1:
            label = _STATUS_LABELS[status] if status < len(_STATUS_LABELS) else str(status)
            msg = f"FMU {what} returned {label} at t = {t:.6f} s: {self._last_messages()}"
            raise PlantError(msg)

    # --- the loop's interface ---------------------------------------------------
    def set_faults(self, fault: np.ndarray, efficiency: np.ndarray, t: float = 0.0) -> None:
        """Set the fault modes and efficiencies (held until changed)."""
        self._fault_buf[:] = [int(f) for f in fault]
        self._eff_buf[:] = [float(e) for e in efficiency]
        self._check(self._raw_set_faults(), "fault/efficiency input", t)

    def set_current(self, current_ned: np.ndarray, t: float = 0.0) -> None:
        """Set the ocean current velocity (held until changed, like :meth:`set_faults`).

        Parameters
        ----------
        current_ned : array_like
            The current ``v_c`` (3,), NED frame (m/s): the FMU inputs
            ``current_ned[1..3]``, 0 at the start. It enters the plant's ``C_A``
            and ``D`` through the relative velocity (SPEC sec. 9).
        t : float, optional
            The time it is set at (s), for messages.

        Raises
        ------
        PlantError
            If ``current_ned`` has not 3 entries, the FMU refuses a value (not
            finite), or the FMU has no current inputs (built before them) and
            the current is not zero.
        """
        values = [float(v) for v in current_ned]
        if len(values) != len(fv.CURRENT_NED_NAMES):
            msg = f"current_ned needs {len(fv.CURRENT_NED_NAMES)} entries (NED), got {len(values)}"
            raise PlantError(msg)
        if not self._has_current_inputs:
            if any(v != 0.0 for v in values):
                msg = (
                    f"FMU {self.fmu_path} has no current_ned inputs (built before ocean "
                    f"currents), so it cannot take the current {values} m/s: rebuild it"
                )
                raise PlantError(msg)
            return
        self._current_buf[:] = values
        self._check(self._raw_set_current(), "current_ned input", t)

    def set_thrust_cmd(self, thrust_cmd: np.ndarray, t: float = 0.0) -> None:
        """Set the thruster inputs for the next step: the commanded forces (N), or a
        curve vehicle's ESC commands (the curves' units)."""
        self._cmd_view[:] = thrust_cmd
        status = self._raw_set_cmd()
        if status > 1:
            self._check(status, "thrust_cmd input", t)

    def do_step(self, t: float, h: float) -> None:
        """One communication step ``[t, t+h)``; raises :class:`PlantError` on Discard/Error."""
        status = self._raw_step(t, h, *self._step_tail)
        if status > 1:
            self._check(status, "doStep", t)

    def exchange(self, thrust_cmd: np.ndarray, t: float, h: float) -> None:
        """:meth:`set_thrust_cmd`, :meth:`do_step` and :meth:`sample` in one call.

        The master's per-step path: the outputs land in the buffer
        :meth:`sample` returns. Raises :class:`PlantError` as those three do.
        """
        self._cmd_view[:] = thrust_cmd
        status = self._raw_set_cmd()
        if status > 1:
            self._check(status, "thrust_cmd input", t)
        status = self._raw_step(t, h, *self._step_tail)
        if status > 1:
            self._check(status, "doStep", t)
        status = self._raw_get()
        if status > 1:
            self._check(status, "get outputs", t + h)

    def sample(self) -> np.ndarray:
        """Read the outputs: ``[eta (6), nu (6), thrust (8), current (8)]``.

        Returns a view of the FMU's output buffer (no copy), valid until the next
        call: copy what must outlive it.
        """
        status = self._raw_get()
        if status > 1:
            self._check(status, "get outputs", float("nan"))
        return self._out_view

    def close(self) -> None:
        """Terminate and free the FMU instance; safe to call twice."""
        fmu = getattr(self, "_fmu", None)
        if fmu is not None:
            self._fmu = None
            # an FMU in the error state may refuse terminate; free it regardless
            with contextlib.suppress(Exception):
                fmu.terminate()
            with contextlib.suppress(Exception):
                fmu.freeInstance()
        _FMI2_ROUTES.pop(getattr(self, "_route_key", 0), None)


class PythonPlant:
    """The Python reference plant behind the same interface as :class:`FmuPlant`.

    Parameters
    ----------
    vehicle : Vehicle
        The plant's vehicle (SPEC sec. 8).
    eta0, nu0 : array_like
        Initial state (NED m, rad; body m/s, rad/s).
    internal_step : float
        The RK4 step (s).
    thrust_scale : float, optional
        A curve vehicle's plant factor on every curve's thrust (as :class:`FmuPlant`).
    """

    def __init__(
        self,
        vehicle: Vehicle,
        eta0: np.ndarray,
        nu0: np.ndarray,
        internal_step: float = 1e-3,
        *,
        thrust_scale: float = 1.0,
    ):
        self._plant = ReferencePlant(
            vehicle, internal_step, eta0=eta0, nu0=nu0, thrust_scale=thrust_scale
        )
        n = self._plant.n_thrusters
        self.n_thrusters = n
        self.eta_nu, self.thrust_current, self.current = _sample_slices(n)
        self._outputs = np.zeros(self.current.stop)
        self.fmi_version = None
        self.messages: list[str] = []

    def set_faults(self, fault: np.ndarray, efficiency: np.ndarray, t: float = 0.0) -> None:
        """Set the fault modes and efficiencies (held until changed)."""
        p = self._plant
        self._guard(lambda: p.set_inputs(p.thrust_cmd, fault, efficiency), "fault input", t)

    def set_current(self, current_ned: np.ndarray, t: float = 0.0) -> None:
        """Set the ocean current ``v_c`` (3,, NED m/s; held until changed, SPEC sec. 9)."""
        self._guard(lambda: self._plant.set_current(current_ned), "current_ned input", t)

    def set_thrust_cmd(self, thrust_cmd: np.ndarray, t: float = 0.0) -> None:
        """Set the thruster inputs for the next step (forces N, or a curve vehicle's
        ESC commands)."""
        self._guard(lambda: self._plant.set_inputs(thrust_cmd), "thrust_cmd input", t)

    def do_step(self, t: float, h: float) -> None:
        """One step ``[t, t+h)``; raises :class:`PlantError` as the FMU would."""
        self._guard(lambda: self._plant.do_step(h), "doStep", t)

    def exchange(self, thrust_cmd: np.ndarray, t: float, h: float) -> None:
        """:meth:`set_thrust_cmd`, :meth:`do_step` and :meth:`sample` in one call."""
        self.set_thrust_cmd(thrust_cmd, t)
        self.do_step(t, h)
        self.sample()

    def _guard(self, call, what: str, t: float) -> None:
        try:
            call()
        except FtcError as exc:
            self.messages.append(str(exc))
            msg = f"Python plant {what} failed at t = {t:.6f} s: {exc}"
            raise PlantError(msg) from None

    def sample(self) -> np.ndarray:
        """The outputs ``[eta (6), nu (6), thrust (8), current (8)]`` (a reused buffer)."""
        out = self._outputs
        p = self._plant
        out[self.eta_nu] = p.state[:12]
        out[self.thrust_current.start : self.current.start] = p.thrust
        out[self.current] = p.current
        return out

    def close(self) -> None:
        """Nothing to release."""
