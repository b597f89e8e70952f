"""A mesh target is measured exactly: crossings with its triangles for the inside test and the transport grid."""

import numpy as np
import pytest
import trimesh
from archcad_ot.grid import Lattice, intervals_from_inside_test, target_intervals
from archcad_shapes.meshes import load_mesh

from archcad.target import Transformed, rotation_matrix


@pytest.fixture(scope="module")
def capsule(tmp_path_factory):
    path = tmp_path_factory.mktemp("mesh") / "capsule.stl"
    trimesh.creation.capsule(height=12.0, radius=9.0, count=[16, 16]).export(path)
    return load_mesh(path, "target.params.file")


def test_the_inside_test_agrees_with_trimeshs_ray_test(capsule):
    lo, hi = capsule.bounds
    points = np.random.default_rng(3).uniform(lo - 1, hi + 1, size=(1500, 3))
    np.testing.assert_array_equal(capsule.contains(points), capsule.mesh.contains(points))


def test_rays_through_shared_edges_and_vertices_count_once(capsule):
    # Points just inside and just outside every mesh vertex: their rays along +x pass through
    # the vertices and edges of the rings, where a crossing counted twice would flip the parity.
    vertices = np.asarray(capsule.mesh.vertices)
    normals = np.asarray(capsule.mesh.vertex_normals)
    assert capsule.contains(vertices - 1e-6 * normals).all()
    assert not capsule.contains(vertices + 1e-6 * normals).any()
    # On the axis (y = z = 0 lies in the mesh's planes of symmetry).
    axis = np.column_stack([np.linspace(-20, 20, 81), np.zeros(81), np.zeros(81)])
    inside = capsule.contains(axis)
    assert inside[np.abs(axis[:, 0]) < 8.5].all() and not inside[np.abs(axis[:, 0]) > 9.5].any()


@pytest.mark.parametrize("turned", [False, True])
def test_grid_intervals_from_the_triangles_match_bisection_of_the_inside_test(capsule, turned):
    target = Transformed(capsule, rotation_matrix([20, 35, 10]), [1.0, -2.0, 0.5]) if turned else capsule
    lo = target.bounds[0] - 1.0
    lattice = Lattice(lo, 2.0, tuple(int(v) for v in np.ceil((target.bounds[1] + 1.0 - lo) / 2.0)))
    assert target.surface_triangles() is not None
    line, a, b = target_intervals(target, lattice, 2)
    line_ref, a_ref, b_ref = intervals_from_inside_test(target.contains, lattice, 2)
    assert np.all(b > a)
    # Every interval the probes found, exactly; the crossings also find the short ones that pass
    # between two probes (near where a line grazes the surface), which bisection cannot see.
    found = np.isin(line, line_ref)
    np.testing.assert_array_equal(line[found], line_ref)
    np.testing.assert_allclose(a[found], a_ref, atol=1e-9)
    np.testing.assert_allclose(b[found], b_ref, atol=1e-9)
    assert np.all(b[~found] - a[~found] < 2 * lattice.step)
