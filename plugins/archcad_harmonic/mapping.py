"""The ``harmonic`` mapping: boundary on the target surface, interior harmonic, foldover-free.

The boundary vertices of the template are placed on the target surface: by the
closest points of the template stretched, axis by axis, onto the target's bounding
box (``boundary: box``, the default: extreme faces go to extreme parts of the
target), of the template aligned by volume (``boundary: project``), or by the
optimal-transport boundary map (``boundary: ot``, any target: the boundary of what
the installed ``ot`` mapping plugin gives). The interior follows by a discrete
harmonic map (:func:`archcad.mapping.harmonic_interior`), which is then untangled
and optimised by :func:`archcad.mapping.foldover_free` (``untangle: true``, the
default): every fan and corner tetrahedron of every cell positive, boundary vertices
on the surface (sliding along it only where the placed boundary leaves no valid
interior). Where that still leaves a cell invalid, a vertex off the surface or a cell
outside (shell cells facing a flat face of the target), the template is mapped again
with its boundary along rays from the target's centre (:func:`archcad.mapping.star_start`,
``star_start: true``, the default), kept if clean (the details' ``star_start``).
``untangle: false`` keeps the linear solve with its reweighting repair.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal, cast

import numpy as np
from pydantic import Field, ValidationError

from archcad.context import Context
from archcad.errors import MappingError, UnknownPluginError
from archcad.kinds import Mapping, MappingResult, PluginParams
from archcad.mapping import (
    align,
    boundary_vertices,
    box_fit,
    cached,
    check_topology,
    foldover_free,
    harmonic_interior,
    place_boundary,
    star_start,
)
from archcad.structure.template import Template
from archcad.target import TargetShape

__all__ = ["Harmonic", "HarmonicParams"]


class HarmonicParams(PluginParams):
    boundary: Literal["box", "project", "ot"] = Field(
        "box",
        description=(
            "How boundary vertices reach the surface: closest points of the template stretched onto the "
            "target's bounding box (box), of the template aligned by volume (project), or the ot mapping's (ot)."
        ),
    )
    samples: int = Field(20_000, ge=1000, le=20_000_000, description="OT samples (boundary: ot).")
    untangle: bool = Field(
        True, description="Untangle and optimise with a barrier that keeps every tetrahedron positive (foldover-free)."
    )
    volume_weight: float = Field(
        1.0, gt=0, le=100, description="Weight of the volume term against the shape term of the untangling energy."
    )
    repair_iterations: int = Field(
        10, ge=0, le=100, description="Reweighting rounds against inverted cells (untangle: false only)."
    )
    star_start: bool = Field(
        True,
        description=(
            "Where the untangled map leaves a cell invalid, a vertex off the surface or a cell outside, map "
            "again with the boundary along rays from the target's centre (a star-shaped target) and keep "
            "that if it is clean."
        ),
    )


class Harmonic(Mapping):
    name = "harmonic"
    description = "Boundary vertices on the target surface, interior by a discrete harmonic map, foldover-free."
    Params = HarmonicParams
    fail_on_inverted_default = True  # foldover-free by construction: an inverted cell is a failure

    def map(
        self, template: Template, target: TargetShape | None, params: HarmonicParams, context: Context
    ) -> MappingResult:
        if target is None:
            raise MappingError("target: the 'harmonic' mapping needs a target shape")
        check_topology(template, target)  # before any expensive work: a mismatch would tear cells
        vertices, report = cached(
            self.name, template, target, params, context, lambda: self._map(template, target, params, context)
        )
        return MappingResult(template.with_vertices(vertices), report)

    def _map(
        self, template: Template, target: TargetShape, params: HarmonicParams, context: Context
    ) -> tuple[np.ndarray, dict[str, Any]]:
        boundary = boundary_vertices(template)
        report: dict[str, Any] = {"plugin": self.name, "boundary": params.boundary}
        if params.boundary == "ot":
            mapped, report["ot"] = _transported(template, target, params, context)
            placed, restricted = mapped[boundary], None
        else:
            if params.boundary == "box":
                try:
                    fitted, report["box"] = box_fit(template, target)
                except MappingError as exc:
                    raise MappingError(f"mapping.params.boundary: 'box': {exc}") from None
                start = fitted[boundary]
            else:
                alignment = align(template, target)
                start = alignment(template.vertices[boundary])
                report["alignment"] = alignment.report()
            # closest points, unless they would leave a cell flat on a cap of the target
            placement = place_boundary(template, boundary, start, target)
            placed, restricted = placement.points, placement.restriction()
            if placement.applied:
                report["placement"] = placement.report()
        unclean = False
        with context.progress.task("harmonic map", total=None):
            rounds = params.repair_iterations if not params.untangle else 0
            vertices, solve = harmonic_interior(template, boundary, placed, repair_iterations=rounds)
            report.update(solve)
            if params.untangle:
                result = foldover_free(
                    template,
                    vertices,
                    boundary,
                    target.project,
                    volume_weight=params.volume_weight,
                    inside=target,
                    restricted=restricted,
                )
                vertices, report["untangle"] = result.vertices, result.report()
                unclean = bool(result.inverted or result.off_surface or result.outside)
        if unclean and params.star_start:
            untangled = report["untangle"]
            context.progress.log(
                f"harmonic: the untangled map left inverted cells: {untangled['inverted_after']}, vertices off the "
                f"surface: {untangled['off_surface']}, cells outside: {untangled['outside_after']}; starting again "
                "with the boundary along rays from the target's centre"
            )
            star = star_start(template, target, boundary, params.volume_weight, context)
            report["star_start"] = star.report()
            if star.vertices is not None:
                vertices = star.vertices
        return vertices, report


def _transported(
    template: Template, target: TargetShape, params: HarmonicParams, context: Context
) -> tuple[np.ndarray, dict[str, Any]]:
    """(n_v, 3) float, mm: the template mapped by the installed ``ot`` mapping plugin, and its details.

    The plugin comes from the build's registry at run time (no import of it), with
    ``samples`` and its defaults otherwise (boundary snapped); only its boundary
    vertices are kept. Its ``plugin`` key is left out of the details, which are nested
    under ``ot``.
    """
    try:
        info = context.plugins().get("mapping", "ot")
    except UnknownPluginError as exc:
        installed = ", ".join(exc.choices) or "none"
        raise MappingError(
            "mapping.params.boundary: 'ot' places the boundary by the 'ot' mapping plugin, which is not "
            f"installed (mapping plugins: {installed}); use boundary: box or project, or install it"
        ) from None
    plugin = cast(Mapping, info.plugin)  # the registry holds only mapping plugins under "mapping"
    # its own parameter model, whose fields only it knows
    make_params = cast("Callable[..., PluginParams]", plugin.Params)
    try:
        ot_params = make_params(samples=params.samples)
    except ValidationError as exc:
        raise MappingError(
            f"mapping.params.boundary: the installed 'ot' mapping plugin (from {info.origin!r}) "
            f"does not take samples={params.samples}: {exc.errors()[0]['msg']}"
        ) from None
    result = plugin.map(template, target, ot_params, context)
    details = {key: value for key, value in result.details.items() if key != "plugin"}
    return result.template.vertices, details
