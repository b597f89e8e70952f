"""A regular grid over the source and the target, and the shapes' densities on it.

A region is measured along lines parallel to x, ``lines`` per cell and axis across
(a midpoint rule across, exact along x): each line is cut into the intervals inside
the region, and the intervals give the covered fraction of every cell, the
region's integral against every cell's hat function, and the pieces a push-forward
moves (:class:`Density`).

* The target's intervals come from its inside test: probes at the cell centres,
  every change between inside and outside located by bisection to round-off, so
  any :class:`~archcad.target.TargetShape` works; a target that is a triangle surface
  (a mesh file) is crossed with its triangles instead, as the source is.
* The source's intervals come from its boundary faces (fan triangles, the same
  split :mod:`archcad.mapping.alignment` uses for the volume): every line is crossed with
  the triangles and the crossings are ordered; the winding number says which
  pieces are inside. This is exact for the union of the template's cells.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from archcad.errors import MappingError

if TYPE_CHECKING:
    from archcad.target import TargetShape

__all__ = [
    "Density",
    "Lattice",
    "coverage",
    "density",
    "intervals_from_inside_test",
    "intervals_from_triangles",
    "target_intervals",
]

_BISECTION_STEPS = 48
_CHUNK_PROBES = 2_000_000
# Lines sit a tiny irrational fraction of a cell off the lattice so that they never pass
# exactly through a template edge or vertex (a crossing there would count twice).
_LINE_JITTER = np.array([0.318309886e-5, 0.271828183e-5])


@dataclass(frozen=True)
class Lattice:
    """A box of ``shape`` cubic cells of side ``step`` with lower corner ``lo`` (mm)."""

    lo: np.ndarray
    step: float
    shape: tuple[int, ...]

    @property
    def dim(self) -> int:
        return len(self.shape)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def hi(self) -> np.ndarray:
        return self.lo + self.step * np.asarray(self.shape)

    def centres(self, axis: int) -> np.ndarray:
        """Cell-centre coordinates along ``axis``."""
        return self.lo[axis] + self.step * (np.arange(self.shape[axis]) + 0.5)

    def half_square_norm(self) -> np.ndarray:
        """``|x|^2 / 2`` at every cell centre (the potential of the identity map)."""
        out = np.zeros(self.shape)
        for axis in range(self.dim):
            c = self.centres(axis)
            out += (0.5 * c**2).reshape([-1 if a == axis else 1 for a in range(self.dim)])
        return out

    def line_positions(self, sub: int) -> list[np.ndarray]:
        """Per cross axis (1 .. d-1): the coordinates of the ``sub`` lines per cell."""
        out = []
        for axis in range(1, self.dim):
            n = self.shape[axis]
            offsets = (np.arange(sub) + 0.5 + _LINE_JITTER[axis - 1]) / sub
            out.append(self.lo[axis] + self.step * (np.arange(n)[:, None] + offsets[None, :]).ravel())
        return out


@dataclass(frozen=True, eq=False)
class Density:
    """A region's density on a lattice, in units of a full cell, and the pieces that carry it.

    A push-forward moves every full cell as one piece and every partly covered cell as
    the pieces of the cutting lines inside it (exact along x, ``lines`` per cell across):
    so mass sits where the region is, not spread over the whole cell.

    Attributes
    ----------
    mass : (shape) float
        The covered fraction of each cell.
    test : (shape) float
        The region measured against each cell's hat function: what a push-forward of the
        other density by hat-function weights is compared with.
    full : (n_full,) int
        Flat indices of the fully covered cells.
    piece_cell : (n_p,) int
        Flat index of the cell holding each piece of a partly covered cell.
    piece_centre, piece_size : (n_p, d) float
        Centre and size of each piece in its cell's local coordinates ([0, 1]^d).
    piece_mass : (n_p,) float
    scale : float
        Factor applied to every mass (to equalise the totals of two densities).
    """

    mass: np.ndarray
    test: np.ndarray
    full: np.ndarray
    piece_cell: np.ndarray
    piece_centre: np.ndarray
    piece_size: np.ndarray
    piece_mass: np.ndarray
    scale: float = 1.0

    def scaled(self, factor: float) -> Density:
        return replace(self, mass=self.mass * factor, test=self.test * factor, scale=self.scale * factor)


Intervals = tuple[np.ndarray, np.ndarray, np.ndarray]

ROUND_OFF = 1e-12
"""Coverage below this fraction of a cell is round-off of the running sums, not region."""
FULL = 1.0 - 1e-9
"""A cell covered to this fraction counts as full."""


def density(lattice: Lattice, lines: int, intervals: Callable[[Lattice, int], Intervals]) -> Density:
    """The :class:`Density` of the region given by ``intervals(lattice, lines per cell)``."""
    from archcad_ot import kernels

    line, a, b = intervals(lattice, lines)
    mass = coverage(lattice, lines, line, a, b, "box")
    test = coverage(lattice, lines, line, a, b, "tent")
    full = np.flatnonzero(mass.ravel() >= FULL)
    # Line numbering -> cell row across (C order over axes 1..d-1) and local coordinates.
    dim, cross = lattice.dim, lattice.shape[1:]
    counts = [n * lines for n in cross]
    position = np.unravel_index(line, counts) if dim > 1 else ()
    row = np.ravel_multi_index(tuple(p // lines for p in position), cross) if dim > 1 else np.zeros_like(line)
    partial = (mass > 0) & (mass < FULL)
    partial_rows = np.ascontiguousarray(np.moveaxis(partial, 0, -1).reshape(-1, lattice.shape[0]))
    which, cell_x, u, du = kernels.line_segments(
        row.astype(np.int64), a, b, float(lattice.lo[0]), float(lattice.step), partial_rows
    )
    n_rows = int(np.prod(cross))
    piece_cell = cell_x * n_rows + row[which]
    centre = [u]
    size = [du]
    for k in range(dim - 1):
        local = position[k][which] % lines
        centre.append((local + 0.5) / lines)
        size.append(np.full(which.size, 1.0 / lines))
    piece_centre = np.stack(centre, axis=1)
    piece_size = np.stack(size, axis=1)
    return Density(mass, test, full, piece_cell, piece_centre, piece_size, np.prod(piece_size, axis=1))


def _cross_points(positions: list[np.ndarray]) -> np.ndarray:
    grids = np.meshgrid(*positions, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def _step_cdf(u: np.ndarray, kernel: str) -> np.ndarray:
    """The part of a cell's test function to the right of a point ``u`` cells left of its centre."""
    if kernel == "box":
        return np.clip(u + 0.5, 0.0, 1.0)
    u = np.clip(u, -1.0, 1.0)
    return np.where(u <= 0, 0.5 * (1 + u) ** 2, 1 - 0.5 * (1 - u) ** 2)


def _cross_weights(
    lattice: Lattice, axis: int, positions: np.ndarray, sub: int, kernel: str
) -> tuple[np.ndarray, np.ndarray]:
    """For lines at ``positions`` across ``axis``: (lines, 2) cell indices and weights.

    ``box``: a line counts for its own cell, weight 1 / sub. ``tent``: for the two nearest
    cell centres with linear (hat) weights, divided by sub. Cells off the lattice get 0.
    """
    n = lattice.shape[axis]
    t = (positions - lattice.lo[axis]) / lattice.step - 0.5
    if kernel == "box":
        own = np.clip(np.rint(t), 0, n - 1).astype(np.int64)
        return np.stack([own, own], axis=1), np.stack([np.full(len(t), 1.0 / sub), np.zeros(len(t))], axis=1)
    first = np.floor(t).astype(np.int64)
    frac = t - first
    cells = np.stack([first, first + 1], axis=1)
    weights = np.stack([1 - frac, frac], axis=1) / sub
    weights = np.where((cells >= 0) & (cells < n), weights, 0.0)
    return np.clip(cells, 0, n - 1), weights


def coverage(
    lattice: Lattice, sub: int, line: np.ndarray, a: np.ndarray, b: np.ndarray, kernel: str = "box"
) -> np.ndarray:
    """How much of each cell's test function the intervals ``[a, b]`` on lines ``line`` cover.

    ``kernel="box"``: the covered fraction of the cell (its mass, in units of a full cell).
    ``kernel="tent"``: the integral against the cell's multilinear hat function (two cells
    wide, total 1): the measure a push-forward onto hat functions gives, so push-forwards
    are compared with the target in the same terms.

    Along x the result is exact: an interval is the difference of two steps, and a step at
    ``t`` covers the cells beyond ``t`` fully and the (at most two) cells whose test
    function straddles ``t`` by the kernel's cumulative weight. Across, lines are sampled
    ``sub`` per cell (a midpoint rule, exact for the hat when ``sub`` is even). Lines are
    numbered in C order over the positions of :meth:`Lattice.line_positions`.
    """
    n0 = lattice.shape[0]
    positions = lattice.line_positions(sub)
    cross = lattice.shape[1:]
    ends = np.concatenate([a, b])
    signs = np.concatenate([np.ones(a.size), -np.ones(b.size)])
    lines = np.concatenate([line, line]).astype(np.int64)
    # Cell rows across and their weights: every combination of the two candidates per cross axis.
    if cross:
        index = np.unravel_index(lines, [len(p) for p in positions])
        per_axis = [_cross_weights(lattice, k + 1, p, sub, kernel) for k, p in enumerate(positions)]
        rows, weights = [], []
        for combo in np.ndindex(*([2] * len(cross))):
            cells = [per_axis[k][0][index[k], c] for k, c in enumerate(combo)]
            w = np.prod([per_axis[k][1][index[k], c] for k, c in enumerate(combo)], axis=0)
            rows.append(np.ravel_multi_index(tuple(cells), cross))
            weights.append(w)
        row, weight = np.concatenate(rows), np.concatenate(weights) * np.tile(signs, len(rows))
        t = np.tile(np.clip((ends - lattice.lo[0]) / lattice.step - 0.5, -1.0, n0), len(rows))
    else:
        row, weight = np.zeros(ends.size, dtype=np.int64), signs
        t = np.clip((ends - lattice.lo[0]) / lattice.step - 0.5, -1.0, n0)
    keep = weight != 0
    row, weight, t = row[keep], weight[keep], t[keep]
    k0 = np.floor(t).astype(np.int64)
    width = n0 + 3  # cells -1 .. n0 + 1, stored at k + 1
    n_rows = int(np.prod(cross)) if cross else 1
    size = n_rows * width
    base = row * width + 1
    point = np.bincount(
        np.concatenate([base + k0, base + k0 + 1]),
        weights=np.concatenate([weight * _step_cdf(k0 - t, kernel), weight * _step_cdf(k0 + 1 - t, kernel)]),
        minlength=size,
    ).reshape(n_rows, width)
    steps = np.bincount(base + k0 + 2, weights=weight, minlength=size).reshape(n_rows, width)
    per_row = (point + np.cumsum(steps, axis=1))[:, 1 : n0 + 1]
    out = np.moveaxis(per_row.reshape(*cross, n0), -1, 0)
    # The running sums leave round-off (~1e-17) in cells the region does not reach; a
    # density's support is where it is positive, so those must be exact zeros.
    return np.where(out > ROUND_OFF, out, 0.0)


def target_intervals(target: TargetShape, lattice: Lattice, sub: int) -> Intervals:
    """The target's inside intervals: exact crossings with its triangles where it is a mesh, else bisection.

    Crossing every line with the triangles costs about lines x triangles per line (a
    bounding-box broad phase); bisecting with a mesh's ray-parity inside test took minutes.
    """
    triangles = target.surface_triangles()
    if triangles is None:
        return intervals_from_inside_test(target.contains, lattice, sub)
    positions = lattice.line_positions(sub)
    if len(positions) != 2:
        raise MappingError("target: a triangle surface is measured on a 3-D lattice only")
    line, a, b = intervals_from_triangles(triangles, positions)
    if line.size == 0:
        raise MappingError(
            "target: no grid line crosses the target's triangles; the target encloses no volume "
            "(or is thinner than the grid step: raise mapping.params.samples)"
        )
    return line, a, b


def intervals_from_inside_test(
    contains: Callable[[np.ndarray], np.ndarray], lattice: Lattice, sub: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inside intervals ``(line, a, b)`` of the region ``contains`` describes, on the lattice's lines."""
    cross = _cross_points(lattice.line_positions(sub))
    dim, n_lines = lattice.dim, len(cross)
    x = np.concatenate([[lattice.lo[0] - lattice.step], lattice.centres(0), [lattice.hi[0] + lattice.step]])
    n_x = len(x)
    inside = np.zeros((n_lines, n_x), dtype=bool)
    chunk = max(1, _CHUNK_PROBES // n_x)
    for first in range(0, n_lines, chunk):
        rows = slice(first, min(first + chunk, n_lines))
        grid = np.empty((rows.stop - rows.start, n_x, dim))
        grid[:, :, 0] = x[None, :]
        grid[:, :, 1:] = cross[rows, None, :]
        inside[rows] = np.asarray(contains(grid.reshape(-1, dim)), dtype=bool).reshape(-1, n_x)
    inside[:, 0] = inside[:, -1] = False
    step = np.diff(inside.astype(np.int8), axis=1)
    enter_line, enter_k = np.nonzero(step == 1)
    leave_line, leave_k = np.nonzero(step == -1)
    if enter_line.size == 0:
        raise MappingError(
            "target: no grid point lies inside the target shape; the target encloses no volume "
            "(or is thinner than the grid step: raise mapping.params.samples)"
        )
    a = _bisect(contains, cross[enter_line], x[enter_k], x[enter_k + 1], entering=True)
    b = _bisect(contains, cross[leave_line], x[leave_k], x[leave_k + 1], entering=False)
    # Row-major nonzero: along each line entries and exits alternate, so they pair up in order.
    return enter_line, a, b


def _bisect(
    contains: Callable[[np.ndarray], np.ndarray], cross: np.ndarray, a: np.ndarray, b: np.ndarray, *, entering: bool
) -> np.ndarray:
    """Boundary crossings between probes ``a`` (outside if entering) and ``b``, to round-off."""
    a, b = a.astype(float).copy(), b.astype(float).copy()
    if a.size == 0:
        return a
    pts = np.empty((a.size, cross.shape[1] + 1))
    pts[:, 1:] = cross
    for _ in range(_BISECTION_STEPS):
        mid = 0.5 * (a + b)
        pts[:, 0] = mid
        hit = np.asarray(contains(pts), dtype=bool)
        move_a = ~hit if entering else hit
        a = np.where(move_a, mid, a)
        b = np.where(move_a, b, mid)
    return 0.5 * (a + b)


def intervals_from_triangles(
    triangles: np.ndarray, positions: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inside intervals ``(line, a, b)`` of the closed, outward-oriented triangle surface.

    Parameters
    ----------
    triangles : (n_t, 3, 3) float
        Triangles of the region's boundary, counter-clockwise seen from outside.
    positions : [y positions, z positions]
        The lines run along x through every (y, z) of the outer product, numbered in C
        order (a single z for the planar case).
    """
    ys, zs = (np.asarray(p, dtype=float) for p in positions)
    tri = np.asarray(triangles, dtype=float)
    tri_y, tri_z = tri[:, :, 1], tri[:, :, 2]
    # Signed area in the (y, z) plane: its sign is the sign of the normal's x component.
    area = (tri_y[:, 1] - tri_y[:, 0]) * (tri_z[:, 2] - tri_z[:, 0]) - (tri_z[:, 1] - tri_z[:, 0]) * (
        tri_y[:, 2] - tri_y[:, 0]
    )
    live = np.abs(area) > 0
    tri, tri_y, tri_z, area = tri[live], tri_y[live], tri_z[live], area[live]
    y0, y1 = np.searchsorted(ys, tri_y.min(axis=1)), np.searchsorted(ys, tri_y.max(axis=1), side="right")
    z0, z1 = np.searchsorted(zs, tri_z.min(axis=1)), np.searchsorted(zs, tri_z.max(axis=1), side="right")
    ny, nz = np.maximum(y1 - y0, 0), np.maximum(z1 - z0, 0)
    count = ny * nz
    t = np.repeat(np.arange(len(tri)), count)
    local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    jy = y0[t] + local // np.maximum(nz[t], 1)
    jz = z0[t] + local % np.maximum(nz[t], 1)
    py, pz = ys[jy], zs[jz]
    # Barycentric coordinates of the line in the triangle's (y, z) projection.
    ay, az = tri_y[t, 0], tri_z[t, 0]
    by, bz = tri_y[t, 1] - ay, tri_z[t, 1] - az
    cy, cz = tri_y[t, 2] - ay, tri_z[t, 2] - az
    qy, qz = py - ay, pz - az
    s = (qy * cz - qz * cy) / area[t]
    r = (by * qz - bz * qy) / area[t]
    hit = (s >= 0) & (r >= 0) & (s + r <= 1)
    t, jy, jz, s, r = t[hit], jy[hit], jz[hit], s[hit], r[hit]
    x = tri[t, 0, 0] + s * (tri[t, 1, 0] - tri[t, 0, 0]) + r * (tri[t, 2, 0] - tri[t, 0, 0])
    sign = np.where(area[t] > 0, -1, 1)  # normal along +x: leaving the region
    line = jy * len(zs) + jz
    order = np.lexsort((x, line))
    line, x, sign = line[order], x[order], sign[order]
    winding = np.cumsum(sign)
    first = np.r_[True, line[1:] != line[:-1]]
    start_of_line = np.maximum.accumulate(np.where(first, np.arange(len(line)), 0))
    before_line = np.where(start_of_line > 0, winding[start_of_line - 1], 0)
    after = winding - before_line
    before = after - sign
    starts = (before <= 0) & (after > 0)
    ends = (before > 0) & (after <= 0)
    if starts.sum() != ends.sum():
        raise MappingError("template: the template's boundary is not closed (a line enters it and never leaves)")
    return line[starts], x[starts], x[ends]
