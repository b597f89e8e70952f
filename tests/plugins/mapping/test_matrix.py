"""The mapping test matrix: every named target x templates x {ot, harmonic}.

Targets: the paper's named shapes (sphere, ellipsoid, cone, frustum, hyperboloid,
twisted prism, torus), a box-and-sphere union and a mesh file, about 30 mm across.
Templates: #22 blocks of 3^3, 4^3 and 5^3 cubes, #1 2^3 and a #14 ball, with and without its
shell cells (every vertex on the boundary: ``shell_cells: drop``); for the
torus (genus 1) rings of #22 with 2, 3 and 4 cells across the tube and rings of #1
and #14. Every mapped template must have no inverted or flat cell, its boundary
vertices on the surface within 1e-6 of the target's size and no vertex or cell
centre outside. ``python benchmarks/bench_mapping.py matrix`` prints the same cases
with their figures. The default run keeps a few fast harmonic cases; the rest is slow.
"""

from __future__ import annotations

import numpy as np
import pytest
from archcad_harmonic.mapping import Harmonic, HarmonicParams
from archcad_honeycombs import Honeycomb
from archcad_ot.mapping import OptimalTransport, OTParams
from targets import MATRIX_BLOCKS, MATRIX_RINGS, NAMED_TARGETS, capsule_mesh

from archcad.context import Context
from archcad.structure.quality import mapping_quality
from archcad.target import TargetShape

ANALYTIC = NAMED_TARGETS
TARGETS = [*ANALYTIC, "mesh"]


BLOCKS = MATRIX_BLOCKS
RINGS = MATRIX_RINGS
FAST = {
    ("harmonic", target, "#22 3^3") for target in ("sphere", "ellipsoid", "cone", "frustum", "hyperboloid", "union")
} | {
    ("harmonic", "torus", "#22 ring 2"),
    ("harmonic", "sphere", "#1 2^3"),
    ("harmonic", "hyperboloid", "#1 2^3"),
    ("harmonic", "cone", "#14 ball, no shell cells"),
    ("harmonic", "union", "#14 ball, no shell cells"),
}


def _cases():
    for mapping in ("ot", "harmonic"):
        for target in TARGETS:
            for template in RINGS if target == "torus" else BLOCKS:
                key = (mapping, target, template)
                marks = [] if key in FAST else [pytest.mark.slow]
                yield pytest.param(*key, id=f"{mapping}-{target}-{template}", marks=marks)


@pytest.fixture(scope="module")
def mesh_target(tmp_path_factory) -> TargetShape:
    """A capsule (radius 9 mm, 12 mm between the caps' centres) written as STL and read as a mesh target."""
    return capsule_mesh(tmp_path_factory.mktemp("mesh"))


@pytest.mark.parametrize(("mapping", "target_name", "template_name"), list(_cases()))
def test_every_target_and_template_maps_without_folds_inside_the_target(
    mapping, target_name, template_name, mesh_target
):
    target = mesh_target if target_name == "mesh" else ANALYTIC[target_name]
    params = (RINGS if target_name == "torus" else BLOCKS)[template_name]
    template = Honeycomb().build(params, Context())
    if mapping == "ot":
        result = OptimalTransport().map(template, target, OTParams(samples=20_000), Context())
    else:
        result = Harmonic().map(template, target, HarmonicParams(), Context())
    q = mapping_quality(template, result.template, target)
    lo, hi = target.bounds
    size = float(np.max(hi - lo))
    assert q.inverted_cells == 0 and q.min_fan_ratio > 0 and q.min_scaled_jacobian > 0
    assert q.boundary_distance_max < 1e-6 * size
    assert q.cell_centres_outside == 0
    assert q.vertices_outside == 0
