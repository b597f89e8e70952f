"""Fig. 3 of the paper: rigid when fully connected, mobile after reconstruction, and the
same mobility on a sphere, a cone and a hyperboloid with the same graph and modules."""

from __future__ import annotations

import warnings

import pytest
from cells import SPECS

import archcad
from archcad.errors import ArchcadWarning

pytestmark = pytest.mark.slow  # four full builds; the bundled fig3 specs also build in tests/test_specs.py


@pytest.fixture(scope="module")
def designs(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")  # the sphere's mapping is computed once and reused
    built = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ArchcadWarning)  # dropped cells are reported in the topology
        for name in ("full", "sphere", "cone", "hyperboloid"):
            design = archcad.Pipeline.from_file(SPECS / f"fig3-{name}.yaml", cache_dir=cache)
            _ = design.kinematics
            built[name] = design
    return built


def test_template_is_tetrahedral_octahedral_with_at_most_40_cells(designs):
    template = designs["full"].mapping.template
    assert template.n_cells <= 40
    assert set(template.cell_kinds) == {"tetrahedron", "octahedron"}


def test_no_cell_is_inverted_and_the_boundary_is_on_every_shape(designs):
    for design in designs.values():
        quality = design.mapping.quality
        assert quality.inverted_cells == 0
        assert quality.boundary_off_surface == 0 and quality.cell_centres_outside == quality.vertices_outside == 0


def test_fully_connected_sphere_has_the_papers_cycles_and_is_rigid(designs):
    full = designs["full"]
    assert full.topology.cycles == 11
    assert full.kinematics.n_dof == 0


def test_reconstructed_sphere_has_five_cycles_and_moves(designs):
    sphere = designs["sphere"]
    assert sphere.topology.cycles == 5 and sphere.topology.assembly_cycles == 5
    assert sphere.kinematics.n_dof > 0


@pytest.mark.parametrize("shape", ["cone", "hyperboloid"])
def test_same_graph_and_modules_give_the_same_dof_on_other_shapes(designs, shape):
    sphere, other = designs["sphere"], designs[shape]
    assert sorted(other.topology.graph.edges) == sorted(sphere.topology.graph.edges)
    assert other.topology.modules == sphere.topology.modules
    assert other.kinematics.n_dof == sphere.kinematics.n_dof
