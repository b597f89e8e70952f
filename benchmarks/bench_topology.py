"""Topology reconstruction benchmark (Fig. 4 setting): success rate and time per design.

Templates #22 and #14 cut to at most 40 cells and mapped onto a sphere; for every
n_bc in 2..12 and 10 seeds, each strategy designs a graph with exactly n_bc basic
cycles, a mobile module per cell and the assembly's DOF. A design succeeds when
its graph meets S2-S6 with u_bc = n_bc. "Reachable" n_bc are those some run of
either strategy reached (and within the (n - 1)/3 bound).

Baseline, measured in the same run: unrepaired random edge subsets (each shared
face kept with probability 1/2, as a GA's first generation), checked with the same
constraint checker within the same time budget per design.

All designs share one memo (module mobility counts, listed cycles), as the designs
a sweep worker builds do.

    python benchmarks/bench_topology.py [--seeds 10] [--mapping ot] [--strategies greedy ga]

``--scaling`` instead times module selection and assembly alone (libraries for every
node of a cactus graph, then S7) on #22 blocks of 4^3 ... 10^3 cubes, unmapped
(congruent cells: one library per cell shape) and with every vertex jittered (no
two cells congruent: every library computed, the case of a mapped design), and
prints the fitted growth exponent of CPU seconds against cells (1: linear) and the
cost per cell. The jittered libraries are built batched (the default) and, as the
baseline measured in the same run, one by one (``batched=False``); the two must be
identical, and the ratio of their times is printed.

    python benchmarks/bench_topology.py --scaling [--sizes 4 6 8 10] [--sequential-cells 1000]

``--local-dofs`` checks the solely-connected rule with the kinematics core: for
every module of one cell of each kind of #1, #14 and #22 (mapped onto a sphere, so
the cells are irregular; up to 4096 face sets per cell), each half-tube's own
motions with the rest of the module held still (``tube_local_dofs``), tabulated by
how many cell edges the tube shares with the module's other tubes, and how many
modules each rule admits with and without such a local motion.

    python benchmarks/bench_topology.py --local-dofs
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import networkx as nx
import numpy as np

import archcad
from archcad.context import Context, Memo
from archcad.kinds import TopologyProblem
from archcad.structure import assemble
from archcad.topology import check_graph

TEMPLATES = {
    "22": {"number": 22, "repeat": [3, 3, 4], "edge": 10},
    "14": {"number": 14, "ball": {"radius": 17}, "edge": 10},
}


def mapped_template(params: dict, mapping: str):
    target = "target: {shape: sphere, params: {radius: 30}}\n" if mapping != "identity" else ""
    spec = (
        "version: 1\n"
        f"template: {{plugin: honeycomb, params: {params}}}\n"
        f"{target}mapping: {{plugin: {mapping}}}\nfabrication: null\n"
    ).replace("'", "")
    design = archcad.Pipeline.from_text(spec)
    return design.mapping.template, design.registry


def dof_of(structure) -> int:
    from archcad.kinematics import count_dof

    return count_dof(structure.vertices, structure.wall_vertices, structure.wall_offsets).n_dof


def design(registry, strategy: str, template, n_bc: int, seed: int, time_limit: float, memo: Memo):
    info = registry.get("topology", strategy)
    params = info.params(n_bc=n_bc, time_limit=time_limit)
    problem = TopologyProblem(template, 0.5, boundary_tubes=True)
    start = time.perf_counter()
    try:
        result = info.plugin.reconstruct(problem, params, Context(seed=seed, memo=memo))
    except archcad.ArchcadError:
        return False, time.perf_counter() - start, None
    structure = assemble(template, result.modules, 0.5)
    dof = dof_of(structure)
    elapsed = time.perf_counter() - start
    check = check_graph(template.graph(), result.graph, np.flatnonzero(template.boundary_cells))
    return check.ok and check.u_bc == n_bc, elapsed, dof


def baseline(template, n_bc: int, seed: int, budget: float) -> bool:
    """Random edge subsets checked by the same checker, for ``budget`` seconds."""
    rng = np.random.default_rng(seed)
    full = template.graph()
    edges = template.cell_pairs
    required = np.flatnonzero(template.boundary_cells)
    deadline = time.perf_counter() + budget
    while time.perf_counter() < deadline:
        keep = rng.random(len(edges)) < 0.5
        graph = nx.Graph(edges[keep].tolist())
        if (
            graph.number_of_nodes()
            and check_graph(full, graph, required).ok
            and (graph.number_of_edges() - graph.number_of_nodes() + 1 == n_bc)
        ):
            return True
    return False


def square_cactus(template, k: int) -> nx.Graph:
    """A cactus on a k x k x k block (k even): the 4-cycles of 2 x 2 squares in every layer,
    joined by one bridge per edge of a spanning tree of the squares (no triangle, every
    node on a cycle)."""
    from archcad.topology.cellgraph import connection_graph

    index = np.rint((template.cell_centres - template.cell_centres.min(axis=0)) / 10.0).astype(int)
    cell_at = {tuple(ijk): c for c, ijk in enumerate(index.tolist())}
    pair_id = {tuple(sorted(p)): e for e, p in enumerate(template.cell_pairs.tolist())}
    edges = []
    half = k // 2
    for i, j, z in np.ndindex(half, half, k):
        a, b, c, d = ((2 * i + x, 2 * j + y, z) for x, y in ((0, 0), (1, 0), (1, 1), (0, 1)))
        for u, v in ((a, b), (b, c), (c, d), (d, a)):
            edges.append(pair_id[tuple(sorted((cell_at[u], cell_at[v])))])
    squares = nx.Graph()
    squares.add_nodes_from(np.ndindex(half, half, k))
    for i, j, z in np.ndindex(half, half, k):
        for axis, limit in ((0, half), (1, half), (2, k)):
            step = [0, 0, 0]
            step[axis] = 1
            other = (i + step[0], j + step[1], z + step[2])
            if other[axis] < limit:
                squares.add_edge((i, j, z), other, axis=axis)
    for low, high in nx.bfs_tree(squares, (0, 0, 0)).edges:
        low, high = sorted((low, high))
        axis = squares.edges[low, high]["axis"]
        u = [2 * low[0], 2 * low[1], low[2]]
        v = [2 * high[0], 2 * high[1], high[2]]
        if axis < 2:
            u[axis] += 1  # the cells of the two squares that face each other
        edges.append(pair_id[tuple(sorted((cell_at[tuple(u)], cell_at[tuple(v)])))])
    return connection_graph(template, edges)


def scaling(sizes: list[int], jitter_cells: int, sequential_cells: int) -> None:
    """Seconds for module libraries + assembly against cells, and the fitted exponents."""
    from archcad.structure import Module
    from archcad.structure.template import Template
    from archcad.topology import DofCache, assemble_modules, check_graph, graph_libraries

    warm_up = TopologyProblem(
        archcad.Pipeline.from_text(
            "version: 1\ntemplate: {plugin: honeycomb, params: {number: 22, repeat: [1, 1, 1], edge: 10}}\n"
            "fabrication: null\n"
        ).mapping.template,
        0.5,
    )
    dof_of(assemble(warm_up.template, [Module(0, frozenset(warm_up.template.faces_of(0)))], 0.5))  # compile once
    print("module selection + assembly on #22 k^3 blocks, cactus of 2x2 squares (libraries of 4, budget 128);")
    print("CPU seconds of this process (BLAS limited to one thread); jittered: batched, then one by one")
    print(
        f"{'k':>3} {'cells':>6} {'u_bc':>5} {'unmapped s':>11} {'warm s':>8} {'jittered s':>11} "
        f"{'one by one s':>13} {'ratio':>6} {'identical':>9} {'N_bc ok':>8}"
    )
    rows = []
    nan = float("nan")
    for k in sizes:
        design = archcad.Pipeline.from_text(
            f"version: 1\ntemplate: {{plugin: honeycomb, params: {{number: 22, repeat: [{k}, {k}, {k}], edge: 10}}}}\n"
            "fabrication: null\n"
        )
        template = design.mapping.template
        graph = square_cactus(template, k)
        check = check_graph(template.graph(), graph, np.zeros(0, dtype=np.int64))
        assert check.ok, check.violations
        jitter = np.random.default_rng(k).uniform(-0.3, 0.3, template.vertices.shape)
        jittered = Template(
            template.vertices + jitter, template.face_vertices, template.face_offsets, template.cell_offsets
        )
        cold = DofCache()
        times = []
        n_bc_ok = True
        runs = [(template, cold, True), (template, cold, True)]  # the second finds every library in the cache
        if template.n_cells <= jitter_cells:
            runs.append((jittered, DofCache(), True))
            if template.n_cells <= sequential_cells:
                runs.append((jittered, DofCache(), False))
        found = []
        for t, cache, batched in runs:
            problem = TopologyProblem(t, 0.5, boundary_tubes=True)
            start = time.process_time()  # CPU time: steadier than wall time on a shared machine
            libraries = graph_libraries(problem, graph, size=4, budget=128, cache=cache, batched=batched)
            assembly = assemble_modules(t, graph, libraries)
            times.append(time.process_time() - start)
            n_bc_ok &= assembly.n_bc == check.u_bc
            found.append((libraries, assembly.modules))
        times += [nan] * (4 - len(times))
        identical = "yes" if len(found) < 4 else ("yes" if found[2] == found[3] else "NO")
        rows.append((template.n_cells, times))
        print(
            f"{k:>3} {template.n_cells:>6} {check.u_bc:>5} {times[0]:>11.3f} {times[1]:>8.3f} "
            f"{times[2]:>11.3f} {times[3]:>13.3f} {times[3] / times[2]:>6.2f} {identical:>9} "
            f"{'yes' if n_bc_ok else 'NO':>8}",
            flush=True,
        )
    columns = (
        ("unmapped (cold cache)", 0),
        ("unmapped (warm cache)", 1),
        ("jittered, batched", 2),
        ("jittered, one by one", 3),
    )
    for label, column in columns:
        timed = [(n, t[column]) for n, t in rows if not np.isnan(t[column])]
        if len(timed) < 2:
            continue
        slope = np.polyfit(np.log([n for n, _ in timed]), np.log([t for _, t in timed]), 1)[0]
        per_cell = 1e3 * timed[-1][1] / timed[-1][0]
        print(f"{label}: time ~ cells^{slope:.2f}; {per_cell:.2f} ms per cell at {timed[-1][0]} cells")
    ratios = [(n, t[3] / t[2]) for n, t in rows if not np.isnan(t[3])]
    if ratios:
        listed = ", ".join(f"{r:.2f} at {n}" for n, r in ratios)
        print(f"one by one / batched (same run): {listed}")


def local_dofs() -> None:
    """Tubes' own motions by shared cell edges, and what each admissibility rule keeps."""
    import itertools

    from archcad.structure import Module
    from archcad.topology.modules import ADMISSIBILITY, face_adjacency, tube_local_dofs

    cases = {
        "1": {"number": 1, "repeat": [2, 2, 2], "edge": 10},
        "14": TEMPLATES["14"],
        "22": TEMPLATES["22"],
    }
    by_shared: dict[int, list[int]] = {}
    templates = {}
    for label, params in cases.items():
        template, registry = mapped_template(params, "ot")
        templates[label] = template
        kinds: dict[str, int] = {}
        for c in np.argsort(template.boundary_cells, kind="stable").tolist():  # interior cells first
            kinds.setdefault(template.cell_kinds[c], c)
        for kind, cell in kinds.items():
            faces = list(template.faces_of(cell))
            adjacency = face_adjacency(template, cell)
            subsets = [frozenset(fs) for k in range(1, len(faces) + 1) for fs in itertools.combinations(faces, k)]
            for fs in subsets:
                structure = assemble(template, [Module(cell, fs)], 0.5)
                local = tube_local_dofs(structure)
                for f, count in zip(structure.tube_face.tolist(), local.tolist(), strict=True):
                    by_shared.setdefault(min(len(adjacency[f] & fs), 3), []).append(count)
            print(f"#{label} {kind}: cell {cell}, {len(faces)} faces, {len(subsets)} face sets")
    print("\nfree half-tubes of a module alone (every other module face set of one cell per kind):")
    print(f"{'shared edges':>12} {'tubes':>7} {'moving alone':>13} {'own motions (median/max)':>25}")
    for shared in sorted(by_shared):
        counts = np.array(by_shared[shared])
        moving = counts[counts > 0]
        label = f"{shared}+" if shared == 3 else str(shared)
        spread = f"{int(np.median(moving))}/{moving.max()}" if moving.size else "-"
        print(f"{label:>12} {counts.size:>7} {moving.size:>13} {spread:>25}")
    print("\nassemblies (greedy, modules: fewest_dof, n_bc 2..8, seeds 0..2): tubes that move alone")
    print(f"{'template':>8} {'rule':>15} {'designs':>8} {'tubes':>7} {'moving alone':>13} {'DOF range':>10}")
    info = registry.get("topology", "greedy")
    memo = Memo()
    for label, template in templates.items():
        for rule in ADMISSIBILITY:
            designs = tubes = moving = 0
            dofs = []
            for n_bc, seed in itertools.product(range(2, 9), range(3)):
                params = info.params(
                    n_bc=n_bc, admissibility=rule, modules="fewest_dof", time_limit=3, keep="boundary_first"
                )
                problem = TopologyProblem(template, 0.5, boundary_tubes=True)
                try:
                    result = info.plugin.reconstruct(problem, params, Context(seed=seed, memo=memo))
                except archcad.ArchcadError:
                    continue
                structure = assemble(template, result.modules, 0.5)
                local = tube_local_dofs(structure)
                designs += 1
                tubes += local.size
                moving += int((local > 0).sum())
                dofs.append(dof_of(structure))
            spread = f"{min(dofs)}..{max(dofs)}" if dofs else "-"
            print(f"{'#' + label:>8} {rule:>15} {designs:>8} {tubes:>7} {moving:>13} {spread:>10}", flush=True)


def main() -> None:
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):  # as the pipeline runs topology and kinematics
        if "--local-dofs" in sys.argv:
            local_dofs()
        elif "--scaling" in sys.argv:
            parser = argparse.ArgumentParser()
            parser.add_argument("--scaling", action="store_true")
            parser.add_argument("--sizes", nargs="+", type=int, default=[4, 6, 8, 10])
            parser.add_argument("--jitter-cells", type=int, default=1000, help="jittered blocks up to this size")
            parser.add_argument(
                "--sequential-cells", type=int, default=1000, help="one-by-one baseline up to this size"
            )
            args = parser.parse_args()
            scaling(args.sizes, args.jitter_cells, args.sequential_cells)
        else:
            run()


def run() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--mapping", default="ot", help="mapping plugin onto the sphere (identity: none)")
    parser.add_argument("--strategies", nargs="+", default=["greedy", "ga"])
    parser.add_argument("--time-limit", type=float, default=10.0, help="per design (s)")
    parser.add_argument("--baseline-budget", type=float, default=1.0, help="per design (s)")
    parser.add_argument("--templates", nargs="+", default=list(TEMPLATES), choices=list(TEMPLATES))
    parser.add_argument("--n-bc", nargs="+", type=int, default=list(range(2, 13)), help="counts to ask for")
    args = parser.parse_args()

    counts = ", ".join(map(str, args.n_bc))
    print(f"mapping: {args.mapping}, seeds: {args.seeds}, n_bc {counts}, strategies: {', '.join(args.strategies)}")
    memo = Memo()
    for label in args.templates:
        params = TEMPLATES[label]
        template, registry = mapped_template(params, args.mapping)
        bound = (template.n_cells - 1) // 3
        boundary = int(template.boundary_cells.sum())
        print(f"\ntemplate #{label}: {template.n_cells} cells ({boundary} boundary), bound {bound}")
        rows = {}
        for n_bc in args.n_bc:
            rows[n_bc] = {
                s: [design(registry, s, template, n_bc, seed, args.time_limit, memo) for seed in range(args.seeds)]
                for s in args.strategies
            }
            rows[n_bc]["baseline"] = [baseline(template, n_bc, seed, args.baseline_budget) for seed in range(3)]
        header = f"{'n_bc':>4} {'reach':>5} " + " ".join(
            f"{s + ' ok':>10} {s + ' med s':>11} {s + ' max s':>11}" for s in args.strategies
        )
        print(header + f" {'DOF range':>10} {'random ok':>9}")
        totals = {s: [0, 0] for s in args.strategies}
        for n_bc, row in rows.items():
            reachable = n_bc <= bound and any(ok for s in args.strategies for ok, _, _ in row[s])
            line = f"{n_bc:>4} {'yes' if reachable else 'no':>5} "
            dofs = [d for s in args.strategies for ok, _, d in row[s] if ok and d is not None]
            for s in args.strategies:
                ok = sum(r[0] for r in row[s])
                if reachable:
                    totals[s][0] += ok
                    totals[s][1] += len(row[s])
                times = [t for r in row[s] for t in [r[1]] if r[0]]
                median = f"{statistics.median(times):.3f}" if times else "-"
                longest = f"{max(times):.3f}" if times else "-"
                line += f"{ok:>7}/{len(row[s]):<2} {median:>11} {longest:>11} "
            dof_range = f"{min(dofs)}..{max(dofs)}" if dofs else "-"
            line += f"{dof_range:>10} {sum(row['baseline']):>6}/{len(row['baseline'])}"
            print(line)
        for s, (ok, n) in totals.items():
            rate = 100 * ok / n if n else float("nan")
            print(f"{s}: {ok}/{n} designs at reachable n_bc = {rate:.1f} % success")


if __name__ == "__main__":
    main()
