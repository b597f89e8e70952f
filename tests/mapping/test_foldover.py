"""Foldover-free maps: the barrier untangles, keeps surface vertices on the surface, and moves only what it must."""

import numpy as np
import pytest
from box_surface import onto_the_box
from cells import cube_block

from archcad.errors import MappingError
from archcad.mapping import boundary_vertices, foldover_free, inverted_cells
from archcad.mapping.foldover import _elements, _Problem
from archcad.structure.quality import mapping_quality


def _vertex(block, point):
    return int(np.flatnonzero(np.all(block.vertices == point, axis=1))[0])


def test_an_interior_vertex_pushed_through_its_neighbours_is_untangled_with_the_surface_held():
    block = cube_block(3, 3, 3)
    surface = boundary_vertices(block)
    vertices = block.vertices.copy()
    vertices[_vertex(block, [1, 1, 1])] = [2.4, 2.3, 2.2]  # beyond the opposite interior vertex
    assert inverted_cells(block, vertices).size > 0
    result = foldover_free(block, vertices, surface)
    assert result.inverted == 0 and result.min_det > 0.5 and result.slid == 0
    assert mapping_quality(block, block.with_vertices(result.vertices), None).inverted_cells == 0
    np.testing.assert_array_equal(result.vertices[surface], vertices[surface])
    # The identity is the optimum: the untangled block is the block again.
    np.testing.assert_allclose(result.vertices, block.vertices, atol=1e-5)


def test_a_corner_flattened_by_the_surface_slides_back_onto_the_surface():
    # The vertex above the block's corner snapped onto the bottom face: the corner
    # tetrahedron at (0, 0, 0) is made of surface vertices only and lies flat in z = 0.
    block = cube_block(3, 3, 3)
    surface = boundary_vertices(block)
    project = onto_the_box(3.0)
    vertices = block.vertices.copy()
    vertices[_vertex(block, [0, 0, 1])] = [0.3, 0.2, 0.0]
    before = mapping_quality(block, block.with_vertices(vertices), None)
    assert before.inverted_cells >= 1
    result = foldover_free(block, vertices, surface, project)
    after = mapping_quality(block, block.with_vertices(result.vertices), None)
    assert result.inverted == after.inverted_cells == 0 and result.slid > 0
    np.testing.assert_allclose(result.vertices[surface], project(result.vertices[surface]), atol=1e-12)


def test_the_exact_phase_starts_again_closer_to_the_surface_only_when_it_failed(monkeypatch):
    from archcad.mapping import foldover

    block = cube_block(3, 3, 3)
    surface = boundary_vertices(block)
    project = onto_the_box(3.0)
    vertices = block.vertices.copy()
    vertices[_vertex(block, [0, 0, 1])] = [0.3, 0.2, 0.0]
    rounds = []
    soft_round = foldover._soft_round

    def recorded(problem, z, kappa):
        rounds.append(kappa)
        return soft_round(problem, z, kappa)

    monkeypatch.setattr(foldover, "_soft_round", recorded)
    assert foldover_free(block, vertices, surface, project).inverted == 0
    assert rounds and foldover.CLOSER_PENALTY not in rounds  # the first exact phase succeeded
    rounds.clear()
    # Count every element as failed: each exact phase is retried once, from the stiffer soft round.
    monkeypatch.setattr(foldover, "DEGENERATE_CORNER", 1e9)
    foldover_free(block, vertices, surface, project)
    stage = (*foldover.PENALTIES, foldover.CLOSER_PENALTY)
    assert rounds and tuple(rounds) == stage * (len(rounds) // len(stage))


def test_a_repair_around_inverted_cells_leaves_the_rest_of_the_map_alone():
    block = cube_block(4, 4, 4)
    surface = boundary_vertices(block)
    vertices = block.vertices * 1.1 + 0.05 * np.sin(block.vertices)  # some smooth map
    untouched = foldover_free(block, vertices, surface, around=1)
    assert untouched.stages == 0 and untouched.vertices is not vertices
    np.testing.assert_array_equal(untouched.vertices, vertices)  # nothing inverted: nothing moves
    folded = vertices.copy()
    moved = _vertex(block, [1, 1, 1])
    folded[moved] = vertices[_vertex(block, [2, 2, 2])] + 0.3
    result = foldover_free(block, folded, surface, around=1)
    assert result.inverted == 0 and result.moved < block.n_vertices // 2
    far = np.linalg.norm(block.vertices - block.vertices[moved], axis=1) > 3.5
    np.testing.assert_array_equal(result.vertices[far], folded[far])


def test_the_result_is_deterministic():
    block = cube_block(3, 3, 3)
    surface = boundary_vertices(block)
    vertices = block.vertices.copy()
    vertices[_vertex(block, [0, 0, 1])] = [0.3, 0.2, 0.0]
    a = foldover_free(block, vertices, surface, onto_the_box(3.0))
    b = foldover_free(block, vertices, surface, onto_the_box(3.0))
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert a.report() == b.report()


def test_the_energy_gradient_matches_finite_differences():
    block = cube_block(3, 3, 3)
    surface = boundary_vertices(block)
    rng = np.random.default_rng(1)
    vertices = block.vertices * 1.5 + rng.normal(0.0, 0.2, block.vertices.shape)
    project = onto_the_box(4.5)
    vertices[surface] = project(vertices[surface])
    elements = _elements(block, 1.5)
    sliding = surface[::3]
    moving = np.union1d(np.setdiff1d(np.arange(block.n_vertices), surface), sliding)
    for mode in ("penalty", "projected"):
        problem = _Problem(elements, vertices, moving, sliding, project, 1.5, 0.7)
        problem.mode, problem.kappa, problem.eps = mode, 50.0, 0.3
        z = vertices[moving].ravel() / 1.5 + rng.normal(0.0, 0.01, 3 * moving.size)
        _, gradient = problem(z)
        direction = rng.normal(size=z.size)
        h = 1e-6
        numeric = (problem(z + h * direction)[0] - problem(z - h * direction)[0]) / (2 * h)
        assert gradient @ direction == pytest.approx(numeric, rel=1e-6)


def test_the_energy_is_the_papers_formula_also_for_inverted_elements():
    # Independent of the kernel: J from the four points and R^-1, det by LAPACK, chi by its definition.
    from archcad.mapping.energy import energy_and_gradient

    rng = np.random.default_rng(7)
    n = 50
    points = rng.normal(size=(80, 3))
    corners = np.stack([rng.choice(80, 4, replace=False) for _ in range(n)])
    inverse = np.linalg.inv(rng.normal(size=(n, 3, 3)) + 3.0 * np.eye(3))
    weight = rng.uniform(0.5, 1.5, n)
    eps, lam = 0.2, 0.7
    total, gradient = energy_and_gradient(corners, inverse, points, weight, eps, lam)
    edges = (points[corners[:, 1:]] - points[corners[:, :1]]).transpose(0, 2, 1)
    j = edges @ inverse
    det = np.linalg.det(j)
    assert (det < 0).any() and (det > 0).any()
    chi = (det + np.sqrt(eps**2 + det**2)) / 2
    f = np.einsum("tik,tik->t", j, j) / chi ** (2 / 3) + lam * (det**2 + 1) / chi
    assert total == pytest.approx(float(weight @ f), rel=1e-12)
    direction = rng.normal(size=points.shape)
    h = 1e-6
    numeric = (
        energy_and_gradient(corners, inverse, points + h * direction, weight, eps, lam)[0]
        - energy_and_gradient(corners, inverse, points - h * direction, weight, eps, lam)[0]
    ) / (2 * h)
    assert float(np.sum(gradient * direction)) == pytest.approx(numeric, rel=1e-6)
    untouched = np.setdiff1d(np.arange(80), corners)
    assert np.all(gradient[untouched] == 0)


def test_bad_input_is_refused_with_the_argument_named():
    block = cube_block(2, 2, 2)
    surface = boundary_vertices(block)
    with pytest.raises(MappingError, match=r"^vertices: expected \(27, 3\)"):
        foldover_free(block, block.vertices[:5], surface)
    with pytest.raises(MappingError, match="turned inside out"):
        foldover_free(block, block.vertices * [1, 1, -1], surface)  # mirrored
    with pytest.raises(MappingError, match=r"^template: the reference template"):
        foldover_free(block.with_vertices(block.vertices * [1, 1, 0]), block.vertices, surface)


def test_the_gradient_through_a_targets_normals_matches_finite_differences_on_faces_edges_and_corners():
    # The box target gives normals on its faces and none on its edges and corners: the energy's
    # gradient takes I - n n^T on the faces and falls back to finite differences elsewhere.
    from archcad_shapes.analytic import Box

    from archcad.mapping import foldover
    from archcad.mapping.foldover import _Inside
    from archcad.target import Transformed

    block = cube_block(3, 3, 3)
    surface = boundary_vertices(block)
    target = Transformed(Box([4.5, 4.5, 4.5]), translation=[2.25, 2.25, 2.25])
    rng = np.random.default_rng(2)
    vertices = block.vertices * 1.5 + rng.normal(0.0, 0.1, block.vertices.shape)
    vertices[surface] = target.project(vertices[surface])
    _, normals = target.project_with_normals(vertices[surface])
    assert np.isnan(normals).any() and not np.isnan(normals).all()  # both paths are exercised
    elements = _elements(block, 1.5)
    moving = np.arange(block.n_vertices)
    inside = _Inside(target, block)
    problem = _Problem(
        elements, vertices, moving, surface, target.project, 1.5, 0.7, inside, target.project_with_normals
    )
    problem.eps = 0.3
    # Sliding variables a little outside, where P is smooth: on the flat faces I - n n^T is exact,
    # on the edges and corners (outward into their wedges) P is linear and finite differences are.
    y = vertices.copy()
    y[surface] += 0.01 * (vertices[surface] - 2.25) / np.linalg.norm(vertices[surface] - 2.25, axis=1)[:, None]
    z = y.ravel() / 1.5
    _, gradient = problem(z)
    assert foldover._ANALYTIC_DERIVATIVE and problem.rough.size  # the edges took finite differences
    for _ in range(3):
        direction = rng.normal(size=z.size)
        h = 1e-7
        numeric = (problem(z + h * direction)[0] - problem(z - h * direction)[0]) / (2 * h)
        assert gradient @ direction == pytest.approx(numeric, rel=1e-4)


def test_normals_and_finite_differences_untangle_to_the_same_map():
    from archcad_shapes.analytic import Sphere

    from archcad.mapping import foldover
    from archcad.target import Transformed

    block = cube_block(3, 3, 3)
    surface = boundary_vertices(block)
    target = Transformed(Sphere(2.6), translation=[1.5, 1.5, 1.5])
    vertices = block.vertices.copy()
    vertices[surface] = target.project(vertices[surface])
    results = []
    for normals in (True, False):
        foldover._ANALYTIC_DERIVATIVE = normals
        try:
            results.append(foldover_free(block, vertices, surface, target.project, inside=target))
        finally:
            foldover._ANALYTIC_DERIVATIVE = True
    for result in results:
        assert result.inverted == 0 and result.outside == 0
        np.testing.assert_allclose(result.vertices[surface], target.project(result.vertices[surface]), atol=1e-12)
    np.testing.assert_allclose(results[0].vertices, results[1].vertices, atol=1e-3)
