"""SSP packages as untrusted input: names that are paths, unchecked FMUs, bad members, bombs."""

from __future__ import annotations

import importlib.util
import io
import re
import shutil
import stat
import struct
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest
from lxml import etree
from masters import master_problem

from co_sim.osp import ssp_members
from co_sim.osp.ssp import (
    CONTROLLER_SOURCE,
    PLANT_SOURCE,
    SYSTEM_STRUCTURE_FILE,
    SspError,
    export_ssp,
    parameter_set_files,
)
from co_sim.osp.ssp_members import MAX_DOCUMENT_BYTES, MAX_FMU_BYTES, MAX_PACKAGE_BYTES
from co_sim.osp.ssp_read import check_ssp, read_ssp
from co_sim.scenario.spec import FaultEvent, builtin_scenario

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("pythonfmu") is None,
    reason="pythonfmu (the 'osp' extra) is not installed",
)

SET = "short"
"""The package's one parameter set: Case 1 for 50 ms with a fault at 20 ms."""
VARIANT = f"{SET}.ssd"
FILES = parameter_set_files(SET)
OUTSIDE = "../../x/outside.fmu"
"""A source that climbs out of the run's unpacked package (``TMP/odin-ssp-run-*/package``)
to ``TMP/x/outside.fmu``."""
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"


def _masters(*names):
    return [
        pytest.param(m, marks=pytest.mark.skipif(master_problem(m) is not None, reason=m))
        for m in names
    ]


@pytest.fixture(scope="module")
def package(tmp_path_factory, plant_fmu2) -> Path:
    fault = FaultEvent(thruster=1, time_s=0.02).model_dump(mode="json")
    scenario = builtin_scenario("case1").with_overrides(name=SET, duration_s=0.05, faults=[fault])
    out = tmp_path_factory.mktemp("hostile-ssp") / "good.ssp"
    return export_ssp([scenario], out, plant_fmu=plant_fmu2).path


@pytest.fixture
def run_tmp(tmp_path, monkeypatch) -> Path:
    """The temporary directory runs unpack into (``tempfile``'s), so a test knows it."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    return tmp


def _members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {info.filename: z.read(info) for info in z.infolist()}


def _write(path: Path, entries) -> Path:
    """A zip of ``entries``: ``(name or ZipInfo, bytes)``, deflated unless a ZipInfo says."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries:
            z.writestr(name, data)
    return path


def _edited(package: Path, target: Path, edits=None, extra=()) -> Path:
    """``package`` with members replaced (``edits``: name to bytes or ``bytes -> bytes``)
    and ``extra`` entries appended."""
    edits = edits or {}
    entries = []
    for name, data in _members(package).items():
        edit = edits.get(name)
        if edit is not None:
            data = edit(data) if callable(edit) else edit
        entries.append((name, data))
    return _write(target, [*entries, *extra])


def _add_component(name: str, source: str = PLANT_SOURCE):
    """An ``.ssd`` edit: one more component, ``name`` of FMU ``source``."""

    def edit(data: bytes) -> bytes:
        root = etree.fromstring(data)
        elements = root.find(f"{SSD}System/{SSD}Elements")
        etree.SubElement(
            elements,
            f"{SSD}Component",
            {"name": name, "source": source, "type": "application/x-fmu-sharedlibrary"},
        )
        return etree.tostring(root, xml_declaration=True, encoding="UTF-8")

    return edit


def _set_source(component: str, source: str):
    def edit(data: bytes) -> bytes:
        root = etree.fromstring(data)
        for element in root.iter(f"{SSD}Component"):
            if element.get("name") == component:
                element.set("source", source)
        return etree.tostring(root, xml_declaration=True, encoding="UTF-8")

    return edit


def _replace(old: bytes, new: bytes):
    def edit(data: bytes) -> bytes:
        assert old in data
        return data.replace(old, new)

    return edit


def _user_dir(tmp_path: Path) -> Path:
    victim = tmp_path / "user-data"
    victim.mkdir()
    (victim / "thesis.tex").write_text("years of work\n")
    return victim


def _intact(victim: Path) -> bool:
    return sorted(p.name for p in victim.iterdir()) == ["thesis.tex"]


def _climbing(path: Path) -> str:
    """A component name that, joined to any directory, points at ``path``."""
    return "/" + "../" * 32 + str(path).lstrip("/")


def _ftc_cosim() -> str:
    script = Path(sys.executable).with_name("ftc-cosim")
    return str(script) if script.exists() else shutil.which("ftc-cosim")


# --- item 2: a component name is a name, never a path --------------------------------


@pytest.mark.parametrize(
    "name",
    ["/../../x", "../x", "a/b", "a\\b", "..", ".", "-x", "a" * 101, "ctl\n"],
    ids=["climbing", "parent", "slash", "backslash", "dotdot", "dot", "dash", "long", "newline"],
)
def test_a_component_name_that_is_no_plain_name_is_refused(package, tmp_path, name):
    edit = _add_component(name)
    hostile = _edited(package, tmp_path / "p.ssp", {SYSTEM_STRUCTURE_FILE: edit, VARIANT: edit})
    with pytest.raises(SspError, match=rf"component name {re.escape(repr(name))} is not a plain"):
        read_ssp(hostile)


def _path_packages(package: Path, tmp_path: Path, victim: Path, marker: Path):
    """Two hostile packages: both variants hold a component climbing to ``victim`` (the
    run would extract into it, then delete it); only ``SystemStructure.ssd`` holds one
    climbing to ``marker`` (the run would extract there and fail)."""
    both = _add_component(_climbing(victim))
    deleting = _edited(
        package, tmp_path / "deleting.ssp", {SYSTEM_STRUCTURE_FILE: both, VARIANT: both}
    )
    only_default = {SYSTEM_STRUCTURE_FILE: _add_component(_climbing(marker))}
    leaving = _edited(package, tmp_path / "leaving.ssp", only_default)
    return {"deleting": deleting, "leaving": leaving}


@pytest.mark.parametrize("kind", ["deleting", "leaving"])
def test_a_component_named_like_a_path_touches_nothing_outside_the_run(
    package, tmp_path, run_tmp, kind
):
    from co_sim.run.ssp import simulate_ssp

    victim, marker = _user_dir(tmp_path), tmp_path / "marker"
    hostile = _path_packages(package, tmp_path, victim, marker)[kind]
    with pytest.raises(SspError, match=r"component name '/\.\./\.\./.*' is not a plain name"):
        simulate_ssp(hostile, master="fmpy")
    assert _intact(victim)
    assert not marker.exists()
    assert list(run_tmp.iterdir()) == []


@pytest.mark.parametrize("kind", ["deleting", "leaving"])
def test_the_installed_cli_refuses_a_component_named_like_a_path(package, tmp_path, kind):
    victim, marker = _user_dir(tmp_path), tmp_path / "marker"
    hostile = _path_packages(package, tmp_path, victim, marker)[kind]
    out = tmp_path / "run"
    argv = [_ftc_cosim(), "run", str(hostile), "--master", "fmpy", "--no-figures"]
    argv += ["--out", str(out)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert re.search(r"component name '/\.\./\.\./.*' is not a plain name", done.stderr)
    assert _intact(victim)
    assert not marker.exists()
    assert not (out / "log.mcap").exists()


# --- item 3: every master runs the FMUs that were checked, from inside the package --------


@pytest.fixture
def outside_fmu(run_tmp, plant_fmu2) -> Path:
    """A loadable FMU where :data:`OUTSIDE` leads from a run's unpacked package."""
    outside = run_tmp / "x" / "outside.fmu"
    outside.parent.mkdir()
    shutil.copyfile(plant_fmu2, outside)
    return outside


def test_fmpy_runs_the_checked_variant_not_system_structure(
    package, tmp_path, outside_fmu, monkeypatch
):
    """``SystemStructure.ssd`` points the plant outside; the set's variant, the one
    checked, does not: fmpy must load the checked members only."""
    import fmpy

    from co_sim.run.ssp import simulate_ssp

    loaded = []
    real = fmpy.read_model_description

    def spy(filename, *args, **kwargs):
        loaded.append(Path(str(filename)).resolve())
        return real(filename, *args, **kwargs)

    monkeypatch.setattr(fmpy, "read_model_description", spy)
    hostile = _edited(
        package, tmp_path / "p.ssp", {SYSTEM_STRUCTURE_FILE: _set_source("odin", OUTSIDE)}
    )
    result = simulate_ssp(hostile, parameter_set=SET, master="fmpy")
    assert result.status == "completed"
    assert outside_fmu.resolve() not in loaded
    run_dirs = [p for p in loaded if "odin-ssp-run-" in str(p)]
    assert sorted(p.name for p in run_dirs) == ["odin_ftc_controller.fmu", "odin_plant.fmu"]
    assert all(p.parent.name == "resources" and p.parents[1].name == "package" for p in run_dirs)


@pytest.mark.parametrize("master", _masters("fmpy", "libcosim", "ecos"))
def test_no_master_loads_a_member_that_climbs_out_of_the_package(
    package, tmp_path, outside_fmu, master
):
    """A member named ``../../x/outside.fmu`` and both variants pointing at it: the
    check read the member's bytes, but the masters would load the file outside."""
    from co_sim.run.ssp import simulate_ssp

    edit = _set_source("odin", OUTSIDE)
    plant = _members(package)[PLANT_SOURCE]
    hostile = _edited(
        package,
        tmp_path / "p.ssp",
        {SYSTEM_STRUCTURE_FILE: edit, VARIANT: edit},
        extra=[(OUTSIDE, plant)],
    )
    with pytest.raises(SspError, match=r"member '\.\./\.\./x/outside\.fmu' is refused"):
        simulate_ssp(hostile, master=master)
    assert sorted(p.name for p in outside_fmu.parents[1].iterdir()) == ["x"]


@pytest.mark.parametrize(
    ("member", "edit", "match"),
    [
        (
            FILES["faults"],
            _replace(b'"value": 1', b'"value": 0'),
            r"faults\.json does not hold the fault events of scenario 'short'",
        ),
        (
            VARIANT,
            _replace(b'<ecos:integer value="1"/>', b'<ecos:integer value="0"/>'),
            r"the Ecos scenario annotation does not apply the fault events",
        ),
    ],
    ids=["libcosim-faults-file", "ecos-annotation"],
)
def test_the_fault_schedule_each_master_reads_is_checked(package, tmp_path, member, edit, match):
    hostile = _edited(package, tmp_path / "p.ssp", {member: edit})
    with pytest.raises(SspError, match=match):
        check_ssp(read_ssp(hostile), SET)


# --- item 4: bad members are refused naming them, never a traceback ------------------------


def _symlink(name: str, target: bytes):
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return info, target


def _scenario_symlink(package: Path, target: Path) -> Path:
    entries = [(n, d) for n, d in _members(package).items() if n != FILES["scenario"]]
    return _write(target, [*entries, _symlink(FILES["scenario"], b"/etc/passwd")])


def _bad_member(package: Path, target: Path, kind: str) -> Path:
    if kind == "symlink":
        return _scenario_symlink(package, target)
    edits = {
        "not-utf8": {FILES["scenario"]: b'{"name": "\xff\xfe"}'},
        "not-json": {FILES["scenario"]: b'{"name": '},
        "delay": {
            SYSTEM_STRUCTURE_FILE: _replace(b'commandDelaySteps="1"', b'commandDelaySteps="one"'),
            VARIANT: _replace(b'commandDelaySteps="1"', b'commandDelaySteps="one"'),
        },
        "fault-time": {
            SYSTEM_STRUCTURE_FILE: _replace(b'time="0.02"', b'time="soon"'),
            VARIANT: _replace(b'time="0.02"', b'time="soon"'),
        },
        "fault-value": {
            SYSTEM_STRUCTURE_FILE: _replace(b'Integer" value="1"', b'Integer" value="x"'),
            VARIANT: _replace(b'Integer" value="1"', b'Integer" value="x"'),
        },
        "base-step": {
            SYSTEM_STRUCTURE_FILE: _replace(b'baseStepSize="0.01"', b'baseStepSize="fast"'),
            VARIANT: _replace(b'baseStepSize="0.01"', b'baseStepSize="fast"'),
        },
    }[kind]
    return _edited(package, target, edits)


BAD_MEMBERS = {
    "symlink": r"resources/short/scenario\.json is a symbolic link",
    "not-utf8": r"resources/short/scenario\.json is not UTF-8 text",
    "not-json": r"resources/short/scenario\.json is not valid JSON",
    "delay": r"SystemStructure\.ssd: commandDelaySteps 'one' is not an integer",
    "fault-time": r"SystemStructure\.ssd: fault event time 'soon' is not a number",
    "fault-value": r"SystemStructure\.ssd: fault event value 'x' is not an integer",
    "base-step": r"SystemStructure\.ssd: baseStepSize 'fast' is not a number",
}


@pytest.mark.parametrize(("kind", "match"), BAD_MEMBERS.items(), ids=list(BAD_MEMBERS))
def test_a_bad_member_exits_2_naming_it(package, tmp_path, capsys, kind, match):
    from co_sim.cli import main

    hostile = _bad_member(package, tmp_path / "p.ssp", kind)
    out = tmp_path / "run"
    assert main(["run", str(hostile), "--master", "fmpy", "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert re.search(match, err), err
    assert not (out / "log.mcap").exists()


# --- item 5: zip bombs ---------------------------------------------------------------------


def _padded_scenario(package: Path, size: int) -> bytes:
    """The package's scenario.json followed by spaces up to ``size`` bytes: valid JSON,
    a few kB deflated."""
    data = _members(package)[FILES["scenario"]]
    return data + b" " * (size - len(data))


def test_a_member_declaring_more_than_the_bound_is_refused_unread(package, tmp_path):
    """The real bound against the zip header: the member is refused before it is read."""
    bomb = _padded_scenario(package, MAX_DOCUMENT_BYTES + 1)
    hostile = _edited(package, tmp_path / "p.ssp", {FILES["scenario"]: bomb})
    assert hostile.stat().st_size < 2 * package.stat().st_size
    with pytest.raises(
        SspError, match=rf"scenario\.json declares {MAX_DOCUMENT_BYTES + 1} bytes, more than"
    ):
        check_ssp(read_ssp(hostile), SET)


def _lie_about_size(path: Path, member: str, declared: int) -> None:
    """Patch the central directory (and local header) of ``member`` to declare
    ``declared`` bytes inflated: the zip then lies about what it holds."""
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as z:
        info = z.getinfo(member)
    struct.pack_into("<I", data, info.header_offset + 22, declared)  # local header
    start = 0
    while True:  # the central entry of this member: its name follows the 46-byte header
        central = data.find(b"PK\x01\x02", start)
        name_len = struct.unpack_from("<H", data, central + 28)[0]
        if data[central + 46 : central + 46 + name_len] == member.encode():
            break
        start = central + 4
    struct.pack_into("<I", data, central + 24, declared)
    path.write_bytes(bytes(data))


def test_a_member_inflating_past_what_its_header_declares_is_refused(package, tmp_path):
    """Headers can lie: the header says a few kB, the bytes inflate past the real bound.
    What is actually inflated is counted: reading stops at the declared size, and the
    member is refused as corrupt, naming it."""
    bomb = _padded_scenario(package, MAX_DOCUMENT_BYTES + 1)
    hostile = _edited(package, tmp_path / "p.ssp", {FILES["scenario"]: bomb})
    _lie_about_size(hostile, FILES["scenario"], 4096)
    with zipfile.ZipFile(hostile) as z:
        assert z.getinfo(FILES["scenario"]).file_size == 4096
    with pytest.raises(SspError, match=r"scenario\.json is corrupt or unreadable"):
        check_ssp(read_ssp(hostile), SET)


def test_the_read_count_is_checked_whatever_the_zip_layer_returns(package, monkeypatch):
    """The bytes actually read are counted against the bound and the declared size,
    not only the header's size: a zip layer returning more than the header declares
    (simulated: this one appends 100 bytes) is caught either way."""
    with ssp_members.PackageReader(package) as reader:
        size = reader.info(FILES["scenario"]).file_size
        real_open = reader._zip.open

        def generous_open(info, *args, **kwargs):
            f = real_open(info, *args, **kwargs)
            data = f.read() + b" " * 100  # more than the header declares
            return io.BytesIO(data)

        monkeypatch.setattr(reader._zip, "open", generous_open)
        with pytest.raises(SspError, match=r"inflates to more than the \d+ bytes"):
            reader.read(FILES["scenario"], limit=size + 10)
        with pytest.raises(SspError, match=rf"holds {size + 100} bytes, its header declares"):
            reader.read(FILES["scenario"], limit=size + 1000)


def _fmu_with_pad(fmu: bytes, size: int) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(fmu)) as src, zipfile.ZipFile(buffer, "w") as dst:
        for info in src.infolist():
            dst.writestr(info, src.read(info))
        dst.writestr(
            zipfile.ZipInfo("resources/pad.bin"), b"\0" * size, compress_type=zipfile.ZIP_DEFLATED
        )
    return buffer.getvalue()


def test_an_fmu_that_unpacks_past_the_bound_is_refused_before_any_master_unpacks_it(
    package, tmp_path, run_tmp
):
    from co_sim.run.ssp import simulate_ssp

    fmu = _fmu_with_pad(_members(package)[PLANT_SOURCE], MAX_FMU_BYTES)
    assert len(fmu) < MAX_FMU_BYTES // 100
    hostile = _edited(package, tmp_path / "p.ssp", {PLANT_SOURCE: fmu})
    with pytest.raises(SspError, match=r"odin_plant\.fmu: its entries declare more than"):
        simulate_ssp(hostile, master="fmpy")
    assert list(run_tmp.iterdir()) == []


def test_many_variants_declaring_more_than_the_package_bound_are_refused_unparsed(
    package, tmp_path, monkeypatch
):
    """Each ``.ssd`` below the member bound, all together past the package's bound."""
    count = MAX_PACKAGE_BYTES // MAX_DOCUMENT_BYTES + 1
    ssd = _members(package)[VARIANT]
    parsed = []
    monkeypatch.setattr(etree, "fromstring", lambda *a, **k: parsed.append(1))
    pad = b"<!--" + b" " * (MAX_DOCUMENT_BYTES - len(ssd) - 8) + b"-->"
    extra = [
        (f"pad{i}.ssd", ssd.replace(b'name="short"', f'name="pad{i}"'.encode()) + pad)
        for i in range(count)
    ]
    hostile = _edited(package, tmp_path / "p.ssp", extra=extra)
    with pytest.raises(SspError, match=rf"its {count + 2} \.ssd files declare \d+ bytes, more"):
        read_ssp(hostile)
    assert parsed == []


def test_a_run_unpacks_only_the_members_it_uses(package, tmp_path, run_tmp, monkeypatch):
    import co_sim.run.ssp as run_ssp

    seen = []
    real = run_ssp._run

    def spy(checked, master, unpacked, *args):
        files = [p for p in unpacked.rglob("*") if p.is_file()]
        seen.extend(str(p.relative_to(unpacked)) for p in files)
        return real(checked, master, unpacked, *args)

    monkeypatch.setattr(run_ssp, "_run", spy)
    junk = [("resources/junk.bin", b"\0" * 2**20), ("case9.json", b"{}")]
    hostile = _edited(package, tmp_path / "p.ssp", extra=junk)
    assert run_ssp.simulate_ssp(hostile, master="fmpy").status == "completed"
    used = [VARIANT, PLANT_SOURCE, CONTROLLER_SOURCE]
    used += [FILES["odin"], FILES["controller"], FILES["faults"]]
    assert sorted(seen) == sorted(used)


# --- item 11 and --live: every option a package run cannot honour is refused ----------------


REFUSED = {
    "--seed 0": r"--seed change a scenario",
    "--seed 3": r"--seed change a scenario",
    "--allocator pinv": r"--allocator change a scenario",
    "--duration 1": r"--duration change a scenario",
    "--period 0.02": r"--period change a scenario",
    "--fault-belief detector": r"--fault-belief change a scenario",
    "--vehicle bluerov2_heavy": r"--vehicle change a scenario",
    "--ki 0.1": r"--ki change a scenario",
    "--plant python": r"--plant python: an SSP package runs the FMI 2\.0 plant FMU it holds",
    "--fmi-version 3": r"--fmi-version 3: an SSP package runs the FMI 2\.0 plant FMU",
    "--port 9000": r"--port 9000: an SSP package .* serves no live view",
    "--pace 0": r"--pace 0\.0: an SSP package .* serves no live view",
    "--live": r"--live serves the native master's run; an SSP package runs in libcosim",
}
HONOURED = {"help", "scenarios", "out", "master", "parameter_set", "no_figures", "force", "strict"}
"""The options of ``run`` a package run honours; every other one is in :data:`REFUSED`.
(``--strict``: the authority check runs on the parameter set's scenario as on any.)"""


def test_every_run_option_is_honoured_or_refused_for_a_package():
    import argparse

    from co_sim.cli import run as cli_run

    parser = argparse.ArgumentParser()
    cli_run.configure(parser)
    refused = {argv.split()[0] for argv in REFUSED}
    for action in parser._actions:
        options = set(action.option_strings)
        assert action.dest in HONOURED or options & refused, action.dest


@pytest.mark.parametrize(("extra", "match"), REFUSED.items(), ids=list(REFUSED))
def test_run_refuses_an_option_a_package_cannot_honour(package, tmp_path, capsys, extra, match):
    from co_sim.cli import main

    out = tmp_path / "refused"
    argv = ["run", str(package), *extra.split(), "--no-figures", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert re.search(match, err), err
    assert "live view on" not in err
    assert not out.exists()
