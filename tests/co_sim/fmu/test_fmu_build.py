"""The plant FMU's build, cache, validity, and its one interface in C, XML and Python."""

from __future__ import annotations

import ctypes
import math
import re
import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy.validation import validate_fmu
from fmu_helpers import unzipped
from numpy.testing import assert_allclose
from repo_paths import REPO
from vehicle_fixtures import SEC2, odin_with

from co_sim.cli import main as cli_main
from co_sim.errors import FmuBuildError, UsageError
from co_sim.fmu import build as fmu_build
from co_sim.fmu import variables as fv
from co_sim.fmu.render import GENERATED_FILES, rendered_files
from co_sim.fmu.vehicle_parameters import vehicle_parameter_values
from co_sim.scenario.vehicle_file import load_vehicle
from ftc_component.axes import PITCH_LIMIT_RAD

SRC = REPO / "fmu_src"


def _config_defines() -> dict[str, str]:
    text = (SRC / "model" / "config.h").read_text()
    return dict(re.findall(r"^#define[ \t]+(\w+)[ \t]+(.+?)[ \t]*(?:/\*.*)?$", text, flags=re.M))


def _xml_variables(version: int) -> dict[str, dict[str, str]]:
    """name -> attributes (merged with the FMI 2 type element) of the source XML."""
    root = ET.parse(fmu_build.description_path(SRC, version)).getroot()
    out = {}
    if version == 2:
        for sv in root.iter("ScalarVariable"):
            (typed,) = list(sv)
            attrs = {**sv.attrib, **typed.attrib, "type": typed.tag}
            out[sv.get("name")] = attrs
    else:
        for el in root.find("ModelVariables"):
            out[el.get("name")] = {**el.attrib, "type": el.tag}
    return out


# ---------------------------------------------------------------------------- the FMU file


def test_fmu_passes_fmpy_validation(plant_fmu: Path) -> None:
    assert validate_fmu(str(plant_fmu)) == []


def test_fmu_holds_description_sources_and_binary(plant_fmu: Path) -> None:
    version = 2 if fmpy.read_model_description(str(plant_fmu)).fmiVersion == "2.0" else 3
    platform_dir = fmpy.platform if version == 2 else fmpy.platform_tuple
    names = set(zipfile.ZipFile(plant_fmu).namelist())
    expected = {
        "modelDescription.xml",
        f"binaries/{platform_dir}/odin.so",
        *(f"sources/{n}" for n in fmu_build.source_files(version)),
        *(f"sources/{n}" for n in ("config.h", "model.h", "variables.h", "fmu.h")),
    }
    if version == 3:
        expected.add("sources/buildDescription.xml")
    assert expected <= names
    other = 3 if version == 2 else 2
    assert f"sources/fmi{other}.c" not in names


@pytest.mark.parametrize(
    ("symbol", "exported"),
    [
        ("DoStep", True),
        ("GetReal_or_Float64", True),
        ("odin_derivatives", False),
        ("odin_rk4_substep", False),
        ("fmu_do_step", False),
        ("model_get_real", False),
    ],
)
def test_only_fmi_entry_points_are_exported(plant_fmu: Path, symbol: str, exported: bool) -> None:
    md = fmpy.read_model_description(str(plant_fmu))
    prefix = "fmi2" if md.fmiVersion == "2.0" else "fmi3"
    if symbol == "GetReal_or_Float64":
        symbol = "fmi2GetReal" if prefix == "fmi2" else "fmi3GetFloat64"
    elif symbol == "DoStep":
        symbol = f"{prefix}DoStep"
    platform_dir = fmpy.platform if prefix == "fmi2" else fmpy.platform_tuple
    library = Path(unzipped(plant_fmu)) / "binaries" / platform_dir / "odin.so"
    lib = ctypes.CDLL(str(library))
    assert hasattr(lib, symbol) is exported


def test_model_descriptions_use_the_documented_sources() -> None:
    root2 = ET.parse(fmu_build.description_path(SRC, 2)).getroot()
    for kind in ("ModelExchange", "CoSimulation"):
        files = [f.get("name") for f in root2.find(kind).iter("File")]
        assert tuple(files) == fmu_build.source_files(2)
    build3 = ET.parse(fmu_build.description_path(SRC, 3, "buildDescription.xml")).getroot()
    files = [f.get("name") for f in build3.iter("SourceFile")]
    assert tuple(files) == fmu_build.source_files(3)


# ---------------------------------------------------------------------------- one interface


def test_config_h_agrees_with_fmu_variables() -> None:
    d = _config_defines()
    assert d["MODEL_IDENTIFIER"] == fv.MODEL_IDENTIFIER
    assert d["INSTANTIATION_TOKEN"] == f'"{fv.INSTANTIATION_TOKEN}"'
    assert int(d["MODEL_NX"]) == fv.N_STATES
    assert int(d["VR_TIME"]) == fv.VR_TIME
    blocks = {
        "VR_THRUST_CMD": fv.THRUST_CMD,
        "VR_EFFICIENCY": fv.EFFICIENCY,
        "VR_FAULT": fv.FAULT,
        "VR_ETA": fv.ETA,
        "VR_NU": fv.NU,
        "VR_THRUST": fv.THRUST,
        "VR_CURRENT": fv.CURRENT,
        "VR_ETA0": fv.ETA0,
        "VR_NU0": fv.NU0,
        "VR_DER_ETA": fv.DER_ETA,
        "VR_DER_NU": fv.DER_NU,
        "VR_THRUST_LAG": fv.THRUST_LAG,
        "VR_DER_THRUST_LAG": fv.DER_THRUST_LAG,
        "VR_CURRENT_NED": fv.CURRENT_NED,
    }
    for macro, vrs in blocks.items():
        assert int(d[macro]) == vrs[0], macro
        assert list(vrs) == list(range(vrs[0], vrs[0] + len(vrs))), macro
    assert int(d["VR_INTERNAL_STEP"]) == fv.PARAMETERS["internal_step"]
    assert int(d["VR_PARAM_FIRST"]) == fv.PARAMETERS["m"]
    assert int(d["VR_COUNT"]) == max(fv.VARIABLES.values()) + 1
    assert int(d["ODIN_N_PARAMS"]) == len(fv.PHYSICAL_PARAMETERS)


@pytest.mark.parametrize("path", GENERATED_FILES)
def test_checked_in_copies_are_the_rendering_for_odin(path: str) -> None:
    assert (SRC / path).read_text() == rendered_files(load_vehicle("odin"))[path]


def test_odins_parameter_values_are_sec2_in_value_reference_order() -> None:
    mapped = vehicle_parameter_values(load_vehicle("odin"))
    assert list(mapped) == list(fv.PHYSICAL_PARAMETERS)
    p = SEC2
    s = math.sin(math.pi / 4.0)
    expected = {
        "m": p.m, "r_G[3]": p.zG, "I_O[1,1]": p.inertia, "I_O[3,3]": p.inertia,
        "V": 4.0 / 3.0 * math.pi * p.r**3, "rho": p.rho, "g": p.g,
        "M_A[1,1]": p.added_mass, "M_A[4,4]": 0.0, "D_lin[1]": p.dt2, "D_lin[6]": p.d2,
        "D_quad[2]": p.dt1, "D_quad[5]": p.d1, "position[1,1]": p.Rz * s,
        "position[8,2]": p.R * s, "direction[5,3]": -1.0, "max_forward[1]": p.thrust_max,
        "max_reverse[8]": p.thrust_max, "tau[3]": p.thrust_tau, "I_idle[2]": p.I_idle,
        "k_I[7]": p.k_I, "I_stall[8]": p.I_stall,
    }  # fmt: skip
    for name, value in expected.items():
        assert_allclose(mapped[name], value, rtol=1e-15, atol=0.0, err_msg=name)


@pytest.mark.parametrize(
    ("odin", "value", "entries"),
    [
        ("thrust_max", 25.0, ("max_forward[1]", "max_reverse[8]")),
        ("thrust_tau", 0.05, ("tau[1]", "tau[8]")),
        ("zG", 0.07, ("r_G[3]",)),
        ("dt1", 120.0, ("D_quad[1]", "D_quad[3]")),
        ("d2", 200.0, ("D_lin[4]", "D_lin[6]")),
        ("k_I", 0.07, ("k_I[1]", "k_I[8]")),
    ],
)
def test_a_scenario_parameter_sets_its_generic_entries(odin, value, entries) -> None:
    mapped = vehicle_parameter_values(odin_with(**{odin: value}))
    for name in entries:
        assert mapped[name] == value, name


def test_config_h_pitch_limit_is_the_python_limit() -> None:
    d = _config_defines()
    degrees = float(d["ODIN_PITCH_LIMIT_DEG"])
    pi_literal = float(re.search(r"\(([\d.]+) / 180\.0\)", d["ODIN_PITCH_LIMIT_RAD"]).group(1))
    assert pi_literal == math.pi
    assert degrees * (pi_literal / 180.0) == PITCH_LIMIT_RAD
    assert math.radians(degrees) == PITCH_LIMIT_RAD


@pytest.mark.parametrize("version", [2, 3])
def test_model_description_agrees_with_fmu_variables(version: int) -> None:
    variables = _xml_variables(version)
    expected = dict(fv.VARIABLES)
    if version == 3:
        expected["time"] = fv.VR_TIME
    assert {n: int(a["valueReference"]) for n, a in variables.items()} == expected
    real = "Real" if version == 2 else "Float64"
    integer = "Integer" if version == 2 else "Int32"
    for name in fv.FAULT_NAMES:
        assert variables[name]["type"] == integer
        assert (variables[name]["min"], variables[name]["max"]) == ("0", "2")
    for name, attrs in variables.items():
        if name not in fv.FAULT_NAMES:
            assert attrs["type"] == real, name
    causality = {
        **dict.fromkeys(
            fv.THRUST_CMD_NAMES + fv.EFFICIENCY_NAMES + fv.FAULT_NAMES + fv.CURRENT_NED_NAMES,
            "input",
        ),
        **dict.fromkeys(fv.ETA_NAMES + fv.NU_NAMES + fv.THRUST_NAMES + fv.CURRENT_NAMES, "output"),
        **dict.fromkeys((*fv.ETA0_NAMES, *fv.NU0_NAMES, *fv.PARAMETERS), "parameter"),
    }
    for name, attrs in variables.items():
        assert attrs["causality"] == causality.get(
            name, "local" if name != "time" else "independent"
        )
    # derivatives point at their states
    for state, der in zip(fv.STATE_NAMES, (f"der({n})" for n in fv.STATE_NAMES), strict=True):
        ref = variables[der]["derivative"]
        if version == 3:
            assert int(ref) == fv.VARIABLES[state]
        else:
            assert list(variables)[int(ref) - 1] == state


@pytest.mark.parametrize("version", [2, 3])
def test_model_description_start_values(version: int) -> None:
    variables = _xml_variables(version)
    for name, value in vehicle_parameter_values(load_vehicle("odin")).items():
        assert float(variables[name]["start"]) == value, name
    d = _config_defines()
    assert float(variables["internal_step"]["start"]) == float(d["DEFAULT_INTERNAL_STEP"])
    for name in fv.THRUST_CMD_NAMES:
        assert float(variables[name]["start"]) == float(d["DEFAULT_THRUST_CMD"])
    for name in fv.EFFICIENCY_NAMES:
        assert float(variables[name]["start"]) == float(d["DEFAULT_EFFICIENCY"])
    for name in fv.FAULT_NAMES:
        assert int(variables[name]["start"]) == int(d["DEFAULT_FAULT"])
    for name in fv.ETA0_NAMES + fv.NU0_NAMES:
        assert float(variables[name]["start"]) == 0.0


@pytest.mark.parametrize("version", [2, 3])
def test_built_description_is_the_source_description(
    version: int, plant_fmu2: Path, plant_fmu3: Path
) -> None:
    path = plant_fmu2 if version == 2 else plant_fmu3
    with zipfile.ZipFile(path) as zf:
        packed = zf.read("modelDescription.xml")
    assert packed == (fmu_build.description_path(SRC, version)).read_bytes()
    md = fmpy.read_model_description(str(path))
    assert md.coSimulation.modelIdentifier == fv.MODEL_IDENTIFIER
    assert md.modelExchange.modelIdentifier == fv.MODEL_IDENTIFIER
    assert md.guid == fv.INSTANTIATION_TOKEN
    assert len(md.derivatives) == fv.N_STATES


def test_variable_name_lookup() -> None:
    assert fv.variable_name(fv.THRUST_CMD[2]) == "thrust_cmd[3]"
    assert fv.variable_name(fv.DER_NU[5]) == "der(nu[6])"
    assert fv.variable_name(fv.VR_TIME) == "time"
    with pytest.raises(KeyError):
        fv.variable_name(10_000)


# ---------------------------------------------------------------------------- build and cache


def test_ensure_fmu_reuses_the_cached_build(tmp_path: Path, plant_fmu2: Path) -> None:
    # a private copy of the session's cached FMU: the session cache is shared by the
    # test workers, whose builds come and go in it
    cache = tmp_path / "cache"
    cache.mkdir()
    digest = plant_fmu2.with_name(plant_fmu2.name + fmu_build.DIGEST_SUFFIX)
    for path in (plant_fmu2, digest):
        shutil.copy2(path, cache / path.name)
    cached = cache / plant_fmu2.name
    before = cached.stat().st_mtime_ns
    again = fmu_build.ensure_fmu(2, cache=cache, vehicle=load_vehicle("odin"))
    assert again == cached
    assert again.stat().st_mtime_ns == before
    assert sorted(p.name for p in cache.iterdir()) == sorted([cached.name, digest.name])


def test_concurrent_builds_leave_one_valid_fmu(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from concurrent.futures import ThreadPoolExecutor

    cache = tmp_path / "cache"
    builds = []
    build = fmu_build.build_fmu

    def counted_build(*args, **kwargs):
        builds.append(args)
        return build(*args, **kwargs)

    monkeypatch.setattr(fmu_build, "build_fmu", counted_build)
    with ThreadPoolExecutor(max_workers=2) as pool:
        paths = list(
            pool.map(
                lambda _: fmu_build.ensure_fmu(2, cache=cache, vehicle=load_vehicle("odin")),
                range(2),
            )
        )
    assert paths[0] == paths[1]
    assert len(builds) == 1  # the second waited on the build lock and found the FMU built
    # no partial files left: the FMU, its recorded digest and its build lock
    name = paths[0].name
    assert sorted(p.name for p in cache.iterdir()) == sorted(
        [name, name + fmu_build.DIGEST_SUFFIX, f".{name}{fmu_build.BUILD_LOCK_SUFFIX}"]
    )
    assert validate_fmu(str(paths[0])) == []


def test_cache_key_depends_on_version(plant_fmu2: Path, plant_fmu3: Path) -> None:
    assert plant_fmu2 != plant_fmu3
    assert plant_fmu2.parent == plant_fmu3.parent
    assert plant_fmu2.name.startswith("odin-fmi2-") and plant_fmu3.name.startswith("odin-fmi3-")


@pytest.mark.parametrize(
    ("env", "expected"),
    [
        ({"ODIN_FTC_CACHE_DIR": "{tmp}/override", "XDG_CACHE_HOME": "{tmp}/xdg"}, "override"),
        ({"XDG_CACHE_HOME": "{tmp}/xdg"}, "xdg/odin-ftc-cosim"),
        ({"HOME": "{tmp}/home"}, "home/.cache/odin-ftc-cosim"),
    ],
)
def test_cache_dir_follows_the_environment(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, env: dict[str, str], expected: str
) -> None:
    for name in ("ODIN_FTC_CACHE_DIR", "XDG_CACHE_HOME"):
        monkeypatch.delenv(name, raising=False)
    for name, value in env.items():
        monkeypatch.setenv(name, value.format(tmp=tmp_path))
    assert fmu_build.cache_dir() == tmp_path / expected


def test_build_refuses_to_overwrite_an_existing_file(tmp_path: Path) -> None:
    target = tmp_path / "mine.fmu"
    target.write_bytes(b"user data")
    with pytest.raises(UsageError, match="refusing to overwrite"):
        fmu_build.build_fmu(2, target, vehicle=load_vehicle("odin"))
    assert target.read_bytes() == b"user data"


def test_cli_refuses_to_overwrite_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "mine.fmu"
    target.write_bytes(b"user data")
    assert cli_main(["build-fmu", "--output", str(target)]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert target.read_bytes() == b"user data"


def test_cli_force_overwrites_with_a_valid_fmu(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "plant.fmu"
    target.write_bytes(b"old")
    assert cli_main(["build-fmu", "--fmi-version", "3", "--output", str(target), "--force"]) == 0
    assert capsys.readouterr().out.strip() == str(target)
    assert validate_fmu(str(target)) == []
    assert fmpy.read_model_description(str(target)).fmiVersion == "3.0"


def test_cli_prints_the_cached_fmu(
    monkeypatch: pytest.MonkeyPatch,
    fmu_cache: Path,
    plant_fmu2: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv("ODIN_FTC_CACHE_DIR", str(fmu_cache))
    assert cli_main(["build-fmu"]) == 0
    assert capsys.readouterr().out.strip() == str(plant_fmu2)


def test_unknown_fmi_version_is_refused() -> None:
    with pytest.raises(UsageError, match="fmi_version must be 2 or 3"):
        fmu_build.build_fmu(4, vehicle=load_vehicle("odin"))


def test_compiler_errors_are_reported(tmp_path: Path) -> None:
    broken = tmp_path / "src"
    shutil.copytree(SRC, broken)
    model_c = broken / "model" / "model.c"
    model_c.write_text(
        model_c.read_text() + "\nint odin_broken(void) { return undeclared_name; }\n"
    )
    with pytest.raises(FmuBuildError, match="building the FMU failed") as info:
        fmu_build.build_fmu(2, tmp_path / "out.fmu", sources=broken, vehicle=load_vehicle("odin"))
    assert "undeclared_name" in str(info.value)
    assert not (tmp_path / "out.fmu").exists()


def test_missing_source_is_reported(tmp_path: Path) -> None:
    partial = tmp_path / "src"
    shutil.copytree(SRC, partial)
    (partial / "fmi" / "fmu.c").unlink()
    with pytest.raises(FmuBuildError, match="fmu.c is missing"):
        fmu_build.build_fmu(2, tmp_path / "out.fmu", sources=partial, vehicle=load_vehicle("odin"))


@pytest.mark.parametrize(
    ("present", "expected"),
    [(("co_sim/_fmu_src", "fmu_src"), "co_sim/_fmu_src"), (("fmu_src",), "fmu_src"), ((), None)],
)
def test_sources_are_found_installed_first(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, present: tuple[str, ...], expected: str | None
) -> None:
    for directory in present:
        (tmp_path / directory).mkdir(parents=True)
        (tmp_path / directory / "model").mkdir()
        (tmp_path / directory / "model" / "config.h").write_text("/* */\n")
    (tmp_path / "co_sim" / "fmu").mkdir(parents=True, exist_ok=True)
    monkeypatch.setattr(fmu_build, "__file__", str(tmp_path / "co_sim" / "fmu" / "build.py"))
    if expected is None:
        with pytest.raises(FmuBuildError, match="sources were not found"):
            fmu_build.source_dir()
    else:
        assert fmu_build.source_dir() == tmp_path / expected


@pytest.mark.parametrize("version", [2, 3])
def test_benchmark_harness_compiles_and_runs(version: int) -> None:
    from co_sim.bench.fmu import bench_do_step, format_report

    result = bench_do_step(version, rounds=3, steps=20)
    for key in ("do_step_ns", "exchange_ns"):
        stats = result[key]
        assert 0.0 < stats["min"] <= stats["median"] <= stats["max"] < math.inf
    report = format_report(result, command="test")
    assert f"FMI {version} CS" in report and "median" in report
