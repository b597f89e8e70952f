"""Targets' normals in closed form: unit, outward, and the tangent plane of the projection."""

import numpy as np
import pytest
from archcad_shapes import analytic as A  # noqa: N812 - short alias for many shapes
from hypothesis import given, settings
from hypothesis import strategies as st
from targets import NAMED_TARGETS, capsule_mesh

from archcad.target import Difference, Transformed, rotation_matrix

SHAPES = {
    **NAMED_TARGETS,
    "box": A.Box([20, 30, 40]),
    "difference": Difference([A.Box([30, 30, 30]), Transformed(A.Sphere(8), translation=[15, 0, 0])]),
    "turned prism": Transformed(A.TwistedPrism(5, 12, 20, 30), rotation_matrix([30, 10, 70]), [1, 2, 3]),
}


@pytest.fixture(scope="module")
def capsule(tmp_path_factory):
    return capsule_mesh(tmp_path_factory.mktemp("mesh"), segments=16)


def _check(shape, points):
    projected, normals = shape.project_with_normals(points)
    np.testing.assert_array_equal(projected, shape.project(points))
    assert normals is not None
    smooth = ~np.isnan(normals).any(axis=1)
    np.testing.assert_allclose(np.linalg.norm(normals[smooth], axis=1), 1.0, atol=1e-12)
    size = float(np.max(np.ptp(shape.bounds, axis=0)))
    q, n = projected[smooth], normals[smooth]
    # Outward: a step along n leaves the shape, a step against it enters (away from seams and rims).
    step = 1e-4 * size
    assert np.mean(~shape.contains(q + step * n)) > 0.97 and np.mean(shape.contains(q - step * n)) > 0.97
    # The tangent plane: the projection's derivative at a smooth surface point is I - n n^T.
    h = 1e-6 * size
    errors = []
    for qi, ni in zip(q[:40], n[:40], strict=False):
        jac = np.stack(
            [
                (shape.project((qi + h * e)[None])[0] - shape.project((qi - h * e)[None])[0]) / (2 * h)
                for e in np.eye(3)
            ],
            axis=1,
        )
        errors.append(np.abs(jac - (np.eye(3) - np.outer(ni, ni))).max())
    assert np.median(errors) < 1e-6
    return smooth


@pytest.mark.parametrize("name", list(SHAPES))
@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_normals_are_unit_outward_and_span_the_projections_tangent_plane(name, seed):
    shape = SHAPES[name]
    lo, hi = shape.bounds
    points = np.random.default_rng(seed).uniform(lo - 3, hi + 3, size=(200, 3))
    smooth = _check(shape, points)
    assert smooth.mean() > 0.3  # outside a prism or a box many points project onto an edge


def test_a_mesh_gives_its_triangles_normals_inside_triangles_and_none_on_edges(capsule):
    points = np.random.default_rng(0).uniform(capsule.bounds[0] - 3, capsule.bounds[1] + 3, size=(300, 3))
    smooth = _check(capsule, points)
    assert 0.2 < smooth.mean() < 1.0  # closest points on edges and corners have no normal
    _, normals = capsule.project_with_normals(capsule.mesh.vertices[:5])
    assert np.isnan(normals).all()


def test_edges_rims_and_apexes_have_no_normal():
    cone = SHAPES["cone"]
    _, normals = cone.project_with_normals(np.array([[0.0, 0.0, 15.0], [15.0, 0.0, -15.0], [0.0, 0.0, -15.0]]))
    assert np.isnan(normals[:2]).all() and normals[2] == pytest.approx([0, 0, -1])
    _, normals = SHAPES["box"].project_with_normals(np.array([[10.0, 15.0, 0.0], [10.0, 15.0, 20.0], [10.0, 0, 0]]))
    assert np.isnan(normals[:2]).all() and normals[2] == pytest.approx([1, 0, 0])


def test_a_shape_without_closed_forms_gives_none():
    shape = A.Extrusion([[0, 0], [10, 0], [0, 10]], 5.0)
    projected, normals = shape.project_with_normals(np.array([[1.0, 1.0, 9.0]]))
    assert normals is None and projected == pytest.approx(shape.project(np.array([[1.0, 1.0, 9.0]])))
