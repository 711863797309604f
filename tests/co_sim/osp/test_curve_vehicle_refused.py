"""The controller FMU drives ideal thrusters only: every path through it refuses a curve vehicle.

A vehicle on measured thruster curves (SPEC sec. 10) needs ESC commands at its plant's
inputs; the controller FMU sends thrusts in N. libcosim, Ecos, SSP packages and the
exports all go through it, so each refuses such a vehicle up front (exit 2, nothing
written) instead of running a plant whose inputs it does not drive.
"""

import pytest

from co_sim.cli import main


@pytest.mark.parametrize(
    "argv",
    [
        ["export-controller", "--scenario", "bluerov2_t200_case1", "--output", "{out}/c.fmu"],
        ["export-system", "--scenario", "bluerov2_t200_case1", "--out", "{out}/osp"],
        ["export-system", "--format", "ssp", "bluerov2_t200_case2", "-o", "{out}/s.ssp"],
        ["run", "bluerov2_t200_case1", "--master", "libcosim", "--out", "{out}/run"],
    ],
    ids=["export-controller", "export-system-osp", "export-system-ssp", "run-libcosim"],
)
def test_a_curve_vehicle_is_refused_before_anything_is_written(tmp_path, capsys, argv):
    out = tmp_path / "out"
    out.mkdir()
    assert main([a.format(out=out) for a in argv]) == 2
    err = capsys.readouterr().err
    assert "vehicle 'bluerov2_heavy_t200' has measured thruster curves" in err
    assert "run it with the native master" in err
    assert "Traceback" not in err
    assert list(out.iterdir()) == []
