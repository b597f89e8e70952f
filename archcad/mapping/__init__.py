"""The mapping toolkit: what every volumetric mapping plugin builds on.

A mapping moves the template's vertices (cells and faces unchanged) so that the
union of its cells fills the target shape. The built-in ``ot`` and ``harmonic``
plugins are made of these pieces, and a new mapping can be too:

- :mod:`~archcad.mapping.alignment`: the source region (exact volume and centroid)
  and its alignment to the target (same centroid, same volume): :func:`align`,
  :class:`Region`, :class:`Alignment`, :func:`target_centroid`, :func:`tetrahedra`, and the
  template stretched onto the target's bounding box: :func:`box_fit`;
- :mod:`~archcad.mapping.boundary`: the template's boundary vertices and surface
  triangles: :func:`boundary_vertices`, :func:`boundary_triangles`;
- :mod:`~archcad.mapping.laplace`: the sparse harmonic (Laplace) solve for interior
  vertices: :func:`harmonic_interior`, :func:`inverted_cells`, :func:`tet_mesh`, and
  :func:`untangle` (the repair of inverted cells near the surface, now by the
  foldover-free optimisation);
- :mod:`~archcad.mapping.foldover`: foldover-free maps: untangling and optimisation
  with a barrier that keeps every tetrahedron of the cells positive, surface vertices
  on the surface: :func:`foldover_free`, :class:`Untangled`;
- :mod:`~archcad.mapping.placement`: the feature-aware placement of the boundary on a
  target with flat caps and sharp rims (no cell left flat on a cap):
  :func:`place_boundary`, :class:`BoundaryPlacement`;
- :mod:`~archcad.mapping.star`: the template mapped with its boundary along rays from the
  centre of a star-shaped target (every boundary vertex on the surface, passing over the
  target's edges), the start both built-in mappings take where their own leaves a cell
  invalid: :func:`star_chart`, :func:`star_start`, :func:`star_centre`, :class:`StarChart`;
- :mod:`~archcad.mapping.topology`: the template's topology against the target's
  (Euler characteristic of the boundary surfaces): :func:`check_topology`,
  :func:`solid_euler_characteristic`, :func:`surface_euler_characteristic`, :func:`describe_topology`;
- :mod:`~archcad.mapping.cache`: the content-addressed disk cache of mapping results
  under ``Context.cache_dir``: :func:`cached`, :func:`cache_key`, :func:`load_cached`,
  :func:`store_cached`.

Importing any of them is light (numpy only): scipy.sparse loads when the Laplace
solve or the untangling first runs, so a plugin may import them at the top of its modules and
``archcad --help`` stays fast. The names in ``__all__`` (here and in each module)
are the public API; anything else, in particular a name starting with ``_``, may
change without notice.
"""

from __future__ import annotations

from archcad.mapping.alignment import Alignment, Region, align, box_fit, target_centroid, tetrahedra
from archcad.mapping.boundary import boundary_triangles, boundary_vertices
from archcad.mapping.cache import CODE_VERSION, cache_key, cached, load_cached, store_cached
from archcad.mapping.foldover import Untangled, foldover_free
from archcad.mapping.laplace import harmonic_interior, inverted_cells, tet_mesh, untangle
from archcad.mapping.placement import BoundaryPlacement, place_boundary
from archcad.mapping.star import StarChart, star_centre, star_chart, star_start
from archcad.mapping.topology import (
    check_topology,
    describe_topology,
    solid_euler_characteristic,
    surface_euler_characteristic,
)

__all__ = [
    "CODE_VERSION",
    "Alignment",
    "BoundaryPlacement",
    "Region",
    "StarChart",
    "Untangled",
    "align",
    "boundary_triangles",
    "boundary_vertices",
    "box_fit",
    "cache_key",
    "cached",
    "check_topology",
    "describe_topology",
    "foldover_free",
    "harmonic_interior",
    "inverted_cells",
    "load_cached",
    "place_boundary",
    "solid_euler_characteristic",
    "star_centre",
    "star_chart",
    "star_start",
    "store_cached",
    "surface_euler_characteristic",
    "target_centroid",
    "tet_mesh",
    "tetrahedra",
    "untangle",
]
