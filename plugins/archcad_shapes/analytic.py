"""Analytic target shapes (mm): exact inside tests, projections, volumes and sampling.

Shapes of revolution (cylinder, cone, frustum, hyperboloid) stand on the z axis
between z = -h/2 and z = h/2; the sphere, ellipsoid, torus and box are centred on
the origin. The spec's ``translate``/``rotate`` keys place them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from archcad.errors import GeometryError
from archcad.target import FlatCap, PlanarShape, SharpFeatures, TargetShape, as_points

__all__ = [
    "Box",
    "Ellipsoid",
    "Extrusion",
    "Hyperboloid",
    "Revolution",
    "Sphere",
    "Torus",
    "TwistedPrism",
]


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(norm > 1e-300, v / np.where(norm > 1e-300, norm, 1.0), fallback)


_FEATURE_RTOL = 1e-9
"""Relative to a shape's size: a surface point this close to an edge, rim or apex has no single normal."""


class Sphere(TargetShape):
    """A ball of radius ``radius`` about the origin."""

    def __init__(self, radius: float) -> None:
        if not radius > 0:
            raise GeometryError(f"sphere radius must be positive, got {radius}")
        self.radius = float(radius)

    def contains(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        return np.einsum("ij,ij->i", p, p) <= self.radius**2

    def project(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        return self.radius * _unit(p, np.array([0.0, 0.0, 1.0]))

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        return np.linalg.norm(as_points(points), axis=1) - self.radius

    @property
    def bounds(self) -> np.ndarray:
        return np.array([[-self.radius] * 3, [self.radius] * 3])

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * np.pi * self.radius**3

    @property
    def euler_characteristic(self) -> int:
        return 2  # a topological ball: its surface is a sphere

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(3)  # symmetric about the origin

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        d = _unit(rng.normal(size=(n, 3)), np.array([0.0, 0.0, 1.0]))
        return d * self.radius * rng.random((n, 1)) ** (1.0 / 3.0)

    def __repr__(self) -> str:
        return f"Sphere(radius={self.radius!r})"

    # Normals in closed form (the derivative of the projection for sliding vertices).

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        projected = self.project(points)
        return projected, projected / self.radius


class Ellipsoid(TargetShape):
    """Semi-axes ``radii = (a, b, c)`` along x, y, z."""

    def __init__(self, radii: Sequence[float] | np.ndarray) -> None:
        self.radii = np.asarray(radii, dtype=float)
        if self.radii.shape != (3,) or not np.all(self.radii > 0):
            raise GeometryError(f"ellipsoid radii must be three positive numbers, got {radii}")

    def contains(self, points: np.ndarray) -> np.ndarray:
        return np.sum((as_points(points) / self.radii) ** 2, axis=1) <= 1.0

    def project(self, points: np.ndarray) -> np.ndarray:
        """Closest surface point (Eberly): the Lagrange multiplier t by bisection, for all points at once.

        In the first octant (signs restored at the end) the closest point is
        ``x_i = e_i^2 y_i / (t + e_i^2)`` with t the root of
        ``F(t) = sum (e_i y_i / (t + e_i^2))^2 - 1`` above ``-e_min^2``. When the point
        has no component along the shortest semi-axes (it lies in their orthogonal
        plane, e.g. on another axis or at the centre) and ``F`` stays at most 0 there,
        there is no such root: the closest point is then off that plane, with
        ``t = -e_min^2`` (the degenerate case; the centre goes to the end of a shortest axis).
        """
        p = as_points(points)
        sign = np.where(p < 0, -1.0, 1.0)
        y = np.abs(p)
        e2 = self.radii**2
        short = e2 <= e2.min() * (1.0 + 1e-12)  # the shortest semi-axes (several when equal)
        t_min = -float(e2.min())
        lowest = np.nextafter(t_min, np.inf)

        def f(t: np.ndarray) -> np.ndarray:
            with np.errstate(over="ignore"):
                value: np.ndarray = np.sum((self.radii * y / (t[:, None] + e2)) ** 2, axis=1) - 1.0
            return value

        # No root above t_min (in floating point): the degenerate case.
        degenerate = ~(f(np.full(len(p), lowest)) > 0)
        lo = np.full(len(p), lowest)
        hi = np.linalg.norm(self.radii * y, axis=1) + float(e2.max())  # F(hi) < 0
        for _ in range(120):  # a bracket of at most ~1e6 mm^2 shrinks below one ulp
            t = 0.5 * (lo + hi)
            positive = f(t) > 0
            lo = np.where(positive, t, lo)
            hi = np.where(positive, hi, t)
        t = 0.5 * (lo + hi)
        x = e2 * y / (t[:, None] + e2)
        if degenerate.any():
            # x_i = e_i^2 y_i / (e_i^2 - e_min^2) off the shortest axes; the rest of the unit level along
            # them, in the direction of the point's (tiny) components there, else along the first.
            yd = y[degenerate]
            flat = np.where(short, 0.0, e2 * yd / np.where(short, 1.0, e2 - e2.min()))
            rest = np.sqrt(np.maximum(1.0 - np.sum((flat / self.radii) ** 2, axis=1), 0.0))
            along = np.where(short, yd, 0.0)
            norm = np.linalg.norm(along, axis=1)
            first = np.arange(3) == int(np.flatnonzero(short)[0])
            along = np.where((norm > 0)[:, None], along / np.where(norm > 0, norm, 1.0)[:, None], first)
            x[degenerate] = flat + along * self.radii * rest[:, None]
        # Onto the surface exactly (the bisection leaves round-off); the norm scaled against underflow.
        r = x / self.radii
        largest = np.abs(r).max(axis=1)
        vanished = ~(largest > 0)  # a point so close to the centre that x underflowed to 0
        x[vanished] = np.where(np.arange(3) == int(np.flatnonzero(short)[0]), self.radii, 0.0)
        largest[vanished] = 1.0
        r[vanished] = x[vanished] / self.radii
        scale = largest * np.linalg.norm(r / largest[:, None], axis=1)
        return sign * (x / scale[:, None])

    @property
    def bounds(self) -> np.ndarray:
        return np.array([-self.radii, self.radii])

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * np.pi * float(np.prod(self.radii))

    @property
    def euler_characteristic(self) -> int:
        return 2  # a topological ball: its surface is a sphere

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(3)  # symmetric about the origin

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return Sphere(1.0).sample(n, rng) * self.radii

    def __repr__(self) -> str:
        return f"Ellipsoid(radii={self.radii.tolist()!r})"

    # Normals in closed form (the derivative of the projection for sliding vertices).

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        projected = self.project(points)
        return projected, _unit(projected / self.radii**2, np.array([0.0, 0.0, 1.0]))


class Box(TargetShape):
    """An axis-aligned box of edge lengths ``size`` centred on the origin."""

    def __init__(self, size: Sequence[float] | np.ndarray) -> None:
        self.half = 0.5 * np.asarray(size, dtype=float)
        if self.half.shape != (3,) or not np.all(self.half > 0):
            raise GeometryError(f"box size must be three positive lengths, got {size}")

    def contains(self, points: np.ndarray) -> np.ndarray:
        return np.all(np.abs(as_points(points)) <= self.half, axis=1)

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        q = np.abs(as_points(points)) - self.half
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        return outside + np.minimum(q.max(axis=1), 0.0)

    def project(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        clamped = np.clip(p, -self.half, self.half)
        inside = self.contains(p)
        # Inside: push the coordinate nearest to its face onto that face.
        gap = self.half - np.abs(p)
        axis = np.argmin(gap, axis=1)
        rows = np.flatnonzero(inside)
        out = clamped.copy()
        out[rows, axis[rows]] = np.where(p[rows, axis[rows]] < 0, -1.0, 1.0) * self.half[axis[rows]]
        return out

    @property
    def bounds(self) -> np.ndarray:
        return np.array([-self.half, self.half])

    @property
    def volume(self) -> float:
        return float(np.prod(2 * self.half))

    @property
    def euler_characteristic(self) -> int:
        return 2  # a topological ball: its surface is a sphere

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(3)  # symmetric about the origin

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(-self.half, self.half, size=(n, 3))

    def features(self) -> SharpFeatures | None:
        """The six faces; every edge is sharp. Off a face: onto the four faces around it or the opposite one.

        A box has no surface off every face, so its ``side`` is off the face nearest each point.
        """
        h = self.half
        caps = []
        for axis in range(3):
            for sign in (-1.0, 1.0):
                normal = np.zeros(3)
                normal[axis] = sign
                others = [h[b] for b in range(3) if b != axis]
                caps.append(FlatCap(h[axis] * normal, normal, float(np.hypot(*others))))

        def off(points: np.ndarray, cap: int, margin: float | np.ndarray) -> np.ndarray:
            p = as_points(points)
            axis, positive = divmod(cap, 2)
            sign = 1.0 if positive else -1.0
            m = np.broadcast_to(np.minimum(np.asarray(margin, dtype=float), h[axis]), len(p))
            # The allowed range along the cap's axis: at least m off its plane.
            lo = np.where(sign > 0, -h[axis], -h[axis] + m)
            hi = np.where(sign > 0, h[axis] - m, h[axis])
            best = np.full(p.shape, np.nan)
            best_d = np.full(len(p), np.inf)
            for face in range(6):
                if face == cap:
                    continue
                b, face_positive = divmod(face, 2)
                q = np.clip(p, -h, h)
                q[:, axis] = np.clip(p[:, axis], lo, hi)
                q[:, b] = h[b] if face_positive else -h[b]
                d = np.linalg.norm(q - p, axis=1)
                better = d < best_d
                best[better], best_d[better] = q[better], d[better]
            return best

        def side(points: np.ndarray, margin: float | np.ndarray) -> np.ndarray:
            p = as_points(points)
            nearest = np.argmin(h - np.abs(p), axis=1)
            cap = 2 * nearest + (p[np.arange(len(p)), nearest] > 0)
            out = np.empty_like(p)
            for k in np.unique(cap):
                mine = cap == k
                m = np.broadcast_to(np.asarray(margin, dtype=float), len(p))[mine]
                out[mine] = off(p[mine], int(k), m)
            return out

        return SharpFeatures(tuple(caps), side, off)

    def __repr__(self) -> str:
        return f"Box(size={(2 * self.half).tolist()!r})"

    # Normals in closed form (the derivative of the projection for sliding vertices).

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The face's axis; NaN on the box's edges and corners (two or three coordinates at a face)."""
        projected = self.project(points)
        at_face = np.abs(np.abs(projected) - self.half) <= _FEATURE_RTOL * float(self.half.max())
        normals = np.where(at_face, np.sign(projected), 0.0)
        normals[at_face.sum(axis=1) != 1] = np.nan
        return projected, normals


def _segments_closest(p2: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest points on segments a[k]-b[k] (m, 2) to 2-D points (n, 2): (n, m, 2) and distances (n, m)."""
    ab = b - a
    t = np.einsum("nmk,mk->nm", p2[:, None, :] - a[None], ab) / np.maximum(np.sum(ab**2, axis=1), 1e-300)
    t = np.clip(t, 0.0, 1.0)
    c = a[None] + t[..., None] * ab[None]
    return c, np.linalg.norm(c - p2[:, None, :], axis=2)


def _revolution_features(
    bottom: float,
    top: float,
    radius_at: Callable[[np.ndarray], np.ndarray],
    project: Callable[[np.ndarray], np.ndarray],
) -> SharpFeatures | None:
    """The flat ends (discs of positive radius at z = ``bottom``, ``top``) of a solid of revolution about z.

    ``side`` moves a point whose closest surface point lies on an end or less than the
    margin from its plane onto the side surface at the nearest allowed height, at the
    point's angle about the axis; other points go to their closest surface point.
    """
    ends = [(bottom, -1.0), (top, 1.0)]
    caps = tuple(
        FlatCap(np.array([0.0, 0.0, z]), np.array([0.0, 0.0, sign]), float(radius_at(np.array([z]))[0]))
        for z, sign in ends
        if float(radius_at(np.array([z]))[0]) > 0
    )
    if not caps:
        return None
    has_bottom, has_top = (any(c.normal[2] == s for c in caps) for s in (-1.0, 1.0))

    def side(points: np.ndarray, margin: float | np.ndarray) -> np.ndarray:
        p = as_points(points)
        q = project(p)
        m = np.minimum(np.asarray(margin, dtype=float), 0.25 * (top - bottom))
        lo = bottom + m if has_bottom else bottom
        hi = top - m if has_top else top
        z = np.clip(q[:, 2], lo, hi)
        moved = z != q[:, 2]
        if not moved.any():
            return q
        # On the axis (to round-off) every direction is as near: the same one in any frame.
        radial = p[moved, :2]
        on_axis = np.linalg.norm(radial, axis=1) <= _FEATURE_RTOL * (top - bottom)
        direction = _unit(np.where(on_axis[:, None], 0.0, radial), np.array([1.0, 0.0]))
        q[moved] = np.column_stack([direction * radius_at(z[moved])[:, None], z[moved]])
        return q

    return SharpFeatures(caps, side)


class Revolution(TargetShape):
    """A solid of revolution about z with a polygonal meridian (cylinder, cone, frustum).

    ``radii[k]`` is the radius at height ``heights[k]``; the ends are closed by discs.
    """

    def __init__(
        self, heights: Sequence[float] | np.ndarray, radii: Sequence[float] | np.ndarray, name: str = "revolution"
    ) -> None:
        self.z = np.asarray(heights, dtype=float)
        self.r = np.asarray(radii, dtype=float)
        self.name = name
        if np.any(np.diff(self.z) <= 0):
            raise GeometryError(f"{name}: heights must increase (the shape needs a positive height)")
        if np.any(self.r < 0) or np.all(self.r == 0):
            raise GeometryError(f"{name}: radii must be non-negative and not all zero")
        # Meridian outline in the (rho, z) half plane, without the axis segment.
        self._a = np.vstack([[0.0, self.z[0]], np.column_stack([self.r, self.z])])
        self._b = np.vstack([np.column_stack([self.r, self.z]), [0.0, self.z[-1]]])

    def radius_at(self, z: np.ndarray) -> np.ndarray:
        return np.interp(z, self.z, self.r, left=-1.0, right=-1.0)

    def contains(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        rho = np.hypot(p[:, 0], p[:, 1])
        return (p[:, 2] >= self.z[0]) & (p[:, 2] <= self.z[-1]) & (rho <= self.radius_at(p[:, 2]))

    def project(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        rho = np.hypot(p[:, 0], p[:, 1])
        c, d = _segments_closest(np.column_stack([rho, p[:, 2]]), self._a, self._b)
        best = c[np.arange(len(p)), np.argmin(d, axis=1)]
        direction = _unit(np.column_stack([p[:, 0], p[:, 1]]), np.array([1.0, 0.0]))
        return np.column_stack([direction * best[:, :1], best[:, 1]])

    @property
    def bounds(self) -> np.ndarray:
        rmax = float(self.r.max())
        return np.array([[-rmax, -rmax, self.z[0]], [rmax, rmax, self.z[-1]]])

    @property
    def volume(self) -> float:
        r0, r1, dz = self.r[:-1], self.r[1:], np.diff(self.z)
        return float(np.sum(np.pi * dz * (r0**2 + r0 * r1 + r1**2) / 3.0))

    @property
    def euler_characteristic(self) -> int:
        return 2  # a topological ball: its surface is a sphere

    @property
    def centroid(self) -> np.ndarray:
        """On the axis, at the height of the frusta's first moments (exact)."""
        r0, r1, z0, dz = self.r[:-1], self.r[1:], self.z[:-1], np.diff(self.z)
        d = r1 - r0
        # Integrals over t in [0, 1] of r(t)^2 and t r(t)^2 with r(t) = r0 + d t.
        square = (r0**2 + r0 * r1 + r1**2) / 3.0
        moment = r0**2 / 2.0 + 2.0 * r0 * d / 3.0 + d**2 / 4.0
        volume = float(np.sum(dz * square))
        return np.array([0.0, 0.0, float(np.sum(dz * (z0 * square + dz * moment))) / volume])

    def features(self) -> SharpFeatures | None:
        """The discs that close the ends (where the radius there is positive); their rims are sharp."""
        return _revolution_features(float(self.z[0]), float(self.z[-1]), self.radius_at, self.project)

    def __repr__(self) -> str:
        return f"Revolution({self.name!r}, heights={self.z.tolist()!r}, radii={self.r.tolist()!r})"

    # Normals in closed form (the derivative of the projection for sliding vertices).

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The normal of the meridian segment the point lies on; NaN at the meridian's corners (rims, apex)."""
        projected = self.project(points)
        rho = np.hypot(projected[:, 0], projected[:, 1])
        meridian = np.column_stack([rho, projected[:, 2]])
        _, d = _segments_closest(meridian, self._a, self._b)
        segment = np.argmin(d, axis=1)
        a, b = self._a[segment], self._b[segment]
        ab = b - a
        length = np.linalg.norm(ab, axis=1)
        t = np.einsum("ij,ij->i", meridian - a, ab) / np.maximum(length**2, 1e-300)
        tol = _FEATURE_RTOL * float(np.ptp(self.z) + self.r.max())
        # Interior of a segment, or the centre of an end disc (on the axis, smooth there).
        axis_end = (ab[:, 1] == 0) & (rho <= tol)
        smooth = (length > tol) & (((t * length > tol) & ((1.0 - t) * length > tol)) | axis_end)
        n_meridian = np.column_stack([ab[:, 1], -ab[:, 0]]) / np.maximum(length, 1e-300)[:, None]
        direction = _unit(projected[:, :2], np.array([1.0, 0.0]))
        normals = np.column_stack([direction * n_meridian[:, :1], n_meridian[:, 1]])
        normals[~smooth] = np.nan
        return projected, normals


class Hyperboloid(TargetShape):
    """A hyperboloid of one sheet about z, :math:`\\rho(z) = a \\sqrt{1 + (z / c)^2}`, |z| <= h/2.

    ``waist_radius`` a at z = 0, ``end_radius`` R at both ends, ``height`` h.
    """

    def __init__(self, waist_radius: float, end_radius: float, height: float) -> None:
        if not (waist_radius > 0 and height > 0 and end_radius > waist_radius):
            raise GeometryError(
                "hyperboloid needs 0 < waist_radius < end_radius and height > 0, got "
                f"{waist_radius}, {end_radius}, {height}"
            )
        self.a, self.big, self.h = float(waist_radius), float(end_radius), float(height)
        self.c = (self.h / 2) / np.sqrt((self.big / self.a) ** 2 - 1.0)
        self.t_end = np.arcsinh(self.h / 2 / self.c)

    def radius_at(self, z: np.ndarray) -> np.ndarray:
        return self.a * np.sqrt(1.0 + (np.asarray(z) / self.c) ** 2)

    def contains(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        rho = np.hypot(p[:, 0], p[:, 1])
        return (np.abs(p[:, 2]) <= self.h / 2) & (rho <= self.radius_at(p[:, 2]))

    def project(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        rho, z = np.hypot(p[:, 0], p[:, 1]), p[:, 2]
        # Side: minimise |(a cosh t, c sinh t) - (rho, z)|^2 over t; coarse grid, then Newton.
        grid = np.linspace(-self.t_end, self.t_end, 65)
        d2 = (self.a * np.cosh(grid)[None] - rho[:, None]) ** 2 + (self.c * np.sinh(grid)[None] - z[:, None]) ** 2
        t = grid[np.argmin(d2, axis=1)]
        for _ in range(30):
            x, y = self.a * np.cosh(t), self.c * np.sinh(t)
            dx, dy = self.a * np.sinh(t), self.c * np.cosh(t)
            g = (x - rho) * dx + (y - z) * dy
            gauss_newton = dx**2 + dy**2  # positive: where the full Hessian is not, its step
            hess = gauss_newton + (x - rho) * x + (y - z) * y
            hess = np.where(hess > 0.1 * gauss_newton, hess, gauss_newton)
            t = np.clip(t - g / hess, -self.t_end, self.t_end)
        side = np.column_stack([self.a * np.cosh(t), self.c * np.sinh(t)])
        d_side = np.hypot(side[:, 0] - rho, side[:, 1] - z)
        # Ends: discs of radius R at z = +-h/2.
        end_z = np.where(z >= 0, self.h / 2, -self.h / 2)
        disc = np.column_stack([np.minimum(rho, self.big), end_z])
        d_disc = np.hypot(disc[:, 0] - rho, disc[:, 1] - z)
        best = np.where((d_side <= d_disc)[:, None], side, disc)
        direction = _unit(p[:, :2], np.array([1.0, 0.0]))
        return np.column_stack([direction * best[:, :1], best[:, 1]])

    @property
    def bounds(self) -> np.ndarray:
        return np.array([[-self.big, -self.big, -self.h / 2], [self.big, self.big, self.h / 2]])

    @property
    def volume(self) -> float:
        return float(np.pi * self.a**2 * (self.h + self.h**3 / (12.0 * self.c**2)))

    @property
    def euler_characteristic(self) -> int:
        return 2  # a topological ball: its surface is a sphere

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(3)  # symmetric about the origin

    def features(self) -> SharpFeatures | None:
        """The two end discs of radius ``end_radius``; their rims are sharp."""
        return _revolution_features(-self.h / 2, self.h / 2, self.radius_at, self.project)

    def __repr__(self) -> str:
        return f"Hyperboloid(waist_radius={self.a!r}, end_radius={self.big!r}, height={self.h!r})"

    # Normals in closed form (the derivative of the projection for sliding vertices).

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The side's gradient of rho^2/a^2 - z^2/c^2 or the end's axis; NaN on the end rims."""
        projected = self.project(points)
        rho = np.hypot(projected[:, 0], projected[:, 1])
        z = projected[:, 2]
        tol = _FEATURE_RTOL * (self.h + self.big)
        end = np.abs(z) >= self.h / 2 - tol
        rim = end & (rho >= self.big - tol)
        direction = _unit(projected[:, :2], np.array([1.0, 0.0]))
        side = _unit(np.column_stack([direction * (rho / self.a**2)[:, None], -z / self.c**2]), np.zeros(3))
        normals = np.where(end[:, None], np.column_stack([np.zeros((len(z), 2)), np.sign(z)]), side)
        normals[rim] = np.nan
        return projected, normals


class Torus(TargetShape):
    """A solid torus about z: tube of radius ``minor_radius`` around a circle of ``major_radius``."""

    def __init__(self, major_radius: float, minor_radius: float) -> None:
        if not (minor_radius > 0 and major_radius > minor_radius):
            raise GeometryError(f"torus needs 0 < minor_radius < major_radius, got {minor_radius} and {major_radius}")
        self.big, self.small = float(major_radius), float(minor_radius)

    def _tube(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rho = np.hypot(p[:, 0], p[:, 1])
        return np.column_stack([rho - self.big, p[:, 2]]), rho

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        q, _ = self._tube(as_points(points))
        return np.linalg.norm(q, axis=1) - self.small

    def contains(self, points: np.ndarray) -> np.ndarray:
        return self.signed_distance(points) <= 0

    def project(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        q, _ = self._tube(p)
        q_on = self.small * _unit(q, np.array([1.0, 0.0]))
        direction = _unit(p[:, :2], np.array([1.0, 0.0]))
        return np.column_stack([direction * (self.big + q_on[:, :1]), q_on[:, 1]])

    @property
    def bounds(self) -> np.ndarray:
        r = self.big + self.small
        return np.array([[-r, -r, -self.small], [r, r, self.small]])

    @property
    def volume(self) -> float:
        return float(2 * np.pi**2 * self.big * self.small**2)

    @property
    def euler_characteristic(self) -> int:
        return 0  # genus 1: its surface is a torus

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(3)  # symmetric about the origin

    def __repr__(self) -> str:
        return f"Torus(major_radius={self.big!r}, minor_radius={self.small!r})"

    # Normals in closed form (the derivative of the projection for sliding vertices).

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        projected = self.project(points)
        q, _ = self._tube(projected)
        direction = _unit(projected[:, :2], np.array([1.0, 0.0]))
        return projected, np.column_stack([direction * (q[:, :1] / self.small), q[:, 1] / self.small])


def _polygon_contains(outline: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """Even-odd rule for (n, 2) points in a closed polygon (m, 2)."""
    a, b = outline, np.roll(outline, -1, axis=0)
    x, y = p2[:, :1], p2[:, 1:2]
    crosses = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return (np.sum(crosses & (x < xi), axis=1) % 2) == 1


def _polygon_area(outline: np.ndarray) -> float:
    x, y = outline[:, 0], outline[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _chunked(fn: Callable[[np.ndarray], np.ndarray], points: np.ndarray, size: int = 20_000) -> np.ndarray:
    return np.concatenate([fn(points[i : i + size]) for i in range(0, max(len(points), 1), size)])[: len(points)]


class Extrusion(PlanarShape):
    """A simple polygon in the xy plane extruded between z = -h/2 and z = h/2 (planar designs)."""

    def __init__(self, outline: Sequence[Sequence[float]] | np.ndarray, height: float) -> None:
        outline = np.asarray(outline, dtype=float)
        if outline.ndim != 2 or outline.shape[1] != 2 or len(outline) < 3:
            raise GeometryError(f"an outline needs at least three (x, y) points, got shape {outline.shape}")
        area = _polygon_area(outline)
        if abs(area) <= 1e-12 * max(1.0, float(np.ptp(outline, axis=0).max()) ** 2):
            raise GeometryError("the outline encloses no area")
        if not height > 0:
            raise GeometryError(f"extrusion height must be positive, got {height}")
        self.outline = outline if area > 0 else outline[::-1]
        self.height = float(height)

    # -- the 2-D outline
    def contains_2d(self, points2: np.ndarray) -> np.ndarray:
        p = np.asarray(points2, dtype=float)
        return _chunked(lambda q: _polygon_contains(self.outline, q), p)

    def project_2d(self, points2: np.ndarray) -> np.ndarray:
        p = np.asarray(points2, dtype=float)
        a, b = self.outline, np.roll(self.outline, -1, axis=0)

        def nearest(q: np.ndarray) -> np.ndarray:
            c, d = _segments_closest(q, a, b)
            return c[np.arange(len(q)), np.argmin(d, axis=1)]

        return _chunked(nearest, p).reshape(-1, 2)

    @property
    def area(self) -> float:
        return _polygon_area(self.outline)

    @property
    def z_range(self) -> tuple[float, float]:
        return (-self.height / 2, self.height / 2)

    # -- the solid
    def contains(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        return (np.abs(p[:, 2]) <= self.height / 2) & self.contains_2d(p[:, :2])

    def project(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        side = np.column_stack([self.project_2d(p[:, :2]), np.clip(p[:, 2], *self.z_range)])
        inside2 = self.contains_2d(p[:, :2])
        cap = np.column_stack([p[:, :2], np.where(p[:, 2] >= 0, self.height / 2, -self.height / 2)])
        d_side = np.linalg.norm(side - p, axis=1)
        d_cap = np.where(inside2, np.abs(cap[:, 2] - p[:, 2]), np.inf)
        return np.where((d_cap < d_side)[:, None], cap, side)

    @property
    def bounds(self) -> np.ndarray:
        lo, hi = self.outline.min(axis=0), self.outline.max(axis=0)
        return np.array([[lo[0], lo[1], -self.height / 2], [hi[0], hi[1], self.height / 2]])

    @property
    def volume(self) -> float:
        return self.area * self.height

    @property
    def euler_characteristic(self) -> int:
        return 2  # a topological ball: its surface is a sphere

    @property
    def centroid(self) -> np.ndarray:
        """The outline's area centroid at mid-height (exact)."""
        a, b = self.outline, np.roll(self.outline, -1, axis=0)
        cross = a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]
        xy = ((a + b) * cross[:, None]).sum(axis=0) / (3.0 * cross.sum())
        return np.array([xy[0], xy[1], 0.0])

    def __repr__(self) -> str:
        return f"Extrusion(outline={self.outline.tolist()!r}, height={self.height!r})"


class TwistedPrism(TargetShape):
    """A regular ``sides``-gon of circumradius ``radius`` swept along z and turned by ``twist`` degrees.

    The section at height z is the base polygon rotated by ``twist * (z / h + 1/2)``;
    the twist keeps areas, so the volume is exact. Projection minimises the distance
    to each twisted side face by Newton's method (two parameters) and to the end caps.
    """

    def __init__(self, sides: int, radius: float, height: float, twist: float) -> None:
        if sides < 3 or not radius > 0 or not height > 0:
            raise GeometryError(
                f"twisted prism needs sides >= 3, radius > 0, height > 0; got {sides}, {radius}, {height}"
            )
        self.sides, self.radius, self.height, self.twist = (
            int(sides),
            float(radius),
            float(height),
            float(twist),
        )
        ang = 2 * np.pi * np.arange(self.sides) / self.sides
        self.polygon = self.radius * np.column_stack([np.cos(ang), np.sin(ang)])
        self.rate = np.radians(self.twist) / self.height

    def _angle(self, z: np.ndarray | float) -> np.ndarray:
        return self.rate * (np.asarray(z) + self.height / 2)

    def _rotate(self, p2: np.ndarray, angle: np.ndarray) -> np.ndarray:
        c, s = np.cos(angle), np.sin(angle)
        return np.column_stack([c * p2[:, 0] - s * p2[:, 1], s * p2[:, 0] + c * p2[:, 1]])

    def contains(self, points: np.ndarray) -> np.ndarray:
        p = as_points(points)
        local = self._rotate(p[:, :2], -self._angle(p[:, 2]))
        return (np.abs(p[:, 2]) <= self.height / 2) & _polygon_contains(self.polygon, local)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        base = Extrusion(self.polygon, self.height).sample(n, rng)
        return np.column_stack([self._rotate(base[:, :2], self._angle(base[:, 2])), base[:, 2]])

    def project(self, points: np.ndarray) -> np.ndarray:
        """Closest points: Newton on every side face from the point's own height, then the caps.

        Points farther than a tenth of the radius from their result are solved again from
        the best of several starting heights (far from a twisted face, its distance has
        several local minima); near the surface, where a mapping calls this, one start is enough.
        """
        p = as_points(points)
        best, best_d = self._project_sides(p, several_starts=False)
        far = np.flatnonzero(best_d > 0.1 * self.radius)
        if far.size:
            again, again_d = self._project_sides(p[far], several_starts=True)
            better = again_d < best_d[far]
            best[far[better]], best_d[far[better]] = again[better], again_d[better]
        return best

    def _closest_on_sides(
        self, p: np.ndarray, several_starts: bool, lo: np.ndarray | float, hi: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Closest points (n, 3) of the side faces between heights ``lo`` and ``hi`` (per point) and distances."""
        a_all, b_all = self.polygon, np.roll(self.polygon, -1, axis=0)
        # Every side face at once: row i * sides + k is point i on side k.
        k = self.sides
        pp = np.repeat(p, k, axis=0)
        a = np.tile(a_all, (len(p), 1))
        e = np.tile(b_all - a_all, (len(p), 1))
        z_lo = np.repeat(np.broadcast_to(np.asarray(lo, dtype=float), len(p)), k)
        z_hi = np.repeat(np.broadcast_to(np.asarray(hi, dtype=float), len(p)), k)
        s, z = self._side_starts(pp, a, e, 9 if several_starts else 0)
        z = np.clip(z, z_lo, z_hi)
        todo = np.arange(len(pp))  # rows still moving
        tolerance = 1e-13 * (self.radius + self.height)
        for _ in range(40):
            s_new, z_new = self._newton_side(pp[todo], a[todo], e[todo], s[todo], z[todo], z_lo[todo], z_hi[todo])
            change = np.maximum(np.abs(s_new - s[todo]) * self.radius, np.abs(z_new - z[todo]))
            s[todo], z[todo] = s_new, z_new
            todo = todo[change > tolerance]
            if not todo.size:
                break
        q = self._side_point(a, e, s, z).reshape(len(p), k, 3)
        d = np.linalg.norm(q - p[:, None, :], axis=2)
        side = np.argmin(d, axis=1)
        return q[np.arange(len(p)), side], d[np.arange(len(p)), side]

    def features(self) -> SharpFeatures | None:
        """The two end polygons (as caps of the circumradius); their edges are sharp."""
        half = self.height / 2
        ends = (-half, half)
        caps = tuple(FlatCap(np.array([0.0, 0.0, z]), np.array([0.0, 0.0, z / half]), self.radius) for z in ends)

        def side(points: np.ndarray, margin: float | np.ndarray) -> np.ndarray:
            p = as_points(points)
            q = self.project(p)
            m = np.minimum(np.asarray(margin, dtype=float), 0.25 * self.height)
            ok = np.abs(q[:, 2]) <= half - m
            if ok.all():
                return q
            bad = np.flatnonzero(~ok)
            m_bad = np.broadcast_to(m, len(p))[bad]
            q[bad] = self._closest_on_sides(p[bad], True, -half + m_bad, half - m_bad)[0]
            return q

        return SharpFeatures(caps, side)

    def _project_sides(self, p: np.ndarray, several_starts: bool) -> tuple[np.ndarray, np.ndarray]:
        """Closest points (n, 3) of the sides and caps to ``p`` (n, 3), and their distances (n,)."""
        half = self.height / 2
        a_all, b_all = self.polygon, np.roll(self.polygon, -1, axis=0)
        best, best_d = self._closest_on_sides(p, several_starts, -half, half)
        for z_cap in (-half, half):
            local = self._rotate(p[:, :2], -self._angle(z_cap))
            inside = _polygon_contains(self.polygon, local)
            c, dd = _segments_closest(local, a_all, b_all)
            edge = c[np.arange(len(p)), np.argmin(dd, axis=1)]
            local = np.where(inside[:, None], local, edge)
            q = np.column_stack([self._rotate(local, self._angle(z_cap)), np.full(len(p), z_cap)])
            d = np.linalg.norm(q - p, axis=1)
            better = d < best_d
            best[better], best_d[better] = q[better], d[better]
        return best, best_d

    def _side_point(self, a: np.ndarray, e: np.ndarray, s: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Points (s, z) of the side faces from corner ``a`` along edge ``e`` ((n, 2) each, or (2,))."""
        local = a + s[:, None] * e
        return np.column_stack([self._rotate(local, self._angle(z)), z])

    def _side_starts(self, p: np.ndarray, a: np.ndarray, e: np.ndarray, levels: int) -> tuple[np.ndarray, np.ndarray]:
        """Starting (s, z) per row: the best of the point's own height and ``levels`` more, s closest at each.

        The distance to a twisted face has several local minima for points far from it;
        starting from the best of several heights finds the closest one.
        """
        half = self.height / 2
        own = np.clip(p[:, 2], -half, half)[:, None]
        heights = np.column_stack([own, np.tile(np.linspace(-half, half, levels), (len(p), 1))])
        lengths = np.einsum("ij,ij->i", e, e)
        best_s, best_z = np.zeros(len(p)), heights[:, 0].copy()
        best_d = np.full(len(p), np.inf)
        for z in heights.T:
            local = self._rotate(p[:, :2], -self._angle(z))
            s = np.clip(np.einsum("ij,ij->i", local - a, e) / lengths, 0.0, 1.0)
            d = np.sum((local - a - s[:, None] * e) ** 2, axis=1) + (p[:, 2] - z) ** 2
            better = d < best_d
            best_s[better], best_z[better], best_d[better] = s[better], z[better], d[better]
        return best_s, best_z

    def _newton_side(
        self,
        p: np.ndarray,
        a: np.ndarray,
        e: np.ndarray,
        s: np.ndarray,
        z: np.ndarray,
        z_lo: np.ndarray | float | None = None,
        z_hi: np.ndarray | float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One Newton step of min |X(s, z) - p|^2 over the side face, clamped to it (``a``, ``e`` per row).

        Heights are clamped to ``z_lo``..``z_hi`` (default: the whole face).

        ``X(s, z) = (R(θ(z)) (a + s e), z)`` is linear in s, and rotations keep lengths, so
        ``X_s = (R e, 0)``, ``X_z = (θ' (-X_y, X_x), 1)``, ``X_sz = θ' (-X_s,y, X_s,x, 0)`` and
        ``X_zz = -θ'^2 (X_x, X_y, 0)``: the 2 x 2 Newton system in closed form. Where its
        Hessian is not positive definite (far from the face) the Gauss-Newton step is taken.
        """
        rate = self.rate
        lx, ly = a[:, 0] + s * e[:, 0], a[:, 1] + s * e[:, 1]
        th = self._angle(z)
        c, sn = np.cos(th), np.sin(th)
        x, y = c * lx - sn * ly, sn * lx + c * ly
        sx, sy = c * e[:, 0] - sn * e[:, 1], sn * e[:, 0] + c * e[:, 1]
        rx, ry, rz = x - p[:, 0], y - p[:, 1], z - p[:, 2]
        zx, zy = -rate * y, rate * x  # X_z = (zx, zy, 1)
        g_s = sx * rx + sy * ry
        g_z = zx * rx + zy * ry + rz
        h_ss = sx * sx + sy * sy
        h_sz_gn = sx * zx + sy * zy
        h_zz_gn = zx * zx + zy * zy + 1.0
        h_sz = h_sz_gn + rate * (-sy * rx + sx * ry)
        h_zz = h_zz_gn - rate * rate * (x * rx + y * ry)
        det = h_ss * h_zz - h_sz * h_sz
        newton = (det > 1e-12 * h_ss * h_zz_gn) & (h_zz > 0)
        h_sz = np.where(newton, h_sz, h_sz_gn)
        h_zz = np.where(newton, h_zz, h_zz_gn)
        det = np.where(newton, det, h_ss * h_zz_gn - h_sz_gn * h_sz_gn)
        det = np.where(det > 0, det, 1e-300)
        step_s = (h_zz * g_s - h_sz * g_z) / det
        step_z = (h_ss * g_z - h_sz * g_s) / det
        # On an edge of the face (s at a bound, pushed beyond it): a step in z alone, along the edge.
        edge = ((s <= 0.0) & (g_s > 0)) | ((s >= 1.0) & (g_s < 0))
        step_s = np.where(edge, 0.0, step_s)
        step_z = np.where(edge, g_z / h_zz, step_z)
        half = self.height / 2
        lo = -half if z_lo is None else z_lo
        hi = half if z_hi is None else z_hi
        # At a height bound, pushed beyond it: a step in s alone, along the bounding line.
        bound = ((z <= lo) & (g_z > 0)) | ((z >= hi) & (g_z < 0))
        step_s = np.where(bound & ~edge, g_s / h_ss, step_s)
        step_z = np.where(bound, 0.0, step_z)
        return np.clip(s - step_s, 0.0, 1.0), np.clip(z - step_z, lo, hi)

    @property
    def bounds(self) -> np.ndarray:
        r = self.radius
        return np.array([[-r, -r, -self.height / 2], [r, r, self.height / 2]])

    @property
    def volume(self) -> float:
        return _polygon_area(self.polygon) * self.height

    @property
    def euler_characteristic(self) -> int:
        return 2  # a topological ball: its surface is a sphere

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(3)  # symmetric about the origin

    def __repr__(self) -> str:
        return f"TwistedPrism(sides={self.sides}, radius={self.radius!r}, height={self.height!r}, twist={self.twist!r})"

    # Normals in closed form (the derivative of the projection for sliding vertices).

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """A side face's ``X_s x X_z`` or a cap's axis; NaN on the twisted edges and the caps' rims."""
        projected = self.project(points)
        z = projected[:, 2]
        local = self._rotate(projected[:, :2], -self._angle(z))
        a_all, b_all = self.polygon, np.roll(self.polygon, -1, axis=0)
        _, d = _segments_closest(local, a_all, b_all)
        side = np.argmin(d, axis=1)
        a, e = a_all[side], (b_all - a_all)[side]
        s = np.einsum("ij,ij->i", local - a, e) / np.einsum("ij,ij->i", e, e)
        tol = _FEATURE_RTOL * (self.radius + self.height)
        edge_length = float(np.linalg.norm(e[0])) if len(e) else 1.0
        cap = np.abs(z) >= self.height / 2 - tol
        on_side = d[np.arange(len(z)), side] <= tol
        inner = (s * edge_length > tol) & ((1.0 - s) * edge_length > tol)
        # X_s = (R e, 0), X_z = (rate (-x, y ...), 1): the outward normal of the side face.
        angle = self._angle(z)
        re = self._rotate(e, angle)
        zx, zy = -self.rate * projected[:, 1], self.rate * projected[:, 0]
        side_normal = _unit(np.column_stack([re[:, 1], -re[:, 0], re[:, 0] * zy - re[:, 1] * zx]), np.zeros(3))
        cap_normal = np.column_stack([np.zeros((len(z), 2)), np.sign(z)])
        normals = np.where(cap[:, None], cap_normal, side_normal)
        normals[(cap & on_side) | (~cap & ~(on_side & inner))] = np.nan
        return projected, normals
