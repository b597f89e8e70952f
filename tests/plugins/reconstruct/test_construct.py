"""The constructive cacti: exact cycle counts, every constraint met, at every scale asked for."""

from __future__ import annotations

import time

import networkx as nx
import numpy as np
import pytest
from archcad_reconstruct.cactus import CactusProblem
from archcad_reconstruct.construct import _Builder, construct_cactus, list_squares
from cells import cube_block
from hypothesis import given, settings
from hypothesis import strategies as st
from reconstruct_problems import as_graph, problem_for

from archcad.context import Context
from archcad.errors import TopologyError
from archcad.kinds import TopologyProblem
from archcad.topology import check_graph, cycle_bound


def assert_feasible(template, problem: CactusProblem, cactus, k: int) -> None:
    graph = as_graph(template, cactus)
    full = template.graph()
    assert all(full.has_edge(u, v) for u, v in graph.edges)  # a subgraph of the adjacency graph
    required = np.flatnonzero(problem.required) if problem.strict else ()
    check = check_graph(full, graph, required)
    assert check.ok, check.violations
    assert check.u_bc == k == cactus.n_cycles
    assert nx.is_connected(graph)
    assert min(len(c) for c in nx.cycle_basis(graph)) >= 4


def test_the_squares_of_a_cube_graph():
    # 2 x 2 x 2 cubes: the cell graph is the 3-cube, whose 4-cycles are its 6 faces.
    squares = list_squares(problem_for(cube_block(2, 2, 2)))
    assert len(squares) == 6 == len({frozenset(s) for s in squares})
    pairs = {tuple(sorted(p)) for p in cube_block(2, 2, 2).cell_pairs.tolist()}
    for a, b, c, d in squares:
        assert {tuple(sorted(e)) for e in ((a, b), (b, c), (c, d), (d, a))} <= pairs


def test_a_merge_across_a_rung_makes_one_cycle_of_the_same_nodes():
    # Two squares side by side in a 2 x 4 x 1 block; the square between them is a rung.
    problem = problem_for(cube_block(4, 2, 1), keep_all=True)
    builder = _Builder(problem, np.random.default_rng(0), {}, list_squares(problem))
    builder.add_cycle([0, 1, 3, 2])
    builder.add_cycle([4, 5, 7, 6])
    assert builder.n_cycles() == 2
    assert builder.rung(2, 3, 4, 5) == -1
    builder.merge(2, 3, 4, 5)
    assert builder.n_cycles() == 1
    assert sorted(builder.cycle_nodes(0)) == list(range(8))
    # Splitting it again across the same rung gives the two squares back.
    assert builder.rung(2, 4, 3, 5) == 1
    builder.split(2, 4, 3, 5)
    assert sorted(sorted(builder.cycle_nodes(v)) for v in (0, 4)) == [[0, 1, 2, 3], [4, 5, 6, 7]]


@settings(max_examples=40, deadline=None)
@given(
    st.tuples(st.integers(2, 5), st.integers(2, 4), st.integers(1, 4)),
    st.floats(0.0, 1.0),
    st.integers(0, 2**32 - 1),
    st.booleans(),
    st.booleans(),
)
def test_whatever_is_built_meets_every_constraint_with_the_count_asked_for(dims, share, seed, keep_all, strict):
    template = cube_block(*dims)
    problem = problem_for(template, keep_all)
    if not strict:
        problem = CactusProblem(problem.n_nodes, problem.edges, problem.required, problem.allowed, strict=False)
    bound = cycle_bound(template)
    if bound < 1:
        return
    k = 1 + round(share * (bound - 1))
    built = construct_cactus(problem, k, np.random.default_rng(seed))
    if built.cactus is None:
        assert built.reason
        return
    assert_feasible(template, problem, built.cactus, k)


@pytest.mark.parametrize("n", [4, 6])
def test_every_count_up_to_80_percent_of_the_bound_is_built(n):
    template = cube_block(n, n, n)
    problem = problem_for(template)
    squares = list_squares(problem)
    bound = cycle_bound(template)
    for k in range(1, int(0.8 * bound) + 1):
        built = construct_cactus(problem, k, np.random.default_rng(k), squares=squares)
        assert built.cactus is not None, (k, built.reason)
        assert_feasible(template, problem, built.cactus, k)


def test_same_seed_same_cactus():
    problem = problem_for(cube_block(4, 4, 3))
    first = construct_cactus(problem, 9, np.random.default_rng(5))
    again = construct_cactus(problem, 9, np.random.default_rng(5))
    assert first.cactus == again.cactus is not None


def test_degree_caps_are_kept_by_the_bridges_and_hung_squares():
    template = cube_block(4, 4, 4)
    problem = problem_for(template)
    caps = {v: 2 for v in range(0, template.n_cells, 3)}
    for k in (3, 12, 18):
        built = construct_cactus(problem, k, np.random.default_rng(k), caps=caps)
        if built.cactus is None:
            continue
        graph = as_graph(template, built.cactus)
        assert all(graph.degree(v) <= 2 for v in caps if v in graph)


def strategy_graph(registry, name: str, template, n_bc: int):
    """The first graph a strategy's search yields (no modules), as its reconstruct gets it."""
    from archcad_reconstruct.cycles import CycleLists
    from archcad_reconstruct.problem import cactus_problem
    from archcad_reconstruct.search import Search

    from archcad.topology.modules import DofCache

    info = registry.get("topology", name)
    params = info.params(n_bc=n_bc, time_limit=60)
    context = Context(seed=3)
    problem = cactus_problem(template, params.keep)
    search = Search(
        TopologyProblem(template, 0.5, boundary_tubes=False),
        problem,
        params,
        rng=context.rng(name),
        progress=context.progress,
        start=time.perf_counter(),
        dof_cache=DofCache(),
        cycle_lists=CycleLists(),
    )
    return problem, next(iter(info.plugin._graphs(search)))


@pytest.mark.slow
@pytest.mark.parametrize("n", [6, 8])
@pytest.mark.parametrize("name", ["greedy", "ga"])
def test_the_search_reaches_25_50_and_80_percent_of_the_bound_on_large_blocks(registry, name, n):
    # #22 blocks of 216 and 512 cubes; every boundary cell kept.
    template = cube_block(n, n, n)
    bound = cycle_bound(template)
    for share in (0.25, 0.5, 0.8):
        k = int(share * bound)
        start = time.perf_counter()
        problem, cactus = strategy_graph(registry, name, template, k)
        assert time.perf_counter() - start < 60
        assert_feasible(template, problem, cactus, k)
        assert set(np.flatnonzero(template.boundary_cells).tolist()) <= set(cactus.nodes)


@pytest.mark.slow
def test_a_216_cell_design_gets_modules_at_half_the_bound(registry):
    template = cube_block(6, 6, 6)
    info = registry.get("topology", "greedy")
    k = cycle_bound(template) // 2
    result = info.plugin.reconstruct(
        TopologyProblem(template, 0.5, boundary_tubes=True), info.params(n_bc=k, time_limit=60), Context(seed=1)
    )
    check = check_graph(template.graph(), result.graph, np.flatnonzero(template.boundary_cells))
    assert check.ok and check.u_bc == k
    assert {m.cell for m in result.modules} == set(result.graph.nodes)


def test_an_n_bc_above_the_bound_is_refused_before_searching(registry):
    template = cube_block(8, 8, 8)
    info = registry.get("topology", "greedy")
    bound = cycle_bound(template)
    start = time.perf_counter()
    with pytest.raises(TopologyError, match=f"at most {bound} basic cycles"):
        info.plugin.reconstruct(
            TopologyProblem(template, 0.5, boundary_tubes=False), info.params(n_bc=bound + 1), Context(seed=1)
        )
    assert time.perf_counter() - start < 15  # refused up front: no search of 512 cells (a hang guard)


def test_the_memory_estimate_grows_with_the_square_of_the_cells():
    from archcad_reconstruct import problem as reconstruct_problem

    small, large = reconstruct_problem.memory_estimate_gb(1000), reconstruct_problem.memory_estimate_gb(2000)
    assert large - reconstruct_problem.BASE_GB == pytest.approx(4 * (small - reconstruct_problem.BASE_GB))


def test_a_design_too_large_for_the_machine_is_refused_before_searching(registry, monkeypatch):
    from archcad_reconstruct import problem as reconstruct_problem

    monkeypatch.setattr(reconstruct_problem, "available_memory_gb", lambda: 0.4)
    template = cube_block(8, 8, 8)
    info = registry.get("topology", "greedy")
    start = time.perf_counter()
    with pytest.raises(TopologyError, match=r"design of 512 cells needs about 0\.6 GB .* than the 0\.4 GB"):
        info.plugin.reconstruct(
            TopologyProblem(template, 0.5, boundary_tubes=False), info.params(n_bc=10), Context(seed=1)
        )
    assert time.perf_counter() - start < 15  # refused up front: no search of 512 cells (a hang guard)
    monkeypatch.setattr(reconstruct_problem, "available_memory_gb", lambda: None)  # unknown: nothing refused
    reconstruct_problem.check_memory(template, reconstruct_problem.cactus_problem(template, "boundary"))
