"""Feature-aware placement of the template's boundary on a target with flat caps and sharp rims.

The closest point of the surface is a good place for a boundary vertex except near a
sharp rim: there it puts every vertex of a cell whose vertices all lie on the
template's boundary (a corner tetrahedron of #1, a prism on the surface of a #14 ball)
onto the same flat cap, and the cell is flat. No local move of the untangler helps: a
vertex sliding on the surface stays on the cap until it crosses the rim, where the
projection folds. :func:`place_boundary` instead decides, for the whole boundary at
once, which vertices belong to each cap and which to the side surface:

1. Every boundary vertex goes to its closest surface point; a vertex whose point lies
   in a cap's plane belongs to that cap.
2. While some cell has all its vertices on one cap (the rim included), one vertex of
   it leaves the cap for the side surface: of its vertices next to the side surface
   (along a boundary edge), the one that came from deepest inside, measured from the
   cap's plane. A flat cell with no vertex next to the side lies wholly inside the cap:
   it is left as it is (counted), since a vertex of it would have to cross the cap.
3. A vertex that left a cap goes to the side surface at least ``SIDE_MARGIN`` boundary
   edges from every cap's plane (:attr:`archcad.target.SharpFeatures.side`): no cell
   keeps all its vertices in one plane, and the untangler, sliding vertices within the
   cap or the side, never has to carry one across the rim.

Every other vertex keeps its closest point, and a target without sharp features (or
one where no cell would be flat) gets exactly the closest points: the old path, bit
for bit. Laying a whole cap out anew (its rim loop onto the rim circle by angle, the
rest by Tutte's embedding inside it) was tried and measured worse: on the coarse caps
of a #1 2^3 block it pulled vertices far from the transport map and put vertices on
one radial line onto one rim point (7 cells inverted after the snap on the cone
instead of 1). Pure and deterministic (no random numbers).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from archcad.errors import MappingError
from archcad.structure.template import Template

if TYPE_CHECKING:
    import scipy.sparse as sp

    from archcad.target import TargetShape

__all__ = ["BoundaryPlacement", "place_boundary"]

PLANE_TOL = 1e-9
"""A closest point within this fraction of the target's size of a cap's plane lies on the cap."""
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
        Cells with every vertex on one cap after the closest-point snap (0: closest points kept).
    left_caps : int
        Vertices moved from a cap to the side surface.
    caps_placed : int
        Caps that had a flat cell at their rim.
    inside_caps : int
        Flat cells with no vertex next to the side surface (wholly inside a cap): no vertex of
        theirs can leave the cap without crossing it, so they are left to the untangler.
    """

    points: np.ndarray
    flat_cells: int = 0
    left_caps: int = 0
    caps_placed: int = 0
    inside_caps: int = 0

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


def _cell_vertex_pairs(template: Template) -> tuple[np.ndarray, np.ndarray]:
    """(cell, vertex) of every vertex of every cell, once each."""
    n_v = template.n_vertices
    cell = template.face_cell[template.corner_face]
    keys = np.unique(cell * n_v + template.face_vertices)
    pair_cell, pair_vertex = np.divmod(keys, n_v)
    return pair_cell, pair_vertex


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


def _flat_cells(
    pair_cell: np.ndarray, pair_label: np.ndarray, n_cells: int, n_caps: int
) -> tuple[np.ndarray, np.ndarray]:
    """Cells whose every vertex is on one cap (label k >= 0), and that cap."""
    total = np.bincount(pair_cell, minlength=n_cells)
    flat = np.zeros(n_cells, dtype=bool)
    cap_of = np.full(n_cells, -1, dtype=np.int64)
    for k in range(n_caps):  # a handful of caps
        on = np.bincount(pair_cell, weights=(pair_label == k), minlength=n_cells) == total
        cap_of[on & ~flat] = k
        flat |= on
    cells = np.flatnonzero(flat & (total > 0))
    return cells, cap_of[cells]


def place_boundary(
    template: Template, boundary: np.ndarray, positions: np.ndarray, target: TargetShape
) -> BoundaryPlacement:
    """Place ``template``'s ``boundary`` vertices (ids), now at ``positions`` (n_b, 3, mm), on ``target``'s surface.

    The closest points, except where they would leave a cell flat on a cap of the
    target's :meth:`~archcad.target.TargetShape.features`: see the module docstring.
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
    label = np.full(boundary.size, -1, dtype=np.int64)
    for k, cap in enumerate(caps):
        label[(label < 0) & (np.abs((snapped - cap.centre) @ cap.normal) <= tol)] = k
    # Every (cell, vertex) pair with the vertex's label: interior vertices are on no cap (-2).
    pair_cell, pair_vertex = _cell_vertex_pairs(template)
    local = np.full(template.n_vertices, -1, dtype=np.int64)
    local[boundary] = np.arange(boundary.size)
    pair_local = local[pair_vertex]

    def pair_labels() -> np.ndarray:
        return np.where(pair_local >= 0, label[np.maximum(pair_local, 0)], -2)

    flat, _ = _flat_cells(pair_cell, pair_labels(), template.n_cells, len(caps))
    if flat.size == 0:
        return BoundaryPlacement(snapped)
    flat_count = int(flat.size)
    graph = _boundary_graph(template, boundary)
    depth = np.zeros(boundary.size)  # how deep inside its cap's plane a vertex came from
    for k, cap in enumerate(caps):
        depth[label == k] = (cap.centre - positions[label == k]) @ cap.normal
    cap_placed = np.zeros(len(caps), dtype=bool)
    left = np.zeros(boundary.size, dtype=bool)
    for _ in range(boundary.size):  # every round moves one vertex per flat cell off its cap
        cells, cap_of = _flat_cells(pair_cell, pair_labels(), template.n_cells, len(caps))
        near_side = (graph @ (label < 0).astype(float)) > 0
        is_flat = np.zeros(template.n_cells, dtype=bool)
        is_flat[cells] = True
        take = is_flat[pair_cell] & (pair_local >= 0)
        take[take] = near_side[pair_local[take]]  # only a vertex next to the side can leave the cap
        reachable = np.zeros(template.n_cells, dtype=bool)
        reachable[pair_cell[take]] = True
        if not take.any():
            break
        cap_placed[cap_of[reachable[cells]]] = True
        c, v = pair_cell[take], pair_local[take]
        order = np.lexsort((v, depth[v], c))  # per cell, the deepest last (ties: the larger id)
        last = np.flatnonzero(np.r_[c[order][1:] != c[order][:-1], True])
        chosen = np.unique(v[order][last])
        label[chosen] = -1
        left[chosen] = True
    still_flat = _flat_cells(pair_cell, pair_labels(), template.n_cells, len(caps))[0]
    points = snapped.copy()
    if left.any():
        edge = np.linalg.norm(snapped[graph.tocoo().row] - snapped[graph.tocoo().col], axis=1)
        margin = SIDE_MARGIN * float(np.median(edge))
        points[left] = features.side(positions[left], margin)
    return BoundaryPlacement(points, flat_count, int(left.sum()), int(cap_placed.sum()), int(still_flat.size))
