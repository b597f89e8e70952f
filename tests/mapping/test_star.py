"""The start along rays from a centre: boundary vertices exactly on the surface of a star-shaped target."""

import json

import numpy as np
import pytest
from cells import cube_block

from archcad.errors import MappingError
from archcad.mapping import boundary_vertices, star_centre, star_chart
from archcad.mapping.foldover import _elements
from archcad.mapping.star import _ChartProblem, _ray_exit, _rotations
from archcad.structure.quality import mapping_quality
from archcad.target import TargetShape


class Box(TargetShape):
    """An axis-aligned box (mm), built here so that the core tests need no plugin."""

    def __init__(self, lo, hi):
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)

    def contains(self, points):
        return np.all((points >= self.lo) & (points <= self.hi), axis=1)

    def project(self, points):
        out = np.clip(points, self.lo, self.hi)
        inside = self.contains(points)
        gaps = np.concatenate([points[inside] - self.lo, self.hi - points[inside]], axis=1)
        nearest, rows = np.argmin(gaps, axis=1), np.flatnonzero(inside)
        out[rows, nearest % 3] = np.where(nearest < 3, self.lo[nearest % 3], self.hi[nearest % 3])
        return out

    @property
    def bounds(self):
        return np.array([self.lo, self.hi])

    @property
    def volume(self):
        return float(np.prod(self.hi - self.lo))

    def __repr__(self):
        return f"Box({self.lo.tolist()}, {self.hi.tolist()})"


class SquareRing(Box):
    """The box [0, 3]^2 x [0, 1] with the square hole [1, 2]^2 through it: not star-shaped about any point."""

    def __init__(self):
        super().__init__([0, 0, 0], [3, 3, 1])

    def contains(self, points):
        hole = np.all((points[:, :2] > 1) & (points[:, :2] < 2), axis=1)
        return super().contains(points) & ~hole

    @property
    def volume(self):
        return 8.0


def _clean(template, target, vertices):
    q = mapping_quality(template, template.with_vertices(vertices), target)
    size = float(np.max(target.hi - target.lo))
    return (
        q.inverted_cells == 0
        and q.min_scaled_jacobian > 0
        and q.boundary_distance_max < 1e-9 * size
        and q.vertices_outside == 0
        and q.cell_centres_outside == 0
    )


def test_a_block_maps_onto_a_box_with_every_boundary_vertex_on_the_surface():
    block, box = cube_block(2, 2, 2), Box([0, 0, 0], [2, 1, 1])
    result = star_chart(block, box, boundary_vertices(block))
    assert result.clean and result.reason == "" and result.tried == 1
    assert result.rotation == 0  # the identity leaves no boundary element flat: it ranks first
    assert _clean(block, box, result.vertices)
    again = star_chart(block, box, boundary_vertices(block))
    assert np.array_equal(result.vertices, again.vertices)  # deterministic


def test_a_slab_whose_every_vertex_is_on_the_boundary_maps_onto_a_cube():
    # 3 x 3 x 1 cubes: every corner of every cell is made of boundary vertices, and a turned start
    # lays some of them flat on a face of the cube; the ranking picks a start that leaves none.
    slab, cube = cube_block(3, 3, 1), Box([0, 0, 0], [1, 1, 1])
    boundary = boundary_vertices(slab)
    assert boundary.size == slab.n_vertices
    result = star_chart(slab, cube, boundary, candidates=64)
    assert result.clean and result.flat_at_start[0] == 0
    assert _clean(slab, cube, result.vertices)


def test_the_centre_is_the_middle_of_a_box_and_a_ring_is_not_star_shaped():
    rng = np.random.default_rng(0)
    centre, reason = star_centre(Box([0, 0, 0], [4, 2, 2]), rng)
    assert reason == "" and np.allclose(centre[1:], 1.0, atol=0.1) and 1.0 - 0.1 <= centre[0] <= 3.0 + 0.1
    centre, reason = star_centre(SquareRing(), rng)
    assert centre is None and "not star-shaped" in reason


def test_a_target_that_is_not_star_shaped_gets_no_start_and_says_why():
    slab = cube_block(3, 3, 1)
    result = star_chart(slab, SquareRing(), boundary_vertices(slab))
    assert not result.clean and result.vertices is None and result.tried == 0
    assert "not star-shaped" in result.reason
    assert json.loads(json.dumps(result.report()))["kept"] is False


def test_a_template_too_large_gets_no_start_and_says_why(monkeypatch):
    import archcad.mapping.star as star

    monkeypatch.setattr(star, "MAX_BOUNDARY_VERTICES", 20)
    block = cube_block(2, 2, 2)
    result = star_chart(block, Box([0, 0, 0], [2, 1, 1]), boundary_vertices(block))
    assert not result.clean and result.tried == 0 and "26 boundary vertices, more than the 20" in result.reason


def test_rays_leave_the_box_on_its_surface():
    box = Box([0, 0, 0], [2, 1, 1])
    centre = np.array([1.0, 0.5, 0.5])
    chart = _ray_exit(box, centre, 10.0)
    directions = np.random.default_rng(1).normal(size=(200, 3))
    points = chart(directions * 3.7)  # the length of a direction does not matter
    assert np.abs(box.project(points) - points).max() < 1e-12
    unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    along = np.cross(points - centre, unit)
    assert np.abs(along).max() < 1e-12  # on the ray


def test_rotations_start_with_the_identity_and_are_proper():
    turns = _rotations(50, np.random.default_rng(2))
    assert turns.shape == (50, 3, 3) and np.array_equal(turns[0], np.eye(3))
    assert np.allclose(turns @ turns.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(turns), 1.0)


def test_the_energy_gradient_over_directions_matches_finite_differences():
    block, box = cube_block(2, 2, 2), Box([0, 0, 0], [2, 1, 1])
    boundary = boundary_vertices(block)
    interior = np.setdiff1d(np.arange(block.n_vertices), boundary)
    chart = _ray_exit(box, np.array([1.0, 0.5, 0.5]), 10.0)
    problem = _ChartProblem(_elements(block, 0.5), chart, boundary, interior, 0.5, 1.0)
    problem.eps = 0.1
    rng = np.random.default_rng(3)
    w = block.vertices[boundary] - 1.0 + 0.05 * rng.normal(size=(boundary.size, 3))
    z = np.concatenate([w.ravel(), ((block.vertices[interior] * [1, 0.5, 0.5]) / 0.5).ravel()])
    _, gradient = problem(z)
    h = 1e-5
    for i in rng.choice(z.size, 12, replace=False):
        step = np.zeros_like(z)
        step[i] = h
        numeric = (problem(z + step)[0] - problem(z - step)[0]) / (2 * h)
        assert numeric == pytest.approx(gradient[i], rel=1e-4, abs=1e-6)


def test_progress_is_reported_per_start_and_bad_counts_are_refused():
    block, box = cube_block(2, 2, 2), Box([0, 0, 0], [2, 1, 1])
    seen = []
    star_chart(block, box, boundary_vertices(block), on_try=lambda k, n: seen.append((k, n)))
    assert seen == [(0, 6)]
    with pytest.raises(MappingError, match="candidates and tries"):
        star_chart(block, box, boundary_vertices(block), tries=0)


def test_the_first_map_in_a_process_is_the_same_as_the_next():
    # BLAS loaded after its thread limit was set kept its threads: the first map in a process
    # then differed in its last bits from the next (here the harmonic start's sparse solve and
    # the optimisation) and ended elsewhere.
    import subprocess
    import sys
    from pathlib import Path

    script = f"""
import sys
sys.path.insert(0, {str(Path(__file__).resolve().parents[1])!r})
import numpy as np
from cells import cube_block
from mapping.test_star import Box
from archcad.mapping import boundary_vertices, star_chart
block, box = cube_block(2, 2, 2), Box([0, 0, 0], [2, 1, 1])
first, second = (star_chart(block, box, boundary_vertices(block)).vertices for _ in range(2))
print(np.array_equal(first, second))
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True"]
