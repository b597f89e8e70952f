"""The source region of a mapping (the union of a template's cells) and its alignment to the target.

Every mapping starts from the same placement: the source region is translated and
scaled uniformly so that its centroid and volume equal the target's (no rotation).
:func:`box_fit` is the other start a boundary can take: the template stretched axis by
axis onto the target's bounding box, so that its extreme faces reach the target's
extreme parts.
For the quadratic transport cost this does not change the optimal map (it is
invariant under translating and scaling one side); it puts the template where the
target is, so that closest points, grids and maps are looked up in the right place.

Every cell is split into fan tetrahedra (cell centre, face centre, one face edge),
so the region's volume and centroid are exact for planar faces. Lengths are in mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from archcad.errors import GeometryError, MappingError
from archcad.structure.template import Template
from archcad.target import TargetShape

__all__ = ["Alignment", "Region", "align", "box_fit", "target_centroid", "tetrahedra"]


def tetrahedra(template: Template) -> tuple[np.ndarray, np.ndarray]:
    """The fan tetrahedralisation of every cell.

    Returns
    -------
    corners : (n_t, 4, 3) float, mm
        Tetrahedra (cell centre, face centre, a, b), one for every face edge (a, b);
        positively oriented when the faces are oriented outward.
    cell : (n_t,) int
        The cell of each tetrahedron.
    """
    face = template.corner_face
    nxt = template.corner_next
    a = template.vertices[template.face_vertices]
    b = template.vertices[template.face_vertices[nxt]]
    cell = template.face_cell[face]
    corners = np.stack([template.cell_centres[cell], template.face_centres[face], a, b], axis=1)
    return corners, cell


def _signed_volumes(corners: np.ndarray) -> np.ndarray:
    o = corners[:, 0]
    volumes: np.ndarray = np.einsum("ij,ij->i", corners[:, 1] - o, np.cross(corners[:, 2] - o, corners[:, 3] - o)) / 6.0
    return volumes


def target_centroid(target: TargetShape) -> np.ndarray:
    """(3,) float, mm: the target's centroid, or a :class:`MappingError` if it has none.

    Exact for the analytic shapes and meshes; combinations estimate it from a fixed
    scrambled Sobol sequence (:func:`archcad.target.sobol_centroid`), so it never
    depends on the build's seed.
    """
    try:
        return np.asarray(target.centroid, dtype=float)
    except GeometryError as exc:
        raise MappingError(f"target: {exc}") from exc


@dataclass(frozen=True)
class Alignment:
    """The map x -> scale (x - source_centre) + target_centre: the source placed onto the target.

    ``source_centre`` and ``target_centre`` are (d,) float (mm), ``scale`` is
    dimensionless; calling the alignment maps (n, d) points.
    """

    source_centre: np.ndarray
    target_centre: np.ndarray
    scale: float

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """(n, d) float, mm: ``points`` (n, d) placed onto the target."""
        placed: np.ndarray = (np.asarray(points, dtype=float) - self.source_centre) * self.scale + self.target_centre
        return placed

    def report(self) -> dict[str, float | list[float]]:
        """The alignment as plain JSON values (for a mapping's details)."""
        return {
            "scale": float(self.scale),
            "source_centre": [float(v) for v in self.source_centre],
            "target_centre": [float(v) for v in self.target_centre],
        }

    @classmethod
    def between(
        cls, source_centre: np.ndarray, source_volume: float, target_centre: np.ndarray, target_volume: float
    ) -> Alignment:
        """Same centroid, same volume; in d dimensions (d = len(source_centre)) pass d-dimensional measures.

        A planar mapping passes the areas of the cross-sections (mm^2) as the volumes.
        """
        if not source_volume > 0:
            raise MappingError("template: the template's cells enclose no volume")
        if not target_volume > 0:
            raise MappingError("target: the target shape encloses no volume")
        dim = len(source_centre)
        return cls(
            np.asarray(source_centre, dtype=float),
            np.asarray(target_centre, dtype=float),
            float((target_volume / source_volume) ** (1.0 / dim)),
        )


@dataclass(frozen=True, eq=False)
class Region:
    """The union of a template's cells: its exact volume and centroid, and its alignment to a target.

    Raises :class:`MappingError` for a template without cells, and (on first use of
    :attr:`volume` or :attr:`centroid`) for inverted or degenerate cells.
    """

    template: Template

    def __post_init__(self) -> None:
        if self.template.n_cells == 0:
            raise MappingError("template: the template has no cells, so there is nothing to map")

    @cached_property
    def _tets(self) -> tuple[np.ndarray, np.ndarray]:
        corners, _ = tetrahedra(self.template)
        volumes = _signed_volumes(corners)  # positive for outward faces
        if np.any(volumes < 0) or volumes.sum() <= 0:
            raise MappingError(
                f"template: cells of {self.template!r} are inverted or degenerate "
                "(a fan tetrahedron has non-positive volume); the reference template must be valid"
            )
        return corners, volumes

    @property
    def volume(self) -> float:
        """Total volume of the cells (mm^3)."""
        return float(self._tets[1].sum())

    @property
    def centroid(self) -> np.ndarray:
        """(3,) float, mm: the volume centroid of the cells."""
        corners, volumes = self._tets
        centroid: np.ndarray = (corners.mean(axis=1) * volumes[:, None]).sum(axis=0) / volumes.sum()
        return centroid

    def align(self, target: TargetShape) -> Alignment:
        """The alignment onto ``target``: same centroid (:func:`target_centroid`), same volume."""
        return Alignment.between(self.centroid, self.volume, target_centroid(target), target.volume)


def align(template: Template, target: TargetShape) -> Alignment:
    """The alignment every mapping starts from: ``template``'s cells centred on ``target``, equal volume."""
    return Region(template).align(target)


def box_fit(template: Template, target: TargetShape) -> tuple[np.ndarray, dict[str, Any]]:
    """(n_v, 3) float, mm: the vertices stretched axis by axis onto ``target``'s bounding box, and a report."""
    lo, hi = np.asarray(target.bounds, dtype=float)
    v = template.vertices
    v_lo, v_hi = v.min(axis=0), v.max(axis=0)
    if not np.all(v_hi > v_lo) or not np.all(hi > lo):
        raise MappingError(
            "stretching the template onto the target's bounding box needs a template and a target with extent "
            "along x, y and z"
        )
    scale = (hi - lo) / (v_hi - v_lo)
    fitted = lo + (v - v_lo) * scale
    return fitted, {"fit": "bounding box", "scale": [float(s) for s in scale], "target_box": [lo.tolist(), hi.tolist()]}
