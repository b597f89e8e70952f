"""The ``harmonic`` mapping: boundary on the target surface, interior harmonic.

The boundary vertices of the aligned template are placed on the target surface,
either by closest-point projection (``boundary: project``; fast, good for convex,
star-shaped targets) or by the optimal-transport boundary map (``boundary: ot``,
any target), and the interior follows by a discrete harmonic map with repair of
inverted cells (:mod:`archcad_ot.laplace`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from archcad_ot import cache
from archcad_ot.mapping import OTParams, _boundary_vertices, target_centroid, transport_vertices
from archcad_ot.region import Alignment, Region
from pydantic import Field

from archcad.errors import MappingError
from archcad.kinds import Mapping, MappingResult, PluginParams

__all__ = ["Harmonic", "HarmonicParams"]


class HarmonicParams(PluginParams):
    boundary: Literal["project", "ot"] = Field("project", description="How boundary vertices reach the surface.")
    samples: int = Field(20_000, ge=1000, le=20_000_000, description="OT samples (boundary: ot).")
    repair_iterations: int = Field(10, ge=0, le=100, description="Reweighting rounds against inverted cells.")


class Harmonic(Mapping):
    name = "harmonic"
    description = "Boundary vertices on the target surface, interior by a discrete harmonic map."
    Params = HarmonicParams

    def map(self, template, target, params, context) -> MappingResult:
        if target is None:
            raise MappingError("target: the 'harmonic' mapping needs a target shape")
        vertices, report = cache.cached(
            self.name, template, target, params, context, lambda: self._map(template, target, params, context)
        )
        return MappingResult(template.with_vertices(vertices), report)

    def _map(self, template, target, params, context) -> tuple[np.ndarray, dict]:
        boundary = _boundary_vertices(template)
        report: dict = {"plugin": self.name, "boundary": params.boundary}
        if params.boundary == "ot":
            ot_params = OTParams(samples=params.samples)
            mapped, ot_report = transport_vertices(template, target, ot_params, context)
            placed = mapped[boundary]
            report["ot"] = ot_report
        else:
            region = Region(template)
            centre = target_centroid(target)
            align = Alignment.between(region.centroid, region.volume, centre, target.volume)
            placed = target.project(align(template.vertices[boundary]))
            report["alignment"] = align.report()
        with context.progress.task("harmonic map", total=None):
            from archcad_ot.laplace import harmonic_interior  # scipy.sparse: loaded on first use

            vertices, solve = harmonic_interior(template, boundary, placed, repair_iterations=params.repair_iterations)
        report.update(solve)
        return vertices, report
