"""A start for targets star-shaped about a point: every boundary vertex on the surface along a ray.

The closest-point placement and the untangler's sliding (:mod:`archcad.mapping.foldover`)
can leave a cell whose every vertex is on the boundary with a corner flat on a flat face
of the target: four points on one plane stay on it however they slide on that face (the
determinant and its gradient along the face are zero), and a closest point jumps across
an edge of the target rather than passing over it. Here the boundary vertices are
parametrised instead by directions from a centre ``c`` inside the target: a direction
``w`` puts its vertex at ``c + ρ(d) d`` with ``d = w / |w|`` and ``ρ(d)`` the distance at
which the ray from ``c`` leaves the target. When the target is star-shaped about ``c``
(every segment from ``c`` to a point inside stays inside: true of a convex shape about
any inner point, of a union of convex shapes about a point common to all) this is a
homeomorphism of the sphere of directions onto the surface: every configuration has every
boundary vertex exactly on the surface, and a vertex passes over an edge of the target
continuously, from one face onto the next.

``c`` is the centre of about the target's largest inscribed ball (from the distance
transform of its inside on a grid; from there most of the surface is seen at a steep
angle), kept only if every sampled segment from it to an inner point stays inside. The
template's boundary starts from its directions about its own centre, turned by a
rotation: of ``candidates`` rotations
(the identity, then seeded random ones) those leaving fewest boundary elements flat
(nothing the optimisation could move) and then fewest inverted are tried in turn, at most
``tries``: the interior from the harmonic map of that boundary
(:func:`archcad.mapping.harmonic_interior`), then the energy of
:mod:`archcad.mapping.foldover` minimised over the directions and the interior vertices
with its ε schedule. The first start that leaves every element positive and every
interior vertex and cell centre inside is kept. Deterministic for a given ``seed``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from archcad.errors import MappingError
from archcad.structure.template import Template
from archcad.tolerances import DEGENERATE_CORNER

if TYPE_CHECKING:
    from archcad.context import Context
    from archcad.mapping.foldover import _Elements
    from archcad.target import TargetShape

__all__ = ["StarChart", "star_centre", "star_chart", "star_start"]

CENTRE_GRID = 48
"""Grid points along the target's longest side for the distance transform that finds the centre."""
CENTRE_SAMPLES = 4096
"""Inner sample points; segments from the centre to them test that the target is star-shaped."""
SEGMENT_POINTS = 16
"""Points tested along each segment from the centre to a sample."""
BISECTION_STEPS = 48
"""Bisections of a ray's exit distance (from 0 to twice the target's diagonal): the surface to 2^-47 of the diagonal."""
DIRECTION_STEP = 1e-6
"""Finite-difference step of the chart in a direction's components (directions have length about 1)."""
CANDIDATES = 256
"""Rotations of the template's directions ranked at the start."""
TRIES = 6
"""Starts optimised at most, best ranked first."""
MAX_BOUNDARY_VERTICES = 2000
"""Larger templates get no start along rays: each evaluation places every boundary vertex by
4 x ``BISECTION_STEPS`` inside tests (about 30 s for the 602 of a 10^3 block on the 60 mm union),
and shell cells, which it is for, belong to coarse templates."""
GAUGE = 1.0
"""Weight of (|w| - 1)^2, which fixes the length of a direction (the chart ignores it)."""


@dataclass(frozen=True, eq=False)
class StarChart:
    """What :func:`star_chart` found.

    Attributes
    ----------
    vertices : (n_v, 3) float, mm, or None
        The first clean start's positions; None when the target is not star-shaped about its
        centre or no start tried was clean.
    centre : (3,) float or None
        The centre of the rays (None: no centre found).
    reason : str
        Empty when ``vertices`` is set, else why not.
    tried : int
        Starts optimised.
    rotation : int or None
        The kept start's rotation (0: the identity, k: the k-th seeded random one).
    flat_at_start : list[int]
        Boundary elements flat at each tried start (in the order tried).
    iterations : int
        L-BFGS iterations over all tries.
    min_det : float or None
        The kept start's smallest ``det J``.
    """

    vertices: np.ndarray | None
    centre: np.ndarray | None
    reason: str
    tried: int
    rotation: int | None
    flat_at_start: list[int]
    iterations: int
    min_det: float | None

    @property
    def clean(self) -> bool:
        return self.vertices is not None

    def report(self) -> dict[str, Any]:
        """Plain JSON values for a mapping's details."""
        return {
            "method": "boundary along rays from a centre (star-shaped target), foldover-free",
            "kept": self.clean,
            "centre": None if self.centre is None else [float(v) for v in self.centre],
            "reason": self.reason,
            "tried": self.tried,
            "rotation": self.rotation,
            "flat_at_start": list(self.flat_at_start),
            "iterations": self.iterations,
            "min_det": self.min_det,
        }


def star_centre(target: TargetShape, rng: np.random.Generator) -> tuple[np.ndarray | None, str]:
    """The centre of about the largest ball inside the target, if the target looks star-shaped about it.

    The centre is the grid point farthest from the outside by the Euclidean distance transform
    of the target's inside test on a grid of ``CENTRE_GRID`` points along its longest side (of
    the points within half a grid step of the deepest, the one nearest to their mean); it is
    kept if every segment from it to ``CENTRE_SAMPLES`` inner points stays inside
    (``SEGMENT_POINTS`` tested on each). Returns the centre, or None and why.
    """
    from scipy.ndimage import distance_transform_edt

    lo, hi = target.bounds
    step = float(np.max(hi - lo)) / CENTRE_GRID
    axes = [lo[k] + step * (0.5 + np.arange(max(int(np.ceil((hi[k] - lo[k]) / step)), 1))) for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    inside = np.asarray(target.contains(grid.reshape(-1, 3)), dtype=bool).reshape(grid.shape[:3])
    if not inside.any():
        return None, "no grid point lies inside the target"
    depth = distance_transform_edt(np.pad(inside, 1))[1:-1, 1:-1, 1:-1]
    # Ties (a box's deepest points fill a segment): the deep point nearest to their mean, the middle.
    deep = grid[depth >= depth.max() - 0.5]
    centre = deep[int(np.argmin(np.linalg.norm(deep - deep.mean(axis=0), axis=1)))]
    samples = target.sample(CENTRE_SAMPLES, rng)
    s = np.linspace(0.0, 1.0, SEGMENT_POINTS + 2)[1:-1]
    along = centre + s[:, None, None] * (samples - centre)[None]
    seen = np.asarray(target.contains(along.reshape(-1, 3)), dtype=bool).reshape(len(s), -1).all(axis=0)
    if not seen.all():
        return None, (
            f"not star-shaped about the centre of its largest inner ball {np.round(centre, 3).tolist()}: "
            f"{int(np.count_nonzero(~seen))} of {len(samples)} segments from it to inner points leave it"
        )
    return centre, ""


def _ray_exit(target: TargetShape, centre: np.ndarray, radius: float) -> Callable[[np.ndarray], np.ndarray]:
    """The chart ``w -> c + ρ(d) d`` (n, 3) -> (n, 3), ρ by bisection on the target's inside test."""

    def chart(w: np.ndarray) -> np.ndarray:
        d = w / np.linalg.norm(w, axis=1, keepdims=True)
        lo = np.zeros(len(d))
        hi = np.full(len(d), radius)
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            inside = target.contains(centre + mid[:, None] * d)
            lo = np.where(inside, mid, lo)
            hi = np.where(inside, hi, mid)
        exit_point: np.ndarray = centre + lo[:, None] * d
        return exit_point

    return chart


class _ChartProblem:
    """E_ε over every element with the boundary vertices at ``chart(w)`` and the others free (units of L).

    The variables are the directions ``w`` (n_b, 3) and the interior positions over ``length``;
    the interface is the one :func:`archcad.mapping.foldover._minimise` drives.
    """

    def __init__(
        self,
        elements: _Elements,
        chart: Callable[[np.ndarray], np.ndarray],
        boundary: np.ndarray,
        interior: np.ndarray,
        length: float,
        lam: float,
    ) -> None:
        from archcad.mapping.energy import energy_and_gradient

        self.energy_and_gradient = energy_and_gradient
        self.elements = elements
        self.points_t = elements.points.T.tocsr()
        self.chart, self.boundary, self.interior = chart, boundary, interior
        self.n_v = int(elements.points.shape[1])
        self.length, self.lam = length, lam
        self.eps = 1.0
        self.inside_weight = 0.0

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n_b = self.boundary.size
        return z[: 3 * n_b].reshape(-1, 3), z[3 * n_b :].reshape(-1, 3)

    def place(self, z: np.ndarray, derivative: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """Vertex positions (n_v, 3) mm and, with ``derivative``, d chart / d w (n_b, 3, 3)."""
        w, inner = self.split(z)
        x = np.empty((self.n_v, 3))
        x[self.interior] = inner * self.length
        n = len(w)
        if not derivative:
            x[self.boundary] = self.chart(w)
            return x, None
        h = DIRECTION_STEP * np.linalg.norm(w, axis=1)
        probes = np.concatenate([w, *(w + h[:, None] * e for e in np.eye(3))])
        p = self.chart(probes).reshape(4, n, 3)
        x[self.boundary] = p[0]
        return x, ((p[1:] - p[0]) / h[None, :, None]).transpose(1, 2, 0)

    def dets(self, z: np.ndarray) -> np.ndarray:
        from archcad.mapping.foldover import _dets

        return _dets(self.elements, self.place(z)[0])

    def min_det(self, z: np.ndarray) -> float:
        return float(self.dets(z).min(initial=np.inf))

    def refresh_inside(self, z: np.ndarray) -> int:
        return 0  # the inside is checked on the result, not kept by a penalty

    def __call__(self, z: np.ndarray) -> tuple[float, np.ndarray]:
        x, dx = self.place(z, True)
        assert dx is not None
        el = self.elements
        total, g_points = self.energy_and_gradient(el.corners, el.inverse, el.points @ x, el.weight, self.eps, self.lam)
        gx = self.points_t @ g_points
        w, _ = self.split(z)
        g_w = np.einsum("nik,ni->nk", dx, gx[self.boundary])
        size = np.linalg.norm(w, axis=1)
        total += GAUGE * float(np.sum((size - 1.0) ** 2))
        g_w += (2.0 * GAUGE * (size - 1.0) / size)[:, None] * w
        return total, np.concatenate([g_w.ravel(), (gx[self.interior] * self.length).ravel()])


def _rotations(count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 3, 3): the identity, then uniformly random rotations (normalised Gaussian quaternions)."""
    q = rng.normal(size=(max(count - 1, 0), 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    a, b, c, d = q.T
    turns = np.stack(
        [
            [a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)],
            [2 * (b * c + a * d), a * a - b * b + c * c - d * d, 2 * (c * d - a * b)],
            [2 * (b * d - a * c), 2 * (c * d + a * b), a * a - b * b - c * c + d * d],
        ]
    ).transpose(2, 0, 1)
    return np.concatenate([np.eye(3)[None], turns])[:count]


def star_chart(
    template: Template,
    target: TargetShape,
    boundary: np.ndarray,
    *,
    seed: int = 0,
    candidates: int = CANDIDATES,
    tries: int = TRIES,
    volume_weight: float = 1.0,
    on_try: Callable[[int, int], None] | None = None,
) -> StarChart:
    """The template mapped with its ``boundary`` vertices (n_b,) int along rays from a centre; see the module.

    ``on_try(k, tries)`` is called before the k-th start is optimised (progress).
    Deterministic for a given ``seed``.
    """
    from archcad.mapping.foldover import single_threaded_blas

    if candidates < 1 or tries < 1:
        raise MappingError("star chart: candidates and tries must be at least 1")
    with single_threaded_blas():
        ids = np.asarray(boundary, dtype=np.int64)
        return _star_chart(template, target, ids, seed, candidates, tries, volume_weight, on_try)


def star_start(
    template: Template, target: TargetShape, boundary: np.ndarray, volume_weight: float, context: Context
) -> StarChart:
    """:func:`star_chart` (seed 0: a mapping does not depend on the spec's seed) with the build's progress."""
    label = "boundary along rays from the target's centre"
    with context.progress.task(label, total=TRIES) as task:

        def on_try(k: int, n: int) -> None:
            task.update(completed=k, total=n, description=f"{label}, start {k + 1} of {n}")

        return star_chart(template, target, boundary, volume_weight=volume_weight, on_try=on_try)


def _star_chart(
    template: Template,
    target: TargetShape,
    boundary: np.ndarray,
    seed: int,
    candidates: int,
    tries: int,
    volume_weight: float,
    on_try: Callable[[int, int], None] | None,
) -> StarChart:
    from archcad.mapping.foldover import PATIENCE, _boundary_volume, _det, _elements, _Inside, _jacobians, _minimise
    from archcad.mapping.laplace import harmonic_interior

    if boundary.size > MAX_BOUNDARY_VERTICES:
        reason = (
            f"the template has {boundary.size:,} boundary vertices, more than the {MAX_BOUNDARY_VERTICES:,} "
            "this start takes (its cost grows with them)"
        )
        return StarChart(None, None, reason, 0, None, [], 0, None)
    rng = np.random.default_rng(seed)
    centre, reason = star_centre(target, rng)
    if centre is None:
        return StarChart(None, None, reason, 0, None, [], 0, None)
    lo, hi = target.bounds
    chart = _ray_exit(target, centre, 2.0 * float(np.linalg.norm(hi - lo)))
    n_v = template.n_vertices
    interior = np.setdiff1d(np.arange(n_v), boundary)
    on_boundary = np.zeros(n_v, dtype=bool)
    on_boundary[boundary] = True
    reference = template.vertices
    ref_volume = _boundary_volume(template, reference)
    if not ref_volume > 0:
        raise MappingError("template: the reference template encloses no volume; it must be valid")
    scale = (target.volume / ref_volume) ** (1.0 / 3.0)
    elements = _elements(template, scale)
    length = (target.volume / max(template.n_cells, 1)) ** (1.0 / 3.0)
    # Elements whose points are all made of boundary vertices: the boundary placement alone decides them.
    uses_interior = np.asarray(abs(elements.points[:, interior]).sum(axis=1)).ravel() > 0
    boundary_only = ~uses_interior[elements.corners].any(axis=1)
    directions = reference[boundary] - reference.mean(axis=0)
    turns = _rotations(candidates, rng)
    starts = np.einsum("kij,nj->kni", turns, directions)
    starts /= np.linalg.norm(starts, axis=2, keepdims=True)
    placed = chart(starts.reshape(-1, 3)).reshape(candidates, -1, 3)
    flat = np.empty(candidates, dtype=np.int64)
    inverted = np.empty(candidates, dtype=np.int64)
    corners, inverse = elements.corners[boundary_only], elements.inverse[boundary_only]
    x = np.zeros((n_v, 3))
    for k in range(candidates):  # one sparse product and one batch of 3 x 3 determinants per rotation
        x[boundary] = placed[k]
        det = _det(_jacobians(corners, inverse, elements.points @ x))
        flat[k] = np.count_nonzero(np.abs(det) <= DEGENERATE_CORNER)
        inverted[k] = np.count_nonzero(det < -DEGENERATE_CORNER)
    order = np.lexsort((np.arange(candidates), inverted, flat))[:tries]
    inside = _Inside(target, template)
    iterations = 0
    flat_tried: list[int] = []
    for attempt, k in enumerate(order):
        if on_try is not None:
            on_try(attempt, len(order))
        flat_tried.append(int(flat[k]))
        start, _ = harmonic_interior(template, boundary, placed[k], repair_iterations=0)
        problem = _ChartProblem(elements, chart, boundary, interior, length, volume_weight)
        z0 = np.concatenate([starts[k].ravel(), (start[interior] / length).ravel()])
        z, used = _minimise(problem, z0, PATIENCE)
        iterations += used
        positions, _ = problem.place(z)
        dmin = problem.min_det(z)
        if dmin > DEGENERATE_CORNER and not inside.outside_cells(positions, ~on_boundary).size:
            return StarChart(positions, centre, "", attempt + 1, int(k), flat_tried, iterations, dmin)
    return StarChart(
        None,
        centre,
        f"none of the {len(order)} starts tried left every cell valid and inside",
        len(order),
        None,
        flat_tried,
        iterations,
        None,
    )
