"""Module libraries: the admissible modules of one node (SI Section 1.3, docs/topology.md).

A module of cell i is the shrunken cell with half-tubes on a subset of its faces.
It is admissible for node i when it

- contains the faces of every graph edge at i (its connectivity),
- has no solely connected half-tube (SI Fig. 3d.5, "leading to local DOFs"). Under
  the default rule ``free_two_edges`` a free half-tube (on a face that is not one of
  the node's connections) shares at least two cell edges with the module's other
  half-tubes - held by a single edge it swings about it - and a connecting tube, held
  by the neighbour at its other end, at least one; ``two_edges`` asks two of every
  half-tube (no tetrahedron then has a mobile module), ``one_edge`` one, ``any``
  nothing, and
- is mobile on its own: n_DOF > 0 by the kinematics core.

Candidates are enumerated smallest first (fewest extra faces: fewest chances of a
secondary connection), exhaustively when the cell has few optional faces and by
sampling within a budget otherwise (a truncated cuboctahedron has 26 faces); the
sample is seeded by the cell's shape, so a library is a function of the cell's
shape and its face sets alone.

Mobility counts and whole libraries are cached under a *shape key* of the cell
(:func:`cell_shape_keys`): its centre, corners and half-tube ends up to a rigid
motion, a reflection and a scale. Congruent cells - the cells of an unmapped block,
and the cells of the same template in every design of a sweep - share them, so
building the libraries of a graph costs time linear in its number of cells.
:func:`graph_libraries` gives the library of every node of a graph.

In a mapped design no two cells are congruent and every library is computed. The
libraries are then built together (``batched``, the default): the candidate walks
advance side by side, each module's J_v is cut from its cell's full module (every
half-tube) and the ranks of equally shaped J_v are decided by one stacked SVD with
``count_dof``'s dense rule, a decision that is not clear-cut being recounted by
``count_dof`` itself; the libraries, counts and cache statistics are those of the
walks one by one (``batched=False``).
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np

from archcad.structure.model import Module, Structure
from archcad.structure.template import Template
from archcad.structure.tubes import assemble

if TYPE_CHECKING:
    import networkx as nx

    from archcad.kinds import TopologyProblem

__all__ = [
    "ADMISSIBILITY",
    "Admissibility",
    "DofCache",
    "ModuleLibrary",
    "cell_shape_keys",
    "face_adjacency",
    "graph_libraries",
    "module_dof",
    "module_library",
    "solely_connected",
    "tube_local_dofs",
]

DofCounter = Callable[[Structure], int]

Admissibility = Literal["free_two_edges", "two_edges", "one_edge", "any"]
"""How many cell edges a half-tube must share with the module's other half-tubes."""
ADMISSIBILITY: tuple[Admissibility, ...] = get_args(Admissibility)
SHARED_EDGES: dict[str, tuple[int, int]] = {
    "free_two_edges": (1, 2),
    "two_edges": (2, 2),
    "one_edge": (1, 1),
    "any": (0, 0),
}
"""Rule -> cell edges asked of a connecting half-tube and of a free one."""

KEY_DECIMALS = 7
"""Shape keys round the scaled distances to this many decimals (congruent cells of a
mapped template agree far better; a near miss only costs a recount)."""


@dataclass
class DofCache:
    """Mobility counts and libraries keyed by cell shape (shared across nodes and designs).

    ``counts`` maps (shape key, local face ids) to the module's n_DOF; ``libraries``
    maps a library request (shape key, required and optional local faces, size,
    budget, rule) to its modules in local face ids. Local face ``k`` of a cell is
    ``template.faces_of(cell)[k]``.
    """

    counts: dict[tuple[str, tuple[int, ...]], int] = field(default_factory=dict)
    libraries: dict[tuple[object, ...], _LocalLibrary] = field(default_factory=dict)
    hits: int = 0
    misses: int = 0
    library_hits: int = 0
    library_misses: int = 0

    def dof(
        self,
        template: Template,
        module: Module,
        shrink: float,
        counter: DofCounter,
        key: str | None = None,
    ) -> int:
        """n_DOF of ``module`` alone, from the cache when a congruent module was counted before."""
        if key is None:
            key = cell_shape_keys(template, [module.cell], shrink)[0]
        first = template.cell_offsets[module.cell]
        local = (key, tuple(sorted(f - int(first) for f in module.faces)))
        if local in self.counts:
            self.hits += 1
            return self.counts[local]
        self.misses += 1
        count = counter(assemble(template, [module], shrink))
        self.counts[local] = count
        return count


@dataclass(frozen=True)
class _LocalLibrary:
    """A library in local face ids (what the cache keeps)."""

    modules: tuple[tuple[int, ...], ...]
    dofs: tuple[int, ...]
    candidates: int
    exhaustive: bool


@dataclass(frozen=True)
class ModuleLibrary:
    """Admissible modules of one node and what it took to find them."""

    cell: int
    required: frozenset[int]
    modules: tuple[Module, ...]
    dofs: tuple[int, ...]
    candidates: int
    """Candidates examined (admissible or not)."""
    exhaustive: bool
    """Whether every superset of the required faces was examined."""


def module_dof(structure: Structure) -> int:
    """n_DOF of ``structure`` by the kinematics core (the mobility count of a module alone)."""
    from archcad.kinematics import count_dof

    return count_dof(structure.vertices, structure.wall_vertices, structure.wall_offsets).n_dof


def cell_shape_keys(template: Template, cells: Sequence[int], shrink: float) -> list[str]:
    """A key per cell, equal for cells whose modules are congruent face by face.

    The key hashes the shrink ratio, the cell's faces in local vertex ids, and the
    pairwise distances (divided by the largest) between its centre, its corners and
    the centre translated by each face's half-tube shift: these points fix every
    module of the cell up to a rigid motion, a reflection and a scale, none of which
    changes a mobility count. Local ids follow the template's own order (faces of the
    cell, vertices in order of appearance), so the translated cells of a block agree.
    """
    from archcad.structure.tubes import _half_translation

    cells = [int(c) for c in cells]
    if not cells:
        return []
    first = template.cell_offsets[cells]
    last = template.cell_offsets[np.asarray(cells) + 1]
    faces = np.concatenate([np.arange(a, b) for a, b in zip(first.tolist(), last.tolist(), strict=True)])
    shifts = _half_translation(template, faces, 1.0)
    keys = []
    start = 0
    for cell, a, b in zip(cells, first.tolist(), last.tolist(), strict=True):
        n_faces = b - a
        corners = template.face_vertices[template.face_offsets[a] : template.face_offsets[b]]
        ids, first_seen, local = np.unique(corners, return_index=True, return_inverse=True)
        order = np.argsort(first_seen)  # local ids in order of appearance
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        centre = template.cell_centres[cell]
        points = np.vstack([centre, template.vertices[ids[order]], centre + shifts[start : start + n_faces]])
        start += n_faces
        distances = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
        scaled = np.round(distances / distances.max(), KEY_DECIMALS) + 0.0  # no negative zeros
        digest = hashlib.blake2b(digest_size=16)
        digest.update(np.float64(shrink).tobytes())
        digest.update(np.diff(template.face_offsets[a : b + 1]).tobytes())
        digest.update(rank[local.ravel()].astype(np.int64).tobytes())
        digest.update(scaled.tobytes())
        keys.append(digest.hexdigest())
    return keys


def face_adjacency(template: Template, cell: int) -> dict[int, set[int]]:
    """Faces of ``cell`` that share a cell edge (two consecutive corners) with each face."""
    faces = list(template.faces_of(cell))
    edges = {f: _edges(template.face(f)) for f in faces}
    return {f: {g for g in faces if g != f and edges[f] & edges[g]} for f in faces}


def _edges(corners: np.ndarray) -> set[tuple[int, int]]:
    ring = corners.tolist()
    return {(min(u, v), max(u, v)) for u, v in zip(ring, ring[1:] + ring[:1], strict=True)}


def solely_connected(
    faces: frozenset[int],
    adjacency: dict[int, set[int]],
    admissibility: Admissibility = "free_two_edges",
    connections: frozenset[int] = frozenset(),
) -> list[int]:
    """Faces of a module sharing fewer cell edges with its other faces than the rule asks.

    ``connections`` are the faces of the node's graph edges (tubes held at both
    ends). ``free_two_edges``: fewer than one for a connection, two for a free
    half-tube; ``two_edges``: fewer than two; ``one_edge``: none; ``any``: never.
    """
    connecting, free = SHARED_EDGES[admissibility]
    return sorted(f for f in faces if len(adjacency[f] & faces) < (connecting if f in connections else free))


def tube_local_dofs(structure: Structure) -> np.ndarray:
    """(n_tubes,) int: motions of each tube alone, every wall of the other tubes held still.

    The flexes of the tube's walls with the vertices it shares with other walls
    fixed: the null space of the tube's rows of J_v on its own vertices. A tube held
    by the rest along a single edge keeps such a motion (it swings); this is the
    paper's "local DOF" of a solely connected tube, measured.
    """
    from archcad.kinematics.linkage import Linkage
    from archcad.tolerances import RANK_TOL

    linkage = Linkage.from_structure(structure)
    jacobian = linkage.constraint_jacobian(linkage.reference).tocsr()
    row_wall = linkage.constraints.row_wall
    wall_tube = structure.wall_tube
    corners = linkage.wall_vertices
    corner_wall = np.repeat(np.arange(linkage.n_walls), np.diff(linkage.wall_offsets))
    counts = np.zeros(structure.n_tubes, dtype=np.int64)
    for tube in range(structure.n_tubes):
        own = wall_tube[corner_wall] == tube
        shared = np.zeros(linkage.n_vertices, dtype=bool)
        shared[corners[~own]] = True
        free = np.setdiff1d(np.unique(corners[own]), np.flatnonzero(shared))
        if free.size == 0:
            continue
        columns = (3 * free[:, None] + np.arange(3)).ravel()
        block = jacobian[np.flatnonzero(wall_tube[row_wall] == tube)][:, columns].toarray()
        sigma = np.linalg.svd(block, compute_uv=False) if block.size else np.zeros(0)
        counts[tube] = columns.size - int((sigma > RANK_TOL).sum())
    return counts


def module_library(
    template: Template,
    cell: int,
    required: frozenset[int],
    shrink: float,
    counter: DofCounter,
    *,
    optional: frozenset[int] | None = None,
    size: int = 8,
    budget: int = 128,
    admissibility: Admissibility = "free_two_edges",
    cache: DofCache | None = None,
    key: str | None = None,
    batched: bool = True,
) -> ModuleLibrary:
    """Up to ``size`` admissible modules of ``cell`` containing the ``required`` faces.

    ``optional`` are the other faces a module may extrude (default: every other
    face of the cell). At most ``budget`` candidates are examined: all supersets in
    order of size when there are few, otherwise the small ones and then random ones
    (seeded by the cell's shape key). ``admissibility`` is the solely-connected rule
    (:func:`solely_connected`, the ``required`` faces being the connections).
    ``batched`` counts the candidates' mobility in stacks (the same library).
    """
    _check_admissibility(admissibility)
    cache = cache if cache is not None else DofCache()
    faces = set(template.faces_of(cell))
    if not required <= faces:
        raise ValueError(f"required faces {sorted(required - faces)} are not faces of cell {cell}")
    optional = frozenset(faces - required) if optional is None else frozenset(optional - required)
    if key is None:
        key = cell_shape_keys(template, [cell], shrink)[0]
    job = _job(template, cell, required, optional, size, budget, admissibility, key)
    local = cache.libraries.get(job.request)
    if local is None:
        cache.library_misses += 1
        if batched:
            local = _build_libraries(template, [job], shrink, counter, cache)[job.request]
        else:
            local = _build_library(
                template, cell, required, optional, shrink, counter, size, budget, admissibility, cache, key
            )
        cache.libraries[job.request] = local
    else:
        cache.library_hits += 1
    return _library(template, cell, required, local)


def _check_admissibility(admissibility: str) -> None:
    if admissibility not in SHARED_EDGES:
        raise ValueError(f"admissibility must be one of {', '.join(ADMISSIBILITY)}, got {admissibility!r}")


def _library(template: Template, cell: int, required: frozenset[int], local: _LocalLibrary) -> ModuleLibrary:
    """A cached library in the face ids of ``cell``."""
    first = int(template.cell_offsets[cell])
    modules = tuple(Module(cell, frozenset(first + k for k in m)) for m in local.modules)
    return ModuleLibrary(cell, required, modules, local.dofs, local.candidates, local.exhaustive)


def _build_library(
    template: Template,
    cell: int,
    required: frozenset[int],
    optional: frozenset[int],
    shrink: float,
    counter: DofCounter,
    size: int,
    budget: int,
    admissibility: Admissibility,
    cache: DofCache,
    key: str,
) -> _LocalLibrary:
    """Examine candidates smallest first; keep the admissible mobile ones (in local face ids)."""
    first = int(template.cell_offsets[cell])
    adjacency = face_adjacency(template, cell)
    # Sample in local ids with a generator seeded by the shape: congruent cells agree.
    local_optional = sorted(f - first for f in optional)
    rng = np.random.default_rng(int(key[:16], 16))
    modules: list[tuple[int, ...]] = []
    dofs: list[int] = []
    examined = 0
    for extra in _candidates(local_optional, budget, rng):
        chosen = required | {first + k for k in extra}
        examined += 1
        if len(chosen) < 2 or solely_connected(chosen, adjacency, admissibility, required):
            continue
        dof = cache.dof(template, Module(cell, chosen), shrink, counter, key)
        if dof > 0:
            modules.append(tuple(sorted(f - first for f in chosen)))
            dofs.append(dof)
            if len(modules) >= size:
                break
    exhaustive = 2 ** len(optional) <= budget and examined == 2 ** len(optional)
    return _LocalLibrary(tuple(modules), tuple(dofs), examined, exhaustive)


def graph_libraries(
    problem: TopologyProblem,
    graph: nx.Graph,
    *,
    size: int = 8,
    budget: int = 128,
    admissibility: Admissibility = "free_two_edges",
    cache: DofCache | None = None,
    counter: DofCounter = module_dof,
    batched: bool = True,
) -> dict[int, ModuleLibrary]:
    """The :func:`module_library` of every node of ``graph``, by node (a library may be empty).

    A node's required faces are those of its graph edges (the ``faces`` edge
    attribute); its optional faces are its other faces, boundary faces only when
    ``problem.boundary_tubes`` is on. Congruent cells share one library (``cache``).
    ``batched`` builds the missing libraries together (:func:`_build_libraries`:
    the same libraries and cache statistics, several times faster); off, one after
    the other.
    """
    template = problem.template
    cache = cache if cache is not None else DofCache()
    boundary = template.boundary_faces
    nodes = sorted(graph.nodes)
    keys = cell_shape_keys(template, nodes, problem.shrink)
    asked = []
    for node, key in zip(nodes, keys, strict=True):
        required = frozenset(data["faces"][node] for _, _, data in graph.edges(node, data=True))
        optional = frozenset(f for f in template.faces_of(node) if problem.boundary_tubes or not boundary[f])
        asked.append((node, required, optional, key))
    if not batched:
        return {
            node: module_library(
                template,
                node,
                required,
                problem.shrink,
                counter,
                optional=optional,
                size=size,
                budget=budget,
                admissibility=admissibility,
                cache=cache,
                key=key,
                batched=False,
            )
            for node, required, optional, key in asked
        }
    _check_admissibility(admissibility)
    jobs: dict[tuple[object, ...], _Job] = {}
    requests = []
    for node, required, optional, key in asked:
        job = _job(template, node, required, optional, size, budget, admissibility, key)
        requests.append(job.request)
        if job.request not in cache.libraries:
            jobs.setdefault(job.request, job)  # the first node of a shape builds it, as in turn
    built = _build_libraries(template, list(jobs.values()), problem.shrink, counter, cache)
    libraries = {}
    for (node, required, _, _), request in zip(asked, requests, strict=True):
        local = cache.libraries.get(request)
        if local is None:
            cache.library_misses += 1
            local = built[request]
            cache.libraries[request] = local
        else:
            cache.library_hits += 1
        libraries[node] = _library(template, node, required, local)
    return libraries


def _candidates(optional: list[int], budget: int, rng: np.random.Generator) -> Iterator[frozenset[int]]:
    """Subsets of ``optional``: all by increasing size if few, else small ones then random ones."""
    n = len(optional)
    if 2**n <= budget:
        for k in range(n + 1):
            for combo in itertools.combinations(optional, k):
                yield frozenset(combo)
        return
    seen: set[frozenset[int]] = set()
    for k in range(3):
        for combo in itertools.combinations(optional, k):
            if len(seen) >= budget // 2:
                break
            seen.add(frozenset(combo))
            yield frozenset(combo)
    for _ in range(20 * budget):
        if len(seen) >= budget:
            return
        mask = rng.random(n) < rng.uniform(0.1, 0.6)
        subset = frozenset(np.asarray(optional)[mask].tolist())
        if subset not in seen:
            seen.add(subset)
            yield subset


# ---------------------------------------------------------------- batched library building
@dataclass(frozen=True)
class _Job:
    """A library to build: the request it is cached under and what :func:`_build_library` takes."""

    request: tuple[object, ...]
    cell: int
    required: frozenset[int]
    optional: frozenset[int]
    size: int
    budget: int
    admissibility: Admissibility
    key: str


def _job(
    template: Template,
    cell: int,
    required: frozenset[int],
    optional: frozenset[int],
    size: int,
    budget: int,
    admissibility: Admissibility,
    key: str,
) -> _Job:
    """The library request of ``cell`` (``optional`` without the required faces), in local face ids."""
    faces = set(template.faces_of(cell))
    if not required <= faces:
        raise ValueError(f"required faces {sorted(required - faces)} are not faces of cell {cell}")
    optional = frozenset(optional - required)
    first = int(template.cell_offsets[cell])
    request = (
        key,
        tuple(sorted(f - first for f in required)),
        tuple(sorted(f - first for f in optional)),
        size,
        budget,
        admissibility,
    )
    return _Job(request, cell, required, optional, size, budget, admissibility, key)


CountKey = tuple[str, tuple[int, ...]]
"""A mobility count's cache key: (shape key, local face ids)."""


class _Walk:
    """The candidate walk of :func:`_build_library` for one job, resumable where a count is missing.

    Candidates are taken in the same order and judged by the same rule; a count
    is taken from the cache, else from the counts ``staged`` by a batch (moved into
    the cache when used, so the cache ends as the sequential walk leaves it), else
    the walk stops and :meth:`wanted` names the counts it needs next.
    """

    def __init__(self, template: Template, job: _Job) -> None:
        self.job = job
        self.first = int(template.cell_offsets[job.cell])
        self.adjacency = face_adjacency(template, job.cell)
        local_optional = sorted(f - self.first for f in job.optional)
        self.candidates = _candidates(local_optional, job.budget, np.random.default_rng(int(job.key[:16], 16)))
        self.ahead: list[tuple[frozenset[int], CountKey | None]] = []
        self.next = 0  # first candidate of ``ahead`` not yet examined
        self.modules: list[tuple[int, ...]] = []
        self.dofs: list[int] = []
        self.examined = 0
        self.done = False

    def _entry(self, i: int) -> tuple[frozenset[int], CountKey | None] | None:
        """The i-th candidate from the walk's position and its count key (None: not admissible)."""
        while len(self.ahead) <= self.next + i:
            extra = next(self.candidates, None)
            if extra is None:
                return None
            job = self.job
            chosen = job.required | {self.first + k for k in extra}
            admissible = len(chosen) >= 2 and not solely_connected(
                chosen, self.adjacency, job.admissibility, job.required
            )
            local = (job.key, tuple(sorted(f - self.first for f in chosen))) if admissible else None
            self.ahead.append((chosen, local))
        return self.ahead[self.next + i]

    def advance(self, cache: DofCache, staged: dict[CountKey, int]) -> None:
        """Examine candidates until the library is full, the candidates run out or a count is missing."""
        while not self.done:
            entry = self._entry(0)
            if entry is None:
                self.done = True
                break
            _, local = entry
            if local is not None:
                if local in cache.counts:
                    cache.hits += 1
                    dof = cache.counts[local]
                elif local in staged:
                    cache.misses += 1
                    dof = cache.counts[local] = staged[local]
                else:
                    return
            self.next += 1
            self.examined += 1
            if local is not None and dof > 0:
                self.modules.append(local[1])
                self.dofs.append(dof)
                self.done = len(self.modules) >= self.job.size
        self.ahead = self.ahead[self.next :]
        self.next = 0

    def wanted(self, cache: DofCache, staged: dict[CountKey, int]) -> list[tuple[CountKey, Module]]:
        """The unknown counts of the next candidates that could fill the library (if all were mobile).

        The walk one by one counts every one of them: before each, fewer than ``size``
        mobile modules can have been found.
        """
        need = self.job.size - len(self.modules)
        out = []
        i = 0
        while need > 0:
            entry = self._entry(i)
            if entry is None:
                break
            i += 1
            chosen, local = entry
            if local is None:
                continue
            known = cache.counts.get(local, staged.get(local))
            if known is None:
                out.append((local, Module(self.job.cell, chosen)))
                need -= 1
            elif known > 0:
                need -= 1
        return out

    def result(self) -> _LocalLibrary:
        n_optional = len(self.job.optional)
        examined = self.examined
        exhaustive = 2**n_optional <= self.job.budget and examined == 2**n_optional
        return _LocalLibrary(tuple(self.modules), tuple(self.dofs), examined, exhaustive)


def _build_libraries(
    template: Template, jobs: Sequence[_Job], shrink: float, counter: DofCounter, cache: DofCache
) -> dict[tuple[object, ...], _LocalLibrary]:
    """The libraries of ``jobs`` (distinct requests), each the one :func:`_build_library` gives.

    All walks advance until each lacks a count; the counts they need next (the next
    candidates that could fill each library) are computed together by
    :func:`_count_modules`, and so on. Every count computed is one the walks one by
    one would compute (:meth:`_Walk.wanted`), and a count enters the cache when a walk
    uses it, so ``counter`` is called as often and the cache and its hit/miss
    statistics end as after the walks one by one.
    """
    walks = [_Walk(template, job) for job in jobs]
    staged: dict[CountKey, int] = {}
    active = walks
    while True:
        for walk in active:
            walk.advance(cache, staged)
        active = [walk for walk in active if not walk.done]
        if not active:
            break
        wanted: dict[CountKey, Module] = {}
        for walk in active:
            for local, module in walk.wanted(cache, staged):
                wanted.setdefault(local, module)
        staged.update(_count_modules(template, wanted, shrink, counter))
    return {walk.job.request: walk.result() for walk in walks}


STACK = 256
"""Matrices per stacked SVD call, and cells whose full modules are held at once (bounds memory)."""


def _count_modules(
    template: Template, wanted: dict[CountKey, Module], shrink: float, counter: DofCounter
) -> dict[CountKey, int]:
    """n_DOF of each wanted module, as ``counter`` gives it.

    With the core's count (:func:`module_dof`), a module's J_v is cut from its cell's
    :class:`_FullModule` (:func:`_full_modules`) and the ranks of equally shaped J_v are decided together
    (:func:`~archcad.kinematics.batched.stacked_nullities`, the dense rule of
    ``count_dof``). A module ``count_dof`` would not decide densely (more than
    ``DENSE_LIMIT`` coordinates), a cell whose walls are near degenerate, and a
    decision that is not clear-cut go to ``count_dof`` itself.
    """
    from archcad.kinematics.batched import stacked_nullities

    counts: dict[CountKey, int] = {}

    def alone(local: CountKey, module: Module) -> None:
        counts[local] = counter(assemble(template, [module], shrink))

    if counter is not module_dof:
        for local, module in wanted.items():
            alone(local, module)
        return counts
    stacks: dict[tuple[int, ...], list[tuple[CountKey, Module, np.ndarray, int]]] = {}

    def decide(items: list[tuple[CountKey, Module, np.ndarray, int]]) -> None:
        nullity, clear = stacked_nullities(np.stack([item[2] for item in items]))
        for (local, module, _, parts), null, ok in zip(items, nullity.tolist(), clear.tolist(), strict=True):
            if ok:
                counts[local] = null - 6 * parts
            else:
                alone(local, module)

    by_cell: dict[int, list[tuple[CountKey, Module]]] = {}
    for local, module in wanted.items():
        by_cell.setdefault(module.cell, []).append((local, module))
    cells = list(by_cell)
    for start in range(0, len(cells), STACK):  # full modules of at most STACK cells held at once
        fulls = _full_modules(template, cells[start : start + STACK], shrink)
        for cell, full in fulls.items():
            _stack_cell(by_cell[cell], full, stacks, decide, alone)
    for stack in stacks.values():
        if stack:
            decide(stack)
    return counts


def _stack_cell(
    items: list[tuple[CountKey, Module]],
    full: _FullModule | None,
    stacks: dict[tuple[int, ...], list[tuple[CountKey, Module, np.ndarray, int]]],
    decide: Callable[[list[tuple[CountKey, Module, np.ndarray, int]]], None],
    alone: Callable[[CountKey, Module], None],
) -> None:
    """Put the J_v of each wanted module of one cell on the stack of its shape (decided when full)."""
    for local, module in items:
        system = full.system(module.faces) if full is not None else None
        if system is None:
            alone(local, module)
            continue
        matrix, parts = system
        stack = stacks.setdefault(matrix.shape, [])
        stack.append((local, module, matrix, parts))
        if len(stack) >= STACK:
            decide(stack)
            stack.clear()


@dataclass(frozen=True)
class _FullModule:
    """Every half-tube of one cell alone: the walls, J_v rows and vertices its modules select from.

    A module of the cell alone is the sub-structure of the walls on its faces: the
    same vertices (the shrunken corners and each half-tube's own far ends), the
    same walls in the same vertex order, so the rows ``count_dof`` builds for it
    (each wall's 3k - 6 rigidity rows, a hinge edge once) are rows of this cell's
    J_v restricted to the module's vertices.
    """

    first: int
    wall_face: np.ndarray
    """(n_w,) local face of each wall."""
    vertex_faces: np.ndarray
    """(n_v, n_faces) bool: the faces whose half-tube walls use each vertex."""
    jacobian: np.ndarray
    """(n_rows, 3 n_v) dense J_v of every wall's own rows (hinge edges twice)."""
    pair_walls: np.ndarray
    """(n_pairs, 2) the walls holding each distinct vertex pair (twice the same when one)."""
    pair_rows: np.ndarray
    """(n_pairs,) a row of ``jacobian`` for each distinct pair (the rows of a pair are equal)."""
    plane_wall: np.ndarray
    plane_rows: np.ndarray
    touching: tuple[int, ...]
    """Bit mask, per local face, of the faces sharing a corner with it."""

    def system(self, faces: frozenset[int]) -> tuple[np.ndarray, int] | None:
        """(J_v of the module on ``faces``, its connected parts); None above the dense limit."""
        from archcad.kinematics.rank import DENSE_LIMIT

        local = [f - self.first for f in faces]
        used = np.flatnonzero(self.vertex_faces[:, local].any(axis=1))
        if 3 * used.size > DENSE_LIMIT:
            return None
        chosen = np.zeros(len(self.touching), dtype=bool)
        chosen[local] = True
        on = chosen[self.wall_face]
        rows = np.concatenate([self.pair_rows[on[self.pair_walls].any(axis=1)], self.plane_rows[on[self.plane_wall]]])
        columns = (3 * used[:, None] + np.arange(3)).ravel()
        return self.jacobian[rows][:, columns], self._parts(local)

    def _parts(self, faces: list[int]) -> int:
        """Connected parts of the half-tubes on ``faces`` (tubes sharing a corner are connected)."""
        left = sum(1 << f for f in faces)
        parts = 0
        while left:
            parts += 1
            front = left & -left
            while front:
                left &= ~front
                grown = 0
                rest = front
                while rest:
                    bit = rest & -rest
                    grown |= self.touching[bit.bit_length() - 1]
                    rest &= ~bit
                front = grown & left
        return parts


def _full_modules(template: Template, cells: Sequence[int], shrink: float) -> dict[int, _FullModule | None]:
    """The :class:`_FullModule` of each of ``cells``, built for all of them at once.

    The vertices are built as :func:`~archcad.structure.tubes.assemble` builds those of
    a module alone (the shrunken corners ``a_i(V)``, then each half-tube's far ends
    ``a_i(V)`` plus its half-tube shift), numbered cell by cell; the rigidity rows of
    all walls come from one :class:`WallConstraints`. A cell whose walls are near
    degenerate, or with an edge in three walls, gets None (count its modules alone).
    """
    from archcad.kinematics import WallConstraints
    from archcad.structure.tubes import _half_translation, shrink_vertices
    from archcad.tolerances import DEGENERATE_AREA, DEGENERATE_EDGE

    cells_array = np.asarray(cells, dtype=np.int64)
    if cells_array.size == 0:
        return {}
    first_face = template.cell_offsets[cells_array]
    n_faces = template.cell_offsets[cells_array + 1] - first_face
    faces = np.repeat(first_face, n_faces) + (
        np.arange(n_faces.sum()) - np.repeat(np.cumsum(n_faces) - n_faces, n_faces)
    )
    face_batch = np.repeat(np.arange(cells_array.size), n_faces)  # position of each face's cell in ``cells``
    # corners of every face in the face's order, and the next corner of the face
    sizes = template.face_sizes[faces]
    corner_face = np.repeat(np.arange(faces.size), sizes)
    corner_pos = np.arange(sizes.sum()) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    corner_vertex = template.face_vertices[template.face_offsets[faces][corner_face] + corner_pos]
    corner_next = np.arange(1, corner_vertex.size + 1)
    corner_next[np.cumsum(sizes) - 1] = np.cumsum(sizes) - sizes
    corner_batch = face_batch[corner_face]
    # shrunken corners: one per distinct (cell, template vertex), as assemble numbers them
    n_tv = template.n_vertices
    keys, near = np.unique(corner_batch * n_tv + corner_vertex, return_inverse=True)
    near = near.ravel()
    key_batch, key_vertex = np.divmod(keys, n_tv)
    centres = template.cell_centres[cells_array]
    cell_points = shrink_vertices(template.vertices[key_vertex], centres[key_batch], shrink)
    shift = _half_translation(template, faces, shrink)
    end_points = cell_points[near] + shift[corner_face]
    points = np.vstack([cell_points, end_points])
    point_batch = np.concatenate([key_batch, corner_batch])
    # number the vertices cell by cell: each cell's corners, then its far ends
    order = np.argsort(point_batch, kind="stable")
    renumber = np.empty_like(order)
    renumber[order] = np.arange(order.size)
    points = points[order] - centres[point_batch[order]]
    point_batch = point_batch[order]
    far = renumber[keys.size + np.arange(corner_vertex.size)]
    near = renumber[near]
    walls = np.column_stack([near, near[corner_next], far[corner_next], far])
    wall_batch = corner_batch
    # the checks of Linkage, ten times stricter, and assemble's edge-in-three-walls check
    corners = points[walls]
    edges = np.linalg.norm(np.roll(corners, -1, axis=1) - corners, axis=2)
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1]), axis=1)
    n_batch = cells_array.size
    longest = np.zeros(n_batch)
    np.maximum.at(longest, wall_batch, edges.max(axis=1))
    shortest = np.full(n_batch, np.inf)
    np.minimum.at(shortest, wall_batch, edges.min(axis=1))
    good = shortest > 10 * DEGENERATE_EDGE * longest
    flat = ~(area > 10 * DEGENERATE_AREA * edges.max(axis=1) ** 2)
    good[wall_batch[flat]] = False
    good[point_batch[~np.isfinite(points).all(axis=1)]] = False
    start, end = walls.ravel(), np.roll(walls, -1, axis=1).ravel()
    _, edge_of, edge_count = np.unique(
        np.minimum(start, end) * points.shape[0] + np.maximum(start, end), return_inverse=True, return_counts=True
    )
    good[np.repeat(wall_batch, 4)[edge_count[edge_of.ravel()] > 2]] = False
    safe = np.where(np.isfinite(points), points, 0.0)
    constraints = WallConstraints.build(
        safe, walls.ravel(), np.arange(0, 4 * walls.shape[0] + 1, 4), merge_shared=False
    )
    rows, cols, values = constraints.jacobian_entries(safe)
    pair_batch = wall_batch[constraints.pair_wall]
    plane_batch = wall_batch[constraints.plane_wall]
    n_pairs = constraints.pairs.shape[0]
    # each cell's rows: its pairs in order, then its planes in order
    pair_order = np.argsort(pair_batch, kind="stable")
    plane_order = np.argsort(plane_batch, kind="stable")
    pair_count = np.bincount(pair_batch, minlength=n_batch)
    plane_count = np.bincount(plane_batch, minlength=n_batch)
    pair_start = np.cumsum(pair_count) - pair_count
    plane_start = np.cumsum(plane_count) - plane_count
    local_row = np.empty(constraints.n_rows, dtype=np.int64)
    local_row[pair_order] = np.arange(n_pairs) - np.repeat(pair_start, pair_count)
    local_row[n_pairs + plane_order] = (
        np.arange(plane_order.size) - np.repeat(plane_start, plane_count) + np.repeat(pair_count, plane_count)
    )
    row_batch = np.concatenate([pair_batch, plane_batch])
    entry_batch = row_batch[rows]
    entry_order = np.argsort(entry_batch, kind="stable")
    entry_count = np.bincount(entry_batch, minlength=n_batch)
    vertex_count = np.bincount(point_batch, minlength=n_batch)
    vertex_start = np.cumsum(vertex_count) - vertex_count
    wall_count = np.bincount(wall_batch, minlength=n_batch)
    wall_start = np.cumsum(wall_count) - wall_count
    entry_row = local_row[rows][entry_order]
    entry_col = (cols - 3 * vertex_start[point_batch[cols // 3]])[entry_order]
    entry_value = values[entry_order]
    entry_start = np.cumsum(entry_count) - entry_count
    wall_face = faces[corner_face] - np.repeat(first_face, n_faces)[corner_face]
    # distinct vertex pairs: a representative row and the (one or two) walls holding each
    pair_key = constraints.pairs[:, 0] * points.shape[0] + constraints.pairs[:, 1]
    by_key = np.argsort(pair_key, kind="stable")
    _, group_start, group_count = np.unique(pair_key[by_key], return_index=True, return_counts=True)
    first_row, last_row = by_key[group_start], by_key[group_start + group_count - 1]
    group_order = np.argsort(pair_batch[first_row], kind="stable")
    first_row, last_row = first_row[group_order], last_row[group_order]
    group_count_per_cell = np.bincount(pair_batch[first_row], minlength=n_batch)
    group_cell_start = np.cumsum(group_count_per_cell) - group_count_per_cell
    out: dict[int, _FullModule | None] = {}
    for b, cell in enumerate(cells_array.tolist()):
        if not good[b]:
            out[cell] = None
            continue
        jacobian = np.zeros((pair_count[b] + plane_count[b], 3 * vertex_count[b]))
        e = slice(entry_start[b], entry_start[b] + entry_count[b])
        jacobian[entry_row[e], entry_col[e]] = entry_value[e]
        w = slice(wall_start[b], wall_start[b] + wall_count[b])
        g = slice(group_cell_start[b], group_cell_start[b] + group_count_per_cell[b])
        own_planes = plane_order[plane_start[b] : plane_start[b] + plane_count[b]]
        own_walls = walls[w] - vertex_start[b]
        vertex_faces = np.zeros((vertex_count[b], n_faces[b]), dtype=bool)
        vertex_faces[own_walls.ravel(), np.repeat(wall_face[w], 4)] = True
        corner_sets = [set(template.face(f).tolist()) for f in template.faces_of(cell)]
        out[cell] = _FullModule(
            first=int(first_face[b]),
            wall_face=wall_face[w],
            vertex_faces=vertex_faces,
            jacobian=jacobian,
            pair_walls=np.column_stack([constraints.pair_wall[first_row[g]], constraints.pair_wall[last_row[g]]])
            - wall_start[b],
            pair_rows=local_row[first_row[g]],
            plane_wall=constraints.plane_wall[own_planes] - wall_start[b],
            plane_rows=local_row[n_pairs + own_planes],
            touching=_touching(corner_sets),
        )
    return out


def _touching(corner_sets: list[set[int]]) -> tuple[int, ...]:
    """Bit mask, per face, of the other faces sharing a corner with it."""
    return tuple(
        sum(1 << j for j, other in enumerate(corner_sets) if j != i and own & other)
        for i, own in enumerate(corner_sets)
    )
