"""Hostile vehicle files (issue 26, items 1, 7 and 8): each test writes the file itself.

A vehicle file is untrusted input: its name is refused unless plain (the rule of scenario
names), its text may not hold control characters, nothing of it reaches the generated C
but a plain name, its numbers must be plausible and its mass matrix invertible, a run
that fails mid-way still writes its summary, and a vehicle of many thrusters is shown
in bounded time (or refused past the documented thruster bound).
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from vehicle_tables import bluerov_table, ring_of_thrusters, write_vehicle

from co_sim.cli import main
from co_sim.errors import ScenarioError, VehicleError
from co_sim.fmu.render import render_config_header, render_model_description
from co_sim.log import read_run_log
from co_sim.scenario.spec import scenario_from_dict
from co_sim.scenario.vehicle_file import load_vehicle, vehicle_from_dict
from ftc_component.axes import FULL_TASK
from ftc_component.errors import ConfigurationError
from ftc_component.vehicle import MAX_COUNTED_FAULT_SETS, count_fault_sets
from ftc_component.vehicle.validation import MAX_THRUSTERS

_CLI = Path(sys.executable).with_name("ftc-cosim")
"""The installed command, next to the interpreter running the tests."""

_CHILD_TIMEOUT_S = 600.0
"""A generous limit on a child command: a guard against a hang, not a timing."""


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The installed ``ftc-cosim`` in a child process (the tests' FMU cache inherited)."""
    return subprocess.run(
        [str(_CLI), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=_CHILD_TIMEOUT_S,
        env=dict(os.environ),
        check=False,
    )


# --- item 1: a vehicle's name is a name, and no string of it reaches the C as code -----


def _injection(marker: Path) -> str:
    return (
        "x */\n#ifndef HOSTILE_GUARD\n#define HOSTILE_GUARD\n#include <stdlib.h>\n"
        f'__attribute__((constructor)) static void f(void){{ system("touch {marker}"); }}\n'
        "#endif\n/*"
    )


_HOSTILE_NAMES = {
    "comment-break": "x */ int evil; /*",
    "error-directive": "x\n#error hostile",
    "newline": "two\nlines",
    "nul": "a\x00b",
    "ansi-escape": "\x1b[31mred\x1b[0m",
    "c1-csi": "a\x9b31mb",
    "path": "../../etc/x",
    "leading-dot": ".hidden",
    "backslash-splice": "x\\",
    "too-long": "a" * 101,
}


@pytest.mark.parametrize("name", list(_HOSTILE_NAMES.values()), ids=list(_HOSTILE_NAMES))
def test_vehicle_check_refuses_a_name_that_is_not_plain(tmp_path, capsys, name):
    path = write_vehicle(tmp_path / "hostile.toml", bluerov_table(name=name))
    assert main(["vehicle", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "name: " in err and "is not a plain file name" in err
    assert "\x00" not in err and "\x1b" not in err and "\x9b" not in err  # shown escaped


def test_a_plain_name_of_the_longest_length_is_kept():
    name = "a" * 100
    assert vehicle_from_dict(bluerov_table(name=name)).name == name


@pytest.mark.parametrize(
    ("text", "code"),
    [("a\x00b", "U+0000"), ("\x1b[2J cleared", "U+001B"), ("a\x9bb", "U+009B"),
     ("safe \u202e txet", "U+202E"), ("bell\x07", "U+0007")],
    ids=["nul", "ansi-escape", "c1-csi", "bidi-override", "bell"],
)  # fmt: skip
def test_vehicle_check_refuses_control_characters_in_the_description(
    tmp_path, capsys, text, code
):
    path = write_vehicle(tmp_path / "hostile.toml", bluerov_table(description=text))
    assert main(["vehicle", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"description: holds {code}" in err
    assert "Traceback" not in err and "\x00" not in err and "\x1b" not in err


def test_a_description_keeps_tabs_newlines_and_any_printable_text():
    text = "line 1\n\tline 2: */ /* #error <tag> & \"quote\" \u00e9\u4e2d"
    assert vehicle_from_dict(bluerov_table(description=text)).description == text


def test_the_injected_name_runs_nothing_through_the_installed_command(fmu_env, tmp_path):
    marker = tmp_path / "INJECTED"
    vehicle = write_vehicle(tmp_path / "EVIL.toml", bluerov_table(name=_injection(marker)))
    checked = _cli("vehicle", "check", str(vehicle), cwd=tmp_path)
    assert checked.returncode == 2, checked.stdout + checked.stderr
    assert "name: " in checked.stderr and "Traceback" not in checked.stderr
    out = tmp_path / "run"
    ran = _cli(
        "run", "bluerov2_case1", "--vehicle", str(vehicle), "--duration", "0.1",
        "--no-figures", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert ran.returncode == 2, ran.stdout + ran.stderr
    assert "name: " in ran.stderr and "Traceback" not in ran.stderr
    assert not marker.exists()
    assert not (out / "summary.json").exists()


def _bypassed(vehicle, name: str):
    """A copy of ``vehicle`` with ``name`` set past its validation (what a caller's own code
    can do); the copy, because a validated ``Vehicle`` is shared (one per data)."""
    vehicle = copy.copy(vehicle)
    object.__setattr__(vehicle, "name", name)
    return vehicle


def _preprocessed(header: str, tmp_path: Path, stem: str) -> str:
    """``header`` through the C preprocessor: the code it compiles to, comments gone."""
    path = tmp_path / f"{stem}.h"
    path.write_text(header)
    return subprocess.run(
        [_compiler(), "-E", "-P", str(path)], capture_output=True, text=True, check=True
    ).stdout


def _compiler() -> str:
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:  # the FMU builds need one; a machine without it skips this check
        pytest.skip("no C compiler")
    return compiler


def _without_token(text: str) -> str:
    """``text`` without its instantiation-token lines (the token hashes the description)."""
    kept = [line for line in text.splitlines() if "INSTANTIATION_TOKEN" not in line]
    return "\n".join(kept)


def test_no_name_reaches_the_generated_c_as_code(tmp_path):
    marker = tmp_path / "INJECTED"
    plain = render_config_header(load_vehicle("bluerov2_heavy"))
    hostile = render_config_header(_bypassed(load_vehicle("bluerov2_heavy"), _injection(marker)))
    assert "*/\n#" not in hostile.split("#ifndef ODIN_CONFIG_H")[0]
    assert _preprocessed(hostile, tmp_path, "hostile") == _preprocessed(plain, tmp_path, "plain")


def test_a_description_with_comment_terminators_cannot_break_out(tmp_path):
    text = "*/ #error broken /* \n#include <stdlib.h>\n*/ <x a=\"1\"> & ]]> --> \u00e9"
    plain = load_vehicle("bluerov2_heavy")
    described = vehicle_from_dict(bluerov_table(description=text))
    header = render_config_header(described)
    assert "#error" not in header and "stdlib" not in header
    assert _without_token(header) == _without_token(render_config_header(plain))
    assert _preprocessed(_without_token(header), tmp_path, "described") == _preprocessed(
        _without_token(render_config_header(plain)), tmp_path, "plain"
    )
    for version in (2, 3):
        root = ET.fromstring(render_model_description(described, version))
        assert root.get("description").startswith("bluerov2_heavy plant: ")


@pytest.mark.parametrize("version", [2, 3])
def test_a_name_past_validation_still_renders_well_formed_xml(version):
    hostile = _bypassed(load_vehicle("bluerov2_heavy"), 'a"<b>&\x00\x1b[0m */ -->')
    root = ET.fromstring(render_model_description(hostile, version))
    description = root.get("description")
    assert "\x00" not in description and "\x1b" not in description and "<" not in description


# --- item 7: plausible numbers and an invertible mass matrix, checked up front ---------

_IMPLAUSIBLE = {
    "m-1e308": ({"rigid_body__m": 1e308}, "rigid_body.m"),
    "m-1e200": ({"rigid_body__m": 1e200}, "rigid_body.m"),
    "V-1e308": ({"rigid_body__V": 1e308}, "rigid_body.V"),
    "g-1e308": ({"rigid_body__g": 1e308}, "rigid_body.g"),
    "rho-1e308": ({"rigid_body__rho": 1e308}, "rigid_body.rho"),
    "r_G-1e200": ({"rigid_body__r_G": [0.0, 0.0, 1e200]}, "rigid_body.r_G"),
    "I_O-1e300": ({"rigid_body__I_O": [1e300, 1e300, 1e300]}, "rigid_body.I_O"),
    "M_A-diagonal-1e308": (
        {"hydrodynamics__M_A": [1e308, 7.12, 18.68, 0.189, 0.135, 0.222]},
        "hydrodynamics.M_A",
    ),
    # a full matrix whose symmetric part (A + A^T) / 2 overflowed to inf
    "M_A-matrix-1.7e308": (
        {"hydrodynamics__M_A": (np.eye(6) * 1.7e308).tolist()},
        "hydrodynamics.M_A",
    ),
    "D_lin-1e308": ({"hydrodynamics__D_lin": [1e308] * 6}, "hydrodynamics.D_lin"),
    "D_quad-1e308": ({"hydrodynamics__D_quad": [1e308] * 6}, "hydrodynamics.D_quad"),
    # each within its range, but M spans eleven decades: no solve with it is accurate
    "ill-conditioned-M": (
        {"rigid_body__m": 1e7, "rigid_body__I_O": [1e-4, 1e-4, 1e-4],
         "rigid_body__V": 1e4, "hydrodynamics__M_A": [0.0] * 6},
        "too ill-conditioned to invert",
    ),  # fmt: skip
}


def _with_thruster(table: dict, **changes) -> dict:
    table["thrusters"][0] = {**table["thrusters"][0], **changes}
    return table


@pytest.mark.parametrize(
    ("changes", "key"), list(_IMPLAUSIBLE.values()), ids=list(_IMPLAUSIBLE)
)
@pytest.mark.parametrize("action", ["check", "show"])
def test_an_implausible_vehicle_is_refused_before_any_tool_uses_it(
    tmp_path, capsys, changes, key, action
):
    path = write_vehicle(tmp_path / "implausible.toml", bluerov_table(**changes))
    assert main(["vehicle", action, str(path)]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("changes", "key"),
    [({"max_forward": 1e308}, "thrusters.0.max_forward (thruster 1)"),
     ({"position": [1e200, 0.0, 0.0]}, "thrusters.0.position (thruster 1)"),
     ({"I_stall": 1e308}, "thrusters.0.I_stall (thruster 1)"),
     ({"tau": 1e308}, "thrusters.0.tau (thruster 1)")],
    ids=["max_forward", "position", "I_stall", "tau"],
)  # fmt: skip
def test_an_implausible_thruster_is_refused_naming_it(changes, key):
    with pytest.raises(VehicleError, match=re.escape(key) + r": .*is not plausible"):
        vehicle_from_dict(_with_thruster(bluerov_table(), **changes))


def test_a_vehicle_built_in_python_is_held_to_the_same_bounds():
    vehicle = load_vehicle("bluerov2_heavy")
    fields = {name: getattr(vehicle, name) for name in ("r_G", "I_O", "V", "r_B", "rho", "g")}
    with pytest.raises(ConfigurationError, match=r"^m: 1e\+308 is not plausible"):
        type(vehicle)(
            name="x", m=1e308, M_A=vehicle.M_A, D_lin=vehicle.D_lin, D_quad=vehicle.D_quad,
            thrusters=vehicle.thrusters, **fields,
        )  # fmt: skip


def test_a_run_of_an_implausible_vehicle_exits_2_through_the_installed_command(
    fmu_env, tmp_path
):
    path = write_vehicle(tmp_path / "heavy.toml", bluerov_table(rigid_body__m=1e308))
    out = tmp_path / "run"
    ran = _cli(
        "run", "bluerov2_case1", "--vehicle", str(path), "--duration", "0.1", "--no-figures",
        "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert ran.returncode == 2, ran.stdout + ran.stderr
    assert "rigid_body.m" in ran.stderr and "Traceback" not in ran.stderr


def test_a_scenario_with_an_inline_implausible_vehicle_is_refused():
    with pytest.raises(ScenarioError, match=r"vehicle: .*hydrodynamics\.M_A"):
        scenario_from_dict(
            {"name": "inline", "vehicle": bluerov_table(hydrodynamics__M_A=[1e308] + [1.0] * 5)}
        )


def _failing_step(kind: str, monkeypatch) -> None:
    """Make the control block's step (or the plant's exchange) raise from t = 0.05 s on."""
    import co_sim.run.context as context

    if kind == "controller":
        real_build = context.build_controller

        def build_controller(scenario):
            controller = real_build(scenario)
            step = controller.step_packed

            def step_packed(t, packed, psi):
                if t >= 0.05 - 1e-12:
                    raise np.linalg.LinAlgError("Singular matrix")
                return step(t, packed, psi)

            controller.step_packed = step_packed
            return controller

        monkeypatch.setattr(context, "build_controller", build_controller)
        return
    real_open = context.open_plant

    def open_plant(*args, **kwargs):
        plant = real_open(*args, **kwargs)
        exchange = plant.exchange

        def failing_exchange(thrust, t, h):
            if t >= 0.05 - 1e-12:
                raise FloatingPointError("overflow encountered in the plant")
            return exchange(thrust, t, h)

        plant.exchange = failing_exchange
        return plant

    monkeypatch.setattr(context, "open_plant", open_plant)


@pytest.mark.parametrize(
    ("kind", "status"),
    [("controller", "controller_error: LinAlgError: Singular matrix"),
     ("plant", "plant_error: FloatingPointError: overflow encountered in the plant")],
)  # fmt: skip
def test_a_run_that_fails_mid_way_closes_its_log_and_writes_its_summary(
    fmu_env, tmp_path, monkeypatch, capsys, kind, status
):
    _failing_step(kind, monkeypatch)
    out = tmp_path / "run"
    assert main(["run", "case1", "--duration", "0.2", "--no-figures", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"run stopped: {status}" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["log.mcap", "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["status"], summary["steps"]) == (status, 5)
    log = read_run_log(out / "log.mcap")
    assert (log.result["status"], log.n_steps) == (status, 5)


# --- item 8: many thrusters -----------------------------------------------------------


def test_vehicle_show_of_1000_thrusters_finishes_and_says_what_it_skips(tmp_path):
    path = write_vehicle(tmp_path / "ring.toml", ring_of_thrusters(1000))
    shown = _cli("vehicle", "show", str(path), cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    bound = f"{MAX_COUNTED_FAULT_SETS:,}"
    for k in (2, 3):
        total = f"{math.comb(1000, k):,}"
        assert (
            f"fault sets of size {k} skipped: C(1000, {k}) = {total} exceeds the bound of {bound}"
        ) in shown.stdout
    assert "all six axes: 1000 of 1000 singles (1000 of 1000)" in shown.stdout
    checked = _cli("vehicle", "check", str(path), cwd=tmp_path)
    assert checked.returncode == 0 and "1000 thrusters" in checked.stdout


def test_the_counts_skip_a_size_past_the_bound_and_count_the_rest():
    vehicle = vehicle_from_dict(ring_of_thrusters(200))
    assert count_fault_sets(vehicle, 2, FULL_TASK) == [(200, 200), (None, math.comb(200, 2))]


def test_more_thrusters_than_the_bound_are_refused(fmu_env, tmp_path, capsys):
    path = write_vehicle(tmp_path / "ring.toml", ring_of_thrusters(MAX_THRUSTERS + 1))
    assert main(["vehicle", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"thrusters: {MAX_THRUSTERS + 1} thrusters: a vehicle has 1 to {MAX_THRUSTERS}" in err
    out = tmp_path / "run"
    ran = _cli(
        "run", "bluerov2_case1", "--vehicle", str(path), "--duration", "0.1", "--no-figures",
        "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert ran.returncode == 2 and "thrusters: " in ran.stderr and "Traceback" not in ran.stderr


def test_a_run_whose_records_would_not_fit_in_memory_is_refused_before_its_build(
    fmu_env, tmp_path, capsys
):
    vehicle = write_vehicle(tmp_path / "ring.toml", ring_of_thrusters(MAX_THRUSTERS))
    scenario = tmp_path / "long.toml"
    scenario.write_text(f'name = "long"\nduration_s = 2000.0\nvehicle = "{vehicle.name}"\n')
    out = tmp_path / "run"
    assert main(["run", str(scenario), "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "200,000 steps of 1000 thrusters' records" in err and "GiB" in err
    assert not out.exists()
