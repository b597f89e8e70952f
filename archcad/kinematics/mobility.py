"""Finite versus merely infinitesimal mobility, told apart by following the flexes.

The linearised count n_DOF = dim null(J_v) - 6 also counts flexes that exist only to
first order (a flat degree-3 vertex has one, and cannot move at all). Near a
configuration x0 the true configuration space is, in general, a union of smooth
branches; its dimension is the number of *finite* DOFs. It is measured here by
moving away from x0 along the configuration space and counting again:

1. take a random flex t (a random combination of the flexes at x0, rigid motions
   projected out: O(n k) for a basis of k flexes, no separation of the internal ones);
2. follow it a few steps by normal-flow continuation: predict x + h t, correct to
   r_v(x) = 0 by minimum-norm Newton (corrections orthogonal to the flexes), and take
   the secant as the next t. Along a finite branch every step advances about h; in a
   direction that exists only to first order the correction pulls the point back
   (second-order obstruction) and the path collapses;
3. at the end point, a generic point of a branch, the linearised count equals the
   branch's dimension (constant rank there). It is counted by inertia (the negative
   pivots of J^T J - tol^2 I, :func:`~archcad.kinematics.rank.gram_inertia_nullity`):
   one sparse factorisation, no basis, no dense work in the number of flexes.

The finite count is the largest end-point count over a few random paths (all
collapsing: zero), never more than the count at x0; the rest is infinitesimal.
Connected parts are classified one by one (the split of a disjoint union is the sum
of its parts' splits; one path through all parts at once would count a part that
cannot move, held at its singular point, with its first-order flexes).

The corrections are exact minimum-norm solves (:class:`MinimumNormSolver` with
``exact=True``): reconstructed designs at scale have a few kept singular values of
J_v below the square root of the Gram shift, and the plain shifted solve damps those
directions so much that Newton stalls (see docs/kinematics.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from archcad.kinematics.dof import flex_space
from archcad.kinematics.linkage import Linkage
from archcad.kinematics.rank import gram_inertia_nullity
from archcad.kinematics.simulation import MinimumNormSolver, _DrivenSystem, newton

__all__ = ["COLLAPSED", "NOT_CONVERGED", "Mobility", "classify_mobility", "finite_mobility", "internal_flexes"]

STEP = 0.04
"""Continuation step: the largest vertex displacement per step (characteristic lengths)."""
STEPS = 5
PATHS = 3
COLLAPSE = 0.3
"""A step advancing less than this fraction of its length means the direction does not extend."""
HALVINGS = 2
"""Step halvings allowed when the corrections do not converge."""
DIRECT_LIMIT = 400_000
"""Coordinates up to which the path corrections factorise M^T M directly (a 1,000-cell
reconstructed design has about 24,000: 0.3 s a factorisation); LSMR above."""
ACCEPT = 0.1
"""A path's points are accepted with residuals up to ACCEPT x the rank threshold (or
``residual_tol`` if larger): far below what could move a singular value across the
threshold. At scale the corrections stall a little above 1e-9 (a 512-cell design:
1.1e-9 to 1.6e-9 however often J is refactorised), so the simulation's 1e-9 would
reject converged points."""
COLLAPSED = -1
"""Path count of a path whose corrections pulled it back (a second-order obstruction)."""
NOT_CONVERGED = -2
"""Path count of a path whose corrections did not converge (no evidence either way)."""


@dataclass(frozen=True)
class Mobility:
    """Finite and infinitesimal DOFs and the evidence for them.

    Attributes
    ----------
    finite, infinitesimal : int
    path_counts : tuple of int
        Linearised DOF at the end of each path followed, part after part
        (:data:`COLLAPSED`, :data:`NOT_CONVERGED`).
    conclusive : bool
        False when, in some part, the corrections of every path failed to converge:
        that part's finite count (0) is then not evidence of obstruction, only of
        paths that could not be followed (a singular point, or numerical trouble).
    parts : int
        Connected parts classified (those with internal flexes).
    """

    finite: int
    infinitesimal: int
    path_counts: tuple[int, ...]
    conclusive: bool = True
    parts: int = 1


def internal_flexes(linkage: Linkage, basis: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """(3n, d) orthonormal flexes orthogonal to the rigid motions at ``positions``."""
    rigid = linkage.rigid_motions_at(positions)
    internal: np.ndarray = basis - rigid @ (rigid.T @ basis)
    if internal.size == 0:
        return internal
    # basis is orthonormal and holds the rigid motions, so internal's singular values are
    # 0 (rigid) or 1 (internal): the small Gram matrix separates them.
    values, vectors = np.linalg.eigh(internal.T @ internal)
    keep = values > 0.25
    flexes: np.ndarray = (internal @ vectors[:, keep]) / np.sqrt(values[keep])
    return flexes


def classify_mobility(
    linkage: Linkage,
    basis: np.ndarray,
    dof: int,
    *,
    tol: float,
    band: float,
    residual_tol: float,
    seed: int = 0,
) -> Mobility:
    """Split the ``dof`` internal flexes of a flex ``basis`` (3n, k; rigid motions included).

    Each connected part is classified on its own linkage from the rows of ``basis`` on
    its vertices (which span its flexes); the parts' splits add up.
    """
    if dof <= 0:
        return Mobility(0, 0, ())
    if linkage.n_parts == 1:
        return finite_mobility(
            linkage, basis, tol=tol, band=band, residual_tol=residual_tol, seed=seed, dof=dof, rigid_included=True
        )
    wall_part = linkage.part[linkage.wall_vertices[linkage.wall_offsets[:-1]]]
    sizes = np.diff(linkage.wall_offsets)
    corner_part = np.repeat(wall_part, sizes)
    finite = infinitesimal = parts = 0
    counts: list[int] = []
    conclusive = True
    rows = basis.reshape(linkage.n_vertices, 3, -1)
    for part in range(linkage.n_parts):
        walls = np.flatnonzero(wall_part == part)
        offsets = np.concatenate([[0], np.cumsum(sizes[walls])])
        sub = Linkage.from_arrays(linkage.reference, linkage.wall_vertices[corner_part == part], offsets)
        space = flex_space(sub, tol=tol, band=band, basis=False)
        part_dof = space.nullity - 6
        if part_dof <= 0:
            continue
        part_basis = rows[sub.used].reshape(3 * sub.n_vertices, -1)
        found = finite_mobility(
            sub,
            part_basis,
            tol=tol,
            band=band,
            residual_tol=residual_tol,
            seed=seed + part,
            dof=part_dof,
            rigid_included=True,
        )
        finite, infinitesimal, parts = finite + found.finite, infinitesimal + found.infinitesimal, parts + 1
        counts.extend(found.path_counts)
        conclusive = conclusive and found.conclusive
    return Mobility(finite, infinitesimal, tuple(counts), conclusive, parts)


def finite_mobility(
    linkage: Linkage,
    flexes: np.ndarray,
    *,
    tol: float,
    band: float,
    residual_tol: float,
    seed: int = 0,
    dof: int | None = None,
    rigid_included: bool = False,
) -> Mobility:
    """Split the internal flexes of one structure into finite and infinitesimal.

    ``flexes`` (3n, k) are its internal flexes (``dof`` = k by default), or with
    ``rigid_included`` any set of vectors spanning the flexes with the rigid motions,
    which are projected out of each random tangent.
    """
    dof = flexes.shape[1] if dof is None else int(dof)
    if dof <= 0 or flexes.shape[1] == 0:
        return Mobility(0, max(dof, 0), ())
    rng = np.random.default_rng(seed)
    rigid = linkage.rigid_motions_at(linkage.reference) if rigid_included else None
    system = _DrivenSystem(linkage, np.zeros(0, dtype=np.int64))
    finite, counts = 0, []
    for _ in range(PATHS):
        tangent = flexes @ rng.standard_normal(flexes.shape[1])
        if rigid is not None:
            tangent -= rigid @ (rigid.T @ tangent)
        tangent = tangent.reshape(-1, 3)
        accept = max(residual_tol, ACCEPT * tol)
        end = _continue(system, linkage.reference, tangent / _size(tangent), accept)
        if isinstance(end, int):
            counts.append(end)
            continue
        count = _end_count(linkage, end, tol, band)
        counts.append(count)
        finite = max(finite, min(count, dof))
        if finite == dof:
            break
    # a path that collapsed or reached an end point is evidence; corrections that never
    # converged on any path are not (they may fail at a singular point, or numerically)
    conclusive = finite == dof or any(count != NOT_CONVERGED for count in counts)
    return Mobility(finite, dof - finite, tuple(counts), conclusive, 1)


_EXACT = True
"""Exact minimum-norm corrections; False gives the plain shifted solve (kept for comparison)."""
_END_COUNT = "inertia"
"""How end points are counted: ``"inertia"`` (one sparse factorisation) or ``"flex_space"``
(the full rank decision of :func:`flex_space`, O(n k^2) for k flexes; kept for comparison)."""


def _end_count(linkage: Linkage, positions: np.ndarray, tol: float, band: float) -> int:
    """Linearised DOF at ``positions``: by inertia, else (or if asked) by :func:`flex_space`."""
    nullity = None
    if _END_COUNT == "inertia":
        nullity = gram_inertia_nullity(linkage.constraint_jacobian(positions), tol)
    if nullity is None:
        nullity = flex_space(linkage, positions, tol=tol, band=band, basis=False).nullity
    return nullity - 6 * linkage.n_parts


def _size(displacement: np.ndarray) -> float:
    """Largest vertex displacement: steps are measured by the vertex that moves most."""
    return float(np.linalg.norm(displacement, axis=1).max())


def _continue(system: _DrivenSystem, x: np.ndarray, tangent: np.ndarray, tol: float) -> np.ndarray | int:
    """End point of STEPS normal-flow continuation steps, or why there is none.

    Each step's corrections use a factor taken at its predicted point (a stale factor
    from an earlier step converges too slowly near singular directions); a step whose
    corrections do not converge is halved up to :data:`HALVINGS` times.
    """
    solver = MinimumNormSolver(direct_limit=DIRECT_LIMIT, exact=_EXACT)
    no_target = np.zeros(0)
    h, halvings = STEP, 0
    steps = 0
    while steps < STEPS:
        predicted = x + h * tangent
        solver.factorise(system.jacobian(predicted))
        corrected, _, _ = newton(system, solver, predicted, no_target, tol)
        if corrected is None:
            if halvings == HALVINGS:
                return NOT_CONVERGED
            h, halvings = 0.5 * h, halvings + 1
            continue
        advance = _size(corrected - x)
        if advance < COLLAPSE * h:
            return COLLAPSED
        tangent, x = (corrected - x) / advance, corrected
        steps += 1
    return x
