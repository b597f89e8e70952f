"""Templates: face sharing, orientation checks, centres, graph."""

from __future__ import annotations

import numpy as np
import pytest

from archcad.errors import TemplateError
from archcad.structure import Template, cell_volumes, face_planarity

TET = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TET_FACES = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]


def test_block_of_cubes_shares_faces_pairwise(cubes):
    t = cubes(2, 2, 2)
    assert t.n_cells == 8 and t.n_faces == 48 and t.n_vertices == 27
    twins = t.face_twin
    interior = twins >= 0
    assert interior.sum() == 24  # 12 shared faces, each seen from both cells
    assert np.array_equal(twins[twins[interior]], np.flatnonzero(interior))
    assert t.interior_face_pairs.shape == (12, 2)
    assert t.boundary_cells.all()
    graph = t.graph()
    assert graph.number_of_nodes() == 8 and graph.number_of_edges() == 12
    u, v, data = next(iter(graph.edges(data=True)))
    assert t.face_cell[data["faces"][u]] == u and t.face_cell[data["faces"][v]] == v


def test_centres_volumes_and_planarity(cubes):
    t = cubes(3, 1, 1, size=2.0)
    np.testing.assert_allclose(t.cell_centres[:, 0], [1, 3, 5])
    np.testing.assert_allclose(cell_volumes(t), 8.0)
    np.testing.assert_allclose(face_planarity(t), 0.0, atol=1e-12)


def test_tetrahedron_volume_is_positive_for_outward_faces():
    t = Template.from_cells(TET, [TET_FACES])
    assert cell_volumes(t)[0] == pytest.approx(1 / 6)
    assert t.boundary_faces.all()


def test_face_shared_with_same_orientation_is_rejected():
    vertices = np.vstack([TET, [[1, 1, 1]]])
    second = [[1, 2, 3], [1, 4, 2], [2, 4, 3], [1, 3, 4]]  # repeats face (1, 2, 3) unreversed
    with pytest.raises(TemplateError, match="same orientation"):
        Template.from_cells(vertices, [TET_FACES, second])


def test_face_shared_by_three_cells_is_rejected():
    vertices = np.vstack([TET, [[1, 1, 1]], [[2, 2, 2]]])
    b = [[1, 3, 2], [1, 4, 3], [1, 2, 4], [2, 3, 4]]
    c = [[1, 3, 2], [1, 5, 3], [1, 2, 5], [2, 3, 5]]
    with pytest.raises(TemplateError, match="shared by 3 cells"):
        Template.from_cells(vertices, [TET_FACES, b, c])


@pytest.mark.parametrize(
    ("vertices", "cells", "message"),
    [
        (TET[:, :2], [TET_FACES], "shape"),
        (np.where(TET == 1, np.nan, TET), [TET_FACES], "non-finite"),
        (TET, [[[0, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]], "at least 3"),
        (TET, [TET_FACES[:3]], "at least 4"),
        (TET, [[[0, 2, 9], *TET_FACES[1:]]], "vertex ids"),
    ],
)
def test_malformed_templates_say_what_is_wrong(vertices, cells, message):
    with pytest.raises(TemplateError, match=message):
        Template.from_cells(vertices, cells)


def test_with_vertices_keeps_topology_and_checks_shape(cubes):
    t = cubes(2, 1, 1)
    moved = t.with_vertices(t.vertices * 3)
    assert moved.n_faces == t.n_faces and np.array_equal(moved.face_twin, t.face_twin)
    np.testing.assert_allclose(moved.cell_centres, 3 * t.cell_centres)
    with pytest.raises(TemplateError, match="shape"):
        t.with_vertices(t.vertices[:-1])


def test_arrays_are_read_only(cubes):
    t = cubes(1, 1, 1)
    with pytest.raises(ValueError):
        t.vertices[0, 0] = 5.0


@pytest.mark.parametrize(("shape", "shells"), [((2, 2, 2), 0), ((3, 1, 1), 3), ((3, 3, 1), 9), ((3, 3, 3), 0)])
def test_shell_cells_are_those_with_no_vertex_inside_the_template(cubes, shape, shells):
    t = cubes(*shape)
    on_boundary = set(t.face_vertices[np.repeat(t.boundary_faces, t.face_sizes)].tolist())
    brute = [all(int(v) in on_boundary for v in t.cell_vertex_ids(c)) for c in range(t.n_cells)]
    assert t.shell_cells.tolist() == brute
    assert int(t.shell_cells.sum()) == shells
