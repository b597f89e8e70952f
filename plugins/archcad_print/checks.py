"""Print checks: what a print shop would refuse or a printer would spoil, per process.

Each rule measures every plate or hinge strip at once (numpy) and, when some fail,
gives one :class:`~archcad.kinds.PrintFinding` naming the worst of them, its value,
the limit, where the limit comes from and the change that passes, computed (the
scale at which every plate reaches the limit, the hinge_end_gap that opens the
corner gaps). The limits are the process's defaults (``default_limits`` of the
parameters, sources in docs/fabrication.md) unless ``check_limits`` sets them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from archcad.errors import FabricationError
from archcad.kinds import PrintFinding
from archcad.structure.model import Structure
from archcad_print.params import PrintParams
from archcad_print.prisms import Prisms
from archcad_print.solids import PrintLayout
from archcad_print.thickening import hinge_edge_corners

__all__ = [
    "RULES",
    "SOURCES",
    "check_print",
    "corner_gaps",
    "corner_pairs",
    "fill_scales",
    "plate_fill",
    "plate_widths",
    "raise_on_errors",
    "width_scales",
]

RULES = (
    "min_plate_thickness",
    "min_hinge_thickness",
    "min_plate_width",
    "min_hinge_width",
    "min_gap",
    "min_plate_fill",
)
"""The rules, in the order they are reported."""

SOURCES: dict[tuple[str, str], str] = {
    ("min_plate_thickness", "MultiJet"): "archcad's margin over the 0.25-0.3 mm features material jetting prints",
    ("min_plate_thickness", "SLA"): "SLA service-bureau design guides (unsupported walls >= 0.6 mm)",
    ("min_hinge_thickness", "MultiJet"): "service-bureau design guides for flexible walls (0.5-1 mm)",
    ("min_hinge_thickness", "SLA"): "service-bureau design guides for flexible walls (0.5-1 mm)",
    ("min_plate_width", "MultiJet"): "archcad rule: rigid plates at least 3 mm (3 default plate thicknesses) wide",
    ("min_plate_width", "SLA"): "archcad rule: rigid plates at least 3 mm (3 default plate thicknesses) wide",
    ("min_hinge_width", "MultiJet"): "service-bureau design guides (smallest printable feature 0.5 mm)",
    ("min_hinge_width", "SLA"): "SLA service-bureau design guides (smallest printable feature 0.5 mm)",
    ("min_gap", "MultiJet"): "printer resolution (600 dpi, 42 um, in x-y): a gap under about 2 voxels closes",
    ("min_gap", "SLA"): "SLA service-bureau design guides (0.5 mm clearance for moving parts printed in place)",
    ("min_plate_fill", "MultiJet"): "archcad rule: the kinematics assume rigid plates; plates cover most of each wall",
    ("min_plate_fill", "SLA"): "archcad rule: the kinematics assume rigid plates; plates cover most of each wall",
}
"""Where each process's default limit comes from (docs/fabrication.md has the table)."""


@dataclass(frozen=True)
class _Names:
    plates: str
    hinges: str
    process: str


def check_print(
    structure: Structure,
    layout: PrintLayout,
    params: PrintParams,
    plates_body: str,
    hinges_body: str,
) -> tuple[PrintFinding, ...]:
    """Every rule's finding for the solids of ``layout`` (none with ``checks: off``)."""
    if params.checks == "off":
        return ()
    limits = params.limits()
    names = _Names(plates_body, hinges_body, params.process)
    rules: list[Callable[[], PrintFinding | None]] = [
        lambda: _plate_thickness(params, limits["min_plate_thickness"], names),
        lambda: _hinge_thickness(params, limits["min_hinge_thickness"], names),
        lambda: _plate_width(structure, layout, limits["min_plate_width"], names),
        lambda: _hinge_width(layout, params, limits["min_hinge_width"], names),
        lambda: _gaps(structure, layout, params, limits["min_gap"], names),
        lambda: _plate_fill(structure, layout, limits["min_plate_fill"], names),
    ]
    severity: Literal["warning", "error"] = "error" if params.checks == "error" else "warning"
    found = [finding for rule in rules if (finding := rule()) is not None]
    return tuple(replace(f, severity=severity) for f in found)


def raise_on_errors(findings: tuple[PrintFinding, ...]) -> None:
    """Stop the build (before any file is written) when a finding is an error (``checks: error``)."""
    errors = [f for f in findings if f.severity == "error"]
    if errors:
        listed = "; ".join(f"{f.rule}: {f.message} - fix: {f.fix}" for f in errors)
        raise FabricationError(
            f"{len(errors)} print checks fail (fabrication.params.checks: error; 'warn' builds anyway): {listed}"
        )


def _finding(rule: str, body: str, value: float, limit: float, unit: str, message: str, fix: str,
             names: _Names) -> PrintFinding:  # fmt: skip
    return PrintFinding(
        rule=rule,
        body=body,
        value=float(value),
        limit=float(limit),
        unit=unit,
        message=message,
        fix=fix,
        source=SOURCES.get((rule, names.process), "docs/fabrication.md"),
    )


# ---------------------------------------------------------------------- thicknesses


def _plate_thickness(params: PrintParams, limit: float, names: _Names) -> PrintFinding | None:
    value = params.plate_thickness
    if value >= limit:
        return None
    return _finding(
        "min_plate_thickness", names.plates, value, limit, "mm",
        f"the plates are {value:g} mm thick, thinner than the {limit:g} mm a {names.process} print needs",
        f"set fabrication.params.plate_thickness to {limit:g} mm or more (the plate insets grow with it)",
        names,
    )  # fmt: skip


def _hinge_thickness(params: PrintParams, limit: float, names: _Names) -> PrintFinding | None:
    value = params.hinge_thickness_mm
    if value >= limit:
        return None
    highest = params.hinge_ratio_range[1]
    if limit <= highest * params.plate_thickness:
        fix = f"set fabrication.params.hinge_thickness to {limit:g} mm or more"
    else:
        plate = _round_up(limit / highest)
        fix = (
            f"set fabrication.params.hinge_thickness to {limit:g} mm and plate_thickness to {plate:g} mm or more "
            f"({names.process} allows hinge_thickness <= {highest:g}·plate_thickness)"
        )
    return _finding(
        "min_hinge_thickness", names.hinges, value, limit, "mm",
        f"the hinge strips are {value:g} mm thick, thinner than the {limit:g} mm flexible walls need",
        fix, names,
    )  # fmt: skip


# ---------------------------------------------------------------------- plate widths and fill


def _wall_polygons(structure: Structure) -> np.ndarray:
    k = int(structure.wall_sizes[0])
    return structure.vertices[structure.wall_vertices].reshape(-1, k, 3)


def _mid_polygons(plates: Prisms) -> np.ndarray:
    """(n, k, 3) plate polygons on the walls' mid-surfaces, in the walls' corner order."""
    return plates.base + 0.5 * plates.sweep[:, None, :]


def plate_widths(polygons: np.ndarray) -> np.ndarray:
    """(n,) the narrowest width of each planar convex polygon of ``polygons`` (n, k, 3).

    A convex polygon is narrowest across one of its edges: the width is the smallest,
    over the edges, of the largest distance of a corner from the edge's line.
    """
    edge = np.roll(polygons, -1, axis=1) - polygons
    normal = np.cross(edge[:, 0], edge[:, 1])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    across = np.cross(normal[:, None, :], edge)
    across /= np.maximum(np.linalg.norm(across, axis=2, keepdims=True), 1e-300)
    offsets = polygons[:, None, :, :] - polygons[:, :, None, :]  # (n, edge i, corner j, 3)
    distance = np.abs(np.einsum("nik,nijk->nij", across, offsets))
    return distance.max(axis=2).min(axis=1)


def _areas(polygons: np.ndarray) -> np.ndarray:
    a = polygons[:, 1:-1] - polygons[:, :1]
    b = polygons[:, 2:] - polygons[:, :1]
    return 0.5 * np.linalg.norm(np.cross(a, b).sum(axis=1), axis=1)


def plate_fill(walls: np.ndarray, plates: np.ndarray) -> np.ndarray:
    """(n,) plate area over wall area, for wall and plate polygons (n, k, 3)."""
    return _areas(plates) / _areas(walls)


def fill_scales(walls: np.ndarray, plates: np.ndarray, limit: float) -> np.ndarray:
    """(n,) the smallest scale of the design at which each plate fills ``limit`` of its wall (inf: none).

    Scaled by s, a wall is s·p and its plate s·p + o (the insets o stay), so the plate's
    area is a quadratic a2 s² + a1 s + a0 with a2 the wall's area; the fill reaches
    ``limit`` at the larger root of (1 - limit) a2 s² + a1 s + a0 = 0.
    """
    offsets = plates - walls
    nxt = np.roll(np.arange(walls.shape[1]), -1)
    twice = np.cross(walls, walls[:, nxt]).sum(axis=1)
    normal = twice / np.linalg.norm(twice, axis=1, keepdims=True)
    a2 = 0.5 * np.einsum("ij,ij->i", normal, twice)
    a1 = 0.5 * np.einsum(
        "ij,ij->i", normal, (np.cross(walls, offsets[:, nxt]) + np.cross(offsets, walls[:, nxt])).sum(axis=1)
    )
    a0 = 0.5 * np.einsum("ij,ij->i", normal, np.cross(offsets, offsets[:, nxt]).sum(axis=1))
    quadratic = (1.0 - limit) * a2
    discriminant = a1 * a1 - 4.0 * quadratic * a0
    with np.errstate(invalid="ignore"):
        root = (-a1 + np.sqrt(discriminant)) / (2.0 * quadratic)
    return np.where(discriminant >= 0, np.maximum(root, 1.0), np.inf)


def width_scales(walls: np.ndarray, plates: np.ndarray, limit: float) -> np.ndarray:
    """(n,) the smallest scale of the design at which each plate is ``limit`` wide (inf: none).

    Scaled by s, the plate's corner j lies s·a_ij + b_ij from the line of its edge i (the
    edges stay parallel to the wall's): the plate is ``limit`` wide across edge i once
    one corner is that far, at s_i = min_j (limit - b_ij) / a_ij, and across all edges
    at max_i s_i.
    """
    nxt = np.roll(np.arange(walls.shape[1]), -1)
    twice = np.cross(walls, walls[:, nxt]).sum(axis=1)
    normal = twice / np.linalg.norm(twice, axis=1, keepdims=True)
    inward = np.cross(normal[:, None, :], walls[:, nxt] - walls)
    inward /= np.maximum(np.linalg.norm(inward, axis=2, keepdims=True), 1e-300)
    offsets = plates - walls
    a = np.einsum("nik,nijk->nij", inward, walls[:, None, :, :] - walls[:, :, None, :])
    b = np.einsum("nik,nijk->nij", inward, offsets[:, None, :, :] - offsets[:, :, None, :])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        needed = np.where(a > 1e-12 * np.abs(a).max(initial=1.0), (limit - b) / a, np.inf)
    return np.maximum(needed.min(axis=2).max(axis=1), 1.0)


def _scale_fix(scale: float, structure: Structure, what: str) -> str:
    if not math.isfinite(scale):
        return f"no scale of the design reaches it: make the insets smaller ({what})"
    edges = _wall_polygons(structure)
    shortest = float(np.linalg.norm(np.roll(edges, -1, axis=1) - edges, axis=2).min())
    factor = _round_up(scale)
    return (
        f"scale the design by {factor:g} or more (the shortest wall edge {shortest:.3g} mm -> "
        f"{factor * shortest:.3g} mm, e.g. the template's edge length x {factor:g}), or make the insets smaller "
        f"({what})"
    )


_INSETS = "plate_thickness, hinge_width or hinge_gap, a larger min_fold_angle"


def _plate_width(structure: Structure, layout: PrintLayout, limit: float, names: _Names) -> PrintFinding | None:
    walls, plates = _wall_polygons(structure), _mid_polygons(layout.solids.plates)
    widths = plate_widths(plates)
    bad = np.flatnonzero(widths < limit)
    if bad.size == 0:
        return None
    worst = int(bad[np.argmin(widths[bad])])
    scale = width_scales(walls[bad], plates[bad], limit)
    return _finding(
        "min_plate_width", f"{names.plates} {worst}", widths[worst], limit, "mm",
        f"plate {worst} is {widths[worst]:.3g} mm wide at its narrowest, less than {limit:g} mm "
        f"({bad.size} of {widths.size} plates are)",
        _scale_fix(float(scale.max()), structure, _INSETS), names,
    )  # fmt: skip


def _plate_fill(structure: Structure, layout: PrintLayout, limit: float, names: _Names) -> PrintFinding | None:
    walls, plates = _wall_polygons(structure), _mid_polygons(layout.solids.plates)
    fill = plate_fill(walls, plates)
    bad = np.flatnonzero(fill < limit)
    if bad.size == 0:
        return None
    worst = int(bad[np.argmin(fill[bad])])
    scale = fill_scales(walls[bad], plates[bad], limit)
    plate_volume = float(layout.solids.plates.volumes().sum())
    hinge_volume = float(layout.solids.hinges.volumes().sum())
    hinge_share = hinge_volume / (plate_volume + hinge_volume)
    return _finding(
        "min_plate_fill", f"{names.plates} {worst}", fill[worst], limit, "",
        f"plate {worst} covers {100 * fill[worst]:.0f} % of its wall, less than {100 * limit:.0f} % "
        f"({bad.size} of {fill.size} plates do); the print is {100 * hinge_share:.0f} % hinge material by volume",
        _scale_fix(float(scale.max()), structure, _INSETS), names,
    )  # fmt: skip


# ---------------------------------------------------------------------- hinge strips


def _hinge_width(layout: PrintLayout, params: PrintParams, limit: float, names: _Names) -> PrintFinding | None:
    hinges = layout.solids.hinges
    if len(hinges) == 0:
        return None
    across = 2.0 * layout.solids.insets
    along = np.linalg.norm(hinges.sweep, axis=1)
    width = np.minimum(across, along)
    bad = np.flatnonzero(width < limit)
    if bad.size == 0:
        return None
    worst = int(bad[np.argmin(width[bad])])
    if across[worst] <= along[worst]:
        what = f"{across[worst]:.3g} mm across its gap"
        short = float(limit - across[bad].min())
        if params.hinge_gap is None:
            fix = f"set fabrication.params.hinge_width to {_round_up(params.hinge_width + short):g} mm or more"
        else:
            fix = f"set fabrication.params.hinge_gap to {_round_up(limit):g} mm or more"
    else:
        what = f"{along[worst]:.3g} mm along its edge"
        fix = (
            f"make fabrication.params.hinge_end_gap ({params.hinge_end_gap:g} mm) smaller, or scale the design up: "
            "the strip spans its plates' end faces less 2·hinge_end_gap"
        )
    return _finding(
        "min_hinge_width", f"{names.hinges} {worst}", width[worst], limit, "mm",
        f"hinge strip {worst} is {what}, less than {limit:g} mm ({bad.size} of {width.size} strips are)",
        fix, names,
    )  # fmt: skip


def corner_pairs(structure: Structure) -> np.ndarray:
    """(p, 2) int: the pairs of hinges whose edges meet at a corner of some wall (each pair once)."""
    if structure.n_hinges == 0:
        return np.zeros((0, 2), dtype=np.int64)
    corners = hinge_edge_corners(structure)
    edge_hinge = np.full(structure.wall_vertices.size, -1, dtype=np.int64)
    hinge_ids = np.arange(structure.n_hinges)
    edge_hinge[corners[:, 0]] = hinge_ids
    edge_hinge[corners[:, 1]] = hinge_ids
    offsets = structure.wall_offsets
    previous = np.arange(-1, structure.wall_vertices.size - 1)
    previous[offsets[:-1]] = offsets[1:] - 1  # corner 0 of each wall follows its last corner
    pairs = np.column_stack([edge_hinge, edge_hinge[previous]])
    pairs = pairs[(pairs >= 0).all(axis=1) & (pairs[:, 0] != pairs[:, 1])]
    return np.unique(np.sort(pairs, axis=1), axis=0)


def corner_gaps(hinges: Prisms, pairs: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """(p,) the distance between the nearest corners of the two hinge strips of each pair.

    Where both strips start at the same plate corner (the usual case) this is their gap:
    each keeps ``hinge_end_gap`` from the corner along its own edge.
    """
    corners = hinges.corners()
    out = np.empty(len(pairs))
    for start in range(0, len(pairs), chunk):
        a, b = pairs[start : start + chunk, 0], pairs[start : start + chunk, 1]
        difference = corners[a][:, :, None, :] - corners[b][:, None, :, :]
        out[start : start + chunk] = np.linalg.norm(difference, axis=3).min(axis=(1, 2))
    return out


def _gaps(
    structure: Structure, layout: PrintLayout, params: PrintParams, limit: float, names: _Names
) -> PrintFinding | None:
    pairs = corner_pairs(structure)
    if pairs.size == 0:
        return None
    gaps = corner_gaps(layout.solids.hinges, pairs)
    bad = np.flatnonzero(gaps < limit)
    if bad.size == 0:
        return None
    worst = int(bad[np.argmin(gaps[bad])])
    a, b = (int(h) for h in pairs[worst])
    needed = _round_up(params.hinge_end_gap * limit / max(float(gaps[worst]), 1e-12))
    return _finding(
        "min_gap", f"{names.hinges} {a}", gaps[worst], limit, "mm",
        f"hinge strips {a} and {b} are {1000 * gaps[worst]:.0f} um apart at a plate corner, less than the "
        f"{1000 * limit:.0f} um that keeps them from fusing ({bad.size} of {gaps.size} corner gaps are)",
        f"set fabrication.params.hinge_end_gap to {needed:g} mm or more (the gap grows in proportion; "
        "the strips get shorter by twice the change)",
        names,
    )  # fmt: skip


def _round_up(value: float, digits: int = 3) -> float:
    """``value`` rounded up to ``digits`` significant digits (a fix that passes, not one just short)."""
    if value <= 0 or not math.isfinite(value):
        return value
    step = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return round(math.ceil(value / step - 1e-9) * step, 12)
