"""Target shapes: closed regions a template is mapped into (sizes in mm).

A shape plugin returns a :class:`TargetShape`. Shapes combine with
:class:`Union`, :class:`Difference` and :class:`Intersection`, and move with
:class:`Transformed`; the spec builds those from ``union:``/``difference:``/
``intersection:`` lists and ``translate``/``rotate`` keys.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from archcad.errors import GeometryError
from archcad.tolerances import SIDE_TOL

if TYPE_CHECKING:
    import numpy.typing as npt

__all__ = [
    "Difference",
    "FlatCap",
    "Intersection",
    "PlanarShape",
    "SharpFeatures",
    "TargetShape",
    "Transformed",
    "Union",
    "as_points",
    "rotation_matrix",
    "sobol_centroid",
]


def as_points(points: np.ndarray) -> np.ndarray:
    """``points`` as a float (n, 3) array, or a ValueError saying what shape it has."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {points.shape}")
    return points


def sobol_centroid(
    contains: Callable[[np.ndarray], npt.ArrayLike], bounds: np.ndarray, log2_points: int = 18
) -> np.ndarray:
    """(d,): a region's centroid from a fixed scrambled Sobol sequence in its box ``bounds``.

    Deterministic (no random numbers), so a mapping that uses it gives the same result,
    and the same cache entry, whatever the build's seed. ``contains`` takes (n, d) points.
    """
    from scipy.stats import qmc

    lo, hi = np.asarray(bounds, dtype=float)
    points = lo + qmc.Sobol(d=len(lo), scramble=True, seed=0).random_base2(log2_points) * (hi - lo)
    inside = points[np.asarray(contains(points), dtype=bool)]
    if len(inside) == 0:
        raise GeometryError("no point of the target's bounding box lies inside it; it encloses no volume")
    centroid: np.ndarray = inside.mean(axis=0)
    return centroid


@dataclass(frozen=True, eq=False)
class FlatCap:
    """A flat end of the target: the disc of ``radius`` about ``centre`` in the plane with outward unit ``normal``.

    Its circular rim is a sharp crease: the rest of the surface meets the disc there at an angle.
    """

    centre: np.ndarray
    normal: np.ndarray
    radius: float


@dataclass(frozen=True, eq=False)
class SharpFeatures:
    """The sharp features of a target that a boundary placement must respect (:meth:`TargetShape.features`).

    ``caps``: the flat faces bounded by sharp rims or edges. ``side(points, margin)``: (n, 3)
    points on the rest of the surface (off every cap), at least ``margin`` (mm, one value or
    one per point) from every cap's plane: the closest point on the surface where that is
    such a point, else the point of the side surface at the nearest allowed distance from the
    cap, in the direction of the point. ``off(points, k, margin)`` (optional, for shapes whose
    caps meet each other, a box): points of the surface at least ``margin`` from cap ``k``'s
    plane, on other caps or the side; without it, :meth:`off_cap` is ``side``.
    """

    caps: tuple[FlatCap, ...]
    side: Callable[[np.ndarray, Any], np.ndarray]
    off: Callable[[np.ndarray, int, Any], np.ndarray] | None = None

    def off_cap(self, points: np.ndarray, cap: int, margin: float | np.ndarray) -> np.ndarray:
        """(n, 3) points of the surface at least ``margin`` (mm) from cap ``cap``'s plane, nearest ``points``."""
        if self.off is not None:
            return self.off(points, cap, margin)
        return self.side(points, margin)


class TargetShape(ABC):
    """A bounded closed region of space with a surface.

    Subclasses implement :meth:`contains`, :meth:`project`, :attr:`bounds` and
    :attr:`volume`; :meth:`sample` and :meth:`signed_distance` have generic
    implementations that subclasses may replace with exact ones.
    """

    @abstractmethod
    def contains(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool: which of the (n, 3) points lie inside (or on) the shape."""

    @abstractmethod
    def project(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) float: the closest point of the shape's surface to each point."""

    @property
    @abstractmethod
    def bounds(self) -> np.ndarray:
        """(2, 3) float: axis-aligned bounding box ``[min, max]``."""

    @property
    @abstractmethod
    def volume(self) -> float:
        """Enclosed volume (mm^3)."""

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """(n,) float: distance to the surface, negative inside."""
        points = as_points(points)
        distance: np.ndarray = np.linalg.norm(points - self.project(points), axis=1)
        return np.where(self.contains(points), -distance, distance)

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Closest surface points (n, 3) and the outward unit normals there (n, 3), or None.

        A row of normals is NaN where the surface has no single normal at that point (an
        edge, a corner, an apex); None (this default) when the shape gives no normals in
        closed form. Sliding vertices take the derivative of the projection at a point of
        the surface as ``I - n nᵀ`` from them, and finite differences where they are NaN.
        """
        return self.project(points), None

    def surface_triangles(self) -> np.ndarray | None:
        """(n, 3, 3) float: the surface as closed, outward-oriented triangles when it is one (a mesh), else None.

        A mapping then measures the inside exactly from line/triangle crossings instead of
        bisecting with :meth:`contains`.
        """
        return None

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """(n, 3) float: points drawn uniformly from the inside, by rejection in the box."""
        lo, hi = self.bounds
        box_volume = float(np.prod(hi - lo))
        fill = self.volume / box_volume if box_volume > 0 else 0.0
        if fill <= 0:
            raise GeometryError(f"{self!r} encloses no volume")
        out: list[np.ndarray] = []
        have = 0
        while have < n:
            batch = int(min(4 * n, max(1024, 1.2 * (n - have) / fill)))
            candidates = rng.uniform(lo, hi, size=(batch, 3))
            inside = candidates[self.contains(candidates)]
            out.append(inside)
            have += len(inside)
        return np.vstack(out)[:n]

    @property
    def euler_characteristic(self) -> int | None:
        """The Euler characteristic of the boundary surface (2 for a ball, 0 for a solid torus), or None if unknown.

        A closed connected surface of genus g has 2 - 2 g. Analytic shapes know theirs,
        a mesh counts its vertices, edges and triangles; a mapping compares it with the
        template's (:func:`archcad.mapping.check_topology`) and refuses a mismatch.
        """
        return None

    @property
    def centre(self) -> np.ndarray:
        """(3,) float: the centre of the bounding box."""
        lo, hi = self.bounds
        centre: np.ndarray = (lo + hi) / 2
        return centre

    @property
    def centroid(self) -> np.ndarray:
        """(3,) float: the centre of mass of the enclosed volume.

        This estimate (:func:`sobol_centroid`, relative error ~1e-4 of the box) is
        replaced by exact values in shapes that know theirs: a mapping aligns the
        template on it, and an estimate off the centre of a symmetric shape breaks the
        map's symmetry.
        """
        return sobol_centroid(self.contains, self.bounds)

    def features(self) -> SharpFeatures | None:
        """The shape's sharp features (flat caps bounded by rims), or None: smooth, or not described.

        A mapping places the template's boundary with them
        (:func:`archcad.mapping.place_boundary`) so that no cell ends flat on one cap.
        """
        return None


class PlanarShape(TargetShape):
    """A 2-D outline extruded along z: the target of planar designs (Fig. 1g).

    Besides the solid's methods it offers the outline's own inside test and
    projection, so a one-layer template can be mapped in the plane.
    """

    @abstractmethod
    def contains_2d(self, points2: np.ndarray) -> np.ndarray:
        """(n,) bool: which of the (n, 2) points lie inside (or on) the outline."""

    @abstractmethod
    def project_2d(self, points2: np.ndarray) -> np.ndarray:
        """(n, 2) float: the closest point of the outline to each (n, 2) point."""

    @property
    @abstractmethod
    def area(self) -> float:
        """Area enclosed by the outline (mm^2)."""

    @property
    @abstractmethod
    def z_range(self) -> tuple[float, float]:
        """Bottom and top of the extrusion (mm)."""


SEAM_ITERATIONS = 30
"""Newton steps of :func:`_seam_points` at most (it converges in a handful where both normals are given)."""
SEAM_ALTERNATIONS = 4
"""Rounds of alternating projections onto the two surfaces that start :func:`_seam_points`."""
OFF_CAP_ROUNDS = 8
"""Off a cap of a union's part: how often another part's closest point too near the cap's plane is sought again."""
SEAM_TOL = 1e-12
"""Relative to the shape's size: a seam point is on both surfaces when both distances are below it."""
SEAM_TANGENT_TOL = 1e-8
"""Relative to the shape's size: a seam point is the closest when the step along the seam is below it
(normals by finite differences are accurate to about 1e-9)."""


def _distances_and_normals(shape: TargetShape, points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Signed distances (n,) and their gradients (n, 3): the outward normal at the closest point.

    From the shape's closed-form normals where it gives them, otherwise (and at its edges,
    where they are NaN) by central differences of the signed distance.
    """
    distance = shape.signed_distance(points)
    _, normals = shape.project_with_normals(points)
    if normals is None:
        normals = np.full(points.shape, np.nan)
    missing = np.flatnonzero(~np.isfinite(normals).all(axis=1))
    if missing.size:
        h = 1e-7 * size
        steps = np.eye(3) * h
        probes = (points[missing, None, :] + np.concatenate([steps, -steps])[None]).reshape(-1, 3)
        values = shape.signed_distance(probes).reshape(-1, 6)
        normals[missing] = (values[:, :3] - values[:, 3:]) / (2 * h)
    return distance, normals


def _seam_points(first: TargetShape, second: TargetShape, points: np.ndarray, size: float) -> np.ndarray:
    """(n, 3): the closest point to each point of the curve where both shapes' surfaces meet; NaN where none is found.

    Newton's method on ``min |y - p|^2`` subject to both signed distances being 0: each step
    is the least correction that zeroes both (linearised) distances plus the step towards
    ``p`` along the seam's tangent (the part of ``p - y`` normal to both gradients). It
    starts near the seam, from a few rounds of alternating projections onto the two surfaces
    from ``p`` (far from both surfaces a signed distance is too far from linear for Newton).
    Surfaces that touch tangentially (parallel normals) have no seam there.
    """
    y = first.project(points)
    for _ in range(SEAM_ALTERNATIONS):
        y = first.project(second.project(y))
    done = np.zeros(len(points), dtype=bool)
    failed = np.zeros(len(points), dtype=bool)
    # where the tangent step does not settle (a kink of the seam, where it crosses an edge of a
    # part), the nearest iterate on both surfaces: on the seam, if perhaps not its closest point
    kept = np.full(points.shape, np.nan)
    kept_d = np.full(len(points), np.inf)
    for _ in range(SEAM_ITERATIONS):
        active = np.flatnonzero(~done & ~failed)
        if active.size == 0:
            break
        ya, pa = y[active], points[active]
        fa, na = _distances_and_normals(first, ya, size)
        fb, nb = _distances_and_normals(second, ya, size)
        cross = np.einsum("ij,ij->i", na, nb)
        aa, bb = np.einsum("ij,ij->i", na, na), np.einsum("ij,ij->i", nb, nb)
        det = aa * bb - cross**2
        apart = det > 1e-8 * aa * bb
        failed[active[~apart]] = True
        det = np.where(apart, det, 1.0)
        # G^-1 for G = [[aa, cross], [cross, bb]] applied to (fa, fb): the least correction's weights
        la, lb = (bb * fa - cross * fb) / det, (aa * fb - cross * fa) / det
        correction = la[:, None] * na + lb[:, None] * nb
        r = pa - ya
        ra, rb = np.einsum("ij,ij->i", na, r), np.einsum("ij,ij->i", nb, r)
        ma, mb = (bb * ra - cross * rb) / det, (aa * rb - cross * ra) / det
        tangent = r - ma[:, None] * na - mb[:, None] * nb
        step = tangent - correction
        length = np.linalg.norm(step, axis=1)
        limit = 0.25 * size
        step *= np.minimum(1.0, limit / np.maximum(length, 1e-300))[:, None]
        y[active] = ya + np.where(apart[:, None], step, 0.0)
        tol = min(SEAM_TOL * size, 0.1 * SIDE_TOL)
        on_both = (np.abs(fa) <= tol) & (np.abs(fb) <= tol)
        distance = np.linalg.norm(r, axis=1)
        nearer = on_both & (distance < kept_d[active])
        kept[active[nearer]], kept_d[active[nearer]] = ya[nearer], distance[nearer]
        converged = on_both & (np.linalg.norm(tangent, axis=1) <= SEAM_TANGENT_TOL * size) & apart
        done[active[converged]] = True
    out = kept  # the unsettled ones' nearest point on both surfaces (NaN where none was)
    final = np.flatnonzero(done)
    if final.size:
        near = (np.abs(first.signed_distance(y[final])) <= SIDE_TOL) & (
            np.abs(second.signed_distance(y[final])) <= SIDE_TOL
        )
        out[final[near]] = y[final[near]]
    return out


def _boxes_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all(a[0] < b[1]) and np.all(b[0] < a[1]))


class _Combination(TargetShape):
    """Boolean combination of shapes.

    The volume is exact when the parts' bounding boxes do not overlap (a sum, or
    the first part's volume for a difference); otherwise it is integrated with a
    scrambled Sobol sequence of 2^19 points in the combination's bounding box
    (relative error about 1e-3, deterministic).
    """

    _volume_log2_samples = 19

    def __init__(self, shapes: Sequence[TargetShape]):
        if len(shapes) < 2:
            raise GeometryError(f"{type(self).__name__.lower()} needs at least two shapes")
        self.shapes = tuple(shapes)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Closest point of this shape's surface: a part's closest point or a seam's.

        Each part's closest point counts where it lies on the combined surface. Where one
        of them does not (it lies inside another part of a union, say), the closest point
        may lie on a seam, the curve where two parts' surfaces meet: the closest point of
        every seam (:func:`_seam_points`) is a candidate too, and the nearest valid
        candidate wins.
        """
        points = as_points(points)
        best = np.full(points.shape, np.nan)
        best_d = np.full(points.shape[0], np.inf)
        rejected = np.zeros(points.shape[0], dtype=bool)
        part_d = []
        for shape in self.shapes:
            candidate = shape.project(points)
            on_surface = self._on_surface(candidate, exclude=shape)
            rejected |= ~on_surface
            d = np.linalg.norm(candidate - points, axis=1)
            part_d.append(d)
            better = on_surface & (d < best_d)
            best[better], best_d[better] = candidate[better], d[better]
        if rejected.any():
            size = float(np.max(np.ptp(self.bounds, axis=0)))
            for i, first in enumerate(self.shapes):
                for j in range(i + 1, len(self.shapes)):
                    second = self.shapes[j]
                    if not _boxes_overlap(first.bounds, second.bounds):
                        continue  # no seam between parts apart
                    # a seam point lies on both parts' surfaces: it is no nearer than either part's closest point
                    rows = np.flatnonzero(rejected & (np.maximum(part_d[i], part_d[j]) < best_d))
                    if rows.size == 0:
                        continue
                    seam = _seam_points(first, second, points[rows], size)
                    valid = np.isfinite(seam[:, 0])
                    valid[valid] = self._on_surface(seam[valid], exclude=first)
                    d = np.linalg.norm(seam - points[rows], axis=1)
                    better = valid & (d < best_d[rows])
                    best[rows[better]], best_d[rows[better]] = seam[better], d[better]
        if np.isnan(best).any():
            # Fall back to the nearest part surface point (a seam the parts do not bound).
            missing = np.isnan(best[:, 0])
            options = np.stack([s.project(points[missing]) for s in self.shapes])
            pick = np.argmin(np.linalg.norm(options - points[missing], axis=2), axis=0)
            best[missing] = options[pick, np.arange(pick.size)]
        return best

    def _on_surface(self, points: np.ndarray, exclude: TargetShape) -> np.ndarray:
        """Surface points of part ``exclude`` that stay on the combined surface."""
        raise NotImplementedError

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`project` with the normal of the part whose surface the point lies on.

        NaN where two parts' surfaces meet (a seam), where a part gives no normal there and
        where :meth:`project` falls back to a part's surface point; None when no part gives normals.
        """
        projected = self.project(points)
        normals = np.full(projected.shape, np.nan)
        on_parts = np.zeros(len(projected), dtype=np.int64)
        given = False
        for shape, sign in zip(self.shapes, self._normal_signs(), strict=True):
            on_part = np.abs(shape.signed_distance(projected)) <= SIDE_TOL
            on_part[on_part] = self._on_surface(projected[on_part], exclude=shape)
            on_parts += on_part
            rows = np.flatnonzero(on_part)
            _, part_normals = shape.project_with_normals(projected[rows])
            if part_normals is not None:
                given = True
                normals[rows] = sign * part_normals
        normals[on_parts != 1] = np.nan
        return projected, normals if given else None

    def _normal_signs(self) -> list[float]:
        """+1 for the parts whose outward normal is the combination's, -1 for those it is inward for."""
        return [1.0] * len(self.shapes)

    def _exact_volume(self) -> float | None:
        """The volume when it follows from the parts' volumes alone, else None."""
        return None

    @cached_property
    def volume(self) -> float:
        exact = self._exact_volume()
        if exact is not None:
            return exact
        from scipy.stats import qmc

        lo, hi = self.bounds
        unit = qmc.Sobol(d=3, scramble=True, seed=0).random_base2(self._volume_log2_samples)
        samples = lo + unit * (hi - lo)
        return float(np.prod(hi - lo) * self.contains(samples).mean())

    def _disjoint(self) -> bool:
        boxes = [s.bounds for s in self.shapes]
        return not any(_boxes_overlap(boxes[i], boxes[j]) for i in range(len(boxes)) for j in range(i + 1, len(boxes)))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(map(repr, self.shapes))})"


class Union(_Combination):
    """Points inside any of the shapes."""

    def _exact_volume(self) -> float | None:
        return float(sum(s.volume for s in self.shapes)) if self._disjoint() else None

    @property
    def euler_characteristic(self) -> int | None:
        """The parts' sum when their boxes are disjoint (separate bodies); otherwise unknown (None)."""
        parts = [s.euler_characteristic for s in self.shapes]
        if not self._disjoint() or any(chi is None for chi in parts):
            return None
        return sum(chi for chi in parts if chi is not None)

    def contains(self, points: np.ndarray) -> np.ndarray:
        points = as_points(points)
        inside: np.ndarray = np.logical_or.reduce([s.contains(points) for s in self.shapes])
        return inside

    def _on_surface(self, points: np.ndarray, exclude: TargetShape) -> np.ndarray:
        others = [s for s in self.shapes if s is not exclude]
        inside_another: np.ndarray = np.logical_or.reduce([s.signed_distance(points) < -SIDE_TOL for s in others])
        return ~inside_another

    @property
    def bounds(self) -> np.ndarray:
        boxes = np.array([s.bounds for s in self.shapes])
        return np.array([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])

    def features(self) -> SharpFeatures | None:
        """The parts' caps (a box's faces, a cone's base...), on the union's surface where they lie on it.

        Off a cap: the nearest of the cap's part's points off it and the other parts' closest
        points that lie on the union's surface at least the margin from the cap's plane. The
        seams between parts are not described (they are not flat).
        """
        owned = [(shape, shape.features()) for shape in self.shapes]
        caps: list[FlatCap] = []
        owner: list[tuple[TargetShape, SharpFeatures, int]] = []
        for shape, features in owned:
            if features is None:
                continue
            for k, cap in enumerate(features.caps):
                caps.append(cap)
                owner.append((shape, features, k))
        if not caps:
            return None
        lo, hi = self.bounds
        size = float(np.max(hi - lo))

        def off(points: np.ndarray, cap: int, margin: float | np.ndarray) -> np.ndarray:
            p = as_points(points)
            shape, features, k = owner[cap]
            m = np.broadcast_to(np.asarray(margin, dtype=float), len(p))
            plane = caps[cap]
            own = features.off_cap(p, k, m)
            best = own.copy()
            best_d = np.where(self._on_surface(own, shape), np.linalg.norm(own - p, axis=1), np.inf)
            for other in self.shapes:
                if other is shape:
                    continue
                q = np.asarray(other.project(p), dtype=float)
                query = p.copy()
                for _ in range(OFF_CAP_ROUNDS):  # too near the cap's plane: look from further inside it
                    short = m - (plane.centre - q) @ plane.normal
                    near = np.flatnonzero(short > 0)
                    if not near.size:
                        break
                    query[near] -= (short[near] + 1e-9 * size)[:, None] * plane.normal
                    q[near] = np.asarray(other.project(query[near]), dtype=float)
                ok = self._on_surface(q, other) & (np.abs((q - plane.centre) @ plane.normal) >= m - 1e-9 * size)
                d = np.where(ok, np.linalg.norm(q - p, axis=1), np.inf)
                better = d < best_d
                best[better], best_d[better] = q[better], d[better]
            lost = np.flatnonzero(~np.isfinite(best_d))
            if lost.size:  # no part's point qualifies (the cap's part is covered there): the nearest surface point
                best[lost] = self.project(best[lost])
            return best

        def side(points: np.ndarray, margin: float | np.ndarray) -> np.ndarray:
            p = as_points(points)
            q = self.project(p)
            m = np.broadcast_to(np.asarray(margin, dtype=float), len(p))
            for cap_index, cap in enumerate(caps):
                near = np.flatnonzero(np.abs((q - cap.centre) @ cap.normal) < m)
                if near.size:
                    q[near] = off(p[near], cap_index, m[near])
            return q

        return SharpFeatures(tuple(caps), side, off)


class Intersection(_Combination):
    """Points inside every shape."""

    def contains(self, points: np.ndarray) -> np.ndarray:
        points = as_points(points)
        inside: np.ndarray = np.logical_and.reduce([s.contains(points) for s in self.shapes])
        return inside

    def _on_surface(self, points: np.ndarray, exclude: TargetShape) -> np.ndarray:
        others = [s for s in self.shapes if s is not exclude]
        on_all: np.ndarray = np.logical_and.reduce([s.signed_distance(points) <= SIDE_TOL for s in others])
        return on_all

    @property
    def bounds(self) -> np.ndarray:
        boxes = np.array([s.bounds for s in self.shapes])
        lo, hi = boxes[:, 0].max(axis=0), boxes[:, 1].min(axis=0)
        if np.any(hi <= lo):
            raise GeometryError(f"{self!r} is empty: the shapes' boxes do not overlap")
        return np.array([lo, hi])


class Difference(_Combination):
    """Points inside the first shape and outside all the others."""

    def _normal_signs(self) -> list[float]:
        return [1.0] + [-1.0] * (len(self.shapes) - 1)

    def _exact_volume(self) -> float | None:
        first = self.shapes[0].bounds
        if any(_boxes_overlap(first, s.bounds) for s in self.shapes[1:]):
            return None
        return float(self.shapes[0].volume)

    def contains(self, points: np.ndarray) -> np.ndarray:
        points = as_points(points)
        inside = self.shapes[0].contains(points)
        for shape in self.shapes[1:]:
            inside &= shape.signed_distance(points) >= 0
        return inside

    def _on_surface(self, points: np.ndarray, exclude: TargetShape) -> np.ndarray:
        first, rest = self.shapes[0], self.shapes[1:]
        ok = np.ones(points.shape[0], dtype=bool)
        if exclude is not first:
            ok &= first.signed_distance(points) <= SIDE_TOL
        for shape in rest:
            if shape is not exclude:
                ok &= shape.signed_distance(points) >= -SIDE_TOL
        return ok

    @property
    def bounds(self) -> np.ndarray:
        return self.shapes[0].bounds


def rotation_matrix(degrees: Sequence[float]) -> np.ndarray:
    """(3, 3): rotation by angles about x, then y, then z (degrees, extrinsic)."""
    ax, ay, az = np.radians(np.asarray(degrees, dtype=float))
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    rotation: np.ndarray = rz @ ry @ rx
    return rotation


class Transformed(TargetShape):
    """A shape rotated (about the origin) and then translated: x -> R x + t."""

    def __init__(
        self, shape: TargetShape, rotation: np.ndarray | None = None, translation: npt.ArrayLike | None = None
    ):
        self.shape = shape
        self.rotation = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        self.translation = np.zeros(3) if translation is None else np.asarray(translation, dtype=float)

    def _to_local(self, points: np.ndarray) -> np.ndarray:
        local: np.ndarray = (as_points(points) - self.translation) @ self.rotation
        return local

    def _to_world(self, points: np.ndarray) -> np.ndarray:
        world: np.ndarray = points @ self.rotation.T + self.translation
        return world

    def contains(self, points: np.ndarray) -> np.ndarray:
        return self.shape.contains(self._to_local(points))

    def project(self, points: np.ndarray) -> np.ndarray:
        return self._to_world(self.shape.project(self._to_local(points)))

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        return self.shape.signed_distance(self._to_local(points))

    def surface_triangles(self) -> np.ndarray | None:
        triangles = self.shape.surface_triangles()
        if triangles is None:
            return None
        moved: np.ndarray = self._to_world(triangles.reshape(-1, 3)).reshape(-1, 3, 3)
        if np.linalg.det(self.rotation) < 0:  # a reflection turns the triangles inside out
            moved = moved[:, ::-1]
        return moved

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        projected, normals = self.shape.project_with_normals(self._to_local(points))
        return self._to_world(projected), None if normals is None else normals @ self.rotation.T

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self._to_world(self.shape.sample(n, rng))

    @property
    def bounds(self) -> np.ndarray:
        lo, hi = self.shape.bounds
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        world = self._to_world(corners)
        return np.array([world.min(axis=0), world.max(axis=0)])

    @property
    def volume(self) -> float:
        return self.shape.volume

    @property
    def euler_characteristic(self) -> int | None:
        return self.shape.euler_characteristic

    def features(self) -> SharpFeatures | None:
        inner = self.shape.features()
        if inner is None:
            return None
        caps = tuple(
            FlatCap(self._to_world(cap.centre[None, :])[0], self.rotation @ cap.normal, cap.radius)
            for cap in inner.caps
        )

        def side(points: np.ndarray, margin: float | np.ndarray) -> np.ndarray:
            return self._to_world(inner.side(self._to_local(points), margin))

        def off(points: np.ndarray, cap: int, margin: float | np.ndarray) -> np.ndarray:
            return self._to_world(inner.off_cap(self._to_local(points), cap, margin))

        return SharpFeatures(caps, side, off if inner.off is not None else None)

    @property
    def centroid(self) -> np.ndarray:
        centroid: np.ndarray = self._to_world(self.shape.centroid[None, :])[0]
        return centroid

    def __repr__(self) -> str:
        rotation = np.round(self.rotation, 12).tolist()
        translation = np.round(self.translation, 12).tolist()
        return f"Transformed({self.shape!r}, rotation={rotation}, translation={translation})"
