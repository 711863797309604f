"""Case 1 and Case 2 stay those of a recorded commit: positions to 1e-9 m.

The plant FMU's C model became Fossen's generic vehicle model (SPEC sec. 8),
which computes ODIN's M, C, D, G and E in another order of operations, so the
logs are no longer byte-identical to those of the digests below. The runs are
instead compared, for FMI 2 and FMI 3 on the native master and with
``--master libcosim``, by the true positions ``eta[1..3]`` at every tenth step
against those recorded from commit ``0ecefa9`` (the last one before the generic
model) in ``tests/data/case_positions.npz``, to 1e-9 m. The digest mask and its
test are kept for the other uses of the digests.

Former statement:

The digests below were recorded from commit ``1a7a66e`` (the last one before the
regrouping into rooms by job) with ``ftc-cosim run case1 case2 --no-figures`` for
FMI 2 and FMI 3 on the native master and with ``--master libcosim``. A log's
``run`` record carries the SHA-256 of the plant FMU (and of the controller FMU for
libcosim), which differs from build to build; the digest is taken over the file's
bytes with those 64-character hashes overwritten by as many zeros, so every other
byte (messages, chunk CRCs, index, summary) counts.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from blas_kernels import kernel_env, kernel_unavailable
from mcap.reader import make_reader
from numpy.testing import assert_allclose

from co_sim.cli import main as cli_main
from co_sim.log.reader import read_run_log

POSITIONS_RECORDED_AT = "0ecefa9"
"""The commit the reference positions come from (before the generic C model)."""

REFERENCE_POSITIONS = Path(__file__).parent / "data" / "case_positions.npz"
"""``<master>_fmi<version>_<case>``: eta[1..3] (m) at every tenth step; ``..._t``: times (s)."""

POSITION_ATOL_M = 1e-9


def _assert_positions_as_recorded(log: Path, key: str) -> None:
    steps = read_run_log(log).steps
    with np.load(REFERENCE_POSITIONS) as reference:
        expected, times = reference[key], reference[f"{key}_t"]
    assert_allclose(steps["t"][::10], times, rtol=0.0, atol=0.0)
    assert_allclose(steps["eta_true"][::10, :3], expected, rtol=0.0, atol=POSITION_ATOL_M)

RECORDED_AT = "1a7a66e"
"""The commit the digests come from."""

DIGESTS = {
    ("native", 2, "case1"): "6746e9b631e4f6ce6ec8469c297c1ff0dc42bb907db3085dae351027ffde44b3",
    ("native", 2, "case2"): "c6985bef6de1968d8d541ac451ce97fa1ec325c8166a6f918d605a2bdefe2d41",
    ("native", 3, "case1"): "bb4818272b2803a8f4d249cab5eb8576b9812df0341388379ddd55e99777d5a1",
    ("native", 3, "case2"): "07196eb387a5d9b06d25c6ab241b3cf01ca129030fd6b6a1ac3a2dfac9c28e5d",
    ("libcosim", 2, "case1"): "5d3cc2a1c68614e912ad6617cc1ee8a7c269adb78bf0aa17e6193c9ebd98d08f",
    ("libcosim", 2, "case2"): "dd542523c9e293dcfdbf7654f6e4e01bb43a6d797e7a26a78bd9bee7293faa0d",
}

_BUILD_HASH_KEYS = ("fmu_sha256", "controller_fmu_sha256")


def masked_log_digest(path: Path) -> str:
    """SHA-256 of a log's bytes with the build-dependent FMU hashes zeroed."""
    data = path.read_bytes()
    with path.open("rb") as stream:
        run = next(m for m in make_reader(stream).iter_metadata() if m.name == "run")
    for key in _BUILD_HASH_KEYS:
        value = run.metadata.get(key)
        if value not in (None, "", "null"):
            value = json.loads(value) if value.startswith('"') else value
            assert len(value) == 64, f"{key} is not a SHA-256 hex digest: {value!r}"
            assert data.count(value.encode()) == 1
            data = data.replace(value.encode(), b"0" * 64)
    return hashlib.sha256(data).hexdigest()


def _libcosim_available() -> bool:
    try:
        from co_sim.run.libcosim import load_libcosim

        load_libcosim()
    except Exception:  # noqa: BLE001 - any failure means the master is unavailable here
        return False
    return True


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_native_positions_equal_the_recorded_commit(fmu_env, tmp_path, fmi_version):
    out = tmp_path / f"fmi{fmi_version}"
    argv = ["run", "case1", "case2", "--fmi-version", str(fmi_version), "--no-figures"]
    assert cli_main([*argv, "--out", str(out)]) == 0
    for case in ("case1", "case2"):
        _assert_positions_as_recorded(out / case / "log.mcap", f"native_fmi{fmi_version}_{case}")


@pytest.mark.skipif(not _libcosim_available(), reason="libcosimpy is not usable here")
def test_libcosim_positions_equal_the_recorded_commit(fmu_env, tmp_path):
    out = tmp_path / "libcosim"
    argv = ["run", "case1", "case2", "--master", "libcosim", "--no-figures"]
    assert cli_main([*argv, "--out", str(out)]) == 0
    for case in ("case1", "case2"):
        _assert_positions_as_recorded(out / case / "log.mcap", f"libcosim_fmi2_{case}")


def test_the_mask_leaves_every_other_byte_counted(fmu_env, tmp_path):
    out = tmp_path / "one"
    assert cli_main(["run", "case1", "--duration", "1", "--no-figures", "--out", str(out)]) == 0
    log = out / "log.mcap"
    before = masked_log_digest(log)
    data = bytearray(log.read_bytes())
    data[len(data) // 2] ^= 0x01
    log.write_bytes(bytes(data))
    assert masked_log_digest(log) != before


# --- zero current: the step content as before currents ---------------------------------
STEP_CONTENT_RECORDED_AT = "d37f968"
"""The commit the step-content digests come from: main before ocean currents and the
integral term (issue 15), with the generic C model; log format 1."""

STEP_CONTENT_FIELDS = (
    "t", "eta_true", "nu_true", "eta_meas", "nu_meas", "x_d", "x_d_dot", "x_d_ddot",
    "thrust_cmd", "thrust", "current", "current_meas", "psi", "unallocated", "fault",
    "held_dofs", "saturated",
)  # fmt: skip
"""Every step field of log format 1: all but ``current_ned``, which format 2 added."""

STEP_CONTENT_DIGESTS = {
    "SkylakeX": {
        "case1": "dfa1084b3b4599ede55a305789559e40e723fcd1947b85598e94f0363dda2751",
        "case2": "ea6bea1d17db0d22067d47f0c52c23221adb4632d7f2ce1b347f67a13dfcf469",
    },
    "Haswell": {
        "case1": "33239896de2193e909ad5930914a8ec5d8cc3a56b144ebc5ef9172f645800668",
        "case2": "16bfb8db3059af2de4d0140144e2c46e0e50b95e3422d2a6c597cdb9e3357a02",
    },
}
"""Per OpenBLAS kernel: SHA-256 over each field's name and its values (little-endian
float64 or int64), in :data:`STEP_CONTENT_FIELDS` order; the same for FMI 2 and FMI 3.

The allocator's pseudoinverse comes from LAPACK, whose last bits depend on the kernel
OpenBLAS runs (co_sim/run/provenance.py): the two kernels' runs differ by at most
4.4e-16 in Case 2's true pose (m and rad). The ``SkylakeX`` digests are those recorded
at d37f968; the ``Haswell`` ones were computed from a checkout of d37f968 itself under
``OPENBLAS_CORETYPE=Haswell`` (on an AMD EPYC, where that checkout also reproduced the
``SkylakeX`` digests under ``OPENBLAS_CORETYPE=SkylakeX``)."""

STEP_CONTENT_BLAS_VERSION = "0.3.31.188.0"
"""The OpenBLAS release (numpy 2.4.6's) of the digests: another release's kernels need
not give the same bits."""


def step_content_digest(arrays) -> str:
    digest = hashlib.sha256()
    for name in STEP_CONTENT_FIELDS:
        values = np.ascontiguousarray(arrays[name])
        values = values.astype("<f8") if values.dtype.kind == "f" else values.astype("<i8")
        digest.update(name.encode())
        digest.update(values.tobytes())
    return digest.hexdigest()


_CHILD_DIGESTS = """
import json, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from test_log_digests import step_content_digest
from co_sim.run.master import simulate
from co_sim.scenario.spec import builtin_scenario
out = {}
for fmi_version, fmu in ((2, sys.argv[2]), (3, sys.argv[3])):
    for case in ("case1", "case2"):
        scenario = builtin_scenario(case)
        assert scenario.current.is_zero and not any(scenario.controller.ki)
        arrays = simulate(scenario, fmu_path=Path(fmu)).arrays
        assert not arrays["current_ned"].any()
        out[f"{fmi_version}-{case}"] = step_content_digest(arrays)
print(json.dumps(out))
"""


@pytest.mark.parametrize("kernel", sorted(STEP_CONTENT_DIGESTS))
def test_without_a_current_every_step_is_as_before_currents_bit_for_bit(
    plant_fmu2, plant_fmu3, kernel
):
    reason = kernel_unavailable(kernel, STEP_CONTENT_BLAS_VERSION)
    if reason is not None:
        pytest.skip(f"the digests are those of OpenBLAS's {kernel} kernel: {reason}")
    child = subprocess.run(
        [sys.executable, "-c", _CHILD_DIGESTS, str(Path(__file__).parent), plant_fmu2, plant_fmu3],
        env=kernel_env(kernel),
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    digests = json.loads(child.stdout)
    expected = {
        f"{version}-{case}": digest
        for version in (2, 3)
        for case, digest in STEP_CONTENT_DIGESTS[kernel].items()
    }
    assert digests == expected


def test_the_step_content_digest_sees_one_ulp():
    from co_sim.run.master import simulate
    from co_sim.scenario.spec import builtin_scenario

    arrays = simulate(builtin_scenario("case1"), plant="python", fmu_path=None).arrays
    before = step_content_digest(arrays)
    arrays["thrust"][1234, 5] = np.nextafter(arrays["thrust"][1234, 5], np.inf)
    assert step_content_digest(arrays) != before
