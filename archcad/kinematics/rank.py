"""Numerical rank and null space of a sparse constraint Jacobian, with the margin of the decision.

The rank of J (m, n) is the number of singular values above an absolute threshold
``tol``; J is dimensionless (see :mod:`archcad.kinematics.constraints`), its largest
singular values are of order one, so one threshold serves every structure and scale.
The decision is reported with its *margin*, the ratio of the smallest kept to the
largest dropped singular value, and flagged *ambiguous* when a singular value lies
within a factor ``band`` of the threshold, i.e. when moving the threshold by that
factor would change the count.

Two methods give the same answer:

* **dense**: the SVD of J, for small matrices (a module, a small assembly), where it
  is fastest;
* **sparse**: block inverse iteration with the sparse LU factor of
  :math:`J^T J + \\mu I` (:math:`\\mu` tiny), which converges to the null space in a
  few steps because the null space and the smallest nonzero singular values are
  separated by many orders of magnitude. The block grows (doubling) until it holds at
  least two kept directions, so the first kept singular value is seen. The singular
  values are then taken from the SVD of the small dense :math:`J X` (Rayleigh-Ritz on
  J, not on :math:`J^T J`), so they are not squared and the null ones come out near
  :math:`10^{-13}`, not :math:`10^{-8}`. Kept values are Ritz upper bounds; iteration
  stops when the count is stable and the first kept value has settled to 5% (or lies
  a thousand times above the ambiguity band, where its digits cannot matter).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from archcad.tolerances import GRAM_SHIFT

__all__ = ["DENSE_LIMIT", "NullSpace", "gram_inertia_nullity", "null_space"]

DENSE_LIMIT = 180
"""Matrices with at most this many columns use the dense SVD."""
OVERSAMPLE = 8
"""Extra block vectors beyond the expected nullity."""
MAX_ITERATIONS = 12


@dataclass(frozen=True)
class NullSpace:
    """The rank decision for one matrix and a basis of its numerical null space.

    Attributes
    ----------
    rank : int
    nullity : int
        Number of columns minus rank.
    basis : (n, nullity) float or None
        Orthonormal basis of the null space (None when not requested).
    singular_values : (k,) float
        The smallest singular values computed, ascending: all dropped ones and at least
        one kept one (unless the rank is zero).
    kept : float
        Smallest kept singular value (inf when the rank is zero).
    dropped : float
        Largest dropped singular value (0 when none is dropped).
    tol : float
        The threshold used.
    band : float
        The ambiguity factor used.
    method : str
        ``"dense"`` or ``"sparse"``.
    """

    rank: int
    nullity: int
    basis: np.ndarray | None
    singular_values: np.ndarray
    kept: float
    dropped: float
    tol: float
    band: float
    method: str

    @property
    def margin(self) -> float:
        """kept / dropped: how clearly the kept and dropped singular values are separated."""
        return float(self.kept / self.dropped) if self.dropped > 0 else float("inf")

    @property
    def ambiguous(self) -> bool:
        """True when a singular value lies within a factor ``band`` of ``tol``."""
        return bool(self.kept < self.tol * self.band or self.dropped > self.tol / self.band)


def null_space(
    J: sp.spmatrix | np.ndarray,
    tol: float,
    *,
    band: float = 100.0,
    basis: bool = True,
    expected_nullity: int = 6,
    method: str = "auto",
    seed: int = 0,
) -> NullSpace:
    """Rank of ``J`` (m, n) at absolute threshold ``tol`` and (optionally) a null-space basis.

    Parameters
    ----------
    J : sparse or dense (m, n)
    tol : singular values <= tol count as zero
    band : ambiguity factor (see :class:`NullSpace`)
    basis : also return the null-space basis
    expected_nullity : a guess of the nullity that sizes the first block (sparse method)
    method : ``"auto"`` (dense up to :data:`DENSE_LIMIT` columns), ``"dense"`` or ``"sparse"``
    seed : seed of the random start block (sparse method); results do not depend on it
    """
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol}")
    n = J.shape[1]
    if method == "auto":
        method = "dense" if n <= DENSE_LIMIT else "sparse"
    if method == "sparse":
        found = _sparse(sp.csr_matrix(J), tol, band, basis, expected_nullity, seed)
        if found is not None:
            return found
    elif method != "dense":
        raise ValueError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    return _dense(J, tol, band, basis)


def _decide(sigma: np.ndarray, n: int, tol: float) -> tuple[int, float, float]:
    """(nullity, kept, dropped) from ascending singular values (padded with zeros to n)."""
    nullity = int(np.count_nonzero(sigma <= tol))
    kept = float(sigma[nullity]) if nullity < sigma.size else float("inf")
    dropped = float(sigma[nullity - 1]) if nullity > 0 else 0.0
    return nullity, kept, dropped


def _dense(J: sp.spmatrix | np.ndarray, tol: float, band: float, want_basis: bool) -> NullSpace:
    if isinstance(J, np.ndarray) or not sp.issparse(J):
        dense = np.asarray(J, dtype=float)
    else:
        dense = J.toarray()
    m, n = dense.shape
    if dense.size == 0:
        sigma, vt = np.zeros(0), np.zeros((0, n))
    elif want_basis:
        _, sigma, vt = _svd(dense, full_matrices=m < n)
    else:
        sigma, vt = scipy.linalg.svdvals(dense), None
    sigma = np.sort(np.concatenate([sigma, np.zeros(max(0, n - sigma.size))]))
    nullity, kept, dropped = _decide(sigma, n, tol)
    null = None
    if want_basis:
        vt = vt if vt is not None else np.zeros((0, n))
        null = np.ascontiguousarray(vt[n - nullity :].T) if nullity else np.zeros((n, 0))
    shown = sigma[: min(n, nullity + OVERSAMPLE)]
    return NullSpace(n - nullity, nullity, null, shown, kept, dropped, tol, band, "dense")


def _svd(a: np.ndarray, full_matrices: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """SVD by divide and conquer (gesdd), falling back to gesvd when gesdd does not converge."""
    usv: tuple[np.ndarray, np.ndarray, np.ndarray]
    try:
        usv = scipy.linalg.svd(a, full_matrices=full_matrices, check_finite=False)
    except (np.linalg.LinAlgError, ValueError):  # gesdd occasionally fails; gesvd is slower, robust
        usv = scipy.linalg.svd(a, full_matrices=full_matrices, check_finite=False, lapack_driver="gesvd")
    return usv


def _sparse(J: sp.csr_matrix, tol: float, band: float, want_basis: bool, expected: int, seed: int) -> NullSpace | None:
    """Block inverse iteration on J^T J + mu I; None when the null space is too large for it."""
    n = J.shape[1]
    gram = (J.T @ J).tocsc()
    mu = GRAM_SHIFT * max(float(gram.diagonal().mean()), np.finfo(float).tiny)
    factor = splu(
        (gram + mu * sp.identity(n, format="csc")).tocsc(),
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        relax=1,  # no relaxed supernodes: a third faster on these matrices at every size
        panel_size=10,
        options={"SymmetricMode": True},
    )
    rng = np.random.default_rng(seed)
    k = min(n, max(expected, 0) + OVERSAMPLE)
    block = np.linalg.qr(rng.standard_normal((n, k)))[0]
    previous: tuple[int, float] | None = None
    for _ in range(4 * MAX_ITERATIONS):
        block = np.linalg.qr(factor.solve(block))[0]
        _, sigma, vt = _svd(np.asarray(J @ block), full_matrices=False)
        order = np.argsort(sigma)
        sigma, ritz = sigma[order], block @ vt[order].T
        nullity = int(np.count_nonzero(sigma <= tol))
        if nullity > k - 2:  # the block holds fewer than two kept directions: grow it
            if 2 * k > n // 2:
                return None  # most of the matrix is null: the dense SVD is the better tool
            block = np.linalg.qr(np.hstack([ritz, rng.standard_normal((n, k))]))[0]
            k, previous = 2 * k, None
            continue
        block = ritz
        # converged when the count is stable and the first kept value has settled, or is so
        # far above the threshold that its last digits cannot matter to the decision
        current = (nullity, float(sigma[nullity]))
        if previous is not None and previous[0] == nullity:
            settled = abs(previous[1] - current[1]) <= 5e-2 * current[1]
            if settled or current[1] > 1e3 * tol * band:
                break
        previous = current
    nullity, kept, dropped = _decide(sigma, n, tol)
    null = np.ascontiguousarray(block[:, :nullity]) if want_basis else None
    return NullSpace(n - nullity, nullity, null, sigma, kept, dropped, tol, band, "sparse")


def gram_inertia_nullity(J: sp.spmatrix, tol: float, *, guard: float = 1e-3) -> int | None:
    """Number of singular values of ``J`` at or below ``tol``, from one sparse factorisation; None if unsure.

    By Sylvester's law of inertia the symmetric factorisation L D L^T of
    :math:`J^T J - tol^2 I` has as many negative pivots as :math:`J^T J` has eigenvalues
    below :math:`tol^2`: the nullity at threshold ``tol``, with no basis and no dense
    work (one sparse LU, symmetric ordering, no pivoting, whose U holds D). None when
    the factorisation pivoted off the diagonal or a pivot is within ``guard`` x tol^2 of
    zero (its sign would be rounding): the caller then counts another way.
    """
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol}")
    n = J.shape[1]
    if n == 0:
        return 0
    J = sp.csr_matrix(J)
    shift = tol * tol
    gram = (J.T @ J).tocsc()
    try:
        factor = splu(
            (gram - shift * sp.identity(n, format="csc")).tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
    except RuntimeError:  # an exactly singular pivot
        return None
    if not np.array_equal(factor.perm_r, factor.perm_c):
        return None
    pivots = factor.U.diagonal()
    if not np.all(np.isfinite(pivots)) or np.abs(pivots).min() < guard * shift:
        return None
    return int(np.count_nonzero(pivots < 0))
