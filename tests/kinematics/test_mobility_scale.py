"""Finite versus infinitesimal at scale: exact corrections, counts by inertia, unions that add up."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from kinematics_builders import cube_block, flat_vertex, fully_connected, half_tube, prism

from archcad.kinematics import analyse
from archcad.kinematics.dof import flex_space
from archcad.kinematics.independent import independent_hinges
from archcad.kinematics.linkage import Linkage
from archcad.kinematics.rank import gram_inertia_nullity, null_space
from archcad.kinematics.settings import KinematicsSettings
from archcad.kinematics.simulation import MinimumNormSolver, follow
from archcad.tolerances import RANK_TOL

DEGREE_3 = [2 * np.pi / 3] * 3  # 1 DOF, infinitesimal
DEGREE_4 = [1.2, 1.7, 1.5, 2 * np.pi - 4.4]  # 2 DOF: 1 finite + 1 infinitesimal
DEGREE_5 = [1.0, 1.3, 1.1, 1.2, 2 * np.pi - 4.6]  # 3 DOF: 2 finite + 1 infinitesimal


def matrix_with(sigma: np.ndarray, rows: int, seed: int) -> np.ndarray:
    """A (rows, len(sigma)) matrix with singular values ``sigma``."""
    rng = np.random.default_rng(seed)
    u = np.linalg.qr(rng.standard_normal((rows, sigma.size)))[0]
    v = np.linalg.qr(rng.standard_normal((sigma.size, sigma.size)))[0]
    matrix: np.ndarray = u @ np.diag(sigma) @ v.T
    return matrix


def test_exact_solves_are_minimum_norm_where_the_shift_damps():
    # singular values 3e-6 and 1e-6 lie below sqrt(GRAM_SHIFT x mean diagonal) ~ 1e-5: the
    # plain shifted solve shrinks those components (Newton then stalls at scale)
    sigma = np.concatenate([np.linspace(2.0, 0.5, 36), [3e-6, 1e-6], np.zeros(2)])
    matrix = matrix_with(sigma, 50, seed=1)
    rhs = matrix @ np.random.default_rng(2).standard_normal(sigma.size)
    exact = np.linalg.pinv(matrix, rcond=1e-12) @ rhs
    solvers = {}
    for flag in (False, True):
        solvers[flag] = MinimumNormSolver(exact=flag)
        solvers[flag].factorise(sp.csr_matrix(matrix))
    plain, refined = solvers[False].solve(rhs), solvers[True].solve(rhs)
    misfit = {name: np.linalg.norm(matrix @ dx - rhs) for name, dx in (("plain", plain), ("refined", refined))}
    # (cond 2e6: normal equations resolve the misfit to about 1e-9 of the right-hand side)
    assert misfit["plain"] > 1e-6 and misfit["refined"] < 1e-3 * misfit["plain"]
    # the solution itself is as accurate as normal equations allow (cond^2 x rounding ~ 4e-4)
    assert np.linalg.norm(plain - exact) > 0.1 * np.linalg.norm(exact)
    assert np.linalg.norm(refined - exact) < 1e-3 * np.linalg.norm(exact)


@settings(max_examples=25, deadline=None)
@given(
    st.integers(min_value=0, max_value=8),
    st.integers(min_value=4, max_value=30),
    st.integers(min_value=0, max_value=10**6),
)
def test_inertia_counts_the_singular_values_below_the_threshold(nullity, kept, seed):
    rng = np.random.default_rng(seed)
    # kept values spread over 1e-5 .. 3, dropped ones 1e-15 .. 1e-10: at least 100x from 1e-7
    sigma = np.concatenate([10.0 ** rng.uniform(-5, 0.5, kept), 10.0 ** rng.uniform(-15, -10, nullity)])
    matrix = matrix_with(sigma, kept + nullity + 5, seed)
    assert gram_inertia_nullity(sp.csr_matrix(matrix), RANK_TOL) == nullity
    assert null_space(matrix, RANK_TOL, basis=False).nullity == nullity


def test_inertia_agrees_with_the_flex_space_on_blocks():
    for structure in (fully_connected(cube_block((2, 2, 2))), fully_connected(cube_block((3, 2, 2)))):
        linkage = Linkage.from_structure(structure)
        J = linkage.constraint_jacobian(linkage.reference)
        assert gram_inertia_nullity(J, RANK_TOL) == flex_space(linkage, basis=False).nullity


def union(structures: list[SimpleNamespace], gap: float = 5.0) -> SimpleNamespace:
    """The disjoint union of duck-typed structures, each shifted along x."""
    vertices, walls, offsets, hinge_walls, hinge_vertices = [], [], [0], [], []
    n_vertices = n_walls = 0
    for index, part in enumerate(structures):
        vertices.append(np.asarray(part.vertices, dtype=float) + np.array([index * gap, 0.0, 0.0]))
        walls.append(np.asarray(part.wall_vertices) + n_vertices)
        offsets.extend((np.asarray(part.wall_offsets)[1:] + offsets[-1]).tolist())
        hinge_walls.append(np.asarray(part.hinge_walls) + n_walls)
        hinge_vertices.append(np.asarray(part.hinge_vertices) + n_vertices)
        n_vertices += len(part.vertices)
        n_walls += len(part.wall_offsets) - 1
    return SimpleNamespace(
        vertices=np.vstack(vertices),
        wall_vertices=np.concatenate(walls),
        wall_offsets=np.asarray(offsets),
        hinge_walls=np.vstack(hinge_walls),
        hinge_vertices=np.vstack(hinge_vertices),
    )


def as_namespace(structure) -> SimpleNamespace:
    names = ("vertices", "wall_vertices", "wall_offsets", "hinge_walls", "hinge_vertices")
    return SimpleNamespace(**{name: np.asarray(getattr(structure, name)) for name in names})


def test_the_split_of_a_disjoint_union_is_the_sum_of_its_parts():
    # one path through every part at once would count the degree-3 vertex, held flat, as
    # finite; part by part the splits add up
    parts = [flat_vertex(DEGREE_3), flat_vertex(DEGREE_4), flat_vertex(DEGREE_5)] * 4
    parts += [as_namespace(half_tube(prism(6), 0)), as_namespace(half_tube(prism(3), 0))] * 2
    result = analyse(union(parts), KinematicsSettings())
    total, finite = 4 * (1 + 2 + 3) + 2 * (3 + 0), 4 * (0 + 1 + 2) + 2 * 3
    assert result.dof.n_parts == len(parts)
    assert (result.n_dof, result.dof_finite, result.dof_infinitesimal) == (total, finite, total - finite)
    assert result.mobility is not None and result.mobility.parts == len(parts) - 2  # the prisms are rigid


def test_many_copies_of_the_extruded_cube_move_finitely():
    copies = [as_namespace(fully_connected(cube_block()))] * 6
    result = analyse(union(copies, gap=40.0), KinematicsSettings())
    assert (result.n_dof, result.dof_finite, result.dof_infinitesimal) == (18, 18, 0)
    assert result.mobility is not None and result.mobility.conclusive


@pytest.mark.slow
def test_a_reconstructed_216_cell_design_moves_finitely():
    """A 6^3 block on a sphere with greedy topology: before exact corrections every path stalled."""
    import archcad

    spec = (
        "version: 1\nname: scale\nseed: 1\n"
        "template: {plugin: honeycomb, params: {number: 22, repeat: [6, 6, 6], edge: 10}}\n"
        "target: {shape: sphere, params: {radius: 36}}\n"
        "mapping: {plugin: harmonic}\n"
        "structure: {shrink: 0.5, boundary_tubes: true}\n"
        "topology: {strategy: greedy, params: {n_bc: 53}}\n"
        "kinematics: {independent_angles: false}\nfabrication: null\n"
    )
    result = archcad.Pipeline.from_text(spec).kinematics
    assert result is not None and result.n_dof > 100
    assert result.mobility is not None and result.mobility.conclusive
    assert (result.dof_finite, result.dof_infinitesimal) == (result.n_dof, 0)


def test_exact_solves_follow_the_same_trajectory():
    linkage = Linkage.from_structure(fully_connected(cube_block((2, 2, 1))))
    space = flex_space(linkage)
    hinges = independent_hinges(linkage.angle_jacobian(linkage.reference), space.basis, RANK_TOL).hinges
    direction = np.zeros(hinges.size)
    direction[0] = 1.0
    runs = [
        follow(
            linkage,
            linkage.reference,
            hinges,
            direction,
            step=0.02,
            max_steps=10,
            residual_tol=1e-9,
            frames=11,
            exact=e,
        )
        for e in (False, True)
    ]
    assert runs[0].steps == runs[1].steps == 10
    np.testing.assert_allclose(runs[1].angles, runs[0].angles, atol=1e-7)
    assert runs[1].max_residual <= 1e-9


def test_a_vertex_whose_paths_never_converge_is_reported_inconclusive():
    result = analyse(flat_vertex(DEGREE_3), KinematicsSettings())
    assert result.mobility is not None
    assert (result.dof_finite, result.dof_infinitesimal, result.mobility.conclusive) == (0, 1, False)
    result = analyse(flat_vertex(DEGREE_4), KinematicsSettings())
    assert result.mobility is not None and result.mobility.conclusive
