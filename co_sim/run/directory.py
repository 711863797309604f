"""A run into a directory: ``summary.json``, ``log.mcap``, the OSP system and the figures."""

from __future__ import annotations

import os
import sys
from contextlib import suppress
from pathlib import Path
from typing import TYPE_CHECKING

from co_sim.errors import LogError, UsageError
from co_sim.log.reader import scan_file
from co_sim.outputs import (
    json_text,
    output_error,
    output_lock,
    part_path,
    prepare_output_dir,
    write_file,
)
from co_sim.run.names import FMU_PLANT, LIBCOSIM_MASTER, MASTERS, NATIVE_MASTER, SSP_MASTERS
from co_sim.scenario.spec import Scenario

if TYPE_CHECKING:  # the masters are imported when a run starts: the CLI's parser stays light
    from co_sim.run.live import LiveView
    from co_sim.run.result import RunResult

__all__ = [
    "SUMMARY_FILE",
    "LOG_FILE",
    "OSP_DIR",
    "OUTPUT_FILES",
    "run_to_directory",
    "plot_runs_together",
]

SUMMARY_FILE = "summary.json"
"""The run's summary: statistics, timing, provenance, the names of the other outputs."""
LOG_FILE = "log.mcap"
"""The run's MCAP log."""
OSP_DIR = "osp"
"""Where ``--master libcosim`` exports the OSP system it runs."""
OUTPUT_FILES = (SUMMARY_FILE, LOG_FILE)
"""Files a run writes besides its figures; an existing one is never overwritten silently."""
_EARLIER_FILES = (*OUTPUT_FILES, *(part_path(Path(name)).name for name in OUTPUT_FILES))
"""What an earlier run may have left: its outputs, or the part files of one that was killed."""


def _progress_bar(total: int, label: str):
    from tqdm import tqdm

    bar = tqdm(
        total=total,
        desc=label,
        unit="step",
        disable=not sys.stderr.isatty(),
        leave=False,
        file=sys.stderr,
    )
    last = [0]

    def update(done: int) -> None:
        bar.update(done - last[0])
        last[0] = done

    return bar, update


def run_to_directory(
    scenario: Scenario,
    out_dir: Path,
    *,
    plant: str = FMU_PLANT,
    fmi_version: int = 2,
    figures: bool = True,
    force: bool = False,
    show_progress: bool = True,
    master: str = NATIVE_MASTER,
    live: LiveView | None = None,
    package: Path | None = None,
) -> RunResult:
    """Run one scenario into ``out_dir``: :data:`SUMMARY_FILE`, :data:`LOG_FILE`, figures.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario.
    out_dir : Path
        Output directory, created if missing.
    plant : {"fmu", "python"}
        The plant FMU (built or found in the cache) or the Python reference plant.
    fmi_version : {2, 3}
        FMI version of the plant FMU.
    figures : bool
        Draw the run's figures (after the run; not timed).
    force : bool
        Replace the :data:`OUTPUT_FILES` of an earlier run in ``out_dir``.
    show_progress : bool
        A progress bar on a terminal's stderr.
    master : {"native", "libcosim"}
        ``"libcosim"`` exports the OSP system into ``out_dir/osp`` and runs it in
        libcosim (:func:`co_sim.run.libcosim.simulate_libcosim`; FMI 2.0 FMU plant only).
    live : LiveView, optional
        Serve the run to Foxglove as it goes (:mod:`co_sim.run.live`; native master
        only); the run starts when a client subscribes to it.
    package : Path, optional
        An SSP package that ``scenario`` is one parameter set of
        (:func:`co_sim.run.ssp.ssp_scenario`): run it in ``master``, one of
        :data:`co_sim.run.names.SSP_MASTERS` (:func:`co_sim.run.ssp.simulate_ssp`).

    The run holds ``out_dir`` (:func:`co_sim.outputs.output_lock`) from start to
    end, so two runs never write into one directory. The log is written as
    ``log.mcap.part`` and renamed once closed, the summary written whole last:
    a run that fails or is interrupted before its first step leaves no log, and
    one that fails later (a full disk) leaves the part log, which
    ``ftc-cosim log recover`` reads.

    Raises
    ------
    UsageError
        For libcosim with another plant, a live view or a mission, outputs of an earlier
        run without ``force``, or a run whose step records would not fit in
        memory (:data:`co_sim.run.context.MAX_RECORD_BYTES`).
    OutputLockedError
        If another command is writing into ``out_dir``.
    OutputError
        If ``out_dir`` or a file in it cannot be written (the message says what
        of the log is left).
    """
    if master == LIBCOSIM_MASTER and (plant != FMU_PLANT or fmi_version != 2):
        msg = "--master libcosim runs the FMI 2.0 plant FMU (--plant fmu --fmi-version 2)"
        raise UsageError(msg)
    if master != NATIVE_MASTER and live is not None:
        msg = "--live serves the native master's run (--master native)"
        raise UsageError(msg)
    if package is None and master not in MASTERS:
        msg = f"--master {master} runs an SSP package (ftc-cosim run PACKAGE.ssp)"
        raise UsageError(msg)
    if package is not None and master not in SSP_MASTERS:
        msg = f"an SSP package runs in one of {', '.join(SSP_MASTERS)}, not {master!r}"
        raise UsageError(msg)
    if master == LIBCOSIM_MASTER and scenario.trajectory.is_mission:
        msg = (
            f"scenario {scenario.name!r} flies a {scenario.trajectory.kind} mission, which the "
            "controller FMU's parameters cannot carry (circle and hold only): run it on the "
            "native master (--master native)"
        )
        raise UsageError(msg)
    from co_sim.run.context import check_record_budget

    check_record_budget(scenario)  # before an FMU is built or a file written
    if master == LIBCOSIM_MASTER and package is None:
        from co_sim.osp.system import check_exportable

        check_exportable(scenario)
    with output_lock(out_dir, "run"):
        prepare_output_dir(out_dir, _EARLIER_FILES, force, "run")
        return _run_into(
            scenario,
            out_dir,
            plant=plant,
            fmi_version=fmi_version,
            figures=figures,
            show_progress=show_progress,
            master=master,
            live=live,
            package=package,
        )


def _holds_no_step(log: Path) -> bool:
    """Whether ``log`` is missing, or holds no intact chunk (so no step to recover)."""
    if not log.exists():
        return True
    try:
        return not any(c.intact for c in scan_file(log).chunks)
    except LogError:
        return True


def _run_into(
    scenario: Scenario,
    out_dir: Path,
    *,
    plant: str,
    fmi_version: int,
    figures: bool,
    show_progress: bool,
    master: str,
    live: LiveView | None,
    package: Path | None,
) -> RunResult:
    """:func:`run_to_directory` once ``out_dir`` is held and prepared."""
    from co_sim.run.master import simulate

    log_part = part_path(out_dir / LOG_FILE)
    fmu_path = None
    if plant == FMU_PLANT and package is None:
        from co_sim.fmu.build import scenario_fmu

        fmu_path = scenario_fmu(scenario, fmi_version)
    if master == LIBCOSIM_MASTER and package is None:
        from co_sim.osp.system import export_system
        from co_sim.run.libcosim import load_libcosim

        load_libcosim()  # a missing extra fails before the export
        try:
            export_system(scenario, out_dir / OSP_DIR, plant_fmu=fmu_path)
        except OSError as exc:
            raise output_error(out_dir / OSP_DIR, exc, "export the OSP system into") from None
    if live is not None:
        live.wait_for_viewer()  # the whole run for the viewer, from its first step
    bar, update = _progress_bar(scenario.steps, scenario.name) if show_progress else (None, None)
    try:
        if package is not None:
            from co_sim.run.ssp import simulate_ssp

            result = simulate_ssp(
                package,
                parameter_set=scenario.name,
                master=master,
                log_path=log_part,
                progress=update,
            )
        elif master == LIBCOSIM_MASTER:
            from co_sim.run.libcosim import simulate_libcosim

            system = out_dir / OSP_DIR
            result = simulate_libcosim(scenario, system, log_path=log_part, progress=update)
        else:
            result = simulate(
                scenario,
                plant=plant,
                fmu_path=fmu_path,
                log_path=log_part,
                progress=update,
                live=live,
            )
    except BaseException:
        # interrupted or failed before the log held a step: nothing is left of the run
        if _holds_no_step(log_part):
            with suppress(OSError):
                log_part.unlink()
        raise
    finally:
        if bar is not None:
            bar.close()
    try:
        os.replace(log_part, out_dir / LOG_FILE)
    except OSError as exc:
        raise output_error(out_dir / LOG_FILE, exc, "rename the finished log to") from None
    summary = dict(result.summary)
    summary["master"] = master
    if package is not None:
        summary["ssp_package"] = str(package)
    summary["log"] = LOG_FILE
    mission = None
    if scenario.trajectory.is_mission:
        from co_sim.run.mission_report import MISSION_KEY, mission_report
        from co_sim.scenario.build import build_trajectory

        mission = build_trajectory(scenario)
        summary[MISSION_KEY] = mission_report(scenario, result.arrays, result.steps, mission)
    if figures and result.steps > 0:
        from co_sim.run.figures import ALL_FIGURE_FILES, ThrusterPanels, write_run_figures

        arr = {key: value[: result.steps] for key, value in result.arrays.items()}
        onsets = {int(k): v for k, v in result.summary["fault_onsets_s"].items()}
        try:
            panels = ThrusterPanels.of_vehicle(
                scenario.vehicle_description(), scenario.plant_thrust_bounds()
            )
            paths = write_run_figures(out_dir, scenario.name, arr, onsets, panels, mission=mission)
        except OSError as exc:  # no half-drawn figure is left; the finished log stays
            for name in ALL_FIGURE_FILES.values():
                (out_dir / name).unlink(missing_ok=True)
            raise output_error(out_dir, exc, "draw the figures into") from None
        summary["figures"] = [p.name for p in paths]
    text = json_text(summary, indent=2, sort_keys=True) + "\n"
    write_file(out_dir / SUMMARY_FILE, text)
    return result


def plot_runs_together(results: dict[str, RunResult], out_dir: Path) -> Path | None:
    """Draw the paths of several runs in one figure in ``out_dir``; None if none ran a step."""
    from co_sim.run.figures import FIGURE_FILES, plot_paths

    arrays = {
        name: {k: v[: r.steps] for k, v in r.arrays.items()}
        for name, r in results.items()
        if r.steps > 0
    }
    if not arrays:
        return None
    path = out_dir / FIGURE_FILES["paths"]
    try:
        plot_paths(arrays, path)
    except OSError as exc:
        path.unlink(missing_ok=True)
        raise output_error(path, exc) from None
    return path
