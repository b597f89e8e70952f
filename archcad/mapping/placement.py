"""Feature-aware placement of the template's boundary on a target with flat caps and sharp rims.

The closest point of the surface is a good place for a boundary vertex except near a
sharp rim: there it puts a vertex and all its edge neighbours in a cell (a corner of a
#1 corner tetrahedron, of the cube at a #14 ball's pole) onto the same flat cap, and
that corner is flat, whatever the other vertices do. No local move of the untangler
helps: a vertex sliding on the surface stays on the cap until it crosses the rim, where
the projection folds. :func:`place_boundary` instead decides, for the whole boundary at
once, which vertices belong to each cap and which to the rest of the surface:

1. Every boundary vertex goes to its closest surface point; a vertex whose point lies
   in a cap's plane (within its radius) belongs to that cap.
2. While some corner is flat (a vertex and every edge neighbour of it in one cell on
   one cap), a vertex of it leaves the cap for the nearest point off it
   (:meth:`archcad.target.SharpFeatures.off_cap`: the side surface, or another face of a
   box, where it is labelled again; a vertex leaves a cap once at most): of the corner's
   vertices next to another region (along a boundary edge), the one that came from
   deepest inside, measured from the cap's plane. A cap with a flat corner none of whose
   vertices is next to another region gives up its whole outer ring (its vertices next to
   another region) in that round, so its part of the boundary shrinks from the rim
   towards the corner without folding.
3. A vertex left on a cap next to one that left it, in no boundary face wholly on the cap,
   leaves too (it would stand alone among other regions, a spike into the rim).
4. A vertex that left a cap goes to the nearest point off it at a height above the cap's
   plane harmonic on the boundary graph between the vertices that stay on the cap (0) and
   the others (their own heights), and at least ``SIDE_MARGIN`` boundary edges: the
   vertices keep their order across the rim and no four of them share a plane.
   :meth:`BoundaryPlacement.restriction` tells the untangler to keep them off that cap
   (by the margin) when they slide.

Every other vertex keeps its closest point, and a target without sharp features (or
one where no corner would be flat) gets exactly the closest points: the old path, bit
for bit. Laying out a whole cap anew (its rim loop onto the rim circle by angle, the
rest by Tutte's embedding inside it) was tried and measured worse: on the coarse caps
of a #1 2^3 block it pulled vertices far from the transport map and put vertices on one
radial line onto one rim point (7 cells inverted after the snap on the cone instead of
1). Pure and deterministic (no random numbers).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from archcad.errors import MappingError
from archcad.structure.template import Template

if TYPE_CHECKING:
    import scipy.sparse as sp

    from archcad.target import FlatCap, SharpFeatures, TargetShape

__all__ = ["BoundaryPlacement", "place_boundary"]

PLANE_TOL = 1e-9
"""A closest point within this fraction of the target's size of a cap's plane lies on the cap."""
DEPTH_TOL = 1e-9
"""Depths below a cap's plane closer than this fraction of the target's size tie (and go by vertex id)."""
SIDE_MARGIN = 0.1
"""How far from a cap's plane a vertex that left the cap goes, in units of the median boundary edge."""


@dataclass(frozen=True)
class BoundaryPlacement:
    """What :func:`place_boundary` did.

    Attributes
    ----------
    points : (n_b, 3) float, mm
        The placed boundary vertices (in the order of the ``boundary`` ids), on the surface.
    flat_cells : int
        Cells with a flat corner on a cap after the closest-point snap (0: closest points kept).
    left_caps : int
        Vertices moved off a cap (to the side surface, or on a box to another face).
    caps_placed : int
        Caps that vertices left.
    inside_caps : int
        Cells left with a flat corner (no vertex of it could leave its cap), for the untangler;
        on a box a vertex that left one face for the next can leave one there.
    off_caps : (k,) int
        Template ids of the vertices that left a cap; they must stay off it.
    off : ((ids, projection), ...)
        Per cap left, those vertices' ids and their projection: the surface at least the
        margin off that cap's plane.
    """

    points: np.ndarray
    flat_cells: int = 0
    left_caps: int = 0
    caps_placed: int = 0
    inside_caps: int = 0
    off_caps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    off: tuple[tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]], ...] = ()

    def restriction(self) -> tuple[tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]], ...] | None:
        """``restricted`` for :func:`~archcad.mapping.foldover_free`: the vertices that left a cap slide off it."""
        return self.off or None

    @property
    def applied(self) -> bool:
        """Whether anything differs from the closest points."""
        return self.left_caps > 0

    def report(self) -> dict[str, Any]:
        """Plain JSON values for a mapping's details."""
        return {
            "method": "feature-aware (flat caps and rims)",
            "flat_cells_after_snap": self.flat_cells,
            "left_caps": self.left_caps,
            "caps_placed": self.caps_placed,
            "flat_inside_caps": self.inside_caps,
        }


def _corners(template: Template) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per face corner: its (cell, vertex) group id, the vertex ``v`` and the next vertex ``w`` of its face.

    The ``w`` of a group's corners are the edge neighbours of ``v`` in that cell: the
    vertices of its corner tetrahedra (:mod:`archcad.structure.quality`).
    """
    v = template.face_vertices
    w = v[template.corner_next]
    cell = template.face_cell[template.corner_face]
    _, group = np.unique(cell * template.n_vertices + v, return_inverse=True)
    return group.ravel(), v, w


def _boundary_graph(template: Template, boundary: np.ndarray) -> sp.csr_matrix:
    """(n_b, n_b) 0/1 adjacency of the boundary vertices along the edges of boundary faces."""
    import scipy.sparse as sp

    corners = np.repeat(template.boundary_faces, template.face_sizes)
    a = template.face_vertices[corners]
    b = template.face_vertices[template.corner_next][corners]
    local = np.full(template.n_vertices, -1, dtype=np.int64)
    local[boundary] = np.arange(boundary.size)
    i, j = local[a], local[b]
    n = boundary.size
    graph = sp.csr_matrix((np.ones(2 * i.size), (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n))
    graph.data[:] = 1.0  # duplicates summed: back to 0/1
    return graph


def _flat_groups(group: np.ndarray, v: np.ndarray, w: np.ndarray, label: np.ndarray) -> np.ndarray:
    """(n_groups,) bool: a vertex and all its edge neighbours in a cell on one cap (label >= 0): flat corners."""
    ok = (label[v] >= 0) & (label[w] == label[v])
    flat: np.ndarray = np.bincount(group, weights=~ok, minlength=int(group.max()) + 1) == 0
    return flat


def _side_heights(
    graph: sp.csr_matrix, points: np.ndarray, label: np.ndarray, left_from: np.ndarray, caps: tuple[FlatCap, ...]
) -> np.ndarray:
    """(n_b,) float, mm: how far above the plane of the cap it left every vertex that left one goes.

    Harmonic on the boundary graph between the vertices still on that cap (height 0) and
    the others that did not leave it (their heights above its plane), so the vertices keep
    their order across the rim and take distinct heights (no four in one plane).
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    heights = np.zeros(len(points))
    degree = np.asarray(graph.sum(axis=1)).ravel()
    laplacian = (sp.diags(degree) - graph).tocsr()
    for k, cap in enumerate(caps):
        moved = np.flatnonzero(left_from == k)
        if moved.size == 0:
            continue
        fixed = np.flatnonzero(left_from != k)
        known = np.where(label[fixed] == k, 0.0, np.abs((points[fixed] - cap.centre) @ cap.normal))
        rhs = -(laplacian[moved][:, fixed] @ known)
        system = laplacian[moved][:, moved] + sp.eye(moved.size) * 1e-9 * float(degree.max())
        heights[moved] = np.atleast_1d(spsolve(system.tocsc(), rhs))
    return heights


@dataclass(frozen=True)
class _OffCap:
    """The projection of a vertex that left cap ``cap``: the surface at least ``margin`` off its plane."""

    features: SharpFeatures
    cap: int
    margin: float

    def __call__(self, points: np.ndarray) -> np.ndarray:
        return self.features.off_cap(points, self.cap, self.margin)


def place_boundary(
    template: Template, boundary: np.ndarray, positions: np.ndarray, target: TargetShape
) -> BoundaryPlacement:
    """Place ``template``'s ``boundary`` vertices (ids), now at ``positions`` (n_b, 3, mm), on ``target``'s surface.

    The closest points, except where they would leave a corner of a cell flat on a cap of
    the target's :meth:`~archcad.target.TargetShape.features`: see the module docstring.
    """
    boundary = np.asarray(boundary, dtype=np.int64)
    positions = np.asarray(positions, dtype=float)
    if positions.shape != (boundary.size, 3):
        raise MappingError(f"positions: expected ({boundary.size}, 3) boundary positions, got shape {positions.shape}")
    snapped = np.asarray(target.project(positions), dtype=float)
    features = target.features()
    if features is None or not features.caps or boundary.size == 0:
        return BoundaryPlacement(snapped)
    lo, hi = np.asarray(target.bounds, dtype=float)
    tol = PLANE_TOL * float(np.max(hi - lo))
    caps = features.caps

    def cap_labels(points: np.ndarray) -> np.ndarray:
        """(n,) the cap each surface point lies on (in its plane, within its radius), or -1."""
        out = np.full(len(points), -1, dtype=np.int64)
        for k, cap in enumerate(caps):
            offset = points - cap.centre
            on = (out == -1) & (np.abs(offset @ cap.normal) <= tol)
            on &= np.linalg.norm(offset, axis=1) <= cap.radius + tol
            out[on] = k
        return out

    # Every template vertex's label: a cap k >= 0, the side (-1), or interior (-2).
    label = np.full(template.n_vertices, -2, dtype=np.int64)
    label[boundary] = cap_labels(snapped)
    group, v, w = _corners(template)
    flat = _flat_groups(group, v, w, label)
    if not flat.any():
        return BoundaryPlacement(snapped)
    cell = template.face_cell[template.corner_face]
    flat_count = int(np.unique(cell[flat[group]]).size)
    graph = _boundary_graph(template, boundary)
    coo = graph.tocoo()
    margin = SIDE_MARGIN * float(np.median(np.linalg.norm(snapped[coo.row] - snapped[coo.col], axis=1)))
    local = np.full(template.n_vertices, -1, dtype=np.int64)
    local[boundary] = np.arange(boundary.size)
    depth = np.zeros(template.n_vertices)  # how deep inside its cap's plane a vertex came from
    for k, cap in enumerate(caps):
        on = label[boundary] == k
        depth[boundary[on]] = (cap.centre - positions[on]) @ cap.normal
    depth = np.round(depth / (DEPTH_TOL * float(np.max(hi - lo))))  # ties (symmetric starts) by id, in any frame
    points = snapped.copy()
    left_from = np.full(template.n_vertices, -1, dtype=np.int64)  # the cap a vertex left (once at most)
    cap_placed = np.zeros(len(caps), dtype=bool)

    def leave(chosen: np.ndarray) -> None:
        """The ``chosen`` vertices (n_v,) bool leave their caps, for the nearest point off each."""
        for k in np.unique(label[chosen]):
            mine = boundary[chosen[boundary] & (label[boundary] == k)]
            points[local[mine]] = features.off_cap(positions[local[mine]], int(k), margin)
            left_from[mine] = k
        cap_placed[np.unique(label[chosen])] = True
        label[boundary[chosen[boundary]]] = cap_labels(points[local[boundary[chosen[boundary]]]])

    for _ in range(boundary.size):  # every round moves at least one vertex off a cap
        flat = _flat_groups(group, v, w, label)
        if not flat.any():
            break
        # Next to another region: a neighbour along a boundary edge on the side or another cap.
        near_other = np.zeros(template.n_vertices, dtype=bool)
        for k in np.unique(label[boundary][label[boundary] >= 0]):
            mine = label[boundary] == k
            near_other[boundary[mine & ((graph @ (~mine).astype(float)) > 0)]] = True
        movable = near_other & (left_from < 0)
        # Candidates of a flat corner: its vertex and its neighbours, those next to another region.
        in_flat = flat[group]
        cand_group = np.concatenate([group[in_flat], group[in_flat]])
        cand_vertex = np.concatenate([v[in_flat], w[in_flat]])
        keep = movable[cand_vertex]
        reachable = np.zeros(flat.size, dtype=bool)
        reachable[cand_group[keep]] = True
        cand_group, cand_vertex = cand_group[keep], cand_vertex[keep]
        chosen = np.zeros(template.n_vertices, dtype=bool)
        if cand_group.size:
            order = np.lexsort((cand_vertex, depth[cand_vertex], cand_group))  # deepest last per corner
            last = np.flatnonzero(np.r_[cand_group[order][1:] != cand_group[order][:-1], True])
            chosen[cand_vertex[order][last]] = True
        # A flat corner wholly inside a cap: its cap gives up its outer ring, so that the cap's
        # part of the boundary shrinks towards the corner without folding.
        deep_groups = np.flatnonzero(flat & ~reachable)
        first_vertex = np.zeros(flat.size, dtype=np.int64)
        first_vertex[group] = v
        for k in np.unique(label[first_vertex[deep_groups]]):
            chosen |= movable & (label == k)
        if not chosen.any():
            break
        leave(chosen)
    # A vertex kept on a cap, next to one that left it, but in no boundary face wholly on the cap
    # would stand alone among other regions (a spike into the rim): it leaves too.
    on_boundary_face = template.boundary_faces[template.corner_face]
    face_of_corner = template.corner_face[on_boundary_face]
    corner_vertex = template.face_vertices[on_boundary_face]
    if left_from.max() >= 0:
        for _ in range(boundary.size):
            lab = label[corner_vertex]
            lowest = np.full(template.n_faces, np.iinfo(np.int64).max)
            highest = np.full(template.n_faces, -3)
            np.minimum.at(lowest, face_of_corner, lab)
            np.maximum.at(highest, face_of_corner, lab)
            whole = (lowest == highest) & (lowest >= 0)  # a boundary face wholly on one cap
            kept = np.zeros(template.n_vertices, dtype=bool)
            kept[corner_vertex[whole[face_of_corner]]] = True
            lone = (label >= 0) & ~kept & (left_from < 0)
            # only where the cap shrank: next to a vertex that left the same cap
            for k in np.unique(label[lone]):
                gone = ((left_from == k)[boundary]).astype(float)
                mine = lone[boundary] & (label[boundary] == k)
                lone[boundary[mine & ~((graph @ gone) > 0)]] = False
            if not lone.any():
                break
            leave(lone)
    # Cells still with a flat corner (none of its vertices could leave), counted for the report.
    inside = int(np.unique(cell[_flat_groups(group, v, w, label)[group]]).size)
    left = left_from[boundary] >= 0
    if not left.any():
        return BoundaryPlacement(points, flat_count, 0, 0, inside)
    # Final heights above the cap each left, harmonic between those that stayed and the rest.
    heights = _side_heights(graph, points, label[boundary], left_from[boundary], caps)
    restricted = []
    for k in np.unique(left_from[boundary][left]):
        mine = left & (left_from[boundary] == k)
        points[mine] = features.off_cap(positions[mine], int(k), np.maximum(heights[mine], margin))
        restricted.append((boundary[mine], _OffCap(features, int(k), margin)))
    return BoundaryPlacement(
        points, flat_count, int(left.sum()), int(cap_placed.sum()), inside, boundary[left], tuple(restricted)
    )
