"""The ``ot`` mapping: optimal transport of the template region onto the target.

Steps: align the template's cells with the target (same centroid and volume); lay a
regular grid over both whose cells inside the source number ``samples``; measure
both regions on it (:mod:`archcad_ot.grid`); solve the transport by the
back-and-forth method (:mod:`archcad_ot.bfm`); give each template vertex the image
of the map there; optionally snap the boundary vertices onto the target surface and
repair the cells that snapping inverted (:func:`archcad.mapping.foldover_free`). Where
that repair cannot keep every cell valid with every boundary vertex on the surface (the
transport can stretch a cell whose every vertex is on the boundary along a curved side
until it is only a sliver on it), the boundary is placed a second time from the template
stretched onto the target's bounding box (:func:`archcad.mapping.box_fit`, as the
``harmonic`` mapping does), the interior kept from the transport, and repaired again;
the second start is kept only if it leaves nothing invalid, off the surface or outside
(the details' ``snap_repair.second_start``). Where neither is clean (shell cells facing a
flat face of the target), the template is mapped a third time with its boundary along rays
from the target's centre (:func:`archcad.mapping.star_start`; the transport is then not
used), kept if clean (``snap_repair.star_start``).
``planar: true`` does the same in the xy plane onto a
:class:`~archcad.target.PlanarShape` (an extruded outline) and maps z affinely onto
the extrusion's thickness.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from pydantic import Field

from archcad.context import Context
from archcad.errors import ConvergenceError, MappingError
from archcad.kinds import Mapping, MappingResult, PluginParams
from archcad.mapping import (
    Alignment,
    Region,
    boundary_triangles,
    boundary_vertices,
    box_fit,
    cached,
    check_topology,
    foldover_free,
    place_boundary,
    star_start,
    target_centroid,
)
from archcad.structure.template import Template
from archcad.target import PlanarShape, TargetShape, Transformed
from archcad_ot.grid import (
    Density,
    Intervals,
    Lattice,
    density,
    intervals_from_inside_test,
    intervals_from_triangles,
    target_intervals,
)

if TYPE_CHECKING:
    from archcad_ot.bfm import BFMResult

__all__ = ["OTParams", "OptimalTransport", "transport_vertices"]

BYTES_PER_CELL = 400
"""Rough peak memory per grid cell (densities, potentials, transforms, corner maps, pieces)."""
MARGIN = 2
"""Empty grid cells around the source and the target."""
REPAIR_RINGS = 2
"""Cells around an inverted one whose vertices the repair after snapping may move first."""


class OTParams(PluginParams):
    """Parameters of the ``ot`` mapping."""

    samples: int = Field(
        100_000, ge=1000, le=20_000_000, description="Grid cells in the source (step = (volume / samples)^(1/d))."
    )
    tolerance: float = Field(
        0.02, gt=0, le=10, description="Stop when no grid cell's mass is off by more than this fraction of a cell."
    )
    max_l1_error: float = Field(
        0.2, gt=0, le=2, description="Fail when the L1 mass error (relative to the total) stays above this."
    )
    max_iterations: int = Field(60, ge=1, le=1000, description="Back-and-forth iterations at most.")
    patience: int = Field(8, ge=1, le=1000, description="Stop after this many iterations without a smaller L1 error.")
    lines: int = Field(
        4, ge=2, le=16, multiple_of=2, description="Cutting lines per grid cell across, to measure the shapes."
    )
    interpolation: Literal["linear", "nearest"] = Field(
        "linear", description="Vertex images: the map interpolated at the vertex, or at the nearest sample (paper)."
    )
    snap_boundary: bool = Field(True, description="Place boundary vertices exactly on the target surface.")
    second_start: bool = Field(
        True,
        description=(
            "Where the repair after snapping leaves a cell invalid or a vertex off the surface, place the "
            "boundary again from the target's bounding box and keep that if it is clean."
        ),
    )
    star_start: bool = Field(
        True,
        description=(
            "Where the repairs still leave a cell invalid, a vertex off the surface or a cell outside, map again "
            "with the boundary along rays from the target's centre (a star-shaped target) and keep that if it is "
            "clean (the transport is then not used)."
        ),
    )
    planar: bool = Field(False, description="Map in the xy plane onto an extruded outline (Fig. 1g).")


def _check_memory(cells: float, key: str = "mapping.params.samples") -> None:
    need = cells * BYTES_PER_CELL
    try:
        available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return
    if need > available:
        raise MappingError(
            f"{key}: the transport grid would have {cells:,.0f} cells and need about {need / 2**30:.1f} GiB, "
            f"more than the {available / 2**30:.1f} GiB available; lower 'samples'"
        )


def _lattice(boxes: list[np.ndarray], step: float) -> Lattice:
    """A grid of cell side ``step`` holding every box with a margin, sides of FFT-friendly lengths."""
    from scipy.fft import next_fast_len

    lo = np.min([b[0] for b in boxes], axis=0) - MARGIN * step
    hi = np.max([b[1] for b in boxes], axis=0) + MARGIN * step
    wanted = np.ceil((hi - lo) / step).astype(int)
    shape = tuple(int(next_fast_len(int(n), real=True)) for n in wanted)
    # Centred on the boxes: a shape symmetric about its centre gets a symmetric grid.
    return Lattice(0.5 * (lo + hi) - 0.5 * step * np.asarray(shape), float(step), shape)


def _solve(lattice: Lattice, mu: Density, nu: Density, params: OTParams, context: Context) -> BFMResult:
    from archcad_ot.bfm import solve_bfm

    with context.progress.task("optimal transport (back-and-forth)", total=params.max_iterations) as task:

        def on_iteration(k: int, worst: float, l1: float) -> None:
            task.update(completed=k, description=f"optimal transport, largest cell error {worst:.2g}, L1 {l1:.2g}")

        result = solve_bfm(
            mu,
            nu,
            lattice.lo,
            lattice.step,
            tolerance=params.tolerance,
            max_iterations=params.max_iterations,
            patience=params.patience,
            on_iteration=on_iteration,
        )
    if result.l1_mass_error > params.max_l1_error:
        raise ConvergenceError(
            f"mapping.params.max_iterations: optimal transport stopped after {result.iterations} iterations with "
            f"an L1 mass error of {result.l1_mass_error:.3g} (largest cell error {result.max_mass_error:.3g}, "
            f"accepted L1 {params.max_l1_error:.3g}); raise 'samples' or 'max_iterations'",
            result,
        )
    return result


def _images(lattice: Lattice, mu: Density, result: BFMResult, points: np.ndarray, params: OTParams) -> np.ndarray:
    """Images of the (aligned) ``points`` under the solved map.

    ``linear``: the map interpolated (multilinearly) from the grid corners at the point.
    ``nearest`` (the paper's rule): every point takes the image of the nearest sample,
    the centre of the nearest grid cell inside the source.
    """
    from scipy.interpolate import RegularGridInterpolator
    from scipy.spatial import cKDTree

    axes = [lattice.lo[k] + lattice.step * np.arange(n + 1) for k, n in enumerate(lattice.shape)]
    interpolate = RegularGridInterpolator(axes, result.nodes, bounds_error=False, fill_value=None)
    if params.interpolation == "nearest":
        cells = np.argwhere(mu.mass >= 0.5)
        if cells.size == 0:
            raise MappingError("mapping.params.samples: no grid cell lies inside the template; raise 'samples'")
        centres = lattice.lo + lattice.step * (cells + 0.5)
        _, nearest = cKDTree(centres).query(points)
        return interpolate(centres[nearest])
    return interpolate(points)


def transport_vertices(
    template: Template, target: TargetShape, params: OTParams, context: Context
) -> tuple[np.ndarray, dict[str, Any]]:
    """Mapped vertex positions (n_v, 3) and the solver's report (no quality figures)."""
    region = Region(template)
    if not target.volume > 0:
        raise MappingError("target: the target shape encloses no volume")
    if params.planar:
        return _planar(template, target, region, params, context)
    align = region.align(target)
    aligned = align(template.vertices)
    step = (target.volume / params.samples) ** (1.0 / 3.0)
    lattice = _lattice([target.bounds, np.array([aligned.min(axis=0), aligned.max(axis=0)])], step)
    _check_memory(lattice.size)
    triangles = boundary_triangles(template, align)
    nu = density(lattice, params.lines, lambda lat, k: target_intervals(target, lat, k))
    mu = density(lattice, params.lines, lambda lat, k: intervals_from_triangles(triangles, lat.line_positions(k)))
    result = _solve(lattice, mu, nu, params, context)
    images = _images(lattice, mu, result, aligned, params)
    report = _report(result, lattice, mu, align, params)
    if params.snap_boundary:
        b = boundary_vertices(template)
        with context.progress.task("boundary onto the surface, repair", total=None):
            snapped, report["snap_repair"] = _snap(template, images, b, images[b], target)
        first = report["snap_repair"]
        clean = _clean(first)
        if params.second_start and not clean:
            # a second start: the boundary from the template stretched onto the target's box
            context.progress.log(
                f"ot: the repair after snapping left inverted cells: {first['inverted_after_repair']}, "
                f"vertices off the surface: {first['off_surface']}, cells outside: {first['outside_after_repair']}; "
                "starting again with the boundary from the target's bounding box"
            )
            fitted, _ = box_fit(template, target)
            with context.progress.task("boundary from the bounding box, repair", total=None):
                second, details = _snap(template, images, b, fitted[b], target)
            clean = _clean(details)
            report["snap_repair"]["second_start"] = {"boundary": "bounding box", "kept": clean, **details}
            if clean:
                snapped = second
        if params.star_start and not clean:
            context.progress.log(
                "ot: the repairs left a cell invalid, a vertex off the surface or a cell outside; "
                "starting again with the boundary along rays from the target's centre"
            )
            star = star_start(template, target, b, 1.0, context)
            report["snap_repair"]["star_start"] = star.report()
            if star.vertices is not None:
                snapped = star.vertices
        images = snapped
    return images, report


def _snap(
    template: Template, images: np.ndarray, boundary: np.ndarray, start: np.ndarray, target: TargetShape
) -> tuple[np.ndarray, dict[str, Any]]:
    """The boundary vertices placed on the surface from ``start`` (n_b, 3), the rest from ``images``, repaired."""
    placement = place_boundary(template, boundary, start, target)  # closest points, unless a cap would flatten a cell
    snapped = images.copy()
    snapped[boundary] = placement.points
    snapped, details = _repair(template, snapped, boundary, target, placement.restriction())
    if placement.applied:
        details["placement"] = placement.report()
    return snapped, details


def _clean(details: dict[str, Any]) -> bool:
    """Whether a repair after snapping left every cell valid, every vertex on the surface and nothing outside."""
    return not (details["inverted_after_repair"] or details["off_surface"] or details["outside_after_repair"])


def _repair(
    template: Template,
    vertices: np.ndarray,
    surface: np.ndarray,
    target: TargetShape,
    restricted: Sequence[tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]] | None = None,
) -> tuple[np.ndarray, dict[str, Any]]:
    """Undo inversions the snapping caused (a closest point can jump across an edge of the target).

    The vertices of the inverted cells, of the cells whose centre or an interior vertex
    lies outside the target (the transport map of a non-convex target can leave it), and
    of their neighbours up to ``REPAIR_RINGS`` cells away are moved by the foldover-free
    optimisation (:func:`archcad.mapping.foldover_free`, keeping to the target's inside),
    surface vertices sliding along the surface where they must; the rest of the
    transport map is kept. Vertices that the placement moved off a flat cap (``restricted``)
    slide only on the rest of the surface.
    """
    result = foldover_free(
        template, vertices, surface, target.project, around=REPAIR_RINGS, inside=target, restricted=restricted
    )
    return result.vertices, {
        "inverted_after_snap": result.inverted_before,
        "inverted_after_repair": result.inverted,
        "outside_after_snap": result.outside_before,
        "outside_after_repair": result.outside,
        "moved_vertices": result.moved,
        "slid_vertices": result.slid,
        "off_surface": result.off_surface,
        "iterations": result.iterations,
    }


def _planar(
    template: Template, target: TargetShape, region: Region, params: OTParams, context: Context
) -> tuple[np.ndarray, dict[str, Any]]:
    shape: TargetShape = target
    to_world: Transformed | None = None
    if isinstance(target, Transformed) and isinstance(target.shape, PlanarShape):
        shape, to_world = target.shape, target
    if not isinstance(shape, PlanarShape):
        raise MappingError(
            "mapping.params.planar: a planar mapping needs an extruded outline as the target "
            f"(shape 'extrusion'), got {target!r}"
        )
    lo_z, hi_z = template.vertices[:, 2].min(), template.vertices[:, 2].max()
    if not hi_z > lo_z:
        raise MappingError("template: a planar mapping needs a template with some thickness along z")
    area_source = region.volume / (hi_z - lo_z)
    lo, hi = shape.bounds
    centre = target_centroid(shape)[:2]
    align = Alignment.between(region.centroid[:2], area_source, centre, shape.area)
    aligned = align(template.vertices[:, :2])
    step = (shape.area / params.samples) ** 0.5
    lattice = _lattice([np.array([lo[:2], hi[:2]]), np.array([aligned.min(axis=0), aligned.max(axis=0)])], step)
    _check_memory(lattice.size)
    # The source in the plane: its side faces cut at mid-height (a tiny offset avoids vertex rows).
    mid_z = lo_z + (hi_z - lo_z) * (0.5 + 1e-7 * np.pi)
    tri3 = boundary_triangles(template, Alignment(np.zeros(3), np.zeros(3), 1.0))
    tri = np.concatenate([align(tri3[:, :, :2].reshape(-1, 2)).reshape(-1, 3, 2), tri3[:, :, 2:]], axis=2)

    def source_intervals(lat: Lattice, k: int) -> Intervals:
        return intervals_from_triangles(tri, [lat.line_positions(k)[0], np.array([mid_z])])

    nu = density(lattice, params.lines, lambda lat, k: intervals_from_inside_test(shape.contains_2d, lat, k))
    mu = density(lattice, params.lines, source_intervals)
    result = _solve(lattice, mu, nu, params, context)
    xy = _images(lattice, mu, result, aligned, params)
    z0, z1 = shape.z_range
    z = z0 + (template.vertices[:, 2] - lo_z) * (z1 - z0) / (hi_z - lo_z)
    report = _report(result, lattice, mu, align, params)
    out = np.column_stack([xy, z])
    if params.snap_boundary:
        side = _side_vertices(template)
        out[side, :2] = shape.project_2d(out[side, :2])
        # Repaired on the extruded outline's surface: end vertices stay on their ends, side ones on the side.
        out, report["snap_repair"] = _repair(template, out, boundary_vertices(template), shape)
    if to_world is not None:
        out = out @ to_world.rotation.T + to_world.translation  # x -> R x + t, as Transformed places the shape
    return out, report


def _side_vertices(template: Template) -> np.ndarray:
    """Vertices of boundary faces that are not top or bottom faces (normal off the z axis)."""
    from archcad.structure.geometry import face_area_vectors

    normals = face_area_vectors(template)
    side = template.boundary_faces & (np.abs(normals[:, 2]) < 0.5 * np.linalg.norm(normals, axis=1))
    return np.unique(template.face_vertices[np.repeat(side, template.face_sizes)])


def _report(result: BFMResult, lattice: Lattice, mu: Density, align: Alignment, params: OTParams) -> dict[str, Any]:
    return {
        "solver": "back-and-forth",
        "samples": params.samples,
        "source_cells": int(np.count_nonzero(mu.mass)),
        "grid": list(lattice.shape),
        "grid_step": float(lattice.step),
        "iterations": result.iterations,
        "best_iteration": result.best_iteration,
        "max_mass_error": result.max_mass_error,
        "interior_mass_error": result.interior_mass_error,
        "rms_mass_error": result.rms_mass_error,
        "l1_mass_error": result.l1_mass_error,
        "mass_error_unit": "grid cell",
        "alignment": align.report(),
    }


class OptimalTransport(Mapping):
    name = "ot"
    description = "Optimal transport onto the target (uniform densities), back-and-forth method on a grid."
    Params = OTParams

    def map(self, template: Template, target: TargetShape | None, params: OTParams, context: Context) -> MappingResult:
        if target is None:
            raise MappingError("target: the 'ot' mapping needs a target shape")
        check_topology(template, target)  # before any expensive work: a mismatch would tear cells

        def compute() -> tuple[np.ndarray, dict[str, Any]]:
            vertices, report = transport_vertices(template, target, params, context)
            return vertices, {"plugin": self.name, **report}

        vertices, report = cached(self.name, template, target, params, context, compute)
        return MappingResult(template.with_vertices(vertices), report)
