"""Runs that stop before their first step, and runs whose numbers leave the floats.

An interrupted set-up leaves nothing (or a valid empty log) and a directory a
rerun accepts; a run whose state, command or statistics are not finite ends
``plant_error`` with a ``summary.json`` that is JSON.
"""

from __future__ import annotations

import json
import signal
from pathlib import Path

import numpy as np
import pytest

from co_sim.cli import main
from co_sim.log import read_run_log
from co_sim.run.master import simulate
from co_sim.scenario.spec import builtin_scenario

_RUN = ["run", "case1", "--duration", "1", "--no-figures"]


def _interrupt(*_args, **_kwargs):
    # Ctrl-C, as Python's handler delivers it (installed by sigint_raises_keyboard_interrupt:
    # a background start would otherwise have SIGINT ignored)
    signal.raise_signal(signal.SIGINT)


def _after(original):
    def wrapped(self, *args, **kwargs):
        original(self, *args, **kwargs)
        _interrupt()

    return wrapped


@pytest.mark.parametrize(
    "where",
    ["building the FMU", "opening the plant", "writing the log's header", "after set-up",
     "before the first step"],
)
def test_an_interrupted_set_up_leaves_nothing_or_a_valid_empty_log(
    fmu_env, tmp_path, monkeypatch, capsys, sigint_raises_keyboard_interrupt, where
):
    import co_sim.run.context as context

    if where == "building the FMU":
        monkeypatch.setattr("co_sim.fmu.build.ensure_fmu", _interrupt)
    elif where == "opening the plant":
        monkeypatch.setattr(context, "open_plant", _interrupt)
    elif where == "writing the log's header":
        monkeypatch.setattr("co_sim.log.writer.world_to_ned_transform", _interrupt)
    elif where == "after set-up":  # the log is open, the step loop not entered yet
        monkeypatch.setattr(context.NativeRun, "__init__", _after(context.NativeRun.__init__))
    else:
        monkeypatch.setattr(context.NativeRun, "fill_ahead", _interrupt)
    out = tmp_path / "run"
    assert main([*_RUN, "--out", str(out)]) == 130
    said = capsys.readouterr()
    assert "interrupted" in said.out + said.err and "Traceback" not in said.err
    monkeypatch.undo()
    left = sorted(p.name for p in out.iterdir()) if out.exists() else []
    if where == "before the first step":  # the run's own handler closes an empty log
        assert left == ["log.mcap", "summary.json"]
        summary = json.loads((out / "summary.json").read_text())
        assert (summary["status"], summary["steps"]) == ("interrupted", 0)
        assert main(["log", "info", str(out / "log.mcap")]) == 0
        assert read_run_log(out / "log.mcap").n_steps == 0
        return
    assert left == []
    # and a rerun into the same directory needs no --force
    assert main([*_RUN, "--out", str(out)]) == 0


def test_a_state_beyond_the_floats_ends_the_run_as_a_plant_error(fmu_env, tmp_path, capsys):
    scenario = tmp_path / "far.toml"
    scenario.write_text(
        'name = "far"\nduration_s = 1.0\n[initial]\neta_offset = [1e300, 0, 0, 0, 0, 0]\n'
    )
    out = tmp_path / "run"
    assert main(["run", str(scenario), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "run stopped: plant_error: non-finite result (position_error_rms_m" in err

    def refuse(constant):
        raise AssertionError(f"summary.json holds {constant}, which is not JSON")

    summary = json.loads((out / "summary.json").read_text(), parse_constant=refuse)
    assert summary["status"].startswith("plant_error: non-finite result")
    assert summary["position_error_rms_m"] is None
    assert summary["attitude_error_rms_deg"] is not None  # the finite statistics stay
    log = read_run_log(out / "log.mcap")
    assert log.result["status"] == summary["status"]
    assert log.result["position_error_max_m"] is None


@pytest.mark.parametrize("plant", ["fmu", "python"])
def test_a_non_finite_command_stops_the_run_at_its_step(fmu_env, plant_fmu2, monkeypatch, plant):
    import co_sim.run.context as context

    real_build = context.build_controller

    def build_controller(scenario):
        controller = real_build(scenario)
        step = controller.step_packed

        def step_packed(t, packed, psi):
            out = step(t, packed, psi)
            if t >= 0.05 - 1e-12:
                # in place: an ideal vehicle's command (what the plant gets) is thrust_cmd
                out.thrust_cmd[:] = np.nan
            return out

        controller.step_packed = step_packed
        return controller

    monkeypatch.setattr(context, "build_controller", build_controller)
    scenario = builtin_scenario("case1").with_overrides(duration_s=0.2)
    result = simulate(scenario, plant=plant, fmu_path=plant_fmu2 if plant == "fmu" else None)
    assert result.status.startswith("plant_error: "), result.status
    assert result.steps == 5
    assert json.loads(json.dumps(result.summary, allow_nan=False)) == result.summary
    assert np.isfinite(result.arrays["thrust_cmd"]).all()


def test_log_json_refuses_what_is_not_json(tmp_path):
    from co_sim.log import RunLogWriter

    with pytest.raises(ValueError, match="Out of range float values are not JSON compliant"):
        RunLogWriter(Path(tmp_path) / "log.mcap", {"x": float("nan")}, 10_000_000).open()
    assert not (tmp_path / "log.mcap").exists()
