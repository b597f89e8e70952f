"""Templates: convex polyhedral cells on one shared vertex array.

A template stores its faces as one ragged array (CSR layout): ``face_vertices``
holds the vertex ids of every cell face one after another, ``face_offsets`` says
where each face starts, and ``cell_offsets`` says which faces belong to each cell.
A face shared by two cells appears twice, once per cell, with opposite
orientation; both copies are *cell faces* and have their own ids. Faces are
oriented outward (counter-clockwise seen from outside the cell).

Everything derived (face twins, centres, the adjacency graph) is computed once,
vectorised, and cached on the frozen object.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from archcad.errors import TemplateError

if TYPE_CHECKING:
    import networkx as nx

__all__ = ["Template"]

FloatArray = np.ndarray
IntArray = np.ndarray


def frozen_array(array: np.ndarray) -> np.ndarray:
    """``array`` made read-only (the arrays of frozen geometry objects never change)."""
    array.setflags(write=False)
    return array


_frozen = frozen_array


@dataclass(frozen=True, eq=False)
class Template:
    """Polyhedral cells sharing vertices; the input of mapping and shrinking.

    Attributes
    ----------
    vertices : (n_v, 3) float
        Vertex positions (mm).
    face_vertices : (n_fv,) int
        Vertex ids of all cell faces, concatenated.
    face_offsets : (n_f + 1,) int
        Face ``f`` is ``face_vertices[face_offsets[f]:face_offsets[f + 1]]``.
    cell_offsets : (n_c + 1,) int
        Cell ``c`` owns faces ``cell_offsets[c]:cell_offsets[c + 1]``.
    cell_kinds : tuple of str, length n_c
        What each cell is (``"cube"``, ``"tetrahedron"``, ...); ``""`` if unknown.
    lattice : (3, 3) float or None
        Rows are the lattice vectors of the honeycomb this template was cut from.
    name : str
        A label for reports, e.g. ``"#22 cubic 2x2x2"``.
    """

    vertices: FloatArray
    face_vertices: IntArray
    face_offsets: IntArray
    cell_offsets: IntArray
    cell_kinds: tuple[str, ...] = field(default=())
    lattice: FloatArray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        vertices = np.array(self.vertices, dtype=float)
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise TemplateError(f"vertices must have shape (n, 3), got {vertices.shape}")
        if not np.isfinite(vertices).all():
            bad = int(np.flatnonzero(~np.isfinite(vertices).all(axis=1))[0])
            raise TemplateError(f"vertex {bad} has a non-finite coordinate: {vertices[bad]}")
        face_vertices = np.array(self.face_vertices, dtype=np.int64).ravel()
        face_offsets = np.array(self.face_offsets, dtype=np.int64).ravel()
        cell_offsets = np.array(self.cell_offsets, dtype=np.int64).ravel()
        _check_offsets("face_offsets", face_offsets, face_vertices.size)
        _check_offsets("cell_offsets", cell_offsets, face_offsets.size - 1)
        if face_vertices.size and (face_vertices.min() < 0 or face_vertices.max() >= len(vertices)):
            raise TemplateError(
                f"face vertex ids must lie in [0, {len(vertices)}), got [{face_vertices.min()}, {face_vertices.max()}]"
            )
        lengths = np.diff(face_offsets)
        if lengths.size and lengths.min() < 3:
            bad = int(np.argmin(lengths))
            raise TemplateError(f"face {bad} has {lengths[bad]} vertices; a face needs at least 3")
        faces_per_cell = np.diff(cell_offsets)
        if faces_per_cell.size and faces_per_cell.min() < 4:
            bad = int(np.argmin(faces_per_cell))
            raise TemplateError(f"cell {bad} has {faces_per_cell[bad]} faces; a cell needs at least 4")
        kinds = tuple(self.cell_kinds) or ("",) * (cell_offsets.size - 1)
        if len(kinds) != cell_offsets.size - 1:
            raise TemplateError(f"cell_kinds has {len(kinds)} entries for {cell_offsets.size - 1} cells")
        lattice = None
        if self.lattice is not None:
            lattice = np.array(self.lattice, dtype=float)
            if lattice.shape != (3, 3) or not np.isfinite(lattice).all():
                raise TemplateError(f"lattice must be a finite (3, 3) array, got shape {lattice.shape}")
            lattice = _frozen(lattice)
        object.__setattr__(self, "vertices", _frozen(vertices))
        object.__setattr__(self, "face_vertices", _frozen(face_vertices))
        object.__setattr__(self, "face_offsets", _frozen(face_offsets))
        object.__setattr__(self, "cell_offsets", _frozen(cell_offsets))
        object.__setattr__(self, "cell_kinds", kinds)
        object.__setattr__(self, "lattice", lattice)
        _ = self.face_twin  # validates face sharing and orientation eagerly

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_cells(
        cls,
        vertices: np.ndarray | Sequence[Sequence[float]],
        cells: Sequence[Sequence[Sequence[int]]],
        kinds: Sequence[str] | None = None,
        lattice: np.ndarray | None = None,
        name: str = "",
    ) -> Template:
        """Build a template from nested lists: ``cells[c][k]`` is the k-th face of cell c."""
        faces = [face for cell in cells for face in cell]
        face_offsets = np.zeros(len(faces) + 1, dtype=np.int64)
        face_offsets[1:] = np.cumsum([len(face) for face in faces])
        cell_offsets = np.zeros(len(cells) + 1, dtype=np.int64)
        cell_offsets[1:] = np.cumsum([len(cell) for cell in cells])
        flat = np.fromiter((v for face in faces for v in face), dtype=np.int64, count=face_offsets[-1])
        return cls(
            vertices=np.asarray(vertices, dtype=float),
            face_vertices=flat,
            face_offsets=face_offsets,
            cell_offsets=cell_offsets,
            cell_kinds=tuple(kinds) if kinds is not None else (),
            lattice=lattice,
            name=name,
        )

    def with_vertices(self, vertices: np.ndarray, name: str | None = None) -> Template:
        """The same cells and faces on new vertex positions (what a mapping returns)."""
        vertices = np.asarray(vertices, dtype=float)
        if vertices.shape != self.vertices.shape:
            raise TemplateError(f"new vertices have shape {vertices.shape}, expected {self.vertices.shape}")
        return Template(
            vertices,
            self.face_vertices,
            self.face_offsets,
            self.cell_offsets,
            self.cell_kinds,
            self.lattice,
            self.name if name is None else name,
        )

    # ------------------------------------------------------------------ sizes and access
    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_faces(self) -> int:
        """Number of cell faces (an interior face counts once per cell)."""
        return int(self.face_offsets.size - 1)

    @property
    def n_cells(self) -> int:
        return int(self.cell_offsets.size - 1)

    def face(self, f: int) -> IntArray:
        """Vertex ids of cell face ``f``, outward oriented."""
        return self.face_vertices[self.face_offsets[f] : self.face_offsets[f + 1]]

    def faces_of(self, cell: int) -> range:
        """Ids of the faces of ``cell``."""
        return range(int(self.cell_offsets[cell]), int(self.cell_offsets[cell + 1]))

    def cell_faces(self, cell: int) -> list[IntArray]:
        """The faces of ``cell`` as vertex-id arrays."""
        return [self.face(f) for f in self.faces_of(cell)]

    def cell_vertex_ids(self, cell: int) -> IntArray:
        """Sorted distinct vertex ids of ``cell``."""
        lo, hi = self.face_offsets[self.cell_offsets[cell]], self.face_offsets[self.cell_offsets[cell + 1]]
        return np.unique(self.face_vertices[lo:hi])

    @cached_property
    def face_sizes(self) -> IntArray:
        """(n_f,) int: number of vertices of each face."""
        return _frozen(np.diff(self.face_offsets))

    @cached_property
    def face_cell(self) -> IntArray:
        """(n_f,) int: the cell owning each face."""
        return _frozen(np.repeat(np.arange(self.n_cells), np.diff(self.cell_offsets)))

    @cached_property
    def corner_face(self) -> IntArray:
        """(n_fv,) int: the face of each entry of ``face_vertices`` (a face corner)."""
        return _frozen(np.repeat(np.arange(self.n_faces), self.face_sizes))

    @cached_property
    def corner_next(self) -> IntArray:
        """(n_fv,) int: index of the next corner of the same face (cyclically)."""
        nxt = np.arange(1, self.face_vertices.size + 1)
        nxt[self.face_offsets[1:] - 1] = self.face_offsets[:-1]
        return _frozen(nxt)

    # ------------------------------------------------------------------ face sharing
    @cached_property
    def face_twin(self) -> IntArray:
        """(n_f,) int: the other cell's copy of each face, or -1 on the boundary.

        Raises :class:`TemplateError` when a face is shared by more than two cells,
        two copies have the same orientation, or two cells share more than one face.
        """
        n_f = self.n_faces
        twin = np.full(n_f, -1, dtype=np.int64)
        if n_f == 0:
            return _frozen(twin)
        width = int(self.face_sizes.max())
        padded = np.full((n_f, width), self.n_vertices, dtype=np.int64)
        column = np.arange(self.face_vertices.size) - np.repeat(self.face_offsets[:-1], self.face_sizes)
        padded[self.corner_face, column] = self.face_vertices
        padded.sort(axis=1)
        _, inverse, counts = np.unique(padded, axis=0, return_inverse=True, return_counts=True)
        inverse = inverse.ravel()
        if counts.max() > 2:
            group = int(np.argmax(counts))
            members = np.flatnonzero(inverse == group)
            raise TemplateError(
                f"face with vertices {self.face(int(members[0])).tolist()} is shared by "
                f"{counts[group]} cells {self.face_cell[members].tolist()}; "
                "at most two cells may share a face"
            )
        order = np.argsort(inverse, kind="stable")
        shared = counts[inverse[order]] == 2
        pairs = order[shared].reshape(-1, 2)
        twin[pairs[:, 0]] = pairs[:, 1]
        twin[pairs[:, 1]] = pairs[:, 0]
        same_cell = self.face_cell[pairs[:, 0]] == self.face_cell[pairs[:, 1]]
        if same_cell.any():
            f = int(pairs[np.argmax(same_cell), 0])
            raise TemplateError(f"cell {self.face_cell[f]} lists face {self.face(f).tolist()} twice")
        self._check_opposite_orientation(pairs)
        cells = np.sort(self.face_cell[pairs], axis=1)
        _, multiplicity = np.unique(cells, axis=0, return_counts=True)
        if multiplicity.size and multiplicity.max() > 1:
            dup = np.unique(cells, axis=0)[int(np.argmax(multiplicity))]
            raise TemplateError(f"cells {dup[0]} and {dup[1]} share more than one face")
        return _frozen(twin)

    def _check_opposite_orientation(self, pairs: IntArray) -> None:
        """Twin faces must traverse their shared vertices in opposite directions."""
        if pairs.size == 0:
            return
        n_v = self.n_vertices
        first = self.face_offsets[pairs[:, 0]]
        a = self.face_vertices[first]
        b = self.face_vertices[self.corner_next[first]]
        edge_keys = (self.corner_face * n_v + self.face_vertices) * n_v + self.face_vertices[self.corner_next]
        wanted = (pairs[:, 1] * n_v + b) * n_v + a
        sorted_keys = np.sort(edge_keys)
        pos = np.clip(np.searchsorted(sorted_keys, wanted), 0, sorted_keys.size - 1)
        ok = sorted_keys[pos] == wanted
        if not ok.all():
            f, g = pairs[int(np.argmin(ok))]
            raise TemplateError(
                f"cells {self.face_cell[f]} and {self.face_cell[g]} share face "
                f"{self.face(int(f)).tolist()} with the same orientation; faces must be oriented "
                "outward, so a shared face appears reversed in its two cells"
            )

    @cached_property
    def boundary_faces(self) -> IntArray:
        """(n_f,) bool: faces on the boundary of the template (no twin)."""
        return _frozen(self.face_twin < 0)

    @cached_property
    def boundary_cells(self) -> IntArray:
        """(n_c,) bool: cells with at least one boundary face."""
        mask = np.zeros(self.n_cells, dtype=bool)
        mask[self.face_cell[self.boundary_faces]] = True
        return _frozen(mask)

    @cached_property
    def shell_cells(self) -> IntArray:
        """(n_c,) bool: cells with every vertex on a boundary face (no vertex inside the template).

        A mapping puts every vertex of such a cell onto the target's surface, so on a flat
        face of the target the cell is flat: it can only straddle an edge or lie where the
        surface is curved. The corner tetrahedra of a block of #1 and the cells that stick
        out of a coarse ball region are shell cells; the cells of a block of cubes are not.
        """
        on_boundary = np.zeros(self.n_vertices, dtype=bool)
        on_boundary[self.face_vertices[np.repeat(self.boundary_faces, self.face_sizes)]] = True
        corner_cell = self.face_cell[self.corner_face]
        inside = np.bincount(corner_cell, weights=~on_boundary[self.face_vertices], minlength=self.n_cells)
        return _frozen(inside == 0)

    @cached_property
    def interior_face_pairs(self) -> IntArray:
        """(n_e, 2) int: each interior face once as (face of lower cell, its twin), sorted."""
        f = np.flatnonzero((self.face_twin >= 0) & (np.arange(self.n_faces) < self.face_twin))
        return _frozen(np.column_stack([f, self.face_twin[f]]).astype(np.int64).reshape(-1, 2))

    @cached_property
    def cell_pairs(self) -> IntArray:
        """(n_e, 2) int: the two cells of each row of :attr:`interior_face_pairs`."""
        return _frozen(self.face_cell[self.interior_face_pairs].reshape(-1, 2))

    # ------------------------------------------------------------------ centres
    @cached_property
    def cell_centres(self) -> FloatArray:
        """(n_c, 3) float: mean of each cell's distinct vertices (o_i of Eq. 1)."""
        n_v = self.n_vertices
        keys = np.unique(self.face_cell[self.corner_face] * n_v + self.face_vertices)
        cells, verts = np.divmod(keys, n_v)
        counts = np.bincount(cells, minlength=self.n_cells)
        sums = np.zeros((self.n_cells, 3))
        np.add.at(sums, cells, self.vertices[verts])
        return _frozen(sums / counts[:, None])

    @cached_property
    def face_centres(self) -> FloatArray:
        """(n_f, 3) float: mean of each face's vertices (c_p)."""
        sums = np.zeros((self.n_faces, 3))
        np.add.at(sums, self.corner_face, self.vertices[self.face_vertices])
        return _frozen(sums / self.face_sizes[:, None])

    # ------------------------------------------------------------------ graph
    def graph(self) -> nx.Graph:
        """The cell adjacency graph: a node per cell, an edge per interior face.

        Each edge carries ``faces = {cell_u: face_u, cell_v: face_v}``; nodes carry
        ``kind`` and ``boundary``.
        """
        import networkx as nx

        graph = nx.Graph()
        for c in range(self.n_cells):
            graph.add_node(c, kind=self.cell_kinds[c], boundary=bool(self.boundary_cells[c]))
        for (f, g), (u, v) in zip(self.interior_face_pairs.tolist(), self.cell_pairs.tolist(), strict=True):
            graph.add_edge(u, v, faces={u: f, v: g})
        return graph

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        return f"<Template{label}: {self.n_cells} cells, {self.n_faces} cell faces, {self.n_vertices} vertices>"


def _check_offsets(name: str, offsets: np.ndarray, total: int) -> None:
    if offsets.size == 0 or offsets[0] != 0 or offsets[-1] != total or np.any(np.diff(offsets) < 0):
        raise TemplateError(
            f"{name} must start at 0, never decrease and end at {total}; got "
            f"{offsets[:3].tolist()}...{offsets[-3:].tolist()}"
        )
