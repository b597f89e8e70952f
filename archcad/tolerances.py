"""Every numerical tolerance of the core, each documented once.

Constants only (no mutable global state, nothing configured at run time): a
function that needs a different value takes it as an argument whose default is
the constant here. Relative tolerances are dimensionless; "characteristic
lengths" are the median wall-edge length of the structure at hand
(:attr:`archcad.kinematics.Linkage.length`), so results do not depend on units.

Algorithm sizes (dense/sparse switch-over points, iteration caps) are not
tolerances and stay beside the algorithm they tune; so do the tolerances of one
plugin's own method (a print process's smallest solid, a grid solver's round-off),
documented in that plugin.
"""

from __future__ import annotations

__all__ = [
    "COLLISION_TOL",
    "DEGENERATE_AREA",
    "DEGENERATE_CORNER",
    "DEGENERATE_EDGE",
    "GRAM_SHIFT",
    "ON_SURFACE_TOL",
    "OUTSIDE_TOL",
    "RANK_BAND",
    "RANK_TOL",
    "RESIDUAL_TOL",
    "SIDE_TOL",
    "TEMPLATE_RTOL",
    "TIE",
]

# ---------------------------------------------------------------- kinematics: rank decisions
RANK_TOL = 1e-7
"""Singular values of the dimensionless (scaled) J_v at or below this count as zero."""
RANK_BAND = 100.0
"""A rank decision is ambiguous when a singular value lies within this factor of RANK_TOL."""
GRAM_SHIFT = 1e-10
"""Relative shift mu of a Gram matrix M^T M (times its mean diagonal) before a sparse
Cholesky factorisation: keeps it positive definite without moving singular values
above sqrt(mu) noticeably (used by the sparse null space and the minimum-norm solves)."""
TIE = 1e-6
"""Relative difference below which two candidate hinges count as equally good (ties
go to the lowest id, so the choice of independent hinges is deterministic)."""

# ---------------------------------------------------------------- kinematics: geometry and motion
DEGENERATE_AREA = 1e-9
"""A wall whose area is below this fraction of its longest edge squared is degenerate."""
DEGENERATE_EDGE = 1e-9
"""An edge shorter than this fraction of the characteristic length is degenerate."""
RESIDUAL_TOL = 1e-9
"""Default largest constraint residual accepted after a simulation step (characteristic
lengths; driven angles in rad)."""
COLLISION_TOL = 1e-6
"""Penetration below this (characteristic lengths) is contact, not collision."""

# ---------------------------------------------------------------- templates, shapes and mapping quality
TEMPLATE_RTOL = 1e-9
"""Template checks, relative to the mean edge length: face planarity, cell convexity,
edge lengths, and (relative to one period) the fractional coordinates of lattice points."""
DEGENERATE_CORNER = 1e-6
"""A mapped cell is inverted or degenerate when a corner tetrahedron's volume is at most this
fraction of the cell's mean corner volume in the reference, times the mapping's mean volume
ratio (so the test does not depend on the mapping's scale): exactly flat corners (four vertices
snapped onto one plane) and round-off count, thin but valid cells (ratios of 1e-3) do not. The
foldover-free untangler holds every tetrahedron's ``det J`` above it (relative to the element's own
reference volume)."""
ON_SURFACE_TOL = 1e-6
"""Relative to the template's size: a boundary vertex farther than this from the target's surface
is off it (a mapping that must put the boundary on the surface is warned about it)."""
OUTSIDE_TOL = 1e-9
"""Relative to the template's size: a vertex this far outside the target still counts as on it."""
SIDE_TOL = 1e-9
"""Signed distance (mm) within which a point counts as on a shape's surface when shapes are
combined: inside a union or intersection, outside a difference's subtracted shapes."""
