"""Batched module libraries: the same libraries, counts and cache statistics as one by one."""

from __future__ import annotations

import functools

import networkx as nx
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

import archcad
from archcad.kinds import TopologyProblem
from archcad.kinematics import count_dof
from archcad.kinematics.batched import stacked_nullities
from archcad.structure import Module, assemble
from archcad.topology.cellgraph import connection_graph
from archcad.topology.modules import DofCache, graph_libraries, module_dof, module_library

TEMPLATES = {
    "1": "{number: 1, repeat: [2, 2, 1], edge: 10}",
    "14": "{number: 14, repeat: [2, 2, 1], edge: 10}",
    "22": "{number: 22, repeat: [3, 3, 2], edge: 10}",
}


@functools.cache
def honeycomb(label: str):
    spec = f"version: 1\ntemplate: {{plugin: honeycomb, params: {TEMPLATES[label]}}}\nfabrication: null\n"
    return archcad.Pipeline.from_text(spec).mapping.template


def jittered(label: str, seed: int, amplitude: float):
    """The template with every vertex moved by up to ``amplitude`` edge lengths (no two cells congruent)."""
    template = honeycomb(label)
    rng = np.random.default_rng(seed)
    return template.with_vertices(
        template.vertices + rng.uniform(-10 * amplitude, 10 * amplitude, template.vertices.shape)
    )


def random_graph(template, seed: int) -> nx.Graph:
    """A spanning tree of the cells plus a few more shared faces (nodes of degree 1 to 4 or so)."""
    rng = np.random.default_rng(seed)
    full = nx.Graph()
    for e, (u, v) in enumerate(template.cell_pairs.tolist()):
        full.add_edge(u, v, id=e, weight=rng.random())
    tree = nx.minimum_spanning_tree(full)
    edges = [data["id"] for _, _, data in tree.edges(data=True)]
    others = sorted(set(range(len(template.cell_pairs))) - set(edges))
    edges += rng.choice(others, size=min(len(others), template.n_cells // 4), replace=False).tolist()
    return connection_graph(template, edges)


def both(problem, graph, **kwargs):
    """graph_libraries batched and one by one, each with its own cache."""
    out = []
    for batched in (True, False):
        cache = DofCache()
        libraries = graph_libraries(problem, graph, cache=cache, batched=batched, **kwargs)
        out.append((libraries, cache))
    return out


def assert_same(batched, sequential):
    (libraries, cache), (expected, expected_cache) = batched, sequential
    assert libraries == expected  # modules, dofs, candidates examined, exhaustive
    assert cache.counts == expected_cache.counts
    stats = ("hits", "misses", "library_hits", "library_misses")
    assert [getattr(cache, s) for s in stats] == [getattr(expected_cache, s) for s in stats]


@pytest.mark.parametrize("label", sorted(TEMPLATES))
@pytest.mark.parametrize("rule", ["free_two_edges", pytest.param("any", marks=pytest.mark.slow)])
def test_batched_libraries_are_the_sequential_ones_on_jittered_cells(label, rule):
    template = jittered(label, seed=1, amplitude=0.03)
    problem = TopologyProblem(template, 0.5, boundary_tubes=True)
    batched, sequential = both(problem, random_graph(template, 0), size=3, budget=32, admissibility=rule)
    assert_same(batched, sequential)
    libraries = batched[0]
    assert any(lib.modules for lib in libraries.values())
    for lib in list(libraries.values())[:4]:  # and each count is the core's
        for module, dof in zip(lib.modules, lib.dofs, strict=True):
            assert dof == count_dof(assemble(template, [module], 0.5)).n_dof


JITTERS = {
    "label": st.sampled_from(sorted(TEMPLATES)),
    "seed": st.integers(0, 2**16),
    "amplitude": st.sampled_from([0.0, 1e-9, 1e-4, 0.01, 0.05, 0.1, 0.2]),
    "size": st.integers(1, 6),
}


def batched_equals_sequential(label, seed, amplitude, size):
    template = jittered(label, seed, amplitude)
    problem = TopologyProblem(template, 0.5, boundary_tubes=seed % 2 == 0)
    assert_same(*both(problem, random_graph(template, seed), size=size, budget=32))


@settings(max_examples=4, deadline=None)
@given(**JITTERS)
def test_batched_equals_sequential_for_any_jitter(label, seed, amplitude, size):
    batched_equals_sequential(label, seed, amplitude, size)


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(**JITTERS)
def test_batched_equals_sequential_for_many_jitters(label, seed, amplitude, size):
    batched_equals_sequential(label, seed, amplitude, size)


def test_unmapped_blocks_reuse_libraries_as_before():
    template = honeycomb("22")
    problem = TopologyProblem(template, 0.5, boundary_tubes=True)
    batched, sequential = both(problem, random_graph(template, 3), size=4, budget=64)
    assert_same(batched, sequential)
    assert batched[1].library_hits > 0  # congruent cells share a library


def test_every_count_goes_to_count_dof_when_no_decision_is_clear(monkeypatch):
    import archcad.kinematics.batched as batched_module

    def unclear(matrices, tol=1e-7, band=100.0):
        return np.full(len(matrices), -1), np.zeros(len(matrices), dtype=bool)

    template = jittered("14", seed=5, amplitude=0.05)
    problem = TopologyProblem(template, 0.5, boundary_tubes=True)
    graph = random_graph(template, 5)
    sequential = both(problem, graph, size=3, budget=32)[1]
    monkeypatch.setattr(batched_module, "stacked_nullities", unclear)
    cache = DofCache()
    assert graph_libraries(problem, graph, size=3, budget=32, cache=cache) == sequential[0]
    assert cache.counts == sequential[1].counts


def test_modules_above_the_dense_limit_are_counted_alone(monkeypatch):
    import archcad.kinematics.rank as rank

    template = jittered("1", seed=2, amplitude=0.05)
    cell = int(np.argmax(np.diff(template.cell_offsets)))  # an octahedron
    expected = module_library(template, cell, frozenset(), 0.5, module_dof, size=64, budget=256, batched=False)
    monkeypatch.setattr(rank, "DENSE_LIMIT", 40)  # most modules of the cell now go to count_dof
    library = module_library(template, cell, frozenset(), 0.5, module_dof, size=64, budget=256)
    assert library == expected and len(library.modules) > 8


def test_another_counter_is_called_as_often_as_one_by_one():
    template = jittered("22", seed=4, amplitude=0.05)
    problem = TopologyProblem(template, 0.5, boundary_tubes=True)
    graph = random_graph(template, 4)
    calls = {True: 0, False: 0}
    results = {}
    for batched in (True, False):

        def counter(structure, batched=batched):
            calls[batched] += 1
            return module_dof(structure) - 1  # a stricter count: some candidates are refused

        results[batched] = graph_libraries(problem, graph, size=3, budget=32, counter=counter, batched=batched)
    assert results[True] == results[False]
    assert calls[True] == calls[False] > 0


def test_a_library_can_be_empty_and_bad_requests_are_refused():
    template = jittered("22", seed=6, amplitude=0.05)
    everything = frozenset(template.faces_of(0))
    for batched in (True, False):
        rigid = module_library(template, 0, everything, 0.5, lambda s: 0, batched=batched)
        assert rigid.modules == () and rigid.candidates == 1
        with pytest.raises(ValueError, match="are not faces of cell 1"):
            module_library(template, 1, everything, 0.5, module_dof, batched=batched)
        with pytest.raises(ValueError, match="admissibility must be one of"):
            module_library(template, 0, frozenset(), 0.5, module_dof, admissibility="no", batched=batched)  # type: ignore[arg-type]


def _svd_nullity(matrix, tol=1e-7):
    sigma = scipy.linalg.svdvals(matrix)
    return matrix.shape[1] - int((sigma > tol).sum())


@settings(max_examples=30, deadline=None)
@given(
    rank=st.integers(0, 12),
    shape=st.tuples(st.integers(1, 14), st.integers(1, 14)),
    seed=st.integers(0, 2**16),
)
def test_stacked_nullities_follow_the_dense_rule(rank, shape, seed):
    m, n = shape
    rank = min(rank, m, n)
    rng = np.random.default_rng(seed)
    stack = np.stack([rng.standard_normal((m, rank)) @ rng.standard_normal((rank, n)) for _ in range(5)])
    nullity, clear = stacked_nullities(stack)
    assert nullity.tolist() == [_svd_nullity(a) for a in stack]
    assert np.all(nullity[clear] == n - rank)


def test_a_singular_value_near_the_threshold_is_not_clear():
    u, _ = np.linalg.qr(np.random.default_rng(0).standard_normal((6, 6)))
    matrices = np.stack([u @ np.diag([1, 1, 1, 1, s, 0]) @ u.T for s in (1e-3, 1e-6, 1e-7, 1e-8, 1e-11)])
    nullity, clear = stacked_nullities(matrices)
    assert nullity.tolist() == [1, 1, 2, 2, 2]
    assert clear.tolist() == [True, False, False, False, True]
    broken = matrices.copy()
    broken[0, 0, 0] = np.nan
    assert stacked_nullities(broken)[1].tolist() == [False, False, False, False, True]
    with pytest.raises(ValueError, match=r"\(B, m, n\) stack"):
        stacked_nullities(matrices[0])


def test_a_module_count_is_the_core_count():
    template = jittered("1", seed=8, amplitude=0.1)
    module = Module(0, frozenset(list(template.faces_of(0))[:3]))
    library = module_library(template, 0, module.faces, 0.5, module_dof, size=1, budget=1, admissibility="any")
    assert library.dofs == (count_dof(assemble(template, [module], 0.5)).n_dof,)


@pytest.mark.parametrize("label", sorted(TEMPLATES))
def test_a_module_matrix_has_the_singular_values_of_count_dofs_matrix(label):
    from archcad.kinematics import Linkage
    from archcad.topology.modules import _full_modules

    template = jittered(label, seed=9, amplitude=0.1)
    cells = list(range(min(template.n_cells, 8)))
    fulls = _full_modules(template, cells, 0.5)
    rng = np.random.default_rng(9)
    for cell in cells:
        faces = list(template.faces_of(cell))
        for _ in range(4):
            chosen = frozenset(f for f in faces if rng.random() < 0.5) or frozenset(faces[:1])
            matrix, parts = fulls[cell].system(chosen)
            structure = assemble(template, [Module(cell, chosen)], 0.5)
            linkage = Linkage.from_arrays(structure.vertices, structure.wall_vertices, structure.wall_offsets)
            rows, cols, values = linkage.constraints.jacobian_entries(linkage.reference)
            expected = np.zeros((linkage.constraints.n_rows, linkage.n_coordinates))
            expected[rows, cols] = values
            assert matrix.shape == expected.shape and parts == linkage.n_parts
            np.testing.assert_allclose(
                scipy.linalg.svdvals(matrix), scipy.linalg.svdvals(expected), rtol=1e-9, atol=1e-12
            )
