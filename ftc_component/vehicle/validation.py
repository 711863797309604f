"""Checks of a vehicle's quantities: finite shapes, unit directions, definite matrices."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigurationError

__all__ = [
    "UNIT_TOLERANCE",
    "DEFINITE_RTOL",
    "finite_array",
    "positive_number",
    "nonnegative_number",
    "nonnegative_array",
    "unit_vector",
    "inertia_matrix",
    "added_mass_matrix",
    "check_inertia_about_gravity_centre",
]

UNIT_TOLERANCE = 1e-9
"""Largest ``| |d| - 1 |`` accepted for a thruster direction ``d``.

Ten significant digits per component pass; a direction is used as given, never
normalised, so that column i of ``E`` is exactly ``[d_i; r_i x d_i]`` of the file.
"""

DEFINITE_RTOL = 1e-12
"""Relative eigenvalue floor of the definiteness and symmetry tests.

A matrix counts as positive definite when its smallest eigenvalue exceeds
``DEFINITE_RTOL`` times its largest, as positive semi-definite when its smallest
is at least ``-DEFINITE_RTOL`` times its largest, and as symmetric when
``|A - A^T| <= DEFINITE_RTOL max|A|`` entrywise.
"""


def _shape_text(shape: tuple[int, ...]) -> str:
    return "x".join(str(n) for n in shape) if len(shape) > 1 else f"{shape[0]} numbers"


def finite_array(value, *shapes: tuple[int, ...]) -> np.ndarray:
    """``value`` as a read-only float array of one of ``shapes``, every entry finite.

    Raises
    ------
    ConfigurationError
        If ``value`` is not numeric, has none of ``shapes``, or holds inf or NaN.
    """
    wanted = " or ".join(_shape_text(s) for s in shapes)
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        msg = f"must be {wanted}, got {value!r}"
        raise ConfigurationError(msg) from None
    if array.shape not in shapes:
        msg = f"must be {wanted}, got shape {array.shape}"
        raise ConfigurationError(msg)
    if not np.all(np.isfinite(array)):
        msg = f"must be finite, got {array.tolist()}"
        raise ConfigurationError(msg)
    array.setflags(write=False)
    return array


def _finite_number(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        msg = f"must be a number, got {value!r}"
        raise ConfigurationError(msg)
    number = float(value)
    if not math.isfinite(number):
        msg = f"must be finite, got {number!r}"
        raise ConfigurationError(msg)
    return number


def positive_number(value) -> float:
    """``value`` as a finite float > 0, or raise ``ConfigurationError``."""
    number = _finite_number(value)
    if number <= 0.0:
        msg = f"must be > 0, got {number!r}"
        raise ConfigurationError(msg)
    return number


def nonnegative_number(value) -> float:
    """``value`` as a finite float >= 0, or raise ``ConfigurationError``."""
    number = _finite_number(value)
    if number < 0.0:
        msg = f"must be >= 0, got {number!r}"
        raise ConfigurationError(msg)
    return number


def nonnegative_array(value, size: int) -> np.ndarray:
    """``value`` as ``size`` finite floats, each >= 0 (read-only)."""
    array = finite_array(value, (size,))
    negative = [i for i, x in enumerate(array.tolist()) if x < 0.0]
    if negative:
        listed = ", ".join(f"entry {i} = {array[i]!r}" for i in negative)
        msg = f"must be >= 0 entrywise, got {listed}"
        raise ConfigurationError(msg)
    return array


def unit_vector(value) -> np.ndarray:
    """``value`` as 3 finite floats of norm 1 within :data:`UNIT_TOLERANCE` (read-only)."""
    array = finite_array(value, (3,))
    norm = float(np.linalg.norm(array))
    if not abs(norm - 1.0) <= UNIT_TOLERANCE:
        if norm > 0.0:
            hint = "; normalised: [" + ", ".join(f"{x!r}" for x in (array / norm).tolist()) + "]"
        else:
            hint = ""
        msg = f"must be a unit vector (norm 1 within {UNIT_TOLERANCE:g}), got norm {norm!r}{hint}"
        raise ConfigurationError(msg)
    return array


def _symmetric(array: np.ndarray) -> np.ndarray:
    """``array`` (square) checked symmetric within :data:`DEFINITE_RTOL`, symmetrised."""
    scale = float(np.max(np.abs(array)))
    asymmetry = float(np.max(np.abs(array - array.T)))
    if asymmetry > DEFINITE_RTOL * scale:
        msg = f"must be symmetric, got largest |A - A^T| = {asymmetry:.3g}"
        raise ConfigurationError(msg)
    return 0.5 * (array + array.T)


def _eigenvalue_range(matrix: np.ndarray) -> tuple[float, float]:
    values = np.linalg.eigvalsh(matrix)
    return float(values[0]), float(values[-1])


def _square(value, size: int) -> np.ndarray:
    """A diagonal of ``size`` numbers, or a ``size`` x ``size`` matrix, as a symmetric matrix."""
    array = finite_array(value, (size,), (size, size))
    matrix = np.diag(array) if array.ndim == 1 else _symmetric(array)
    matrix.setflags(write=False)
    return matrix


def inertia_matrix(value) -> np.ndarray:
    """A 3x3 symmetric positive definite inertia tensor (kg m^2), read-only.

    ``value`` is either 3 numbers (the diagonal) or a 3x3 matrix.

    Raises
    ------
    ConfigurationError
        If the shape is wrong, an entry is not finite, or the matrix is not
        symmetric positive definite (:data:`DEFINITE_RTOL`).
    """
    matrix = _square(value, 3)
    low, high = _eigenvalue_range(matrix)
    if not low > DEFINITE_RTOL * max(high, 0.0) or high <= 0.0:
        msg = f"must be symmetric positive definite, got eigenvalues from {low:.6g} to {high:.6g}"
        raise ConfigurationError(msg)
    return matrix


def added_mass_matrix(value) -> np.ndarray:
    """A 6x6 symmetric positive semi-definite added-mass matrix ``M_A``, read-only.

    ``value`` is either 6 numbers (Fossen's ``-X_udot, ..., -N_rdot``, the
    diagonal) or a 6x6 matrix; units kg, kg m and kg m^2 by block.

    Raises
    ------
    ConfigurationError
        If the shape is wrong, an entry is not finite, or the matrix is not
        symmetric positive semi-definite (:data:`DEFINITE_RTOL`).
    """
    matrix = _square(value, 6)
    low, high = _eigenvalue_range(matrix)
    if low < -DEFINITE_RTOL * max(high, 0.0):
        msg = (
            "must be symmetric positive semi-definite, got smallest eigenvalue "
            f"{low:.6g} (largest {high:.6g})"
        )
        raise ConfigurationError(msg)
    return matrix


def check_inertia_about_gravity_centre(m: float, r_G: np.ndarray, I_O: np.ndarray) -> None:
    """Raise unless the inertia about the centre of gravity is positive definite.

    ``M_RB = [[m I3, -m S(r_G)], [m S(r_G), I_O]]`` is positive definite exactly
    when ``m > 0`` and its Schur complement ``I_O + m S(r_G)^2 = I_O - m (|r_G|^2
    I3 - r_G r_G^T)``, the inertia tensor about CG, is.
    """
    r = np.asarray(r_G, dtype=float)
    about_cg = np.asarray(I_O, dtype=float) - m * (float(r @ r) * np.eye(3) - np.outer(r, r))
    low, high = _eigenvalue_range(about_cg)
    if not low > DEFINITE_RTOL * max(high, 0.0) or high <= 0.0:
        msg = (
            "the inertia about the centre of gravity, I_O - m (|r_G|^2 I3 - r_G r_G^T), must be "
            f"positive definite (else M_RB is not), got eigenvalues from {low:.6g} to {high:.6g}"
        )
        raise ConfigurationError(msg)
