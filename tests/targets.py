"""The mapping test matrix's targets and templates, once: the paper's named shapes (about 30 mm across,
or scaled), a mesh capsule, #22/#1/#14 blocks and rings. Shared by the mapping and shape tests and by
``benchmarks/bench_mapping.py``, which prints the figures the matrix asserts."""

from __future__ import annotations

from pathlib import Path

import trimesh
from archcad_honeycombs import HoneycombParams
from archcad_shapes import analytic as A  # noqa: N812 - short alias for many shapes
from archcad_shapes.meshes import load_mesh

from archcad.target import TargetShape, Transformed, Union


def named_targets(scale: float = 1.0) -> dict[str, TargetShape]:
    """Sphere, ellipsoid, cone, frustum, hyperboloid, twisted prism and torus of the paper, and a
    box-and-sphere union: about 30 mm across, times ``scale``."""
    k = float(scale)
    return {
        "sphere": A.Sphere(15 * k),
        "ellipsoid": A.Ellipsoid([18 * k, 13 * k, 11 * k]),
        "cone": A.Revolution([-15 * k, 15 * k], [15 * k, 0], "cone"),
        "frustum": A.Revolution([-15 * k, 15 * k], [15 * k, 6 * k], "frustum"),
        "hyperboloid": A.Hyperboloid(8 * k, 14 * k, 30 * k),
        "twisted prism": A.TwistedPrism(4, 15 * k, 30 * k, 45),
        "torus": A.Torus(14 * k, 7 * k),
        "union": Union([A.Box([30 * k, 15 * k, 15 * k]), Transformed(A.Sphere(10 * k), translation=[15 * k, 0, 0])]),
    }


NAMED_TARGETS: dict[str, TargetShape] = named_targets()
"""The named targets at about 30 mm, the size of the test matrix."""


def _ring(number: int, across: int) -> HoneycombParams:
    """A ring with ``across`` cells of 10 mm across the tube, in the torus's proportions (hole : tube 1 : 2)."""
    width = 10.0 * across
    ring = {"inner_radius": width / 2, "outer_radius": 1.5 * width, "height": width}
    return HoneycombParams(number=number, ring=ring, edge=10, max_cells=5000)


MATRIX_BLOCKS: dict[str, HoneycombParams] = {
    "#22 3^3": HoneycombParams(number=22, repeat=(3, 3, 3), edge=10),
    "#22 4^3": HoneycombParams(number=22, repeat=(4, 4, 4), edge=10),
    "#22 5^3": HoneycombParams(number=22, repeat=(5, 5, 5), edge=10),
    "#1 2^3": HoneycombParams(number=1, repeat=(2, 2, 2), edge=10),
    "#14 ball": HoneycombParams(number=14, ball={"radius": 20.0}, edge=10),
    "#14 ball, no shell cells": HoneycombParams(number=14, ball={"radius": 20.0}, edge=10, shell_cells="drop"),
}
"""The matrix's templates for targets that are topological balls."""
MATRIX_RINGS: dict[str, HoneycombParams] = {
    "#22 ring 2": _ring(22, 2),
    "#22 ring 3": _ring(22, 3),
    "#22 ring 4": _ring(22, 4),
    "#1 ring 2": _ring(1, 2),
    "#14 ring 2": _ring(14, 2),
}
"""The matrix's templates for the torus (genus 1)."""


def capsule_mesh(folder: Path, segments: int = 24) -> TargetShape:
    """A capsule (radius 9 mm, 12 mm between the caps' centres) written as STL into ``folder`` and read as a mesh."""
    path = folder / "capsule.stl"
    trimesh.creation.capsule(height=12.0, radius=9.0, count=[segments, segments]).export(path)
    return load_mesh(path, "target.params.file")
