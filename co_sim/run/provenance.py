"""What a run's bits depend on beyond its inputs: the linear-algebra build numpy runs on.

A run is reproducible bit for bit on one machine. Across machines one more thing
counts: numpy's LAPACK (the SVD behind the allocators' pseudoinverse, the solves of
the generic vehicle's fast step) runs on BLAS kernels that OpenBLAS chooses for the
CPU at start-up (``Haswell``, ``SkylakeX``, ``Zen``, ...), and different kernels sum
in different orders, so a pseudoinverse can differ in its last bits. The small
matrix products and the element-wise arithmetic of the control step do not depend
on the kernel (measured: 3x3 to 30x30 products are the same under ``Haswell`` and
``SkylakeX``; SVD, solve, inv, lstsq, Cholesky, QR and eigh are not). The ``run``
record therefore names the build (:func:`linear_algebra_build`), and a replay on
another build says so before it compares (:func:`linear_algebra_note`).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.log.schemas import LINEAR_ALGEBRA_KEY

__all__ = [
    "LINEAR_ALGEBRA_KEY",
    "linear_algebra_build",
    "describe_linear_algebra",
    "linear_algebra_note",
]


def _numpy_blas(libraries: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The BLAS library numpy itself loaded, of those threadpoolctl found.

    numpy's wheels carry their OpenBLAS in ``numpy.libs`` (or ``numpy/.libs``); scipy's,
    when scipy is loaded too, lies beside it in ``scipy.libs``. A numpy linked against
    a system BLAS has none there: the first BLAS library found is then taken.
    """
    blas = [lib for lib in libraries if lib.get("user_api") == "blas"]
    numpy_dir = Path(np.__file__).resolve().parent
    own = (numpy_dir, numpy_dir.parent / "numpy.libs")
    for lib in blas:
        path = Path(str(lib.get("filepath", ""))).resolve()
        if any(directory in path.parents for directory in own):
            return lib
    return blas[0] if blas else None


def linear_algebra_build() -> dict[str, str | None]:
    """numpy's version and its BLAS library: name, version and the kernel chosen here.

    Read once per process (OpenBLAS picks its kernel when it is loaded; reading the
    loaded libraries takes about 0.5 ms), a new dict each call.

    Returns
    -------
    dict
        ``numpy`` (version), ``blas`` (threadpoolctl's ``internal_api``, e.g.
        ``openblas``; None when none is found), ``blas_version`` and ``blas_kernel``
        (OpenBLAS's ``architecture``, e.g. ``Haswell``; None where the library does not
        say).
    """
    return dict(_read_build())


@functools.cache
def _read_build() -> dict[str, str | None]:
    # threadpoolctl reads each loaded BLAS library's own report (OpenBLAS's core name,
    # MKL's version) through its C API; importing it costs about 2 ms.
    from threadpoolctl import threadpool_info

    lib = _numpy_blas(threadpool_info())
    return {
        "numpy": np.__version__,
        "blas": None if lib is None else lib.get("internal_api"),
        "blas_version": None if lib is None else lib.get("version"),
        "blas_kernel": None if lib is None else lib.get("architecture"),
    }


def describe_linear_algebra(build: dict[str, Any]) -> str:
    """``numpy 2.4.6 on openblas 0.3.31 (kernel Haswell)``: a build in words."""
    text = f"numpy {build.get('numpy')}"
    if build.get("blas"):
        text += f" on {build['blas']} {build.get('blas_version') or ''}".rstrip()
        if build.get("blas_kernel"):
            text += f" (kernel {build['blas_kernel']})"
    return text


def linear_algebra_note(logged: Any, here: dict[str, Any] | None = None) -> str | None:
    """Why a bit-for-bit comparison with a log may fail on this build; None if it need not.

    Parameters
    ----------
    logged : dict or None
        The log's ``run`` record entry (:data:`LINEAR_ALGEBRA_KEY`); None or not a dict
        for a log written before the key existed (no note: nothing to compare).
    here : dict, optional
        This process's build; :func:`linear_algebra_build` by default.
    """
    if not isinstance(logged, dict):
        return None
    here = linear_algebra_build() if here is None else here
    keys = ("numpy", "blas", "blas_version", "blas_kernel")
    if all(logged.get(key) == here.get(key) for key in keys):
        return None
    note = (
        f"log written with {describe_linear_algebra(logged)}, replaying with "
        f"{describe_linear_algebra(here)}: LAPACK's results (the allocator's pseudoinverse) "
        "can differ in the last bits between builds and kernels, so a bit-for-bit comparison "
        "can fail"
    )
    same_library = all(logged.get(key) == here.get(key) for key in keys[:3])
    if same_library and here.get("blas") == "openblas" and logged.get("blas_kernel"):
        note += (
            f"; OPENBLAS_CORETYPE={logged['blas_kernel']} selects the log's kernel where "
            "this CPU can run it"
        )
    return note
