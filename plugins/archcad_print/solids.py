"""What both processes do first: fold ranges -> plate insets -> plate and hinge solids.

Everything here is numpy; no CAD kernel is loaded, so every error a user can
cause (a thickness the walls cannot take, a hinge gap that cannot fit the fold
range) is raised before any file is written.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from archcad.errors import FabricationError
from archcad.kinds import FabricationJob
from archcad.structure.model import Structure
from archcad_print.fold_clearance import (
    clearance_angles,
    clearance_insets,
    fold_ranges,
    guaranteed_angles,
    printed_fold_angles,
)
from archcad_print.params import PrintParams
from archcad_print.thickening import Thickened, thicken

if TYPE_CHECKING:
    from archcad_print.prisms import Prisms

TRIMS_LISTED = 5
"""Trimmed hinge ends the warning names one by one; the details list them all."""

__all__ = ["TRIMS_LISTED", "PrintLayout", "checked_layout", "fold_report", "lay_out", "part_count", "volume_report"]


@dataclass(frozen=True, eq=False)
class PrintLayout:
    """The solids of one print and the fold range they were sized for.

    Attributes
    ----------
    solids : plates (one per wall) and hinge strips (one per hinge)
    printed : (n_h,) float, hinge angles (rad) of the printed configuration
    ranges : (n_h, 2) float, smallest/largest angle each hinge must reach (rad)
    clearance : (n_h,) float, beta: the tightest angle the insets were sized for
    guaranteed : (n_h,) float, the smallest angle the insets actually clear (<= clearance)
    angle_source : where the fold range came from ("simulated motion", ...)
    """

    solids: Thickened
    printed: np.ndarray
    ranges: np.ndarray
    clearance: np.ndarray
    guaranteed: np.ndarray
    angle_source: str


def lay_out(
    job: FabricationJob, params: PrintParams, reach: float = 0.0, extents: np.ndarray | None = None
) -> PrintLayout:
    """Size every hinge's plate inset from its fold range and make the solids.

    ``reach`` > 0 makes hinge strips reach that far into their plates (for mesh unions);
    ``extents`` reuses the strip extents (and so the trims) of an earlier layout.
    """
    structure = job.structure
    if structure.n_walls == 0:
        raise FabricationError("the structure is empty: it has no walls to print")
    phi, sides = printed_fold_angles(structure)
    ranges = fold_ranges(phi, job.hinge_angle_range, params.min_fold_angle_rad, params.size_for_motion)
    beta = clearance_angles(ranges)
    clear = clearance_insets(params.plate_thickness, beta)
    if params.hinge_gap is None:
        insets = clear + 0.5 * params.hinge_width
    else:
        insets = np.full(structure.n_hinges, 0.5 * params.hinge_gap)
        short = insets < clear * (1 - 1e-12)
        if short.any():
            h = int(np.argmax(np.where(short, clear, -np.inf)))
            raise FabricationError(
                f"fabrication.params.hinge_gap = {params.hinge_gap:g} mm cannot fit the fold range of "
                f"{int(short.sum())} hinges: hinge {h} must reach {math.degrees(beta[h]):.2f}°, which needs "
                f"a gap of at least t_p·cot(angle/2) = {2 * clear[h]:.4g} mm"
            )
    solids = thicken(
        structure,
        params.plate_thickness,
        params.hinge_thickness_mm,
        insets,
        phi,
        sides,
        params.hinge_end_gap,
        reach,
        extents,
    )
    if job.hinge_angle_range is not None and params.size_for_motion:
        source = "simulated motion"
    elif params.min_fold_angle is not None:
        source = "printed angles and min_fold_angle"
    else:
        source = "printed angles"
    return PrintLayout(solids, phi, ranges, beta, guaranteed_angles(params.plate_thickness, insets), source)


def checked_layout(job: FabricationJob, params: PrintParams) -> PrintLayout:
    """:func:`lay_out`, then make sure no two solids overlap (they may only touch).

    Warns once, naming the hinges, vertices and trims, when strips were trimmed (to clear
    another strip, or a plate of another hinge).
    """
    from archcad_print.overlap import check_touching_only

    layout = lay_out(job, params)
    check_touching_only([("plate", layout.solids.plates), ("hinge", layout.solids.hinges)])
    trims = layout.solids.trims
    if trims:
        listed = "; ".join(trim.describe() for trim in trims[:TRIMS_LISTED])
        more = (
            f"; and {len(trims) - TRIMS_LISTED} more (fabrication details: hinge_trims)"
            if len(trims) > TRIMS_LISTED
            else ""
        )
        ends = len({(trim.hinge, trim.vertex) for trim in trims})
        plates = sum(trim.reason == "plate" for trim in trims)
        warnings.warn(
            f"{ends} hinge strip ends overlapped a neighbouring strip or another hinge's plate at a shared vertex "
            f"and were trimmed ({len(trims) - plates} for a strip, {plates} for a plate): {listed}{more}",
            stacklevel=2,
        )
    return layout


def part_count(structure: Structure) -> int:
    """Connected parts of the structure: walls joined through hinges."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = structure.n_walls
    a, b = structure.hinge_walls[:, 0], structure.hinge_walls[:, 1]
    graph = coo_matrix((np.ones(a.size), (a, b)), shape=(n, n))
    return int(connected_components(graph, directed=False)[0])


def fold_report(layout: PrintLayout, params: PrintParams) -> dict[str, Any]:
    """JSON-ready summary of the thicknesses and the fold range the insets guarantee."""
    deg = np.degrees
    insets = layout.solids.insets
    has_hinges = insets.size > 0
    narrowest = layout.guaranteed.max() if has_hinges else 0.0

    def span(values: np.ndarray) -> list[float] | None:
        return [round(float(values.min()), 6), round(float(values.max()), 6)] if values.size else None

    return {
        "plate_thickness_mm": params.plate_thickness,
        "hinge_thickness_mm": params.hinge_thickness_mm,
        "hinge_width_mm": params.hinge_width if params.hinge_gap is None else None,
        "hinge_gap_mm": span(2 * insets),
        "plate_inset_mm": span(insets),
        "fold_range_source": layout.angle_source,
        "printed_angle_deg": span(deg(layout.printed)),
        "required_fold_range_deg": (
            [round(float(deg(layout.ranges[:, 0].min())), 4), round(float(deg(layout.ranges[:, 1].max())), 4)]
            if has_hinges
            else None
        ),
        # Every hinge clears all inside angles in [g, 360 - g]; the narrowest such range:
        "guaranteed_fold_range_deg": (
            [round(float(deg(narrowest)), 4), round(float(360 - deg(narrowest)), 4)] if has_hinges else None
        ),
        # Strip ends shortened to clear a neighbouring strip or another hinge's plate at a shared vertex:
        "hinge_trims": [trim.as_dict() for trim in layout.solids.trims],
    }


def volume_report(names: dict[str, tuple[str, Prisms]]) -> dict[str, Any]:
    """Solids and volumes (mm^3) per body: ``names`` maps body -> (material name, Prisms)."""
    out: dict[str, Any] = {}
    total = 0.0
    for body, (material, prisms) in names.items():
        volume = float(prisms.volumes().sum())
        total += volume
        out[body] = {"material": material, "solids": len(prisms), "volume_mm3": round(volume, 6)}
    for entry in out.values():
        entry["volume_fraction"] = round(entry["volume_mm3"] / total, 6) if total > 0 else 0.0
    return out
