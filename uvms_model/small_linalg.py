"""inv, solve and eigh of the tiny matrices of one control or plant step, without np.linalg's
Python wrappers.

At 6x6..9x9 np.linalg.inv, solve and eigh spend more time in their wrappers (type and shape
checks, an errstate context per call) than in LAPACK: measured on a loaded 2-core machine, inv
of a 9x9 18 µs against 4 µs for the same gufunc called directly, eigh of a 6x6 8.5 against 4.2.
These functions call those very gufuncs (numpy.linalg._umath_linalg, what np.linalg calls:
the same LAPACK routines, bit-identical results) on float64 arrays and raise LinAlgError when
the result holds a NaN, which is how the gufuncs report a singular matrix or no convergence (the
case in which np.linalg raises; the gufunc's RuntimeWarning is left to the caller's errstate).
Without that private module (another numpy than constraints.txt pins) they are np.linalg's.
"""

from __future__ import annotations

import math

import numpy as np

try:
    from numpy.linalg import _umath_linalg as _gufuncs
except ImportError:  # pragma: no cover - numpy without the module: the public functions
    _gufuncs = None


def _checked(result: np.ndarray, what: str) -> np.ndarray:
    if math.isnan(result.sum()):
        raise np.linalg.LinAlgError(f"{what}: singular matrix or no convergence")
    return result


def inv(A: np.ndarray) -> np.ndarray:
    """A⁻¹ of a square float64 A (n, n) (np.linalg.inv)."""
    if _gufuncs is None:  # pragma: no cover
        return np.linalg.inv(A)
    return _checked(_gufuncs.inv(A, signature="d->d"), "inv")


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b for a square float64 A (n, n) and b (n,) (np.linalg.solve)."""
    if _gufuncs is None:  # pragma: no cover
        return np.linalg.solve(A, b)
    return _checked(_gufuncs.solve1(A, b, signature="dd->d"), "solve")


def eigh(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (n,) ascending and eigenvectors (n, n) as columns of a symmetric float64 A
    (n, n), its lower triangle read (np.linalg.eigh)."""
    if _gufuncs is None:  # pragma: no cover
        return np.linalg.eigh(A)
    values, vectors = _gufuncs.eigh_lo(A, signature="d->dd")
    _checked(values, "eigh")
    return values, vectors
