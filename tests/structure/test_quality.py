import json
import warnings

import numpy as np
import pytest

from archcad.errors import ArchcadWarning, MappingError
from archcad.structure.quality import (
    check_inverted,
    corner_volumes,
    degenerate_cells,
    fan_volumes,
    mapping_quality,
    scaled_jacobians,
)
from archcad.structure.template import Template

CUBE = [[0, 2, 6, 4], [1, 5, 7, 3], [0, 4, 5, 1], [2, 3, 7, 6], [0, 1, 3, 2], [4, 6, 7, 5]]


def cube_template():
    vertices = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    return Template.from_cells(vertices, [CUBE], ["cube"])


def test_corner_volumes_of_a_unit_cube_are_one_sixth():
    assert np.allclose(corner_volumes(cube_template()), 1 / 6)


def test_a_cube_has_right_angled_corners_and_24_fan_tetrahedra_of_a_24th():
    t = cube_template()
    np.testing.assert_allclose(scaled_jacobians(t), 1.0)
    np.testing.assert_allclose(fan_volumes(t), 1 / 24)


def test_identity_mapping_has_no_inverted_cell_and_no_spread():
    t = cube_template()
    q = mapping_quality(t, t, None)
    assert q.inverted_cells == 0
    assert q.volume_cv == pytest.approx(0.0)
    assert q.min_scaled_jacobian == pytest.approx(1.0)
    assert q.min_fan_ratio == pytest.approx(1.0)
    assert type(q).from_json(json.loads(json.dumps(q.to_json()))) == q


def test_a_vertex_pushed_through_the_opposite_face_inverts_the_cell():
    t = cube_template()
    moved = t.vertices.copy()
    moved[0] = [1.5, 1.5, 1.5]
    q = mapping_quality(t, t.with_vertices(moved), None)
    assert q.inverted_cells == 1
    assert q.inverted == (0,)
    with pytest.raises(MappingError, match=r"mapping\.fail_on_inverted"):
        check_inverted(q, fail=True)
    with pytest.warns(ArchcadWarning, match="inverted or flattened 1 of 1"):
        check_inverted(q, fail=False)


def test_boundary_distance_is_measured_against_the_target():
    from archcad_shapes.analytic import Box

    t = cube_template()
    shifted = t.with_vertices(t.vertices - 0.5)
    q = mapping_quality(t, shifted, Box([1, 1, 1]))
    assert q.boundary_distance_max == pytest.approx(0.0, abs=1e-12)
    q2 = mapping_quality(t, shifted, Box([2, 2, 2]))
    assert q2.boundary_distance_max == pytest.approx(0.5)
    assert q2.vertices_outside == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_inverted(q2, fail=True)


def test_a_corner_flattened_onto_a_plane_counts_as_inverted():
    # Vertex 7 is (1, 1, 1); its neighbours (0, 1, 1), (1, 0, 1), (1, 1, 0) span the plane x + y + z = 2.
    t = cube_template()
    moved = t.vertices.copy()
    moved[7] = [2 / 3, 2 / 3, 2 / 3]  # onto that plane: a corner tetrahedron of volume exactly 0
    mapped = t.with_vertices(moved)
    assert corner_volumes(mapped).min() == pytest.approx(0.0, abs=1e-15)
    assert corner_volumes(mapped).min() >= -1e-15  # nothing negative: the old test passed it
    q = mapping_quality(t, mapped, None)
    assert q.inverted_cells == 1 and degenerate_cells(t, mapped).tolist() == [0]
    assert q.min_scaled_jacobian == pytest.approx(0.0, abs=1e-12)
    # A little back towards where it was, it is a valid (thin) cell again.
    moved[7] = [0.7, 0.7, 0.7]
    assert mapping_quality(t, t.with_vertices(moved), None).inverted_cells == 0


def test_the_degenerate_test_does_not_depend_on_the_mapping_s_scale():
    t = cube_template()
    moved = t.vertices.copy()
    moved[7] = [0.667, 0.667, 0.667]  # a corner of 1e-3 of its reference volume: thin, not degenerate
    ratios = []
    for scale in (1e-3, 1.0, 1e3):
        q = mapping_quality(t, t.with_vertices(moved * scale), None)
        assert q.inverted_cells == 0
        ratios.append(q.min_corner_ratio)
    assert ratios == pytest.approx([ratios[1]] * 3, rel=1e-9)


def test_the_quality_report_reads_back_with_its_new_fields():
    t = cube_template()
    moved = t.vertices.copy()
    moved[7] = [2 / 3, 2 / 3, 2 / 3]
    q = mapping_quality(t, t.with_vertices(moved), None)
    doc = json.loads(json.dumps(q.to_json()))
    assert {"min_fan_ratio", "min_scaled_jacobian"} <= set(doc)
    assert type(q).from_json(doc) == q


def test_boundary_vertices_off_the_surface_are_counted_and_warned_about_with_shell_cells_named():
    from archcad_shapes.analytic import Box

    from archcad.structure.quality import check_on_surface

    t = cube_template()  # one cube: every vertex on the boundary, a shell cell
    on = mapping_quality(t, t.with_vertices(t.vertices - 0.5), Box([1, 1, 1]))
    assert on.shell_cells == 1 and on.boundary_off_surface == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_on_surface(on, "ot")  # nothing off the surface: no warning
    moved = t.vertices - 0.5
    moved[7] *= 0.9  # one corner 0.05 inside the unit box, off its surface
    off = mapping_quality(t, t.with_vertices(moved), Box([1, 1, 1]))
    assert off.boundary_off_surface == 1
    assert off.boundary_distance_max == pytest.approx(0.05)
    with pytest.warns(
        ArchcadWarning,
        match=r"'ot' mapping left 1 of 8 boundary vertices .*1 of the template's 1 cells are shell .*keeps 0 cells",
    ):
        check_on_surface(off, "ot")
    assert type(off).from_json(json.loads(json.dumps(off.to_json()))) == off
