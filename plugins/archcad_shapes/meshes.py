"""User-supplied targets: closed triangle meshes (STL, OBJ, PLY) and STEP solids.

trimesh reads the meshes and answers closest-point queries; inside tests count exact
crossings of a ray with the triangles (:meth:`MeshShape.contains`); a STEP file is read
with build123d, its solids are tessellated and then treated as a mesh, with the B-rep's
exact volume. Both libraries are imported only
when such a target is built.

What is checked, in this order; each problem is a :class:`GeometryError` that names the
spec key and the file (nothing else escapes, and nothing waits on a pipe or a device):

- **the file** (:mod:`archcad_shapes.inputs`): a regular file (not a directory, FIFO,
  device or socket) of at most 256 MiB, judged from ``os.stat`` before it is opened and
  read once, within that limit; a mesh file ends in ``.stl``, ``.obj`` or ``.ply``;
- **readable**: trimesh (or, for STEP, OpenCASCADE through build123d) reads it; a STEP
  file starts with ``ISO-10303-21;``;
- **triangles**: at least one; vertex indices that exist; every coordinate finite
  ("vertex 12 (a corner of triangle 4) has a non-finite coordinate");
- **size**: after ``scale``, the mesh lies within :data:`MAX_OFFSET` (1000 km) of the
  origin and is between :data:`MIN_SIZE` (1 µm) and :data:`MAX_SIZE` (1 km) across --
  outside, the units are almost surely wrong, and the message says the size and the
  ``scale`` that would fix it; it is not flat and not all of its triangles are
  degenerate (zero area);
- **closed**: every edge belongs to exactly two triangles (no holes, no edge shared by
  three or more triangles), and the two run opposite ways (consistently oriented);
- **outward**: a mesh whose signed volume is negative is inside out (all its faces
  reversed); it is used turned the right way out, with an
  :class:`~archcad.errors.ArchcadWarning` saying so. Only all faces reversed together is
  fixed; a mesh with some faces reversed against their neighbours is refused above;
- **no self-intersection**: no two triangles that share no vertex meet (an R-tree of the
  triangles' boxes, then a segment-triangle test), so overlapping bodies, bodies that
  touch and surfaces folded through themselves are refused. Several disjoint bodies and
  cavities are fine. Overlaps of coplanar triangles alone are not found. To keep the time
  bounded (a few seconds), the triangle test runs only for at most
  :data:`MAX_TEST_TRIANGLES` triangles and stops when the pairs of overlapping triangle
  boxes pass :data:`MAX_CANDIDATE_PAIRS` (counted as they are found); beyond (larger
  meshes, or fine fans of long thin triangles as in a faceted cylinder's caps)
  only overlaps *between* bodies are looked for, by intersecting the outward bodies with
  manifold3d (for at most :data:`MAX_BODIES` bodies), and a body folded through itself is
  not found.
- **STEP**: read in a child process, so that a damaged file that crashes OpenCASCADE
  (some do, in its STEP transfer) or takes longer than :data:`STEP_TIMEOUT` is an error
  too; at least one solid (a file of surfaces only is refused); several solids
  are used together when they are disjoint, and refused when two overlap (they would be
  counted twice); every solid encloses a volume; the tessellation is closed; the same
  size bounds (a STEP file carries its units: there is no ``scale``).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import logging
import sys
import types
import warnings
from collections.abc import Callable, Iterator
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from archcad.errors import ArchcadWarning, GeometryError
from archcad.files import MAX_INPUT_BYTES, check_input_file, read_input_file
from archcad.target import TargetShape

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

    import trimesh

__all__ = [
    "MAX_BODIES",
    "MAX_CANDIDATE_PAIRS",
    "MAX_OFFSET",
    "MAX_SIZE",
    "MAX_STEP_SOLIDS",
    "MAX_TEST_TRIANGLES",
    "MESH_SUFFIXES",
    "MIN_SIZE",
    "STEP_TIMEOUT",
    "MeshShape",
    "check_mesh_suffix",
    "load_mesh",
    "load_step",
]

MESH_SUFFIXES = (".stl", ".obj", ".ply")
"""File name endings of the mesh formats read (case does not matter)."""

MIN_SIZE = 1e-3
"""Smallest extent (mm, the largest side of the bounding box) of a target file: 1 µm."""

MAX_SIZE = 1e6
"""Largest extent (mm) of a target file: 1 km."""

MAX_OFFSET = 1e9
"""Largest distance (mm, along an axis) of a target's vertex from the origin: 1000 km."""

MAX_TEST_TRIANGLES = 100_000
"""Meshes with more triangles are not tested triangle against triangle for self-intersections."""

MAX_CANDIDATE_PAIRS = 2_000_000
"""Budget of the self-intersection test: at most this many pairs of overlapping triangle boxes."""

MAX_STEP_SOLIDS = 1000
"""STEP files with more solids are refused (overlaps are checked pair by pair)."""

MAX_BODIES = 1000
"""Meshes with more bodies (connected parts) are not checked for overlaps between bodies."""

STEP_TIMEOUT = 600.0
"""Seconds a STEP file may take to read and tessellate."""

_PAIR_CHUNK = 500_000
_QUERY_CHUNK = 256  # candidate triangle pairs tested at once


CHUNK = 10_000
"""Points per call of trimesh's inside test and closest-point query: a whole transport grid at once
took tens of GiB."""


class MeshShape(TargetShape):
    """A watertight triangle mesh (mm)."""

    def __init__(self, mesh: trimesh.Trimesh, label: str, volume: float | None = None) -> None:
        self.mesh = mesh
        self.label = label
        self._volume = float(volume) if volume is not None else float(abs(mesh.volume))
        if not self._volume > 0:
            raise GeometryError(f"{label}: the mesh encloses no volume")

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Inside test: the winding number of a ray along +x, from exact crossings with the triangles.

        The triangles are binned by their (y, z) boxes, so a point is tested against the few
        triangles of its bin only; points on a shared edge or vertex count for exactly one of
        its triangles (a top-left rule), so no crossing counts twice. Chunks of ``CHUNK`` points.
        """
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        out = np.zeros(len(points), dtype=bool)
        lo, hi = self.bounds
        box = np.flatnonzero(np.all((points >= lo) & (points <= hi), axis=1))
        for start in range(0, box.size, CHUNK):
            rows = box[start : start + CHUNK]
            out[rows] = self._winding(points[rows]) > 0
        return out

    @cached_property
    def _bins(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(y, z) bins of the triangles: lower corner, bin size, bins per axis, CSR offsets and triangle ids."""
        tri = np.asarray(self.mesh.triangles, dtype=float)[:, :, 1:]
        lo, hi = tri.min(axis=(0, 1)), tri.max(axis=(0, 1))
        n = max(1, int(np.sqrt(len(tri))))
        size = np.maximum((hi - lo) / n, 1e-300)
        first = np.clip(((tri.min(axis=1) - lo) / size).astype(np.int64), 0, n - 1)
        last = np.clip(((tri.max(axis=1) - lo) / size).astype(np.int64), 0, n - 1)
        span = last - first + 1
        count = span[:, 0] * span[:, 1]
        owner = np.repeat(np.arange(len(tri)), count)
        local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        by = first[owner, 0] + local // span[owner, 1]
        bz = first[owner, 1] + local % span[owner, 1]
        key = by * n + bz
        order = np.argsort(key, kind="stable")
        offsets = np.searchsorted(key[order], np.arange(n * n + 1))
        return lo, size, np.array([n]), offsets, owner[order]

    def _winding(self, points: np.ndarray) -> np.ndarray:
        """(n,) int: crossings of the ray from each point along +x, leaving (+1) minus entering (-1)."""
        lo, size, (n,), offsets, ids = self._bins
        cell = ((points[:, 1:] - lo) / size).astype(np.int64)
        valid = np.all((cell >= 0) & (cell < n), axis=1)
        key = np.where(valid, cell[:, 0] * n + cell[:, 1], 0)
        count = np.where(valid, offsets[key + 1] - offsets[key], 0)
        point = np.repeat(np.arange(len(points)), count)
        local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        tri = np.asarray(self.mesh.triangles, dtype=float)[ids[offsets[key[point]] + local]]
        p = points[point]
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        area = _cross2(b - a, c - a)
        orient = np.sign(area)
        inside = np.ones(len(p), dtype=bool)
        for u, v in ((a, b), (b, c), (c, a)):
            edge = (v - u) * orient[:, None]  # counter-clockwise in (y, z)
            e = _cross2(edge, p - u)
            top_left = (edge[:, 1] < 0) | ((edge[:, 1] == 0) & (edge[:, 2] > 0))
            inside &= (e > 0) | ((e == 0) & top_left)
        inside &= area != 0
        # The crossing's x on the triangle's plane, from the barycentric coordinates in (y, z).
        safe = np.where(area != 0, area, 1.0)
        s = _cross2(p - a, c - a) / safe
        r = _cross2(b - a, p - a) / safe
        x = a[:, 0] + s * (b[:, 0] - a[:, 0]) + r * (c[:, 0] - a[:, 0])
        ahead = inside & (x > p[:, 0])
        sign = np.where(area > 0, 1, -1)  # the normal's x component has the sign of the (y, z) area
        return np.bincount(point[ahead], weights=sign[ahead], minlength=len(points)).astype(np.int64)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Closest points on the triangles, in chunks of ``CHUNK`` points (bounded memory)."""
        import trimesh

        points = np.asarray(points, dtype=float).reshape(-1, 3)
        out = np.empty_like(points)
        for start in range(0, len(points), CHUNK):
            closest, _, _ = trimesh.proximity.closest_point(self.mesh, points[start : start + CHUNK])
            out[start : start + CHUNK] = closest
        return out

    def project_with_normals(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Closest points and their triangle's normal; NaN on the triangles' edges and corners.

        A closest point inside a triangle (every barycentric coordinate above ``1e-9``) has
        that triangle's plane as its tangent plane; on an edge or at a corner the projection
        collapses a wedge of space and has no single normal.
        """
        import trimesh

        points = np.asarray(points, dtype=float).reshape(-1, 3)
        out = np.empty_like(points)
        normals = np.full_like(points, np.nan)
        for start in range(0, len(points), CHUNK):
            rows = slice(start, start + CHUNK)
            closest, _, triangle = trimesh.proximity.closest_point(self.mesh, points[rows])
            out[rows] = closest
            corners = self.mesh.triangles[triangle]
            barycentric = trimesh.triangles.points_to_barycentric(corners, closest)
            inner = np.all(barycentric > 1e-9, axis=1)
            normals[rows][inner] = self.mesh.face_normals[triangle[inner]]
        return out, normals

    def surface_triangles(self) -> np.ndarray | None:
        """The mesh's triangles (closed and outward: :func:`load_mesh` checks and orients them)."""
        return np.asarray(self.mesh.triangles, dtype=float)

    @property
    def bounds(self) -> np.ndarray:
        return np.asarray(self.mesh.bounds, dtype=float)

    @property
    def volume(self) -> float:
        return self._volume

    @property
    def euler_characteristic(self) -> int:
        """V - E + F of the closed triangle mesh (2 - 2 genus per body)."""
        return int(self.mesh.euler_number)

    @property
    def centroid(self) -> np.ndarray:
        """The centre of mass of the closed triangle mesh (exact for its triangles)."""
        return np.asarray(self.mesh.center_mass, dtype=float)

    def __repr__(self) -> str:
        return f"MeshShape({self.label})"


def _cross2(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The (y, z) cross product of (n, 3) vectors: u_y v_z - u_z v_y."""
    result: np.ndarray = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
    return result


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def check_mesh_suffix(path: Path) -> str:
    """The trimesh file type of ``path`` (``"stl"``, ...); :class:`ValueError` for other endings."""
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise ValueError(
            f"mesh file {path} is not an STL, OBJ or PLY file: its name ends in {suffix or 'no extension'!r}, "
            f"expected one of {', '.join(MESH_SUFFIXES)}"
        )
    return suffix[1:]


def _read(path: Path, what: str, key: str) -> bytes:
    try:
        return read_input_file(path, what, MAX_INPUT_BYTES)
    except ValueError as exc:
        raise GeometryError(f"{key}: {exc}") from None


def _size_check(extent: float, where: str, scale: float | None) -> None:
    """Refuse an absurd size: ``extent`` is the largest side of the bounding box (mm)."""
    if MIN_SIZE <= extent <= MAX_SIZE:
        return
    if extent == 0:
        raise GeometryError(f"{where}: all its vertices are at one point, so it encloses no volume")
    problem = "small" if extent < MIN_SIZE else "large"
    limit = f"{MIN_SIZE:g} mm" if extent < MIN_SIZE else f"{MAX_SIZE:g} mm"
    if scale is None:
        hint = "check the units the file was written in"
    else:
        raw = extent / scale
        suggestion = 100.0 / raw if raw > 0 else 1.0  # about 10 cm across
        hint = (
            f"it is {raw:.3g} units across in the file and scale = {scale:g}; if the file is in other units, "
            f"set target.params.scale to the factor from them to mm (e.g. 1000 for metres, 25.4 for inches; "
            f"scale = {suggestion:.3g} makes it 100 mm across)"
        )
    raise GeometryError(
        f"{where} is too {problem}: {extent:.3g} mm across, {'below' if problem == 'small' else 'above'} "
        f"{limit}; {hint}"
    )


def _position_check(farthest: float, where: str) -> None:
    """Refuse coordinates so far from the origin that products of them lose all precision or overflow."""
    if farthest > MAX_OFFSET:
        raise GeometryError(
            f"{where} lies too far from the origin: a vertex is {farthest:.3g} mm from it, beyond {MAX_OFFSET:g} mm; "
            "move the part near the origin (or check the units)"
        )


def _one_mesh(loaded: Any, where: str) -> trimesh.Trimesh:
    import trimesh

    if isinstance(loaded, trimesh.Scene):
        if not loaded.geometry:
            raise GeometryError(f"{where} has no triangles")
        if hasattr(loaded, "to_mesh"):
            loaded = loaded.to_mesh()
        else:  # older trimesh: dump(concatenate=True) gives one mesh
            loaded = loaded.dump(concatenate=True)
    if not isinstance(loaded, trimesh.Trimesh):
        raise GeometryError(f"{where} has no triangles (it holds a {type(loaded).__name__})")
    return loaded


def _check_raw(vertices: np.ndarray, faces: np.ndarray, where: str) -> None:
    """Triangles present, indices valid, coordinates finite (before trimesh cleans anything)."""
    if len(faces) == 0 or len(vertices) == 0:
        raise GeometryError(f"{where} has no triangles")
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        width = vertices.shape[1] if vertices.ndim == 2 else vertices.ndim
        raise GeometryError(f"{where}: its vertices have {width} coordinates, expected 3 (x, y, z)")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise GeometryError(f"{where}: its faces are not triangles (shape {faces.shape})")
    bad = np.flatnonzero((faces < 0).any(axis=1) | (faces >= len(vertices)).any(axis=1))
    if bad.size:
        f = int(bad[0])
        raise GeometryError(
            f"{where}: triangle {f} refers to vertex {faces[f].tolist()}, but the file has {len(vertices)} vertices"
        )
    finite = np.isfinite(vertices).all(axis=1)
    if not finite.all():
        v = int(np.flatnonzero(~finite)[0])
        corners = np.flatnonzero((faces == v).any(axis=1))
        corner = f" (a corner of triangle {int(corners[0])})" if corners.size else ""
        count = int((~finite).sum())
        more = f"; {count} vertices in all" if count > 1 else ""
        raise GeometryError(
            f"{where}: vertex {v}{corner} has a non-finite coordinate {vertices[v].tolist()}{more}; "
            "the file is damaged or was written by a tool that failed"
        )


def _check_closed(mesh: trimesh.Trimesh, where: str) -> None:
    """Every edge in exactly two triangles, running opposite ways."""
    _, counts = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
    open_edges, shared = int((counts == 1).sum()), int((counts > 2).sum())
    if open_edges or shared:
        parts = []
        if open_edges:
            parts.append(f"{open_edges} edges belong to one triangle only (holes in the surface)")
        if shared:
            parts.append(
                f"{shared} edges are shared by more than two triangles (bodies touching along an edge, "
                "or duplicated triangles)"
            )
        raise GeometryError(
            f"{where} is not watertight: {'; '.join(parts)}, so it does not bound a volume; "
            "close the holes (e.g. in a mesh repair tool) and try again"
        )
    _, inverse, repeats = np.unique(mesh.edges, axis=0, return_inverse=True, return_counts=True)
    twice = np.flatnonzero(repeats > 1)
    if twice.size:
        # the triangle with the most such edges (a reversed triangle among right ones has three)
        bad_edges = np.bincount(mesh.edges_face[repeats[inverse.ravel()] > 1], minlength=len(mesh.faces))
        triangle = int(np.argmax(bad_edges))
        raise GeometryError(
            f"{where}: its triangles are not consistently oriented: at {twice.size} edges both triangles run the "
            f"same way, so some triangles (e.g. triangle {triangle}) are reversed against their neighbours; "
            "re-orient them (e.g. 'unify normals' in a mesh tool) and try again"
        )


def _crossing_pairs(mesh: trimesh.Trimesh) -> np.ndarray | None:
    """(k, 2) triangle pairs that share no vertex and meet; None when the test would take too long.

    Candidates are the pairs whose boxes overlap (an R-tree, queried in chunks); the test
    is not run for more than :data:`MAX_TEST_TRIANGLES` triangles, and stops when the
    candidates pass :data:`MAX_CANDIDATE_PAIRS` (many long thin triangles meeting at one
    vertex, as in the fans of a finely faceted cylinder).
    """
    if len(mesh.faces) > MAX_TEST_TRIANGLES:
        return None
    triangles = np.asarray(mesh.triangles, dtype=float)
    faces = np.asarray(mesh.faces)
    size = float(np.ptp(triangles.reshape(-1, 3), axis=0).max())
    pad = 1e-9 * size
    lo, hi = triangles.min(axis=1) - pad, triangles.max(axis=1) + pad
    tree = mesh.triangles_tree
    firsts: list[np.ndarray] = []
    seconds: list[np.ndarray] = []
    total = 0
    for start in range(0, len(faces), _QUERY_CHUNK):
        ids, counts = tree.intersection_v(lo[start : start + _QUERY_CHUNK], hi[start : start + _QUERY_CHUNK])
        total += len(ids)
        if total > MAX_CANDIDATE_PAIRS:
            return None
        first = start + np.repeat(np.arange(len(counts)), np.asarray(counts, dtype=np.int64))
        second = np.asarray(ids, dtype=np.int64)
        keep = first < second
        firsts.append(first[keep])
        seconds.append(second[keep])
    a, b = np.concatenate(firsts), np.concatenate(seconds)
    found: list[np.ndarray] = []
    for start in range(0, len(a), _PAIR_CHUNK):
        pa, pb = a[start : start + _PAIR_CHUNK], b[start : start + _PAIR_CHUNK]
        fa, fb = faces[pa], faces[pb]
        share = (fa[:, :, None] == fb[:, None, :]).any(axis=(1, 2))
        pa, pb = pa[~share], pb[~share]
        if pa.size == 0:
            continue
        hit = _edges_pierce(triangles[pa], triangles[pb]) | _edges_pierce(triangles[pb], triangles[pa])
        if hit.any():
            found.append(np.column_stack([pa[hit], pb[hit]]))
    return np.vstack(found) if found else np.zeros((0, 2), dtype=np.int64)


def _overlapping_bodies(mesh: trimesh.Trimesh) -> tuple[int, int, float] | None:
    """Two outward bodies (connected parts) of ``mesh`` whose insides overlap, with the common volume.

    manifold3d intersects the bodies whose boxes overlap; cavities (inward bodies) and
    bodies manifold3d does not take as manifold are left out, and so are meshes of more
    than :data:`MAX_BODIES` bodies.
    """
    import manifold3d
    import trimesh

    labels = trimesh.graph.connected_component_labels(mesh.face_adjacency, node_count=len(mesh.faces))
    n_bodies = int(labels.max()) + 1 if len(labels) else 0
    if not 2 <= n_bodies <= MAX_BODIES:
        return None
    groups = np.split(np.argsort(labels, kind="stable"), np.cumsum(np.bincount(labels))[:-1])
    bodies = [cast("trimesh.Trimesh", mesh.submesh([faces], append=True)) for faces in groups]
    volumes = np.array([float(b.volume) for b in bodies])
    lo = np.array([b.bounds[0] for b in bodies])
    hi = np.array([b.bounds[1] for b in bodies])
    solids: dict[int, Any] = {}

    def solid(i: int) -> Any:
        if i not in solids:
            body = bodies[i]
            made = manifold3d.Manifold(
                manifold3d.Mesh64(
                    np.ascontiguousarray(body.vertices, dtype=np.float64),
                    np.ascontiguousarray(body.faces, dtype=np.uint64),
                )
            )
            solids[i] = made if made.status() == manifold3d.Error.NoError else None
        return solids[i]

    for i in np.flatnonzero(volumes > 0):
        touching = np.flatnonzero(np.all((lo[i] <= hi) & (lo <= hi[i]), axis=1) & (volumes > 0))
        for j in touching[touching > i]:
            a, b = solid(int(i)), solid(int(j))
            if a is None or b is None:
                continue
            common = float((a ^ b).volume())
            if common > 1e-9 * min(volumes[i], volumes[j]):
                return int(i), int(j), common
    return None


def _edges_pierce(edges_of: np.ndarray, faces_of: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    """(n,) bool: some edge of triangle ``edges_of[i]`` meets triangle ``faces_of[i]``.

    Möller-Trumbore for segments, boundaries included (triangles of a closed surface that
    share no vertex do not even touch); an edge in the triangle's plane does not count.
    """
    v0, e1, e2 = faces_of[:, 0], faces_of[:, 1] - faces_of[:, 0], faces_of[:, 2] - faces_of[:, 0]
    normal_scale = np.linalg.norm(np.cross(e1, e2), axis=1)
    out = np.zeros(len(faces_of), dtype=bool)
    for k in range(3):
        p0, p1 = edges_of[:, k], edges_of[:, (k + 1) % 3]
        d = p1 - p0
        h = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, h)
        ok = np.abs(det) > eps * normal_scale * np.linalg.norm(d, axis=1)
        inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
        s = p0 - v0
        u = inv * np.einsum("ij,ij->i", s, h)
        q = np.cross(s, e1)
        v = inv * np.einsum("ij,ij->i", d, q)
        t = inv * np.einsum("ij,ij->i", e2, q)
        out |= ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t >= -eps) & (t <= 1 + eps)
    return out


def _check_self_intersections(mesh: trimesh.Trimesh, where: str) -> None:
    pairs = _crossing_pairs(mesh)
    if pairs is not None and len(pairs):
        a, b = (int(i) for i in pairs[0])
        near = np.round(np.asarray(mesh.triangles[a]).mean(axis=0), 6).tolist()
        raise GeometryError(
            f"{where} intersects itself: triangles {a} and {b} (around {near}) cross or touch "
            f"({len(pairs)} such pairs of triangles in all), so its inside is not defined; "
            "merge overlapping bodies into one (a mesh union) or repair the surface, and try again"
        )
    if pairs is None:
        overlap = _overlapping_bodies(mesh)
        if overlap is not None:
            i, j, common = overlap
            raise GeometryError(
                f"{where} intersects itself: its bodies {i} and {j} (connected parts) overlap, "
                f"sharing {common:.6g} mm³, so that volume would count twice; merge them into one "
                "(a mesh union) and try again"
            )


@contextlib.contextmanager
def _quiet_trimesh() -> Iterator[None]:
    """Silence trimesh's log while it reads: it logs the tracebacks of the readers it tried and gave up on."""
    logger = logging.getLogger("trimesh")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def load_mesh(path: Path, key: str, scale: float = 1.0) -> MeshShape:
    """A mesh target from an STL, OBJ or PLY file; ``key`` names the spec key in errors."""
    import trimesh

    try:
        check_input_file(path, "mesh file", MAX_INPUT_BYTES)  # before the name: a FIFO is a FIFO
        file_type = check_mesh_suffix(path)
    except ValueError as exc:
        raise GeometryError(f"{key}: {exc}") from None
    data = _read(path, "mesh file", key)
    where = f"{key}: mesh {path}"
    try:
        # from memory: read once and within the limit; no other file is opened (OBJ materials)
        with _quiet_trimesh():
            loaded = trimesh.load_mesh(io.BytesIO(data), file_type=file_type, process=False)
        mesh = _one_mesh(loaded, where)
        vertices = np.array(mesh.vertices, dtype=float)
        faces = np.array(mesh.faces, dtype=np.int64)
    except GeometryError:
        raise
    except Exception as exc:  # trimesh raises many kinds for unreadable files
        raise GeometryError(f"{key}: cannot read mesh {path}: {type(exc).__name__}: {exc}") from None
    _check_raw(vertices, faces, where)
    _position_check(float(np.abs(vertices).max()) * scale, where)
    _size_check(float(np.ptp(vertices, axis=0).max()) * scale, where, scale)
    mesh = trimesh.Trimesh(vertices * scale, faces, process=True)  # vertices merged in mm
    thickness = np.ptp(mesh.vertices, axis=0)
    if thickness.min() <= 0:
        axis = "xyz"[int(np.argmin(thickness))]
        raise GeometryError(f"{where} is flat (0 mm thick along {axis}), so it encloses no volume")
    if not mesh.nondegenerate_faces().any():
        raise GeometryError(f"{where}: all its {len(mesh.faces)} triangles are degenerate (zero area)")
    _check_closed(mesh, where)
    if mesh.volume < 0:
        warnings.warn(
            f"{where} is inside out: its faces are reversed (signed volume {mesh.volume:.6g} mm³); "
            "using it with every face turned the right way out",
            ArchcadWarning,
            stacklevel=2,
        )
        mesh.invert()
    _check_self_intersections(mesh, where)
    return MeshShape(mesh, f"{path.name} sha256:{_digest(data)} scale={scale}")


def _is_step(data: bytes) -> bool:
    return data.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"ISO-10303-21")


def _overlaps(solids: list[Any], volumes: list[float], where: str) -> None:
    """Refuse two solids that overlap (their common part has volume); disjoint solids are fine."""
    boxes = [s.bounding_box() for s in solids]
    lo = np.array([[b.min.X, b.min.Y, b.min.Z] for b in boxes])
    hi = np.array([[b.max.X, b.max.Y, b.max.Z] for b in boxes])
    for i in range(len(solids)):
        touching = np.flatnonzero(np.all((lo[i] <= hi) & (lo <= hi[i]), axis=1))
        for j in touching[touching > i]:
            common = solids[i].intersect(solids[int(j)])
            parts = [] if common is None else list(common) if isinstance(common, list) else [common]
            shared = sum(abs(float(part.volume)) for part in parts)
            if shared > 1e-9 * min(volumes[i], volumes[int(j)]):
                raise GeometryError(
                    f"{where}: solids {i} and {int(j)} overlap (their common part is {shared:.6g} mm³), so it "
                    "would be counted twice; fuse the solids into one (or separate them) and export again"
                )


_Solids = tuple[np.ndarray, np.ndarray, list[float]]


def _read_step(path: Path, where: str, tolerance: float) -> _Solids:
    """The tessellated solids of a STEP file (vertices, triangles) and their B-rep volumes, checked."""
    import build123d as bd

    try:
        shape = bd.import_step(str(path))
    except Exception as exc:  # OCP raises its own types
        raise GeometryError(f"{where}: cannot read it: {exc}") from None
    solids = list(shape.solids()) if hasattr(shape, "solids") else []
    if not solids:
        faces = len(shape.faces()) if hasattr(shape, "faces") else 0
        if faces:
            raise GeometryError(
                f"{where} holds no solid, only {faces} surfaces; export the part as a solid body (a closed volume)"
            )
        raise GeometryError(f"{where} holds no solid (no geometry could be read from it)")
    if len(solids) > MAX_STEP_SOLIDS:
        raise GeometryError(f"{where} holds {len(solids)} solids, more than {MAX_STEP_SOLIDS}; fuse them")
    volumes = [float(s.volume) for s in solids]
    for i, v in enumerate(volumes):
        if not v > 0:
            raise GeometryError(f"{where}: solid {i} encloses no volume ({v:.3g} mm³)")
    box = shape.bounding_box()
    _size_check(max(box.size.X, box.size.Y, box.size.Z), where, None)
    if len(solids) > 1:
        _overlaps(solids, volumes, where)
    vertices: list[np.ndarray] = []
    triangles: list[np.ndarray] = []
    offset = 0
    for solid in solids:
        verts, tris = solid.tessellate(tolerance)
        vertices.append(np.array([[v.X, v.Y, v.Z] for v in verts], dtype=float).reshape(-1, 3))
        triangles.append(np.asarray(tris, dtype=np.int64).reshape(-1, 3) + offset)
        offset += len(verts)
    return np.vstack(vertices), np.vstack(triangles), volumes


def _read_step_in_child(
    conn: Connection, path: Path, where: str, tolerance: float, reader: Callable[[Path, str, float], _Solids]
) -> None:
    try:
        result: tuple[str, Any] = ("ok", reader(path, where, tolerance))
    except GeometryError as exc:
        result = ("error", str(exc))
    except BaseException as exc:
        result = ("error", f"{where}: cannot read it: {type(exc).__name__}: {exc}")
    conn.send(result)
    conn.close()


def _read_step_isolated(
    path: Path, where: str, tolerance: float, reader: Callable[[Path, str, float], _Solids] = _read_step
) -> _Solids:
    """``reader`` (:func:`_read_step`) in a child process, so a crash or a hang of OpenCASCADE is an error.

    OpenCASCADE dereferences what a damaged file says; some damaged files end the
    process (a segmentation fault in its STEP transfer). The children are forked from a
    fork server (started at the first STEP file, with build123d imported once): a clean,
    single-threaded process, so that they start at once and never inherit locks held by
    this process's threads. Where there is no fork server the file is read in this process.
    """
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return reader(path, where, tolerance)
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["build123d", "archcad_shapes.meshes"])
    receiver, sender = context.Pipe(duplex=False)
    process = context.Process(target=_read_step_in_child, args=(sender, path, where, tolerance, reader), daemon=True)
    main = sys.modules.get("__main__")
    # the fork server and its children import the main module unless told nothing of it: a script that
    # reads a STEP target at its top level (no ``if __name__ == "__main__":``) would run again in them
    sys.modules["__main__"] = types.ModuleType("__main__")
    try:
        process.start()
    finally:
        if main is not None:
            sys.modules["__main__"] = main
    sender.close()
    try:
        if not receiver.poll(STEP_TIMEOUT):
            process.kill()
            raise GeometryError(f"{where}: reading it took longer than {STEP_TIMEOUT:g} s; stopped")
        status, payload = receiver.recv()
    except EOFError:
        process.join()
        raise GeometryError(
            f"{where}: cannot read it: the STEP reader (OpenCASCADE) crashed on it (exit code {process.exitcode}); "
            "the file is damaged: export it again"
        ) from None
    finally:
        receiver.close()
        process.join(timeout=10)
        if process.is_alive():
            process.kill()
            process.join()
    if status != "ok":
        raise GeometryError(str(payload))
    vertices, triangles, volumes = payload
    return vertices, triangles, volumes


def load_step(path: Path, key: str, tolerance: float = 0.05) -> MeshShape:
    """A STEP solid, tessellated to ``tolerance`` (mm); volume from the B-rep.

    The file is read in a child process (see :func:`_read_step_isolated`).
    """
    import trimesh

    data = _read(path, "STEP file", key)
    where = f"{key}: STEP file {path}"
    if not _is_step(data):
        raise GeometryError(f"{where}: cannot read it: it does not start with 'ISO-10303-21;'")
    vertices, triangles, volumes = _read_step_isolated(path, where, tolerance)
    mesh = trimesh.Trimesh(vertices, triangles, process=True)
    mesh.merge_vertices()
    if len(mesh.faces) == 0 or not mesh.is_watertight:
        raise GeometryError(f"{where}: its tessellated solids are not closed (open or shared edges)")
    if mesh.volume < 0:
        mesh.invert()
    return MeshShape(mesh, f"{path.name} sha256:{_digest(data)} step", volume=sum(volumes))
