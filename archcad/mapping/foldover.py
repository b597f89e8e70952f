"""Foldover-free maps: untangle a mapped template and optimise it with a barrier on every tetrahedron.

**Elements.** Every cell is measured by tetrahedra whose corners are linear in the
vertex positions: its *fan* tetrahedra (cell centre, face centre, face edge; the
centres are vertex means, as :attr:`Template.cell_centres` and
:attr:`Template.face_centres`) and its *corner* tetrahedra
(:func:`archcad.structure.quality.corner_volumes`; one per vertex where three of
the cell's faces meet, else one per face corner). Element ``t`` has the edge matrix
``D_t = [p_1 - p_0, p_2 - p_0, p_3 - p_0]`` and, in the reference template,
``R_t`` (scaled by ``s``, the cube root of the mapped boundary's volume over the
reference volume, so that ``det J = 1`` keeps an element's share of the volume);
its Jacobian is ``J_t = D_t R_t^{-1}``. A map is foldover-free when every element
has ``det J_t > 0``: then no fan tetrahedron and no corner tetrahedron of any cell
is inverted or flat.

**Energy** (Garanzha, Kaporin, Kudryavtseva, Protais, Ray and Sokolov 2021,
*Foldover-free maps in 50 lines of code*, ACM Trans. Graph. 40(4)):

.. math::

    E_\\varepsilon(x) = \\sum_t w_t \\Big( \\frac{\\operatorname{tr} J_t^\\top J_t}
        {\\chi(\\det J_t, \\varepsilon)^{2/3}}
        + \\lambda \\frac{\\det^2 J_t + 1}{\\chi(\\det J_t, \\varepsilon)} \\Big),
    \\qquad \\chi(D, \\varepsilon) = \\frac{D + \\sqrt{\\varepsilon^2 + D^2}}{2}

with ``w_t`` the element's reference volume over the mean of its kind. The first
term is the Dirichlet energy density ``tr JᵀJ`` of the map, made invariant to scale
(it is at least 3, with equality for a similarity); the second, weighted by
``λ = volume_weight``, is at least 2, with equality for ``det J = 1``. For ε > 0 the
energy is smooth everywhere (χ > 0 also for inverted elements); as ε → 0 it becomes
an infinite barrier at ``det J = 0``.

**Untangling.** Minimise :math:`E_\\varepsilon` by L-BFGS (scipy.optimize) and
update ε after every minimisation by the paper's rule: with ``σ = max(1 - E/E_prev,
1/10)``, ``μ = (1 - σ) χ(D_min, ε)``: ``ε ← 2 sqrt(μ (μ - D_min))`` while ``D_min < μ``,
else ``ε ← 1e-12`` (the barrier); stop when every element is positive and the energy
changes by less than ``1e-5`` relative. Gradients come from the closed forms
``∂ det/∂c_j`` (cross products of J's columns). One sparse matrix maps the vertex
positions to the elements' points (the vertices and the cell and face centres they
share); the energy and its gradient with respect to the points are one compiled loop
over the elements (:mod:`archcad.mapping.energy`), and the transposed matrix takes the
gradient back to the vertices.

**The surface.** Vertices on the target surface (``surface``) are held first. Where
that leaves cells inverted (an element made of held vertices only, such as a cube's
corner vertex and its three neighbours all projected onto the flat end of a cone,
cannot be repaired by the others), the surface vertices of the inverted cells (then
also of the cells one and two face-neighbours away, then all) *slide* along the
surface: first with a soft penalty ``κ |y - P(y)|² / L²`` (κ = 100, then 1000; ``P``
the closest-point projection, whose gradient is ``2 (y - P(y))``; ``L`` a cell's
size), which lets a vertex leave a feature onto which the projection collapses
several (an apex, an edge); then exactly on it: the vertex is at ``P(y)`` of a free
``y``, the gradient passes through ``P`` as ``I - n nᵀ`` with the target's normal n at
``P(y)`` (:meth:`~archcad.target.TargetShape.project_with_normals`; finite differences
where it gives none: edges, rims, apexes) and ``|y - P(y)|² / L²``
keeps ``y`` near the surface. When that exact phase leaves an element not positive or a
point outside, one more soft round (``CLOSER_PENALTY``) starts it again closer to the
surface. The free vertices are then optimised once more with the surface held. Every
surface vertex ends exactly where ``project`` puts it. A stage that a wider one follows
gives up after ``PATIENCE`` updates of ε that leave an element not positive.

scipy and numba (the energy kernel) are imported on use, so importing this module stays light.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from archcad.errors import MappingError
from archcad.structure.template import Template
from archcad.tolerances import DEGENERATE_CORNER

if TYPE_CHECKING:
    import scipy.sparse as sp

    from archcad.target import TargetShape

__all__ = ["Untangled", "foldover_free"]

EPS_BARRIER = 1e-12
"""ε once every element is positive: the energy is then the barrier itself."""
ENERGY_RTOL = 1e-5
"""Stop when the energy of one minimisation changed by less than this, relative."""
INNER_ITERATIONS = 200
"""L-BFGS iterations per minimisation (between updates of ε)."""
OUTER_ITERATIONS = 40
"""Updates of ε at most, per stage."""
PATIENCE = 3
"""A stage that may be followed by a wider one gives up after this many updates of ε with an
element still not positive (the held vertices leave no room: sliding must help)."""
LBFGS = {"maxiter": INNER_ITERATIONS, "maxcor": 40, "gtol": 1e-10, "ftol": 1e-13}
"""scipy's L-BFGS-B options for one minimisation. A memory of 40 steps (scipy's default is
10) takes the 1,000-cell twisted prism in 409 iterations instead of 606, same result quality."""
FD_STEP = 1e-7
"""Step of the finite differences of the projection, in units of a cell's size."""
HOLD = 1.0
"""Weight of |y - P(y)|^2 / L^2 that keeps a sliding vertex's free variable y near the surface."""
PENALTIES = (1e2, 1e3)
"""κ of the soft surface penalty that lets sliding vertices leave a collapsed feature first."""
CLOSER_PENALTY = 1e4
"""κ of one more soft round when the exact phase, started from the last soft place, leaves an element
not positive or a point outside: it starts the exact phase again closer to the surface (the distance
goes as 1/sqrt(κ))."""
INSIDE_WEIGHTS = (1e2, 1e6)
"""κ of the penalty ``κ max(d + m, 0)^2 / L^2`` on free vertices and cell centres at signed distance d: the
first, raised tenfold after every update of ε that leaves a point outside, up to the second."""
INSIDE_MARGIN = 0.05
"""m: how deep (in units of a cell's size) the penalty wants free vertices and cell centres inside."""
INSIDE_BAND = 0.3
"""Points deeper inside than this (units of a cell's size) are left out of the penalty until the next ε update."""
_ANALYTIC_DERIVATIVE = True
"""Take dP from the target's normals where it gives them; False: finite differences everywhere (the old
path, kept as the benchmark's baseline)."""


@dataclass(frozen=True)
class Untangled:
    """What :func:`foldover_free` found.

    Attributes
    ----------
    vertices : (n_v, 3) float, mm
        The optimised positions (surface vertices exactly on the surface).
    inverted : int
        Cells with an element of ``det J`` at most ``DEGENERATE_CORNER`` (0: foldover-free).
    inverted_before : int
        The same count for the positions it started from.
    min_det : float
        The smallest ``det J`` over all elements (1: an element keeps its volume share).
    moved : int
        Vertices allowed to move (free or sliding) in the last stage.
    slid : int
        Surface vertices that slid along the surface.
    off_surface : int
        Surface vertices left near the surface, not on it: the last resort where no place on
        the surface keeps their cells valid (0 unless every other stage failed).
    outside : int
        Cells with their centre or a vertex outside ``inside`` (0 without ``inside``).
    outside_before : int
        The same count for the positions it started from.
    iterations : int
        L-BFGS iterations, all stages together.
    stages : int
        Minimisations with a given set of moving vertices (1 when no vertex had to slide).
    """

    vertices: np.ndarray
    inverted: int
    inverted_before: int
    min_det: float
    moved: int
    slid: int
    off_surface: int
    iterations: int
    stages: int
    outside: int = 0
    outside_before: int = 0

    def report(self) -> dict[str, Any]:
        """Plain JSON values for a mapping's details."""
        return {
            "method": "foldover-free (Garanzha et al. 2021)",
            "inverted_before": self.inverted_before,
            "inverted_after": self.inverted,
            "min_det": float(self.min_det),
            "moved_vertices": self.moved,
            "slid_vertices": self.slid,
            "off_surface": self.off_surface,
            "outside_before": self.outside_before,
            "outside_after": self.outside,
            "iterations": self.iterations,
            "stages": self.stages,
        }


@dataclass(frozen=True, eq=False)
class _Elements:
    """Every element as four points, each a fixed combination of the vertex positions.

    ``points`` (n_p, n_v) sparse: the points the elements use (the vertices, the cell and
    face centres, the means of corners' other neighbours) as rows over the vertices;
    ``corners`` (n_t, 4) int: element ``t``'s points ``p_0 .. p_3`` (rows of ``points``);
    ``inverse`` (n_t, 3, 3): ``R_t^{-1}``, so ``J_t = [p_1 - p_0, p_2 - p_0, p_3 - p_0] R_t^{-1}``.
    A cell's centre is shared by all its elements: it is computed once, not once per element.
    ``cell`` (n_t,) int, ``weight`` (n_t,) float.
    """

    points: sp.csr_matrix
    corners: np.ndarray
    inverse: np.ndarray
    cell: np.ndarray
    weight: np.ndarray

    @property
    def size(self) -> int:
        return len(self.cell)

    def moved_by(self, ids: np.ndarray) -> np.ndarray:
        """(n_t,) bool: the elements with a point that depends on one of the vertices ``ids``."""
        depends = np.diff(self.points.tocsc()[:, ids].tocsr().indptr) > 0
        moved: np.ndarray = depends[self.corners].any(axis=1)
        return moved


def _point_rows(template: Template) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """The points of the elements as sparse rows over the vertices, every element's four points and its cell."""
    import scipy.sparse as sp

    n_v = template.n_vertices
    fv = template.face_vertices
    nxt = template.corner_next
    prev = np.empty_like(nxt)
    prev[nxt] = np.arange(nxt.size)
    face = template.corner_face
    cell = template.face_cell[face]
    eye = sp.identity(n_v, format="csr")
    # Vertex means of cells and faces.
    keys = np.unique(cell * n_v + fv)
    key_cell, key_vertex = np.divmod(keys, n_v)
    counts = np.bincount(key_cell, minlength=template.n_cells)
    cell_mean = sp.csr_matrix((1.0 / counts[key_cell], (key_cell, key_vertex)), shape=(template.n_cells, n_v))
    sizes = template.face_sizes
    face_mean = sp.csr_matrix((1.0 / sizes[face], (face, fv)), shape=(template.n_faces, n_v))
    # Corner tetrahedra (v, u, w, x): x the mean of v's other edge neighbours in the cell.
    group_keys, group = np.unique(cell * n_v + fv, return_inverse=True)
    group = group.ravel()
    degree = np.bincount(group)
    if np.any(degree < 3):
        raise MappingError("template: a cell vertex has fewer than three edges; cells must be closed polyhedra")
    # Where three faces meet, the three face corners give the same tetrahedron: keep one.
    first = np.zeros(fv.size, dtype=bool)
    first[np.unique(group, return_index=True)[1]] = True
    keep = np.flatnonzero(first | (degree[group] != 3))
    neighbours = sp.csr_matrix((np.ones(fv.size), (group, fv[nxt])), shape=(group_keys.size, n_v))
    g = group[keep]
    others = (neighbours[g] - eye[fv[prev[keep]]] - eye[fv[nxt[keep]]]).multiply(1.0 / (degree[g] - 2)[:, None])
    others = sp.csr_matrix(others)
    others.eliminate_zeros()
    points = sp.vstack([eye, cell_mean, face_mean, others], format="csr")
    at_cell, at_face, at_other = n_v, n_v + template.n_cells, n_v + template.n_cells + template.n_faces
    fan = np.stack([at_cell + cell, at_face + face, fv, fv[nxt]], axis=1)
    corner = np.stack([fv[keep], fv[prev[keep]], fv[nxt[keep]], at_other + np.arange(keep.size)], axis=1)
    return points, np.concatenate([fan, corner]), np.concatenate([cell, cell[keep]])


def _edge_matrices(corners: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """(n, 3, 3): column ``k`` of entry ``t`` is ``p_{k+1} - p_0`` of element ``t``'s points at ``positions``."""
    p = positions[corners]
    edges: np.ndarray = (p[:, 1:] - p[:, :1]).transpose(0, 2, 1)
    return edges


def _elements(template: Template, scale: float) -> _Elements:
    """The elements of ``template`` with reference shapes from its own vertices, scaled by ``scale``."""
    points, corners, cell = _point_rows(template)
    n_fan = template.face_vertices.size
    ref = _edge_matrices(corners, points @ template.vertices) * scale
    volume = np.linalg.det(ref)
    if not np.all(volume > 0):
        raise MappingError(
            "template: the reference template has inverted or flat cells (a fan or corner tetrahedron of "
            "non-positive volume); the reference template must be valid"
        )
    weight = np.empty(len(cell))
    weight[:n_fan] = volume[:n_fan] / volume[:n_fan].mean()
    weight[n_fan:] = volume[n_fan:] / volume[n_fan:].mean()
    inverse = np.ascontiguousarray(np.linalg.inv(ref))
    return _Elements(points, np.ascontiguousarray(corners, dtype=np.int64), inverse, cell, 0.5 * weight)


def _chi(det: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """χ(D, ε) and χ'(D) = χ / sqrt(ε² + D²), without cancellation for D < 0."""
    root = np.sqrt(eps * eps + det * det)
    chi = np.where(det >= 0, 0.5 * (det + root), 0.5 * eps * eps / (root - np.minimum(det, 0.0)))
    return chi, chi / root


def _det(j: np.ndarray) -> np.ndarray:
    """det of every (3, 3) matrix of ``j`` (n, 3, 3), in closed form."""
    det: np.ndarray = (
        j[:, 0, 0] * (j[:, 1, 1] * j[:, 2, 2] - j[:, 2, 1] * j[:, 1, 2])
        + j[:, 1, 0] * (j[:, 2, 1] * j[:, 0, 2] - j[:, 0, 1] * j[:, 2, 2])
        + j[:, 2, 0] * (j[:, 0, 1] * j[:, 1, 2] - j[:, 1, 1] * j[:, 0, 2])
    )
    return det


def _jacobians(corners: np.ndarray, inverse: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(n, 3, 3): every element's J from its points' positions ``points`` (rows that ``corners`` index)."""
    product: np.ndarray = _edge_matrices(corners, points) @ inverse
    return product


def _dets(elements: _Elements, vertices: np.ndarray) -> np.ndarray:
    return _det(_jacobians(elements.corners, elements.inverse, elements.points @ vertices))


class _Inside:
    """The target whose inside free vertices and cell centres should keep to, and the cells' vertex means."""

    def __init__(self, target: TargetShape, template: Template) -> None:
        import scipy.sparse as sp

        self.target = target
        n_v = template.n_vertices
        cell = template.face_cell[template.corner_face]
        keys = np.unique(cell * n_v + template.face_vertices)
        key_cell, key_vertex = np.divmod(keys, n_v)
        counts = np.bincount(key_cell, minlength=template.n_cells)
        self.cell_mean = sp.csr_matrix((1.0 / counts[key_cell], (key_cell, key_vertex)), shape=(template.n_cells, n_v))
        self.cell_mean_csc = self.cell_mean.tocsc()

    def outside_cells(self, vertices: np.ndarray, free: np.ndarray) -> np.ndarray:
        """(k,) int: cells whose centre, or one of whose ``free`` (bool, n_v) vertices, lies outside the target."""
        out_centres = ~np.asarray(self.target.contains(self.cell_mean @ vertices), dtype=bool)
        out_vertex = np.zeros(len(vertices), dtype=bool)
        if free.any():
            out_vertex[free] = ~np.asarray(self.target.contains(vertices[free]), dtype=bool)
        touched = (self.cell_mean @ out_vertex.astype(float)) > 0
        return np.flatnonzero(out_centres | touched)

    def signed(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances (n,) of (n, 3) points (mm, negative inside) and their gradients (n, 3)."""
        projected, normals = self.target.project_with_normals(points)
        r = points - projected
        d = np.linalg.norm(r, axis=1)
        # Where the closest point has a normal n, r = ±|r| n gives the side (and n the gradient) without
        # an inside test; elsewhere the target's inside test decides.
        if normals is None:
            smooth = inside = np.zeros(len(points), dtype=bool)
        else:
            smooth = ~np.isnan(normals).any(axis=1)
            inside = np.einsum("ij,ij->i", r, np.where(smooth[:, None], normals, 0.0)) < 0
        rough = np.flatnonzero(~smooth)
        if rough.size:
            inside[rough] = np.asarray(self.target.contains(points[rough]), dtype=bool)
        sign = np.where(inside, -1.0, 1.0)
        grad = np.where(d[:, None] > 0, r / np.where(d > 0, d, 1.0)[:, None], 0.0) * sign[:, None]
        if normals is not None:
            grad[smooth] = normals[smooth]
        return sign * d, grad


class _Problem:
    """E_ε of the moving vertices (the others held), in units of a cell's size ``length``.

    A sliding vertex's variable is a free point y; the vertex is at P(y) (``projected``:
    exactly on the surface, gradient through the finite-difference derivative of P, and
    ``HOLD |y - P(y)|²`` keeps y near the surface) or at y itself with the penalty
    ``kappa |y - P(y)|²`` (``penalty``: lets a vertex leave a feature the projection collapses
    onto, an apex or an edge).
    """

    def __init__(
        self,
        elements: _Elements,
        vertices: np.ndarray,
        moving: np.ndarray,
        sliding: np.ndarray,
        project: Callable[[np.ndarray], np.ndarray] | None,
        length: float,
        lam: float,
        inside: _Inside | None = None,
        project_normals: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray | None]] | None = None,
    ) -> None:
        import scipy.sparse as sp

        from archcad.mapping.energy import energy_and_gradient

        self.energy_and_gradient = energy_and_gradient  # imported once per problem, not per evaluation
        held = np.setdiff1d(np.arange(len(vertices)), moving)
        active = np.flatnonzero(elements.moved_by(moving))  # elements that move at all
        used, corners = np.unique(elements.corners[active], return_inverse=True)
        rows = sp.csc_matrix(elements.points[used])
        self.corners = np.ascontiguousarray(corners.reshape(-1, 4), dtype=np.int64)
        self.inverse = np.ascontiguousarray(elements.inverse[active])
        # The points in mm from z (units of L): part @ z + offset (the held vertices' share).
        self.part = (rows[:, moving] * length).tocsr()
        self.part_t = self.part.T.tocsr()
        self.offset = np.asarray(rows[:, held] @ vertices[held])
        self.weight = np.ascontiguousarray(elements.weight[active])
        self.length, self.lam = length, lam
        self.sliding = np.flatnonzero(np.isin(moving, sliding))  # positions within ``moving``
        self.sliding_ids = moving[self.sliding]
        self.surface_part = np.full(self.sliding.size, -1, dtype=np.int64)
        self.restricted = self.surface_part >= 0
        self.part_projects: list[Callable[[np.ndarray], np.ndarray]] = []
        self.project = project
        self.project_normals = project_normals
        self.rough = np.zeros(0, dtype=np.int64)  # sliding points without a normal at the last evaluation
        self.mode = "projected"
        self.kappa = 0.0
        self.eps = 1.0
        self.inside = inside
        self.inside_weight = INSIDE_WEIGHTS[0]
        if inside is not None:
            self._inside_points(inside, vertices, moving, held, sliding)

    def _inside_points(
        self, inside: _Inside, vertices: np.ndarray, moving: np.ndarray, held: np.ndarray, sliding: np.ndarray
    ) -> None:
        """The points kept inside: the moving vertices that do not slide, and the centres of cells they move."""
        import scipy.sparse as sp

        n_v = len(vertices)
        free = np.setdiff1d(moving, sliding)
        cells = np.unique(inside.cell_mean_csc[:, moving].tocsr().nonzero()[0])
        rows = sp.vstack([sp.identity(n_v, format="csr")[free], inside.cell_mean[cells]], format="csc")
        self.points_part = rows[:, moving].tocsr()
        self.points_part_t = self.points_part.T.tocsr()
        self.points_offset = np.asarray(rows[:, held] @ vertices[held]) / self.length
        self.active = np.arange(self.points_part.shape[0])

    def refresh_inside(self, z: np.ndarray) -> int:
        """Keep in the penalty only the points within ``INSIDE_BAND`` of the surface or outside it.

        Returns how many points are outside. Not in the soft-surface phase (``penalty``), which
        only frees sliding vertices from collapsed features: the inside is kept by the
        exact-surface phase and the free vertices' optimisation that follow.
        """
        if self.inside is None or self.mode == "penalty":
            return 0
        x, _ = self._place(z, False)
        q = (self.points_part @ x + self.points_offset) * self.length
        d, _ = self.inside.signed(q)
        self.active = np.flatnonzero(d / self.length > -INSIDE_BAND)
        return int(np.count_nonzero(d > 0))

    def inside_penalty(self, x: np.ndarray) -> tuple[float, np.ndarray | None]:
        """κ Σ max(d + m, 0)² over the active points at positions ``x`` (units of L), and its gradient."""
        if self.inside is None or self.mode == "penalty" or not self.active.size:
            return 0.0, None
        part = self.points_part[self.active]
        q = part @ x + self.points_offset[self.active]
        d, grad = self.inside.signed(q * self.length)
        excess = np.maximum(d / self.length + INSIDE_MARGIN, 0.0)
        total = self.inside_weight * float(excess @ excess)
        return total, part.T @ (2.0 * self.inside_weight * excess[:, None] * grad)

    def restrict(self, parts: np.ndarray, projects: list[Callable[[np.ndarray], np.ndarray]]) -> None:
        """Sliding vertex ``i`` with ``parts[i] = k >= 0`` (n_v,) slides by ``projects[k]``, a part of the surface.

        They have no normals of the whole surface: their derivative is by finite differences.
        """
        self.surface_part = parts[self.sliding_ids]
        self.restricted = self.surface_part >= 0
        self.part_projects = projects

    def _project(self, y: np.ndarray, index: np.ndarray | None = None) -> np.ndarray:
        """P of the points ``y`` (units of L) of the sliding vertices at ``index`` (default: all, in order)."""
        assert self.project is not None
        part = self.surface_part if index is None else self.surface_part[index]
        projected: np.ndarray = _project_parts(self.project, self.part_projects, part, y * self.length) / self.length
        return projected

    def _place(self, z: np.ndarray, derivative: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Positions (n_moving, 3) and, with ``derivative``, dP_i/dy_k (n_sliding, 3, 3) of the sliding ones.

        With the target's normals n at P(y) the derivative is the tangent projector ``I - n nᵀ``
        (exact on the surface, where the hold term drives y); finite differences where the
        target gives none (an edge, an apex) or gives no normals at all.
        """
        x = z.reshape(-1, 3).copy()
        if self.mode != "projected" or not self.sliding.size:
            return x, None
        y = x[self.sliding]
        if not derivative:
            x[self.sliding] = self._project(y)
            return x, None
        n = len(y)
        every = np.arange(n)
        if self.project_normals is None or not _ANALYTIC_DERIVATIVE:
            probes = np.concatenate([y, *(y + FD_STEP * e for e in np.eye(3))])
            p = self._project(probes, np.tile(every, 4)).reshape(4, n, 3)
            x[self.sliding] = p[0]
            return x, ((p[1:] - p[0]) / FD_STEP).transpose(1, 2, 0)
        # The finite-difference probes of the points that had no normal last time go in the same call.
        guess = self.rough if self.rough.size and self.rough.max() < n else np.zeros(0, dtype=np.int64)
        probe = np.concatenate([y, *(y[guess] + FD_STEP * e for e in np.eye(3))])
        projected, normals = self.project_normals(probe * self.length)
        normal = np.full(y.shape, np.nan) if normals is None else normals[:n].copy()
        if self.restricted.any():  # on their part of the surface, by finite differences
            index = np.concatenate([every, np.tile(guess, 3)])
            mine = self.restricted[index]
            projected = projected.copy()
            projected[mine] = self._project(probe[mine], index[mine]) * self.length
            normal[self.restricted] = np.nan
        p0 = projected[:n] / self.length
        x[self.sliding] = p0
        dp = np.eye(3) - normal[:, :, None] * normal[:, None, :]
        rough = np.flatnonzero(np.isnan(normal).any(axis=1))
        known = np.isin(rough, guess)
        if known.any():
            at = np.searchsorted(guess, rough[known])
            p = projected[n:].reshape(3, guess.size, 3)[:, at] / self.length
            dp[rough[known]] = ((p - p0[rough[known]]) / FD_STEP).transpose(1, 2, 0)
        missing = rough[~known]
        if missing.size:
            p = self._project(np.concatenate([y[missing] + FD_STEP * e for e in np.eye(3)]), np.tile(missing, 3))
            dp[missing] = ((p.reshape(3, missing.size, 3) - p0[missing]) / FD_STEP).transpose(1, 2, 0)
        self.rough = rough
        return x, dp

    def points(self, x: np.ndarray) -> np.ndarray:
        """Positions (mm) of the elements' points with the moving vertices at ``x`` (units of L)."""
        points: np.ndarray = self.part @ x + self.offset
        return points

    def min_det(self, z: np.ndarray) -> float:
        det = _det(_jacobians(self.corners, self.inverse, self.points(self._place(z, False)[0])))
        return float(det.min(initial=np.inf))

    def __call__(self, z: np.ndarray) -> tuple[float, np.ndarray]:
        x, dp = self._place(z, True)
        total, g_points = self.energy_and_gradient(
            self.corners, self.inverse, self.points(x), self.weight, self.eps, self.lam
        )
        gx = self.part_t @ g_points
        penalty, g_inside = self.inside_penalty(x)
        if g_inside is not None:
            total += penalty
            gx += g_inside
        if self.sliding.size:
            y = z.reshape(-1, 3)[self.sliding]
            if dp is not None:  # through the projection; y held near the surface
                gx[self.sliding] = np.einsum("nik,ni->nk", dp, gx[self.sliding])
                r, weight = y - x[self.sliding], HOLD
            else:
                r, weight = y - self._project(y), self.kappa
            total += weight * float(np.sum(r * r))
            gx[self.sliding] += 2.0 * weight * r
        return total, gx.ravel()


def _project_parts(
    project: Callable[[np.ndarray], np.ndarray],
    parts: list[Callable[[np.ndarray], np.ndarray]],
    part: np.ndarray,
    points: np.ndarray,
) -> np.ndarray:
    """Closest points of (n, 3) ``points``: on the surface, or on part ``part[i] >= 0`` of it."""
    out = np.asarray(project(points), dtype=float).copy()
    for k in np.unique(part[part >= 0]):
        mine = part == k
        out[mine] = parts[int(k)](points[mine])
    return out


class _Minimised(Protocol):
    """What :func:`_minimise` drives: E_ε and its gradient at z, the smallest det J, the inside's penalty."""

    eps: float
    inside_weight: float

    def __call__(self, z: np.ndarray) -> tuple[float, np.ndarray]: ...

    def min_det(self, z: np.ndarray) -> float: ...

    def refresh_inside(self, z: np.ndarray) -> int: ...


def _minimise(problem: _Minimised, z: np.ndarray, patience: int | None) -> tuple[np.ndarray, int]:
    """The paper's loop: L-BFGS on E_ε, then ε from the smallest determinant. Returns z and the L-BFGS iterations.

    Stops when every element is positive and the energy settled, after OUTER_ITERATIONS
    updates of ε, or (``patience``) after that many updates with an element still not positive.
    """
    from scipy.optimize import minimize

    dmin = problem.min_det(z)
    problem.eps = float(np.sqrt(1e-12 + 0.04 * dmin**2)) if dmin <= 0 else EPS_BARRIER
    iterations = tangled = 0
    problem.refresh_inside(z)
    for _ in range(OUTER_ITERATIONS):
        before, _ = problem(z)
        result = minimize(problem, z, jac=True, method="L-BFGS-B", options=LBFGS)
        z, after = result.x, float(result.fun)
        iterations += int(result.nit)
        dmin = problem.min_det(z)
        settled = abs(before - after) <= ENERGY_RTOL * abs(after)
        if problem.refresh_inside(z) and problem.inside_weight < INSIDE_WEIGHTS[1]:
            problem.inside_weight *= 10.0  # a point still outside: push harder
            settled = False
        if dmin > DEGENERATE_CORNER and settled and problem.eps == EPS_BARRIER:
            break
        tangled = tangled + 1 if dmin <= DEGENERATE_CORNER else 0
        if patience is not None and tangled >= patience:
            break
        sigma = max(1.0 - after / before, 0.1) if before > 0 else 0.1
        mu = (1.0 - sigma) * float(_chi(np.array([dmin]), problem.eps)[0][0])
        problem.eps = float(2.0 * np.sqrt(mu * (mu - dmin))) if dmin < mu else EPS_BARRIER
    return z, iterations


def _cells_vertices(template: Template, cells: np.ndarray, rings: int) -> np.ndarray:
    """Vertices of ``cells`` and of the cells ``rings`` face-neighbours away."""
    pairs = template.cell_pairs
    for _ in range(rings):
        cells = np.unique(np.concatenate([cells, pairs[np.isin(pairs, cells).any(axis=1)].ravel()]))
    corner_cell = template.face_cell[template.corner_face]
    return np.unique(template.face_vertices[np.isin(corner_cell, cells)])


def _boundary_volume(template: Template, vertices: np.ndarray) -> float:
    """Signed volume enclosed by the fan triangles of the boundary faces at ``vertices`` (mm^3)."""
    moved = template.with_vertices(vertices)
    face = moved.corner_face
    keep = moved.boundary_faces[face]
    c = moved.face_centres[face][keep]
    a = vertices[moved.face_vertices][keep]
    b = vertices[moved.face_vertices[moved.corner_next]][keep]
    return float(np.einsum("ij,ij->i", c, np.cross(a, b)).sum() / 6.0)


@contextmanager
def single_threaded_blas() -> Iterator[None]:
    """BLAS on one thread inside: L-BFGS makes many tiny BLAS calls, which threads make many times slower
    on busy cores, and a thread count that depends on the machine would change the result's last bits.

    scipy's optimiser and sparse solvers are imported first: a BLAS library loaded only after the limit
    was set would keep its threads (and the first untangling in a process would differ from the next).
    """
    import scipy.optimize  # loads the BLAS library that the limit must reach
    import scipy.sparse.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def foldover_free(
    reference: Template,
    vertices: np.ndarray,
    surface: np.ndarray,
    project: Callable[[np.ndarray], np.ndarray] | None = None,
    *,
    around: int | None = None,
    volume_weight: float = 1.0,
    inside: TargetShape | None = None,
    restricted: Sequence[tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]] | None = None,
) -> Untangled:
    """Untangle and optimise ``vertices`` (n_v, 3, mm) of ``reference``'s cells so that no element folds.

    Parameters
    ----------
    reference : the template before mapping (the reference shapes; valid cells)
    vertices : (n_v, 3) float, mm: the mapped positions to start from
    surface : (n_s,) int: ids of the vertices on the target surface (held, or sliding)
    project : (n, 3) -> (n, 3): closest points on the target surface; None: surface
        vertices never move
    around : None: every vertex not on the surface moves (the whole map is optimised);
        k: only the vertices of the cells that are inverted and of the cells up to k
        face-neighbours away, widening to all when that is not enough (a repair that
        leaves the rest of the map as it is; nothing moves when no cell is inverted)
    volume_weight : λ, the weight of the volume term against the shape term
    inside : the target whose inside the vertices not on the surface and the cell centres
        keep to (a penalty, see ``INSIDE_WEIGHT``; needed where the target is not convex); with
        ``around``, cells with their centre or a vertex outside are repaired like inverted ones
    restricted : ((ids, projection), ...): surface vertices that slide only on a part of the
        surface, and that part's closest points (e.g. a :class:`~archcad.mapping.BoundaryPlacement`'s
        vertices that left a flat cap, kept off it: :meth:`BoundaryPlacement.restriction`)

    The energy, the ε schedule and the sliding of surface vertices are described in
    the module docstring. Deterministic (no random numbers).
    """
    with single_threaded_blas():
        return _foldover_free(reference, vertices, surface, project, around, volume_weight, inside, restricted)


def _foldover_free(
    reference: Template,
    vertices: np.ndarray,
    surface: np.ndarray,
    project: Callable[[np.ndarray], np.ndarray] | None,
    around: int | None,
    volume_weight: float,
    inside_target: TargetShape | None,
    restricted: Sequence[tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]] | None = None,
) -> Untangled:
    x = np.array(vertices, dtype=float)
    n_v = reference.n_vertices
    if x.shape != (n_v, 3):
        raise MappingError(f"vertices: expected ({n_v}, 3) positions, got shape {x.shape}")
    on_surface = np.zeros(n_v, dtype=bool)
    on_surface[np.asarray(surface, dtype=np.int64)] = True
    ref_volume = _boundary_volume(reference, reference.vertices)
    if not ref_volume > 0:
        raise MappingError("template: the reference template encloses no volume; it must be valid")
    mapped_volume = _boundary_volume(reference, x)
    if not mapped_volume > 0:
        raise MappingError("vertices: the mapped boundary encloses no volume (is it turned inside out?)")
    scale = (mapped_volume / ref_volume) ** (1.0 / 3.0)
    elements = _elements(reference, scale)
    length = (mapped_volume / max(reference.n_cells, 1)) ** (1.0 / 3.0)

    inside = _Inside(inside_target, reference) if inside_target is not None else None
    # The target's own projection comes with its normals: the analytic derivative of P.
    project_normals = None
    if inside_target is not None and project is not None and project == inside_target.project:
        project_normals = inside_target.project_with_normals
    part_of_surface = np.full(n_v, -1, dtype=np.int64)  # which restricted part a vertex slides on
    part_projects: list[Callable[[np.ndarray], np.ndarray]] = []
    if restricted is not None and project is not None:
        for ids, part_project in restricted:
            ids = np.asarray(ids, dtype=np.int64)
            part_of_surface[ids[on_surface[ids]]] = len(part_projects)
            part_projects.append(part_project)

    def project_ids(points: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """The closest points of (n, 3) ``points`` of the vertices ``ids`` on their part of the surface."""
        assert project is not None
        return _project_parts(project, part_projects, part_of_surface[ids], points)

    def bad_cells(positions: np.ndarray) -> np.ndarray:
        return np.unique(elements.cell[_dets(elements, positions) <= DEGENERATE_CORNER])

    def outside_cells(positions: np.ndarray) -> np.ndarray:
        return inside.outside_cells(positions, ~on_surface) if inside is not None else np.zeros(0, dtype=np.int64)

    bad = bad_cells(x)
    before = int(bad.size)
    outside_before = outside_cells(x)
    if around is not None and bad.size == 0 and outside_before.size == 0:
        return Untangled(x, 0, 0, float(_dets(elements, x).min()), 0, 0, 0, 0, 0)
    # Cells that leave the target are repaired like inverted ones: they widen the region and
    # let their surface vertices slide.
    bad = np.union1d(bad, outside_before)
    iterations = stages = moved = slid = off = 0
    plans = _stages(reference, on_surface, around, project is not None)
    for plan, (movable, sliding) in enumerate(plans):
        if stages and bad.size == 0:
            break
        last = plan == len(plans) - 1
        movable_ids = movable(bad)
        free = movable_ids[~on_surface[movable_ids]]
        slide = sliding(bad)
        if slide.size:
            assert project is not None
            moving = np.union1d(free, slide)
            problem = _Problem(elements, x, moving, slide, project, length, volume_weight, inside, project_normals)
            problem.restrict(part_of_surface, part_projects)
            z_soft = x[moving].ravel() / length
            for kappa in PENALTIES:
                z_soft, used = _soft_round(problem, z_soft, kappa)
                iterations += used
            z, used = _exact_round(problem, z_soft)
            iterations += used
            if problem.min_det(z) <= DEGENERATE_CORNER or problem.refresh_inside(z):  # again, closer to the surface
                z_soft, used = _soft_round(problem, z_soft, CLOSER_PENALTY)
                z, used_exact = _exact_round(problem, z_soft)
                iterations += used + used_exact
            soft = x.copy()
            soft[moving] = z_soft.reshape(-1, 3) * length  # near the surface
            x[moving] = z.reshape(-1, 3) * length
            x[slide] = project_ids(x[slide], slide)
            slid = max(slid, int(slide.size))
            if last and bad_cells(x).size and not bad_cells(soft).size:
                x, off = _partly_projected(reference, x, soft, slide, bad_cells)
        elif _held_bad(elements, x, free):  # nothing can move these: go straight to sliding
            continue
        if free.size:
            problem = _Problem(elements, x, free, np.zeros(0, dtype=np.int64), None, length, volume_weight, inside)
            z, used = _minimise(problem, x[free].ravel() / length, None if last or project is None else PATIENCE)
            iterations += used
            x[free] = z.reshape(-1, 3) * length
        moved = int(free.size + slide.size)
        stages += 1
        bad = np.union1d(bad_cells(x), outside_cells(x))
    return Untangled(
        x,
        int(bad_cells(x).size),
        before,
        float(_dets(elements, x).min()),
        moved,
        slid,
        off,
        iterations,
        stages,
        outside=int(outside_cells(x).size),
        outside_before=int(outside_before.size),
    )


def _soft_round(problem: _Problem, z: np.ndarray, kappa: float) -> tuple[np.ndarray, int]:
    """One minimisation with the sliding vertices held near the surface by ``kappa |y - P(y)|²``."""
    problem.mode, problem.kappa = "penalty", kappa
    return _minimise(problem, z, PATIENCE)


def _exact_round(problem: _Problem, z: np.ndarray) -> tuple[np.ndarray, int]:
    """One minimisation with the sliding vertices exactly on the surface (at ``P(y)``)."""
    problem.mode = "projected"
    return _minimise(problem, z, PATIENCE)


def _partly_projected(
    reference: Template,
    projected: np.ndarray,
    soft: np.ndarray,
    slide: np.ndarray,
    bad_cells: Callable[[np.ndarray], np.ndarray],
) -> tuple[np.ndarray, int]:
    """The last resort: sliding vertices of cells that no place on the surface keeps valid stay near it.

    ``soft`` (valid, sliding vertices near the surface) and ``projected`` (on it) differ
    only in the ``slide`` vertices; the vertices of cells inverted on the surface take
    their ``soft`` position, widening until no cell is inverted (at worst all of them).
    Returns the positions and how many vertices stay off the surface.
    """
    out = projected.copy()
    off = np.zeros(len(out), dtype=bool)
    sliding = np.zeros(len(out), dtype=bool)
    sliding[slide] = True
    while True:
        bad = bad_cells(out)
        more = np.zeros(len(out), dtype=bool)
        more[_cells_vertices(reference, bad, 0)] = True
        more &= sliding & ~off
        if not bad.size or not more.any():
            return out, int(off.sum())
        off |= more
        out[off] = soft[off]


def _held_bad(elements: _Elements, vertices: np.ndarray, free: np.ndarray) -> bool:
    """Whether an element that none of the ``free`` vertices moves is inverted or flat."""
    moves = elements.moved_by(free)
    return bool(np.any(_dets(elements, vertices)[~moves] <= DEGENERATE_CORNER))


def _stages(
    reference: Template, on_surface: np.ndarray, around: int | None, can_slide: bool
) -> list[tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]]:
    """The stages in turn, each (movable vertices, sliding surface vertices) as functions of the inverted cells.

    First the free vertices alone (all of them, or those ``around`` the inverted cells),
    then also the surface vertices of the inverted cells, of the cells one and two
    neighbours away, and last every vertex.
    """
    everything = np.arange(reference.n_vertices)
    none = np.zeros(0, dtype=np.int64)

    def near(rings: int | None) -> Callable[[np.ndarray], np.ndarray]:
        if rings is None:
            return lambda bad: everything
        return lambda bad: _cells_vertices(reference, bad, rings)

    def surface_of(rings: int | None) -> Callable[[np.ndarray], np.ndarray]:
        ids = near(rings)

        def surface(bad: np.ndarray) -> np.ndarray:
            v = ids(bad)
            on: np.ndarray = v[on_surface[v]]
            return on

        return surface

    local = near(around)
    wider = near(None if around is None else around + 2)
    if not can_slide:
        return [(local, lambda bad: none), (near(None), lambda bad: none)]
    return [
        (local, lambda bad: none),
        (local, surface_of(0)),
        (local, surface_of(1)),
        (wider, surface_of(2)),
        (near(None), surface_of(None)),
    ]
