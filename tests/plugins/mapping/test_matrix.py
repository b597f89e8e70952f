"""The mapping test matrix: every named target x templates x {ot, harmonic}.

Targets: the paper's named shapes (sphere, ellipsoid, cone, frustum, hyperboloid,
twisted prism, torus), a box-and-sphere union and a mesh file, about 30 mm across.
Templates: #22 blocks of 3^3, 4^3 and 5^3 cubes, #1 2^3 and a #14 ball; for the
torus (genus 1) rings of #22 with 2, 3 and 4 cells across the tube and rings of #1
and #14. Every mapped template must have no inverted or flat cell, its boundary
vertices on the surface within 1e-6 of the target's size and no vertex or cell
centre outside. ``python benchmarks/bench_mapping.py matrix`` prints the same cases
with their figures. The default run keeps a few fast harmonic cases; the rest is slow.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from archcad_harmonic.mapping import Harmonic, HarmonicParams
from archcad_honeycombs import Honeycomb, HoneycombParams
from archcad_ot.mapping import OptimalTransport, OTParams
from archcad_shapes import analytic as A  # noqa: N812 - short alias for many shapes
from archcad_shapes.meshes import load_mesh

from archcad.context import Context
from archcad.structure.quality import mapping_quality
from archcad.target import TargetShape, Transformed, Union

ANALYTIC = {
    "sphere": A.Sphere(15),
    "ellipsoid": A.Ellipsoid([18, 13, 11]),
    "cone": A.Revolution([-15, 15], [15, 0], "cone"),
    "frustum": A.Revolution([-15, 15], [15, 6], "frustum"),
    "hyperboloid": A.Hyperboloid(8, 14, 30),
    "twisted prism": A.TwistedPrism(4, 15, 30, 45),
    "torus": A.Torus(14, 7),
    "union": Union([A.Box([30, 15, 15]), Transformed(A.Sphere(10), translation=[15, 0, 0])]),
}
TARGETS = [*ANALYTIC, "mesh"]


def _ring(number: int, across: int) -> HoneycombParams:
    """A ring with ``across`` cells of 10 mm across the tube, in the torus's proportions (hole : tube 1 : 2)."""
    width = 10.0 * across
    ring = {"inner_radius": width / 2, "outer_radius": 1.5 * width, "height": width}
    return HoneycombParams(number=number, ring=ring, edge=10, max_cells=5000)


BLOCKS = {
    "#22 3^3": HoneycombParams(number=22, repeat=(3, 3, 3), edge=10),
    "#22 4^3": HoneycombParams(number=22, repeat=(4, 4, 4), edge=10),
    "#22 5^3": HoneycombParams(number=22, repeat=(5, 5, 5), edge=10),
    "#1 2^3": HoneycombParams(number=1, repeat=(2, 2, 2), edge=10),
    "#14 ball": HoneycombParams(number=14, ball={"radius": 20.0}, edge=10),
}
RINGS = {
    "#22 ring 2": _ring(22, 2),
    "#22 ring 3": _ring(22, 3),
    "#22 ring 4": _ring(22, 4),
    "#1 ring 2": _ring(1, 2),
    "#14 ring 2": _ring(14, 2),
}
FAST = {
    ("harmonic", target, "#22 3^3") for target in ("sphere", "ellipsoid", "cone", "frustum", "hyperboloid", "union")
} | {("harmonic", "torus", "#22 ring 2"), ("harmonic", "sphere", "#1 2^3"), ("harmonic", "hyperboloid", "#1 2^3")}
RIM = (
    "cells with every vertex on the boundary (the corner tetrahedra of #1 2^3, the prisms on the #14 ball's "
    "surface) meet the {target}, of which the target describes no sharp features (features() is None), so the "
    "boundary takes the closest points: the untangler's sliding finds no place on the surface that keeps all "
    "their corners positive, and its last resort leaves a few vertices near, not on, the surface"
)
RIMS = {"twisted prism": "twisted prism's edges", "union": "union's box and the seam of its parts"}
CAP = (
    "the #14 ball has cells with every vertex on the boundary that the closest points put wholly onto the "
    "{cap}: the feature-aware placement moves one vertex of each off the cap, but the vertex next to the side "
    "can lie across the cap from the rim (3.6 mm off the axis, moved to the rim, for harmonic on the cone), "
    "and the untangler's last resort leaves vertices off the surface (up to {distance} of the target's "
    "size; {outside} outside)"
)
MESH = (
    "the capsule's STL has flat facets and no features to place on: the #14 ball's cells with every vertex on "
    "the boundary end with vertices near, not on, the surface (the untangler's last resort; up to {distance} "
    "of the size, {outside} vertices outside)"
)
CAPS = {"cone": "cone's base", "frustum": "frustum's base", "hyperboloid": "hyperboloid's ends"}
CAP_FIGURES = {  # largest distance off the surface, points outside (measured, docs/mapping.md)
    ("ot", "cone"): ("2.9 %", "16 vertices"),
    ("ot", "frustum"): ("3.4 %", "1 cell centre and 4 vertices"),
    ("ot", "hyperboloid"): ("3.8 %", "8 cell centres and 8 vertices"),
    ("harmonic", "cone"): ("2.9 %", "8 vertices"),
    ("harmonic", "frustum"): ("2.1 %", "3 vertices"),
    ("harmonic", "hyperboloid"): ("1.9 %", "8 cell centres and 8 vertices"),
}
KNOWN_FAILURES: dict[tuple[str, str, str], str] = {
    **{
        (mapping, target, "#14 ball"): CAP.format(cap=CAPS[target], distance=distance, outside=outside)
        for (mapping, target), (distance, outside) in CAP_FIGURES.items()
    },
    **{
        (mapping, target, template): RIM.format(target=RIMS[target])
        for mapping, target, template in [
            ("ot", "twisted prism", "#14 ball"),
            ("harmonic", "twisted prism", "#14 ball"),
            ("harmonic", "union", "#1 2^3"),
            ("ot", "union", "#14 ball"),
            ("harmonic", "union", "#14 ball"),
        ]
    },
    **{
        (mapping, "mesh", "#14 ball"): MESH.format(distance=distance, outside=outside)
        for mapping, (distance, outside) in {"ot": ("3.1 %", "16")}.items()
    },
}
"""(mapping, target, template): why the case cannot be met (strict xfail; measured, see docs/mapping.md)."""


def _cases():
    for mapping in ("ot", "harmonic"):
        for target in TARGETS:
            for template in RINGS if target == "torus" else BLOCKS:
                key = (mapping, target, template)
                marks = [] if key in FAST else [pytest.mark.slow]
                if key in KNOWN_FAILURES:
                    marks.append(pytest.mark.xfail(reason=KNOWN_FAILURES[key], strict=True))
                yield pytest.param(*key, id=f"{mapping}-{target}-{template}", marks=marks)


@pytest.fixture(scope="module")
def mesh_target(tmp_path_factory) -> TargetShape:
    """A capsule (radius 9 mm, 12 mm between the caps' centres) written as STL and read as a mesh target."""
    path = tmp_path_factory.mktemp("mesh") / "capsule.stl"
    trimesh.creation.capsule(height=12.0, radius=9.0, count=[24, 24]).export(path)
    return load_mesh(path, "target.params.file")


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
