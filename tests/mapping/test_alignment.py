"""The source region and its alignment: exact volume and centroid, centred on the target, equal volume."""

import json

import numpy as np
import pytest
from cells import cube_block

from archcad.errors import GeometryError, MappingError
from archcad.mapping import Alignment, Region, align, box_fit, target_centroid, tetrahedra
from archcad.structure import Template
from archcad.target import TargetShape


class Ball(TargetShape):
    """A ball (mm) with an exact centroid, built here so that the core tests need no plugin."""

    def __init__(self, radius: float, centre=(0.0, 0.0, 0.0)):
        self.radius, self.centre_ = float(radius), np.asarray(centre, dtype=float)

    def contains(self, points):
        return np.linalg.norm(points - self.centre_, axis=1) <= self.radius

    def project(self, points):
        d = points - self.centre_
        return self.centre_ + self.radius * d / np.linalg.norm(d, axis=1, keepdims=True)

    @property
    def bounds(self):
        return np.array([self.centre_ - self.radius, self.centre_ + self.radius])

    @property
    def volume(self):
        return 4 / 3 * np.pi * self.radius**3

    @property
    def centroid(self):
        return self.centre_

    def __repr__(self):
        return f"Ball({self.radius}, {self.centre_.tolist()})"


class NoCentroid(Ball):
    @property
    def centroid(self):
        raise GeometryError("no point of the target's bounding box lies inside it")


def test_the_region_of_a_cube_block_has_its_exact_volume_and_centroid():
    block = cube_block(2, 2, 2, size=10.0)
    region = Region(block)
    assert region.volume == pytest.approx(8000.0, rel=1e-12)
    np.testing.assert_allclose(region.centroid, [10.0, 10.0, 10.0], atol=1e-12)


def test_fan_tetrahedra_tile_every_cell():
    block = cube_block(2, 1, 1)
    corners, cell = tetrahedra(block)
    assert corners.shape == (2 * 6 * 4, 4, 3) and cell.shape == (48,)
    o = corners[:, 0]
    volumes = np.einsum("ij,ij->i", corners[:, 1] - o, np.cross(corners[:, 2] - o, corners[:, 3] - o)) / 6
    assert np.all(volumes > 0)  # outward faces: positively oriented
    np.testing.assert_allclose(np.bincount(cell, weights=volumes), [1.0, 1.0])


def test_the_alignment_centres_the_template_and_scales_it_to_equal_volume():
    block = cube_block(2, 3, 1, size=10.0)
    ball = Ball(12.0, centre=(5.0, -3.0, 40.0))
    alignment = align(block, ball)
    assert alignment.scale == pytest.approx((ball.volume / 6000.0) ** (1 / 3), rel=1e-12)
    placed = Region(block.with_vertices(alignment(block.vertices)))
    assert placed.volume == pytest.approx(ball.volume, rel=1e-12)
    np.testing.assert_allclose(placed.centroid, ball.centroid, atol=1e-12)
    again = Region(block).align(ball)  # the same alignment both ways
    assert again.report() == alignment.report()
    report = alignment.report()
    assert json.loads(json.dumps(report)) == report
    assert report["target_centre"] == [5.0, -3.0, 40.0]


def test_a_planar_alignment_matches_areas():
    alignment = Alignment.between(np.array([1.0, 1.0]), 4.0, np.array([0.0, 0.0]), 16.0)
    assert alignment.scale == pytest.approx(2.0)
    np.testing.assert_allclose(alignment(np.array([[0.0, 0.0], [2.0, 2.0]])), [[-2.0, -2.0], [2.0, 2.0]])


def test_what_cannot_be_aligned_names_the_section_at_fault():
    with pytest.raises(MappingError, match=r"^template:"):
        Alignment.between(np.zeros(3), 0.0, np.zeros(3), 1.0)
    with pytest.raises(MappingError, match=r"^target:"):
        Alignment.between(np.zeros(3), 1.0, np.zeros(3), 0.0)
    with pytest.raises(MappingError, match=r"^target: no point"):
        target_centroid(NoCentroid(1.0))
    with pytest.raises(MappingError, match=r"^template: the template has no cells"):
        Region(Template(np.zeros((0, 3)), [], [0], [0]))
    block = cube_block(1, 1, 1)
    mirrored = block.with_vertices(block.vertices * [-1.0, 1.0, 1.0])
    with pytest.raises(MappingError, match="inverted or degenerate"):
        align(mirrored, Ball(1.0))


def test_the_box_fit_stretches_the_template_onto_the_targets_bounding_box_axis_by_axis():
    block = cube_block(2, 1, 1)  # 2 x 1 x 1
    fitted, report = box_fit(block, Ball(3.0, centre=(1.0, 0.0, 0.0)))
    np.testing.assert_allclose(fitted.min(axis=0), [-2.0, -3.0, -3.0])
    np.testing.assert_allclose(fitted.max(axis=0), [4.0, 3.0, 3.0])
    np.testing.assert_allclose(report["scale"], np.array([6.0, 6.0, 6.0]) / np.ptp(block.vertices, axis=0))
    flat = block.with_vertices(block.vertices * [1.0, 1.0, 0.0])
    with pytest.raises(MappingError, match="extent along x, y and z"):
        box_fit(flat, Ball(1.0))
