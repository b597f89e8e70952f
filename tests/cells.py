"""Templates built directly (no plugin) for core tests."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np

from archcad.structure import Template
from archcad.topology.cactus import CactusProblem

REPO = Path(__file__).resolve().parents[1]
SPECS = REPO / "specs"


def cube_block(nx: int, ny: int, nz: int, size: float = 1.0) -> Template:
    """A block of unit cubes built directly (no plugin), for core tests."""
    idx = lambda i, j, k: (i * (ny + 1) + j) * (nz + 1) + k  # noqa: E731
    vertices = np.array([[i, j, k] for i in range(nx + 1) for j in range(ny + 1) for k in range(nz + 1)], dtype=float)
    cells = []
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):

                def c(a: int, b: int, d: int, i=i, j=j, k=k) -> int:
                    return idx(i + a, j + b, k + d)

                cells.append(
                    [
                        [c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0)],
                        [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)],
                        [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)],
                        [c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0)],
                        [c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0)],
                        [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)],
                    ]
                )
    return Template.from_cells(vertices * size, cells, ["cube"] * len(cells), np.eye(3) * size)


def as_graph(template: Template, cactus) -> nx.Graph:
    """The cactus's kept cells and edges as a networkx graph over cell indices."""
    graph = nx.Graph()
    graph.add_nodes_from(cactus.nodes)
    graph.add_edges_from(template.cell_pairs[list(cactus.edges)].tolist())
    return graph


def problem_for(template: Template, keep_all: bool = False) -> CactusProblem:
    """The cactus problem of a template: boundary cells (or all) required, every cell allowed."""
    required = np.ones(template.n_cells, bool) if keep_all else template.boundary_cells.copy()
    return CactusProblem(template.n_cells, template.cell_pairs, required, np.ones(template.n_cells, bool))
