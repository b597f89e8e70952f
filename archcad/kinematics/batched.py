"""Rank decisions of many small dense matrices at once, by the rule of :func:`count_dof`.

A topology search counts the mobility of thousands of modules, each a dense J_v of
some tens of rows and columns: one LAPACK call per matrix costs far less than the
Python around it. :func:`stacked_nullities` takes a stack of equally shaped
matrices, computes all their singular values in one call and applies the dense rank
rule of :func:`archcad.kinematics.rank.null_space` (singular values at or below
``tol`` are zero; a decision is *clear* unless a singular value lies within a factor
``band`` of ``tol``, what :attr:`NullSpace.ambiguous` flags). A caller that must
agree with :func:`count_dof` exactly recounts the unclear ones with it.
"""

from __future__ import annotations

import numpy as np

from archcad.tolerances import RANK_BAND, RANK_TOL

__all__ = ["stacked_nullities"]


def stacked_nullities(
    matrices: np.ndarray, tol: float = RANK_TOL, band: float = RANK_BAND
) -> tuple[np.ndarray, np.ndarray]:
    """(B,) int nullity (columns minus rank) and (B,) bool clear-cut flag of a (B, m, n) stack.

    A matrix whose singular values could not be computed (non-finite entries, or
    LAPACK not converging for the stack) is reported unclear with nullity -1.
    """
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol}")
    matrices = np.asarray(matrices, dtype=float)
    if matrices.ndim != 3:
        raise ValueError(f"matrices must be a (B, m, n) stack, got shape {matrices.shape}")
    count, m, n = matrices.shape
    nullity = np.full(count, -1, dtype=np.int64)
    clear = np.zeros(count, dtype=bool)
    if count == 0:
        return nullity, clear
    if m == 0 or n == 0:
        nullity[:] = n
        clear[:] = True
        return nullity, clear
    finite = np.isfinite(matrices).all(axis=(1, 2))
    if not finite.any():
        return nullity, clear
    try:
        sigma = np.linalg.svd(matrices[finite], compute_uv=False)
    except np.linalg.LinAlgError:  # one matrix of the stack did not converge: let the caller recount all
        return nullity, clear
    kept_mask = sigma > tol
    rank = kept_mask.sum(axis=1)
    kept = np.where(kept_mask, sigma, np.inf).min(axis=1)
    dropped = np.where(kept_mask, 0.0, sigma).max(axis=1)  # padding zeros (n > m) are dropped too
    nullity[finite] = n - rank
    clear[finite] = (kept >= tol * band) & (dropped <= tol / band) & np.isfinite(sigma).all(axis=1)
    return nullity, clear
