"""The paper's named target shapes (about 30 mm across) and a mesh capsule, shared by the mapping and shape tests."""

from __future__ import annotations

from pathlib import Path

import trimesh
from archcad_shapes import analytic as A  # noqa: N812 - short alias for many shapes
from archcad_shapes.meshes import load_mesh

from archcad.target import TargetShape, Transformed, Union

NAMED_TARGETS: dict[str, TargetShape] = {
    "sphere": A.Sphere(15),
    "ellipsoid": A.Ellipsoid([18, 13, 11]),
    "cone": A.Revolution([-15, 15], [15, 0], "cone"),
    "frustum": A.Revolution([-15, 15], [15, 6], "frustum"),
    "hyperboloid": A.Hyperboloid(8, 14, 30),
    "twisted prism": A.TwistedPrism(4, 15, 30, 45),
    "torus": A.Torus(14, 7),
    "union": Union([A.Box([30, 15, 15]), Transformed(A.Sphere(10), translation=[15, 0, 0])]),
}
"""Sphere, ellipsoid, cone, frustum, hyperboloid, twisted prism and torus of the paper, and a box-and-sphere union."""


def capsule_mesh(folder: Path, segments: int = 24) -> TargetShape:
    """A capsule (radius 9 mm, 12 mm between the caps' centres) written as STL into ``folder`` and read as a mesh."""
    path = folder / "capsule.stl"
    trimesh.creation.capsule(height=12.0, radius=9.0, count=[segments, segments]).export(path)
    return load_mesh(path, "target.params.file")
