"""The DOF count against an independent formulation and across methods, on random assemblies and designs."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from kinematics_builders import cube_block, fully_connected, half_tube, perturbed, prism

import archcad
from archcad.errors import GeometryError
from archcad.kinematics import count_dof
from archcad.kinematics import dof as dof_module
from archcad.kinematics.dof import flex_space
from archcad.kinematics.linkage import Linkage
from archcad.kinematics.rank import NullSpace
from archcad.structure import Module, assemble


def rigid_body_dof(structure) -> int:
    """DOF with one rigid body (6 velocities) per wall and ball joints at shared vertices.

    A velocity field moves every wall rigidly, v(p) = v_w + omega_w x p; walls sharing a
    vertex must give it the same velocity (two shared vertices make a hinge). Independent
    of J_v, so it checks the vertex formulation.
    """
    vertices = np.asarray(structure.vertices, dtype=float)
    vertices = (vertices - vertices.mean(axis=0)) / np.abs(vertices).max()
    sizes = np.diff(structure.wall_offsets)
    wall_of = np.repeat(np.arange(sizes.size), sizes)
    rows = []
    for vertex in np.unique(structure.wall_vertices):
        walls = np.unique(wall_of[structure.wall_vertices == vertex])
        p = vertices[vertex]
        skew = np.array([[0, p[2], -p[1]], [-p[2], 0, p[0]], [p[1], -p[0], 0]])  # omega x p = skew @ omega
        for a, b in pairwise(walls):
            row = np.zeros((3, 6 * sizes.size))
            row[:, 6 * a : 6 * a + 3], row[:, 6 * a + 3 : 6 * a + 6] = np.eye(3), skew
            row[:, 6 * b : 6 * b + 3], row[:, 6 * b + 3 : 6 * b + 6] = -np.eye(3), -skew
            rows.append(row)
    matrix = np.vstack(rows) if rows else np.zeros((0, 6 * sizes.size))
    rank = np.linalg.matrix_rank(matrix, tol=1e-9)
    return 6 * sizes.size - rank - 6 * Linkage.from_structure(structure).n_parts


@pytest.mark.parametrize(
    "structure",
    [
        half_tube(prism(5), 0),
        fully_connected(cube_block()),
        fully_connected(perturbed(cube_block(), 0.05, 1)),
        fully_connected(cube_block((2, 1, 1))),
        fully_connected(cube_block((2, 2, 1))),
    ],
)
def test_vertex_and_rigid_body_formulations_agree(structure):
    assert count_dof(structure).n_dof == rigid_body_dof(structure)


@st.composite
def random_assembly(draw):
    template = cube_block((2, 2, 1))
    modules = []
    for cell in range(template.n_cells):
        faces = list(template.faces_of(cell))
        chosen = draw(st.sets(st.sampled_from(faces), min_size=1, max_size=len(faces)))
        modules.append(Module(cell, frozenset(chosen)))
    amplitude = draw(st.sampled_from([0.0, 0.03]))
    return perturbed(template, amplitude, draw(st.integers(0, 100))), modules


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_assembly())
def test_random_assemblies_get_the_same_count_from_every_method(case):
    template, modules = case
    try:
        structure = assemble(template, modules, 0.5)
    except GeometryError:  # e.g. an edge in three walls: not a structure
        return
    counts = counts_by_method(structure)
    assert len(set(counts.values())) == 1, counts
    assert counts["dense"] == rigid_body_dof(structure)


def counts_by_method(structure, methods=("dense", "sparse", "substructured")) -> dict[str, int]:
    """DOF from every method, each one answering by itself (no fallback to another)."""
    linkage = Linkage.from_structure(structure)
    counts = {}
    for method in methods:
        space = flex_space(linkage, method=method, basis=method != "dense")
        assert space.method == method or method == "sparse", (method, space.method)
        if method == "substructured":  # its flexes are checked on the whole J_v: clean, not borderline
            assert space.dropped < 1e-10, space.dropped
        counts[method] = space.nullity - 6 * linkage.n_parts
    return counts


@pytest.mark.parametrize(
    ("seed", "left_out"),
    [
        (40, {20}),  # gluing half-blocks once lost a rigid motion: 5 flexes from substructuring, 6 from the rest
        (98, set()),  # ... and here kept the sixth only by a factor 1.6 (glue mismatch 6e-8)
    ],
)
def test_perturbed_blocks_with_nearly_singular_halves_keep_every_flex(seed, left_out):
    """Half of each of these 2x2x1 blocks has a near-flex (singular value ~1e-6) that the other half removes.

    The flex basis of such a half is defined only to about rounding / 1e-6; an absolute threshold
    at every glue then dropped a true flex.
    """
    template = cube_block((2, 2, 1))
    modules = [Module(c, frozenset(set(template.faces_of(c)) - left_out)) for c in range(template.n_cells)]
    structure = assemble(perturbed(template, 0.03, seed), modules, 0.5)
    assert counts_by_method(structure) == {"dense": 0, "sparse": 0, "substructured": 0}


@pytest.fixture(scope="module")
def block_64():
    return cube_block((4, 4, 4))


@pytest.mark.parametrize("amplitude", [1e-2, 1e-3])
def test_an_irregular_64_cell_block_is_counted_by_substructuring_like_the_sparse_method(block_64, amplitude):
    """2,688 coordinates: the default method is substructuring. Irregular as after a mapping.

    Gluing flexes with the global threshold at every level lost 3 flexes here at 1e-3 (n_dof = -3).
    """
    linkage = Linkage.from_structure(fully_connected(perturbed(block_64, amplitude, 0)))
    assert linkage.n_coordinates > dof_module.SPARSE_LIMIT
    result = count_dof(fully_connected(perturbed(block_64, amplitude, 0)))
    sparse = flex_space(linkage, method="sparse", basis=False)
    assert result.method == "substructured"
    assert result.n_dof == sparse.nullity - 6 == 0
    assert not result.ambiguous and result.dropped < 1e-12


GREEDY_DESIGN = """
version: 1
name: greedy-design
template: {plugin: honeycomb, params: {number: 22, repeat: [3, 3, 4]}}
topology: {strategy: greedy, params: {n_bc: 5}}
fabrication: null
"""


@pytest.fixture(scope="module")
def greedy_design():
    design = archcad.Pipeline.from_text(GREEDY_DESIGN)
    return design.mapping.template, design.topology.modules, design.spec.structure.shrink


@pytest.mark.parametrize(
    ("amplitude", "seed"),
    [(0.0, 0), pytest.param(0.01, 1, marks=pytest.mark.slow), (0.03, 2), pytest.param(0.1, 3, marks=pytest.mark.slow)],
)
def test_a_greedy_topology_design_gets_the_same_count_from_every_method(greedy_design, amplitude, seed):
    """A 36-cell design of the greedy strategy (cactus graph, 5 basic cycles) and perturbed copies."""
    template, modules, shrink = greedy_design
    structure = assemble(perturbed(template, amplitude, seed), modules, shrink)
    assert len(modules) == 36 and structure.n_walls > 150
    counts = counts_by_method(structure)
    assert len(set(counts.values())) == 1, counts
    if amplitude == 0.0:
        assert counts["dense"] == rigid_body_dof(structure)
    else:  # irregularity never adds freedom
        regular = count_dof(assemble(template, modules, shrink)).n_dof
        assert counts["dense"] <= regular


def test_a_substructured_count_below_the_rigid_motions_is_not_trusted(monkeypatch):
    linkage = Linkage.from_structure(fully_connected(cube_block((2, 1, 1))))

    def too_few(*args, **kwargs):
        return NullSpace(linkage.n_coordinates - 5, 5, None, np.zeros(5), 1.0, 0.0, 1e-7, 100.0, "substructured")

    monkeypatch.setattr(dof_module, "substructured_null_space", too_few)
    space = flex_space(linkage, method="substructured", basis=False)
    assert space.method != "substructured"
    assert space.nullity == flex_space(linkage, method="dense", basis=False).nullity
