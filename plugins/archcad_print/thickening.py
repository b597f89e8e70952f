"""From zero-thickness walls to plate and hinge solids.

Each plate is its wall polygon, inset in the wall's plane by ``d_h`` from every hinge
edge h (not from free edges), swept through the plate thickness t_p centred on the
wall's mid-surface. Each hinge is a strip of thickness t_h bridging the gap between
its two plates' end faces: two slabs along the walls, mitred on the bisector plane
of the printed angle, so its cross-section (normal to the hinge edge) is the hexagon

    A end (+t_h/2), A end (-t_h/2), outer mitre, B end (-t_h/2), B end (+t_h/2), inner mitre

The strip spans the overlap of the two plates' end faces along the edge, shortened
by ``end_gap`` at both ends: at a plate corner two hinge strips then keep a gap
instead of touching along a line. Strips touch their plates face to face only.

Where a strip still interpenetrates a neighbour at a structure vertex its edge
shares (a sharp fold sends the outer mitre far from the edge, into a neighbouring
strip or into the plate of another hinge there), the strip is cut back at that
vertex, normal to its edge, by the least length that clears the neighbour, plus
``end_gap``: each :class:`HingeTrim` says what changed and why (``reason``
``"strip"`` or ``"plate"``). A trim that would leave a strip shorter than its
thickness, or strips overlapping away from a shared vertex, is an error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from archcad.errors import FabricationError
from archcad.kinematics.angles import wall_normals
from archcad.structure.model import Structure
from archcad_print.overlap import DEPTH_TOLERANCE, candidate_pairs, convex_pieces, penetration_depths
from archcad_print.prisms import Prisms, fan

__all__ = ["HINGE_CAP", "HINGE_HALVES", "HingeTrim", "Thickened", "hinge_edge_corners", "thicken"]

HINGE_CAP = np.array([[0, 1, 2], [0, 2, 5], [5, 2, 3], [5, 3, 4]])
"""Triangulation of the hinge hexagon: its two mitred halves, each a convex trapezoid."""

HINGE_HALVES = np.array([[0, 1, 2, 5], [5, 2, 3, 4]])
"""The hexagon's corners of each convex half (the slab along wall A, the slab along wall B)."""

TOLERANCE = 1e-6
"""Shortest plate edge or hinge strip (mm) still accepted as a solid."""

MAX_REASSIGNMENTS = 8
"""Rounds of cutting the other strip of a pair when the chosen one would get too short."""


@dataclass(frozen=True, eq=False)
class Thickened:
    """Printable solids of a structure.

    Attributes
    ----------
    plates : Prisms, one per wall (plate w thickens wall w)
    hinges : Prisms, one per hinge (hexagonal mitred strips)
    insets : (n_h,) float, distance (mm) of both plate end faces from each hinge edge
    """

    plates: Prisms
    hinges: Prisms
    insets: np.ndarray
    extents: np.ndarray
    """(n_h, 2) float: where each strip starts and ends along its edge (mm from its first vertex)."""
    trims: tuple[HingeTrim, ...] = ()
    """Strips shortened at a vertex to clear their neighbours (strips, or other hinges' plates)."""


@dataclass(frozen=True)
class HingeTrim:
    """One hinge strip shortened at one end to clear what it overlapped there.

    ``reason`` says what that was: ``"strip"``, the strips of the hinges ``others``, or
    ``"plate"``, the plates ``others`` (plate w thickens wall w; none of them is one of
    the hinge's own two). A strip end cut for both reasons has one record of each, with
    the same ``trimmed_mm``: how much shorter that end is in all (the cut that clears
    the plates, then what more, if anything, clears the strips).
    """

    hinge: int
    vertex: int
    """The structure vertex (index into ``vertices``) at the trimmed end."""
    others: tuple[int, ...]
    """The hinges (reason "strip") or plates (reason "plate") it overlapped at that vertex."""
    depth_mm: float
    """How deep it penetrated them before (the largest separating-axis overlap)."""
    trimmed_mm: float
    """How much shorter the strip is at this end."""
    length_mm: float
    """The strip's length left."""
    reason: Literal["strip", "plate"] = "strip"
    """What the strip overlapped: another hinge's strip, or a plate that is not one of its own."""

    def describe(self) -> str:
        """One sentence: what changed and why."""
        others = ", ".join(str(h) for h in self.others)
        what = "overlapped hinge" if self.reason == "strip" else "entered plate"
        return (
            f"hinge {self.hinge} {what} {others} by {self.depth_mm:.3g} mm at vertex {self.vertex}: "
            f"its strip is trimmed there by {self.trimmed_mm:.3g} mm to {self.length_mm:.3g} mm"
        )

    def as_dict(self) -> dict[str, object]:
        """JSON-ready fields, rounded to 1e-6 mm."""
        return {
            "hinge": self.hinge,
            "vertex": self.vertex,
            "reason": self.reason,
            "overlapped_hinges" if self.reason == "strip" else "overlapped_plates": list(self.others),
            "depth_mm": round(self.depth_mm, 6),
            "trimmed_mm": round(self.trimmed_mm, 6),
            "length_mm": round(self.length_mm, 6),
        }


def hinge_edge_corners(structure: Structure) -> np.ndarray:
    """(n_h, 2) int: the corner (index into ``wall_vertices``) starting each hinge edge in walls A and B."""
    wv, offsets = structure.wall_vertices, structure.wall_offsets
    n_v = structure.n_vertices
    nxt = np.arange(1, wv.size + 1)
    nxt[offsets[1:] - 1] = offsets[:-1]
    keys = wv * n_v + wv[nxt]
    order = np.argsort(keys, kind="stable")
    u, v = structure.hinge_vertices[:, 0], structure.hinge_vertices[:, 1]
    out = np.empty((structure.n_hinges, 2), dtype=np.int64)
    for col, key in enumerate((u * n_v + v, v * n_v + u)):
        pos = np.clip(np.searchsorted(keys, key, sorter=order), 0, max(keys.size - 1, 0))
        found = order[pos] if keys.size else pos
        wall = np.searchsorted(offsets, found, side="right") - 1
        bad = (keys[found] != key) | (wall != structure.hinge_walls[:, col])
        if bad.any():
            h = int(np.flatnonzero(bad)[0])
            raise FabricationError(
                f"hinge {h}: edge {structure.hinge_vertices[h].tolist()} is not an edge of wall "
                f"{int(structure.hinge_walls[h, col])} as the structure says; the structure is inconsistent"
            )
        out[:, col] = found
    return out


def thicken(
    structure: Structure,
    plate_thickness: float,
    hinge_thickness: float,
    insets: np.ndarray,
    fold_angles: np.ndarray,
    fold_sides: np.ndarray,
    end_gap: float,
    reach: float = 0.0,
    extents: np.ndarray | None = None,
) -> Thickened:
    """Plate and hinge solids of ``structure`` at its current configuration.

    Parameters
    ----------
    insets : (n_h,) float, plate inset (mm) at each hinge
    fold_angles, fold_sides : (n_h,) printed hinge angles (rad) and folding sides
        (:func:`archcad_print.fold_clearance.printed_fold_angles`)
    end_gap : shortening (mm) of each hinge strip at both ends
    reach : how far (mm) each strip reaches into its plates: 0 for exact face contact; a
        little more for mesh unions, which join only faces that coincide exactly
    extents : (n_h, 2) strip extents along the edges from an earlier call
        (``Thickened.extents``), reused as they are; None finds them and resolves the
        strips that overlap at shared vertices

    Raises FabricationError naming the wall or hinge too small for the insets, or the
    hinges whose overlap no trim resolves.
    """
    sizes = structure.wall_sizes
    if structure.n_walls == 0:
        raise FabricationError("the structure has no walls: nothing to fabricate")
    if not np.all(sizes == sizes[0]):
        raise FabricationError(f"walls have {sorted(set(sizes.tolist()))} corners; all walls must have the same number")
    k = int(sizes[0])
    insets = np.asarray(insets, dtype=float)
    if insets.shape != (structure.n_hinges,):
        raise ValueError(f"insets have shape {insets.shape}, expected ({structure.n_hinges},)")
    normals = wall_normals(structure.vertices, structure.wall_vertices, structure.wall_offsets)
    corners = hinge_edge_corners(structure)
    edge_inset = np.zeros(structure.wall_vertices.size)
    edge_inset[corners[:, 0]] = insets
    edge_inset[corners[:, 1]] = insets
    inner = _inset_polygons(structure, normals, edge_inset.reshape(-1, k))
    plates = Prisms(
        inner - 0.5 * plate_thickness * normals[:, None, :],
        plate_thickness * normals,
        fan(k),
    )
    hinges, extents, trims = _hinge_strips(
        structure, normals, inner.reshape(-1, 3), corners, insets, fold_angles, fold_sides,
        hinge_thickness, end_gap, reach, extents, plates,
    )  # fmt: skip
    extents.setflags(write=False)
    return Thickened(plates, hinges, insets, extents, trims)


def _inset_polygons(structure: Structure, normals: np.ndarray, inset: np.ndarray) -> np.ndarray:
    """(n_w, k, 3) float: each wall polygon with edge i moved inward by ``inset[w, i]``.

    Corner i is where the offset lines of edges i - 1 and i meet:
    q_i = p_i + (d_{i-1} v - d_i u) / sin(theta), u and v the unit directions of the
    edges arriving at and leaving p_i, theta the turn between them.
    """
    n_w, k = inset.shape
    p = structure.vertices[structure.wall_vertices].reshape(n_w, k, 3)
    edge = np.roll(p, -1, axis=1) - p
    length = np.linalg.norm(edge, axis=2, keepdims=True)
    v = edge / np.where(length > 0, length, 1.0)
    u = np.roll(v, 1, axis=1)
    turn = np.einsum("wj,wij->wi", normals, np.cross(u, v))
    bad = (turn < 1e-9).any(axis=1) | (length[..., 0] <= TOLERANCE).any(axis=1)
    if bad.any():
        w = int(np.flatnonzero(bad)[0])
        raise FabricationError(f"wall {w}{_wall_where(structure, w)} is degenerate or not convex")
    d_prev = np.roll(inset, 1, axis=1)
    q = p + (d_prev[..., None] * v - inset[..., None] * u) / turn[..., None]
    kept = np.einsum("wij,wij->wi", np.roll(q, -1, axis=1) - q, v)
    small = (kept <= TOLERANCE).any(axis=1)
    if small.any():
        w = int(np.flatnonzero(small)[0])
        across = np.round(inset[w], 4).tolist()
        raise FabricationError(
            f"wall {w}{_wall_where(structure, w)} is too small for its plate: its edges need insets of "
            f"{across} mm from the hinges ({int(small.sum())} walls are); use a smaller "
            "fabrication.params.plate_thickness or hinge_width, or a larger min_fold_angle"
        )
    return q


def _wall_where(structure: Structure, w: int) -> str:
    tube = int(structure.wall_tube[w])
    cells = [int(c) for c in structure.tube_cells[tube] if c >= 0]
    return f" (tube {tube} on template face {int(structure.tube_face[tube])}, cells {cells})"


def _hinge_strips(
    structure: Structure,
    normals: np.ndarray,
    inner: np.ndarray,
    corners: np.ndarray,
    insets: np.ndarray,
    phi: np.ndarray,
    sides: np.ndarray,
    hinge_thickness: float,
    end_gap: float,
    reach: float,
    extents: np.ndarray | None,
    plates: Prisms,
) -> tuple[Prisms, np.ndarray, tuple[HingeTrim, ...]]:
    n_h = structure.n_hinges
    if n_h == 0:
        return Prisms(np.zeros((0, 6, 3)), np.zeros((0, 3)), HINGE_CAP), np.zeros((0, 2)), ()
    start = structure.vertices[structure.hinge_vertices[:, 0]]
    edge = structure.vertices[structure.hinge_vertices[:, 1]] - start
    axis = edge / np.linalg.norm(edge, axis=1, keepdims=True)
    n_a, n_b = normals[structure.hinge_walls[:, 0]], normals[structure.hinge_walls[:, 1]]
    side = np.asarray(sides, dtype=float)[:, None]
    fold_a, fold_b = -side * n_a, -side * n_b  # each wall's normal toward the folding side
    into_a, into_b = np.cross(n_a, axis), -np.cross(n_b, axis)  # in-plane, away from the edge
    half = 0.5 * np.asarray(phi, dtype=float)[:, None]
    bisector = np.cos(half) * into_a + np.sin(half) * fold_a
    bisector /= np.linalg.norm(bisector, axis=1, keepdims=True)
    t = 0.5 * hinge_thickness
    mitre = t / np.sin(half)
    d = (insets + reach)[:, None]
    section = np.stack(
        [
            d * into_a + t * fold_a,
            d * into_a - t * fold_a,
            -mitre * bisector,
            d * into_b - t * fold_b,
            d * into_b + t * fold_b,
            mitre * bisector,
        ],
        axis=1,
    )
    if extents is not None:
        extents = np.asarray(extents, dtype=float)
        if extents.shape != (n_h, 2):
            raise ValueError(f"extents have shape {extents.shape}, expected ({n_h}, 2)")
        return _strips(start, axis, section, extents), extents.copy(), ()
    # Extent along the edge: where both plates' end faces are, less the end gaps.
    nxt = np.arange(1, structure.wall_vertices.size + 1)
    nxt[structure.wall_offsets[1:] - 1] = structure.wall_offsets[:-1]
    ends = inner[np.stack([corners, nxt[corners]], axis=2)]  # (n_h, wall A/B, 2 ends, 3)
    s = np.einsum("hwej,hj->hwe", ends - start[:, None, None, :], axis)
    s0 = s.min(axis=2).max(axis=1) + end_gap
    s1 = s.max(axis=2).min(axis=1) - end_gap
    short = s1 - s0 <= TOLERANCE
    if short.any():
        h = int(np.flatnonzero(short)[0])
        walls = structure.hinge_walls[h].tolist()
        raise FabricationError(
            f"hinge {h} between walls {walls} has no room: the plates' end faces overlap by "
            f"{s1[h] - s0[h] + 2 * end_gap:.4g} mm along the edge, "
            f"less 2 x hinge_end_gap = {2 * end_gap:g} mm "
            f"({int(short.sum())} hinges are too short); use a smaller fabrication.params.hinge_end_gap, "
            "plate_thickness or hinge_width"
        )
    extents = np.column_stack([s0, s1])
    extents, trims = _resolve_vertex_conflicts(
        structure, start, axis, section, extents, end_gap, hinge_thickness, plates
    )
    return _strips(start, axis, section, extents), extents, trims


def _strips(start: np.ndarray, axis: np.ndarray, section: np.ndarray, extents: np.ndarray) -> Prisms:
    """Hinge prisms: ``section`` (n_h, 6, 3) placed at ``extents[:, 0]`` along each edge, swept to ``extents[:, 1]``."""
    base = start[:, None, :] + extents[:, 0, None, None] * axis[:, None, :] + section
    return Prisms(base, (extents[:, 1] - extents[:, 0])[:, None] * axis, HINGE_CAP)


def _overlapping_strips(strips: Prisms, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Of the candidate ``pairs`` of strips, (m, 2) those that interpenetrate and (m,) their depths (mm)."""
    pieces = convex_pieces(strips)
    depth = penetration_depths(pieces, pieces, pairs[:, 0], pairs[:, 1])
    hit = depth > DEPTH_TOLERANCE
    return pairs[hit], depth[hit]


def _resolve_vertex_conflicts(
    structure: Structure,
    start: np.ndarray,
    axis: np.ndarray,
    section: np.ndarray,
    extents: np.ndarray,
    end_gap: float,
    min_length: float,
    plates: Prisms,
) -> tuple[np.ndarray, tuple[HingeTrim, ...]]:
    """Trim strips that overlap a neighbour at a shared vertex until they clear it.

    First the strips that enter a plate of another hinge at a vertex of their edge: only
    the strip can give way, so it is cut back there by the least length that clears the
    plate, plus ``end_gap``. Then the strips that still overlap each other (see
    :func:`_clear_strips`). Both only shorten strips, so what one resolved stays resolved;
    the whole set is checked again after. Raises FabricationError when a cut would leave a
    strip shorter than ``min_length`` (its thickness), or strips overlap without sharing
    a vertex.
    """
    untrimmed = extents
    strips = _strips(start, axis, section, extents)
    plate_pieces = convex_pieces(plates)
    # One broad phase for both: strips only shorten from here, so its pairs stay a superset.
    n_h = len(strips)
    pairs = candidate_pairs(np.concatenate([strips.bounds(), plates.bounds()]))
    strip_pairs = pairs[pairs[:, 1] < n_h]
    plate_pairs = pairs[(pairs[:, 0] < n_h) & (pairs[:, 1] >= n_h)] - np.array([0, n_h])
    hinge, wall, vertex, at_start, depth = _plate_conflicts(structure, strips, plate_pairs, plate_pieces, start, axis)
    kept = (plate_pieces[0][wall], plate_pieces[1][wall])
    need = _least_cuts(start, axis, section, extents, hinge, at_start, kept, min_length)
    impossible = ~np.isfinite(need)
    if impossible.any():
        raise FabricationError(
            _plate_refusal(structure, axis, plates, hinge, wall, vertex, depth, impossible, min_length)
        )
    base = _apply_cuts(extents, hinge, at_start, need + end_gap)
    short = _too_short(extents, base, min_length)
    if short.any():
        h = int(np.flatnonzero(short)[0])
        at = sorted({int(x) for x in vertex[hinge == h]})
        raise FabricationError(
            f"hinge {h} must be cut at both ends (vertices {at}) to clear the plates of other hinges it enters "
            f"there, which leaves {max(float(base[h, 1] - base[h, 0]), 0.0):.3g} mm of it, less than its "
            f"thickness {min_length:g} mm ({int(short.sum())} such hinges): no printable resolution; use a "
            "thinner fabrication.params.hinge_thickness or print another configuration"
        )
    trimmed, strip_cuts = _clear_strips(structure, start, axis, section, base, end_gap, min_length, strip_pairs)
    final = _strip_pieces(start[hinge], axis[hinge], section[hinge], trimmed[hinge])
    still = penetration_depths(final, kept, np.arange(hinge.size), np.arange(hinge.size)) > DEPTH_TOLERANCE
    if still.any():
        k = int(np.flatnonzero(still)[0])
        raise FabricationError(
            f"hinge {int(hinge[k])} still enters plate {int(wall[k])} after trimming at vertex {int(vertex[k])} "
            f"({int(still.sum())} such strips): no printable resolution by trimming"
        )
    trims = _trims(*strip_cuts, untrimmed, trimmed, "strip") + _trims(
        hinge, wall, vertex, depth, at_start, untrimmed, trimmed, "plate"
    )
    return trimmed, tuple(sorted(trims, key=lambda t: (t.hinge, t.vertex, t.reason)))


def _plate_conflicts(
    structure: Structure,
    strips: Prisms,
    pairs: np.ndarray,
    plate_pieces: tuple[np.ndarray, np.ndarray],
    start: np.ndarray,
    axis: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Strips that enter a plate of another hinge at a vertex of their edge.

    Returns (m,) arrays: the hinge, the wall (its plate), the shared vertex, whether that
    vertex starts the hinge's edge, and the separating-axis depth. Of the candidate
    (hinge, wall) ``pairs``, a plate counts when its wall is not one of the hinge's own
    two and has a vertex of the hinge's edge. (Strips entering a plate away from their
    edge's vertices are left to the overlap check, which names them.)
    """
    hinge, wall = pairs[:, 0], pairs[:, 1]
    n_v = np.int64(structure.n_vertices)
    corners = np.repeat(np.arange(structure.n_walls, dtype=np.int64), structure.wall_sizes) * n_v
    corners += structure.wall_vertices  # one key per (wall, vertex) corner
    u, v = structure.hinge_vertices[hinge, 0], structure.hinge_vertices[hinge, 1]
    has_u, has_v = np.isin(wall * n_v + u, corners), np.isin(wall * n_v + v, corners)
    own = (structure.hinge_walls[hinge, 0] == wall) | (structure.hinge_walls[hinge, 1] == wall)
    near = ~own & (has_u | has_v)
    hinge, wall, u, v, has_u, has_v = hinge[near], wall[near], u[near], v[near], has_u[near], has_v[near]
    depth = penetration_depths(convex_pieces(strips), plate_pieces, hinge, wall)
    hit = depth > DEPTH_TOLERANCE
    hinge, wall, u, v, has_u, has_v, depth = (x[hit] for x in (hinge, wall, u, v, has_u, has_v, depth))
    # A plate at both ends of the edge (rare): the end nearer its centre.
    along = np.einsum("mj,mj->m", plate_pieces[0][wall, 0].mean(axis=1) - start[hinge], axis[hinge])
    length = np.linalg.norm(structure.vertices[v] - structure.vertices[u], axis=1)
    at_start = np.where(has_u & has_v, along < 0.5 * length, has_u)
    return hinge, wall, np.where(at_start, u, v), at_start, depth


def _plate_refusal(
    structure: Structure,
    axis: np.ndarray,
    plates: Prisms,
    hinge: np.ndarray,
    wall: np.ndarray,
    vertex: np.ndarray,
    depth: np.ndarray,
    impossible: np.ndarray,
    min_length: float,
) -> str:
    """Why the first strip of ``impossible`` cannot clear the plate it enters: the hinge, plate, vertex and angle."""
    k = int(np.flatnonzero(impossible)[0])
    h, w, at = int(hinge[k]), int(wall[k]), int(vertex[k])
    owners = np.flatnonzero((structure.hinge_walls == w).any(axis=1) & (structure.hinge_vertices == at).any(axis=1))
    if owners.size:
        o = int(owners[0])
        angle = np.degrees(np.arccos(np.clip(abs(float(np.dot(axis[h], axis[o]))), 0.0, 1.0)))
        whose = f"a plate of hinge {o}, whose edge meets its edge there at {angle:.1f}°"
    else:
        normal = np.cross(plates.base[w, 1] - plates.base[w, 0], plates.base[w, 2] - plates.base[w, 0])
        normal /= np.linalg.norm(normal)
        angle = np.degrees(np.arcsin(np.clip(abs(float(np.dot(axis[h], normal))), 0.0, 1.0)))
        whose = f"its edge leaves that plate's wall at {angle:.1f}°"
    return (
        f"hinge {h} enters plate {w} by {depth[k]:.3g} mm at vertex {at} ({whose}): cutting its strip back at "
        f"vertex {at} until it clears the plate would leave less than its thickness {min_length:g} mm of it "
        f"({np.unique(hinge[impossible]).size} such strips): no printable resolution; use a thinner "
        "fabrication.params.hinge_thickness or print another configuration"
    )


def _clear_strips(
    structure: Structure,
    start: np.ndarray,
    axis: np.ndarray,
    section: np.ndarray,
    extents: np.ndarray,
    end_gap: float,
    min_length: float,
    candidates: np.ndarray,
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Trim strips that overlap each other at a shared vertex until they clear each other.

    For each overlapping pair, either strip could be cut back (normal to its edge) at
    the shared vertex until it clears the other, untrimmed, strip: the least such cut
    is found for both by bisection on the separating-axis depth, all pairs at once, and
    the shorter one is made, plus ``end_gap``; where that leaves a strip (cut at both
    ends) shorter than ``min_length``, its pairs cut the other strip instead when that
    one can take it. Cutting only shortens strips, so pairs resolved separately stay
    resolved together. Returns the trimmed extents and the cuts made (cut strip, the
    strip it cleared, vertex, depth, whether at the start of its edge). ``candidates``
    are the strip pairs whose bounding boxes meet. Raises
    FabricationError when strips overlap without sharing a vertex, or when neither cut
    leaves a strip at least ``min_length`` (its thickness) long.
    """
    pairs, depth = _overlapping_strips(_strips(start, axis, section, extents), candidates)
    none = np.zeros(0, dtype=np.int64)
    if not len(pairs):
        return extents, (none, none, none, np.zeros(0), np.zeros(0, dtype=bool))
    ends = structure.hinge_vertices
    a, b = pairs[:, 0], pairs[:, 1]
    vertex = np.full(len(pairs), -1, dtype=np.int64)
    for end_a in (0, 1):
        for end_b in (0, 1):
            same = ends[a, end_a] == ends[b, end_b]
            vertex[same] = ends[a, end_a][same]
    apart = vertex < 0
    if apart.any():
        k = int(np.flatnonzero(apart)[0])
        raise FabricationError(
            f"hinges {int(a[k])} and {int(b[k])} overlap by {depth[k]:.3g} mm but share no vertex "
            f"({int(apart.sum())} such pairs): their walls come too close for these thicknesses; no trim at a "
            "vertex resolves it (use a thinner fabrication.params.hinge_thickness or plate_thickness)"
        )
    # Both ways to resolve each pair: cut the first strip, or the second.
    cut = np.concatenate([a, b])
    keep = np.concatenate([b, a])
    at_start = ends[cut, 0] == np.concatenate([vertex, vertex])
    kept = _strip_pieces(start[keep], axis[keep], section[keep], extents[keep])
    need = _least_cuts(start, axis, section, extents, cut, at_start, kept, min_length)
    n = len(pairs)
    chosen = np.where(need[:n] <= need[n:], np.arange(n), np.arange(n, 2 * n))
    possible = np.isfinite(need[chosen])
    if not possible.all():
        k = int(np.flatnonzero(~possible)[0])
        angle = np.degrees(np.arccos(np.clip(abs(float(np.dot(axis[a[k]], axis[b[k]]))), 0.0, 1.0)))
        raise FabricationError(
            f"hinges {int(a[k])} and {int(b[k])} overlap by {depth[k]:.3g} mm at vertex {int(vertex[k])}, where "
            f"their edges meet at {angle:.1f}°: cutting either strip back until it clears the other would leave "
            f"less than its thickness {min_length:g} mm of it ({int((~possible).sum())} such pairs): no printable "
            "resolution; use a thinner fabrication.params.hinge_thickness or print another configuration"
        )
    # A strip cut at both ends may get too short: cut its partners instead where they can take it.
    for _ in range(MAX_REASSIGNMENTS):
        trimmed = _apply_cuts(extents, cut[chosen], at_start[chosen], need[chosen] + end_gap)
        short = _too_short(extents, trimmed, min_length)
        flip = short[cut[chosen]] & np.isfinite(need[(chosen + n) % (2 * n)]) & ~short[keep[chosen]]
        if not flip.any():
            break
        chosen = np.where(flip, (chosen + n) % (2 * n), chosen)
    trimmed = _apply_cuts(extents, cut[chosen], at_start[chosen], need[chosen] + end_gap)
    short = _too_short(extents, trimmed, min_length)
    if short.any():
        h = int(np.flatnonzero(short)[0])
        raise FabricationError(
            f"hinge {h} must be cut at both ends to clear its neighbours, which leaves "
            f"{max(float(trimmed[h, 1] - trimmed[h, 0]), 0.0):.3g} mm of it, less than its thickness "
            f"{min_length:g} mm, and its neighbours cannot be cut instead ({int(short.sum())} such hinges): no "
            "printable resolution; use a thinner fabrication.params.hinge_thickness"
        )
    cut, keep, at_start = cut[chosen], keep[chosen], at_start[chosen]
    left, _ = _overlapping_strips(_strips(start, axis, section, trimmed), candidates)
    if len(left):
        raise FabricationError(
            f"hinges {left[0].tolist()} still overlap after trimming at their shared vertex "
            f"({len(left)} pairs): no printable resolution by trimming"
        )
    return trimmed, (cut, keep, vertex[chosen % n], depth[chosen % n], at_start)


def _too_short(before: np.ndarray, after: np.ndarray, min_length: float) -> np.ndarray:
    """(n_h,) bool: strips that were cut and are now shorter than ``min_length``."""
    return np.any(after != before, axis=1) & (after[:, 1] - after[:, 0] < min_length)


def _apply_cuts(extents: np.ndarray, cut: np.ndarray, at_start: np.ndarray, amount: np.ndarray) -> np.ndarray:
    """``extents`` with strip ``cut[m]`` shortened by ``amount[m]`` at its start or end (the largest cut wins)."""
    trimmed = extents.copy()
    np.maximum.at(trimmed[:, 0], cut[at_start], (extents[cut, 0] + amount)[at_start])
    np.minimum.at(trimmed[:, 1], cut[~at_start], (extents[cut, 1] - amount)[~at_start])
    return trimmed


def _least_cuts(
    start: np.ndarray,
    axis: np.ndarray,
    section: np.ndarray,
    extents: np.ndarray,
    cut: np.ndarray,
    at_start: np.ndarray,
    kept: tuple[np.ndarray, np.ndarray],
    min_length: float,
    steps: int = 40,
) -> np.ndarray:
    """(m,) float: least shortening (mm) of strip ``cut[m]`` at its start or end that clears the solid ``kept[m]``.

    ``kept`` holds convex pieces (as :func:`archcad_print.overlap.convex_pieces` gives
    them) aligned with ``cut``: the other strip of a pair, or a plate.

    Bisection on the separating-axis depth, which can only fall as the strip shortens;
    inf where even a strip of ``min_length`` still overlaps.
    """
    index = np.arange(cut.size)

    def clear(amount: np.ndarray) -> np.ndarray:
        shortened = extents[cut].copy()
        shortened[:, 0] += np.where(at_start, amount, 0.0)
        shortened[:, 1] -= np.where(at_start, 0.0, amount)
        pieces = _strip_pieces(start[cut], axis[cut], section[cut], shortened)
        return penetration_depths(pieces, kept, index, index) <= DEPTH_TOLERANCE

    lo = np.zeros(cut.size)
    hi = np.maximum(extents[cut, 1] - extents[cut, 0] - min_length, 0.0)
    possible = clear(hi)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        ok = clear(mid)
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    return np.where(possible, hi, np.inf)


def _strip_pieces(
    start: np.ndarray, axis: np.ndarray, section: np.ndarray, extents: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The convex halves of hinge strips, as :func:`archcad_print.overlap.convex_pieces` gives them."""
    base = start[:, None, :] + extents[:, 0, None, None] * axis[:, None, :] + section
    return base[:, HINGE_HALVES], (extents[:, 1] - extents[:, 0])[:, None] * axis


def _trims(
    cut: np.ndarray,
    keep: np.ndarray,
    vertex: np.ndarray,
    depth: np.ndarray,
    at_start: np.ndarray,
    before: np.ndarray,
    after: np.ndarray,
    reason: Literal["strip", "plate"],
) -> list[HingeTrim]:
    """One :class:`HingeTrim` per (hinge, vertex) strip end cut for ``reason`` (``keep``: what it cleared)."""
    out: list[HingeTrim] = []
    if not cut.size:
        return out
    order = np.lexsort((keep, vertex, cut))
    keys = np.column_stack([cut[order], vertex[order]])
    splits = np.flatnonzero(np.any(np.diff(keys, axis=0) != 0, axis=1)) + 1
    for group in np.split(order, splits):
        h, v = int(cut[group[0]]), int(vertex[group[0]])
        end = 0 if at_start[group[0]] else 1
        out.append(
            HingeTrim(
                hinge=h,
                vertex=v,
                others=tuple(sorted({int(o) for o in keep[group]})),
                depth_mm=float(depth[group].max()),
                trimmed_mm=float(abs(after[h, end] - before[h, end])),
                length_mm=float(after[h, 1] - after[h, 0]),
                reason=reason,
            )
        )
    return out
