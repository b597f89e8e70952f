"""Quality of a mapped template: inverted cells, spread of volumes, fit to the target.

**Corner tetrahedra.** At every face corner (vertex ``v`` of face ``f`` of cell
``C``, with ``u`` before and ``w`` after ``v`` along ``f``'s outward cycle) the
corner tetrahedron is ``(v, w, u, x)``, where ``x`` is the mean of the other edge
neighbours of ``v`` in ``C`` (those not on ``f``). Its signed volume

.. math:: \\tfrac16 \\big((u - v) \\times (w - v)\\big) \\cdot (x - v)

is positive for a convex cell. At a vertex of degree 3 (every vertex of a cube,
tetrahedron, truncated octahedron...) ``x`` is the third neighbour and the three
face corners give the classic corner tetrahedron of hexahedral meshing; at higher
degree (octahedra) ``x`` averages the remaining neighbours.

**Inverted or degenerate.** A cell counts as inverted (``inverted_cells``) when any
of its corner tetrahedra has a volume at most
:data:`~archcad.tolerances.DEGENERATE_CORNER` times the cell's mean corner volume in
the reference, times the mapping's mean volume ratio (``volume_scale``): negative
volumes, and also exactly flat corners (a vertex and its three neighbours snapped onto
one plane, the flat end of a cone) and round-off.

**Scaled Jacobian.** At a corner, ``6 V / (|u - v| |w - v| |x - v|)``: the signed
volume of the corner tetrahedron over the product of its three edges at ``v``. It
is the standard hexahedral-mesh measure (the determinant of the three unit edge
vectors at a corner: 1 for a right-angled corner, 0 flat, negative inverted),
defined the same way for every cell through its corner tetrahedra. Cells with
non-orthogonal corners start below 1 (sqrt(2)/2 ≈ 0.71 at the corners of a regular
tetrahedron and of a truncated octahedron). ``min_scaled_jacobian`` is the smallest
over all corners of all cells.

**Face triangulation.** Mapped faces are not planar, so the cell's volume is taken
from the fan tetrahedra (cell centre, face centre, face edge) that
:func:`archcad.structure.geometry.cell_volumes` sums; ``min_fan_ratio`` is the
smallest mapped / reference fan tetrahedron volume (after scaling by the mean
volume ratio): at most 0 where a face folds over its cell's centre.

**Volume spread.** The coefficient of variation of ``V_mapped / V_reference`` over
the cells: 0 when the mapping scales every cell alike (what a uniform-density
transport aims at).

**Fit.** Distances of the boundary vertices (vertices of boundary faces) to the
target's surface, how many are farther from it than
:data:`~archcad.tolerances.ON_SURFACE_TOL` of the template's size
(``boundary_off_surface``), and how many vertices and cell centres lie outside the target.

**Shell cells.** ``shell_cells`` counts the cells with every vertex on the template's
boundary (:attr:`archcad.structure.Template.shell_cells`): a map with its boundary on
the target's surface lays such a cell flat on any flat face of the target, so they
tell why a mapping could not keep every boundary vertex on the surface.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, SupportsFloat

import numpy as np

from archcad.errors import ArchcadWarning, MappingError, TemplateError
from archcad.structure.geometry import cell_volumes
from archcad.structure.template import Template
from archcad.target import TargetShape
from archcad.tolerances import DEGENERATE_CORNER, ON_SURFACE_TOL, OUTSIDE_TOL

__all__ = [
    "MappingQuality",
    "check_inverted",
    "check_on_surface",
    "corner_volumes",
    "degenerate_cells",
    "fan_volumes",
    "mapping_quality",
    "scaled_jacobians",
]


def _corner_edges(template: Template) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n_fv, 3) each: the edges u - v, w - v and x - v of the corner tetrahedron at every face corner."""
    fv = template.face_vertices
    nxt = template.corner_next
    prev = np.empty_like(nxt)
    prev[nxt] = np.arange(nxt.size)
    cell = template.face_cell[template.corner_face]
    v = fv
    u, w = fv[prev], fv[nxt]
    # Edge neighbours of v in its cell: the 'next' vertex of every corner of v in that cell.
    key = cell * template.n_vertices + v
    unique_keys, group = np.unique(key, return_inverse=True)
    group = group.ravel()
    counts = np.bincount(group)
    sums = np.zeros((unique_keys.size, 3))
    np.add.at(sums, group, template.vertices[w])
    pts = template.vertices
    others = counts[group] - 2
    if np.any(others < 1):
        raise TemplateError("a cell vertex has fewer than three edges; cells must be closed polyhedra")
    x = (sums[group] - pts[u] - pts[w]) / others[:, None]
    return pts[u] - pts[v], pts[w] - pts[v], x - pts[v]


def corner_volumes(template: Template) -> np.ndarray:
    """(n_fv,) float: signed volume of the corner tetrahedron at every face corner (mm^3)."""
    a, b, c = _corner_edges(template)
    volumes: np.ndarray = np.einsum("ij,ij->i", np.cross(a, b), c) / 6.0
    return volumes


def scaled_jacobians(template: Template) -> np.ndarray:
    """(n_fv,) float: ``6 V / (|u - v| |w - v| |x - v|)`` of the corner tetrahedron at every face corner.

    The determinant of the three unit edge vectors at the corner: 1 for a right angle,
    0 when flat, negative when inverted; 0 where an edge has length 0.
    """
    a, b, c = _corner_edges(template)
    lengths = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
    det = np.einsum("ij,ij->i", np.cross(a, b), c)
    jacobians: np.ndarray = np.divide(det, lengths, out=np.zeros_like(det), where=lengths > 0)
    return jacobians


def fan_volumes(template: Template) -> np.ndarray:
    """(n_fv,) float: signed volume of the fan tetrahedron (cell centre, face centre, a, b) of each face edge, mm^3."""
    face = template.corner_face
    o = template.cell_centres[template.face_cell[face]]
    c = template.face_centres[face] - o
    a = template.vertices[template.face_vertices] - o
    b = template.vertices[template.face_vertices[template.corner_next]] - o
    volumes: np.ndarray = np.einsum("ij,ij->i", c, np.cross(a, b)) / 6.0
    return volumes


def degenerate_cells(reference: Template, mapped: Template) -> np.ndarray:
    """(k,) int, sorted: cells of ``mapped`` that are inverted or degenerate (see the module docstring).

    A corner tetrahedron of volume at most ``DEGENERATE_CORNER`` times its cell's mean
    corner volume in ``reference``, times the mean mapped / reference cell volume ratio.
    """
    ref_corner, map_corner = corner_volumes(reference), corner_volumes(mapped)
    corner_cell = mapped.face_cell[mapped.corner_face]
    ref_vol, map_vol = cell_volumes(reference), cell_volumes(mapped)
    ratio = map_vol / np.where(ref_vol != 0, ref_vol, np.nan)
    scale = float(np.nanmean(ratio)) if np.isfinite(ratio).any() else 1.0
    counts = np.maximum(np.bincount(corner_cell, minlength=mapped.n_cells), 1)
    mean_ref = np.bincount(corner_cell, weights=ref_corner, minlength=mapped.n_cells) / counts
    limit = DEGENERATE_CORNER * abs(scale) * mean_ref[corner_cell]
    return np.unique(corner_cell[map_corner <= limit])


@dataclass(frozen=True)
class MappingQuality:
    """How well a mapped template (same cells as its reference) fills the target.

    The fields from ``boundary_vertices`` on are None without a target.
    """

    cells: int
    inverted_cells: int = 0
    """Cells inverted or degenerate: a corner tetrahedron of (relatively) at most DEGENERATE_CORNER volume."""
    inverted: tuple[int, ...] = ()
    """Ids of inverted cells (at most 20)."""
    min_corner_ratio: float | None = None
    """Smallest mapped / reference corner volume, after scaling by the mean volume ratio."""
    min_fan_ratio: float | None = None
    """Smallest mapped / reference volume of a fan tetrahedron (cell centre, face centre, face
    edge: the triangulation of the non-planar mapped faces), after scaling by the mean volume ratio."""
    min_scaled_jacobian: float | None = None
    """Smallest scaled Jacobian over the corners of all cells (1: right angle, 0: flat, < 0: inverted)."""
    volume_scale: float | None = None
    """Mean mapped / reference cell volume."""
    volume_cv: float | None = None
    """Coefficient of variation of the cell volume ratios (0: every cell scaled alike)."""
    volume_ratio_min: float | None = None
    volume_ratio_max: float | None = None
    """Extreme volume ratios, relative to the mean."""
    shell_cells: int = 0
    """Cells with every vertex on the template's boundary (see the module docstring)."""
    boundary_vertices: int | None = None
    boundary_distance_mean: float | None = None
    boundary_distance_max: float | None = None
    """Distances of the boundary vertices to the target's surface (mm)."""
    boundary_off_surface: int | None = None
    """Boundary vertices farther than ON_SURFACE_TOL of the template's size from the surface."""
    vertices_outside: int | None = None
    cell_centres_outside: int | None = None

    def to_json(self) -> dict[str, Any]:
        """JSON-ready; keys of what was not measured are left out."""
        out: dict[str, Any] = {}
        for item in fields(self):
            value = getattr(self, item.name)
            if item.name == "inverted":
                value = list(value)
            elif value is None and item.name in _TARGET_FIELDS:
                continue
            out[item.name] = value
        return out

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> MappingQuality:
        """The inverse of :meth:`to_json` (unknown keys are ignored)."""
        names = {item.name for item in fields(cls)}
        values = {k: v for k, v in doc.items() if k in names}
        values["inverted"] = tuple(values.get("inverted", ()))
        return cls(**values)


_TARGET_FIELDS = frozenset(
    (
        "boundary_vertices",
        "boundary_distance_mean",
        "boundary_distance_max",
        "boundary_off_surface",
        "vertices_outside",
        "cell_centres_outside",
    )
)


def mapping_quality(reference: Template, mapped: Template, target: TargetShape | None) -> MappingQuality:
    """How well ``mapped`` (same cells as ``reference``) fills ``target``. Deterministic: no timings."""
    if mapped.n_cells != reference.n_cells or mapped.n_vertices != reference.n_vertices:
        raise TemplateError(
            f"mapped template ({mapped.n_cells} cells, {mapped.n_vertices} vertices) does not match "
            f"the reference ({reference.n_cells} cells, {reference.n_vertices} vertices)"
        )
    if reference.n_cells == 0:
        return MappingQuality(cells=0)
    ref_corner, map_corner = corner_volumes(reference), corner_volumes(mapped)
    bad = degenerate_cells(reference, mapped)
    ref_vol, map_vol = cell_volumes(reference), cell_volumes(mapped)
    ratio = map_vol / np.where(ref_vol != 0, ref_vol, np.nan)
    mean_ratio = float(np.nanmean(ratio))
    scaled = ratio / mean_ratio if mean_ratio != 0 else ratio
    corner_ratio = map_corner / np.where(ref_corner != 0, ref_corner, np.nan) / (mean_ratio or 1.0)
    ref_fan = fan_volumes(reference)
    fan_ratio = fan_volumes(mapped) / np.where(ref_fan != 0, ref_fan, np.nan) / (mean_ratio or 1.0)
    measured: dict[str, Any] = {
        "cells": reference.n_cells,
        "inverted_cells": int(bad.size),
        "inverted": tuple(int(c) for c in bad[:20]),
        "min_corner_ratio": _float(np.nanmin(corner_ratio)),
        "min_fan_ratio": _float(np.nanmin(fan_ratio)),
        "min_scaled_jacobian": _float(np.min(scaled_jacobians(mapped))),
        "volume_scale": _float(mean_ratio),
        "volume_cv": _float(np.nanstd(scaled)),
        "volume_ratio_min": _float(np.nanmin(scaled)),
        "volume_ratio_max": _float(np.nanmax(scaled)),
        "shell_cells": int(np.count_nonzero(reference.shell_cells)),
    }
    if target is not None:
        boundary = np.unique(mapped.face_vertices[np.repeat(mapped.boundary_faces, mapped.face_sizes)])
        size = float(np.ptp(mapped.vertices, axis=0).max()) or 1.0
        tol = OUTSIDE_TOL * size
        dist = np.abs(target.signed_distance(mapped.vertices[boundary])) if boundary.size else np.zeros(0)
        outside = target.signed_distance(mapped.vertices) > tol
        centres_out = ~target.contains(mapped.cell_centres)
        measured.update(
            {
                "boundary_vertices": int(boundary.size),
                "boundary_distance_mean": _float(dist.mean()) if dist.size else 0.0,
                "boundary_distance_max": _float(dist.max()) if dist.size else 0.0,
                "boundary_off_surface": int(np.count_nonzero(dist > ON_SURFACE_TOL * size)),
                "vertices_outside": int(outside.sum()),
                "cell_centres_outside": int(centres_out.sum()),
            }
        )
    return MappingQuality(**measured)


def check_inverted(
    quality: MappingQuality, *, fail: bool, key: str = "mapping.fail_on_inverted", default_of: str | None = None
) -> None:
    """Warn loudly about inverted or degenerate cells, or raise :class:`MappingError` when ``fail``.

    ``default_of`` names the mapping plugin whose default ``fail`` is (the spec left ``key``
    unset), for the message.
    """
    count = quality.inverted_cells
    if count == 0:
        return
    cells = ", ".join(str(c) for c in quality.inverted)
    message = (
        f"the mapping inverted or flattened {count} of {quality.cells} cells (cells {cells}); "
        "try more samples, another mapping, or a template that fits the target better"
    )
    if fail:
        why = f" (the default of the {default_of!r} mapping; set it to false to only warn)" if default_of else ""
        raise MappingError(f"{key} is true{why} and {message}")
    warnings.warn(f"{message} (set {key}: true to make this an error)", ArchcadWarning, stacklevel=2)


def check_on_surface(quality: MappingQuality, mapping: str) -> None:
    """Warn when ``mapping``, which maps onto a target, left boundary vertices off its surface.

    With shell cells in the template the warning says why that can be unavoidable and
    what to do about it (leave them out of the template).
    """
    off = quality.boundary_off_surface
    if not off:
        return
    message = (
        f"the {mapping!r} mapping left {off} of {quality.boundary_vertices} boundary vertices off the "
        f"target's surface (up to {quality.boundary_distance_max:.3g} mm)"
    )
    if quality.shell_cells:
        message += (
            f"; {quality.shell_cells} of the template's {quality.cells} cells are shell cells (every vertex on "
            "its boundary), which lie flat wherever all their vertices reach one flat face of the target, so "
            "the mapping kept them valid off the surface: leave them out (honeycomb template: shell_cells: drop, "
            f"which keeps {quality.cells - quality.shell_cells} cells) or take a template with more cells across"
        )
    else:
        message += "; try another mapping or a template that fits the target better"
    warnings.warn(message, ArchcadWarning, stacklevel=2)


def _float(value: SupportsFloat) -> float | None:
    """A JSON-ready float: None for NaN or infinity."""
    value = float(value)
    return value if np.isfinite(value) else None
