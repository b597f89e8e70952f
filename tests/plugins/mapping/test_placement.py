"""Feature-aware boundary placement: no cell left flat on a flat cap of the target, every vertex on the surface."""

import numpy as np
import pytest
from archcad_honeycombs import Honeycomb, HoneycombParams
from archcad_shapes import analytic as A  # noqa: N812 - short alias for the shapes
from hypothesis import given, settings
from hypothesis import strategies as st
from targets import NAMED_TARGETS

from archcad.context import Context
from archcad.errors import MappingError
from archcad.mapping import boundary_vertices, box_fit, foldover_free, harmonic_interior, place_boundary
from archcad.target import Transformed, rotation_matrix

CONE = A.Revolution([-15, 15], [15, 0], "cone")
FRUSTUM = A.Revolution([-15, 15], [15, 6], "frustum")
HYPERBOLOID = A.Hyperboloid(8, 14, 30)
SIZE = 30.0


@pytest.fixture(scope="module")
def block():
    """The #1 2^3 block (tetrahedra and octahedra; its corner tetrahedra have every vertex on the boundary)."""
    template = Honeycomb().build(HoneycombParams(number=1, repeat=(2, 2, 2), edge=10), Context())
    return template, boundary_vertices(template)


def _squashed_start(template, boundary, target, squash):
    """The block stretched onto the target's box, then narrowed about the axis: the corners come near the rims."""
    fitted, _ = box_fit(template, target)
    start = fitted[boundary].copy()
    start[:, :2] *= squash
    return fitted, start


def _flat_on_a_cap(template, boundary, points, target):
    """Cells whose every vertex lies in the plane of one cap of ``target``."""
    on = np.zeros((len(target.features().caps), template.n_vertices), dtype=bool)
    for k, cap in enumerate(target.features().caps):
        on[k, boundary] = np.abs((points[boundary] - cap.centre) @ cap.normal) <= 1e-9 * SIZE
    cell = template.face_cell[template.corner_face]
    v = template.face_vertices
    return {int(c) for k in range(on.shape[0]) for c in np.unique(cell) if on[k, v[cell == c]].all()}


def test_smooth_targets_and_unproblematic_starts_keep_the_closest_points_bit_for_bit(block):
    template, boundary = block
    sphere = A.Sphere(15)
    assert sphere.features() is None
    start = box_fit(template, sphere)[0][boundary]
    placed = place_boundary(template, boundary, start, sphere)
    assert not placed.applied and np.array_equal(placed.points, sphere.project(start))
    _, start = _squashed_start(template, boundary, FRUSTUM, 1.0)  # no cell would be flat: closest points
    placed = place_boundary(template, boundary, start, FRUSTUM)
    assert placed.flat_cells == 0 and np.array_equal(placed.points, FRUSTUM.project(start))


def test_a_corner_tetrahedron_at_the_frustums_rim_leaves_the_base_and_the_untangler_keeps_the_surface(block):
    template, boundary = block
    fitted, start = _squashed_start(template, boundary, FRUSTUM, 0.6)
    closest = FRUSTUM.project(start)
    assert _flat_on_a_cap(template, boundary, _with(fitted, boundary, closest), FRUSTUM)  # the problem
    placed = place_boundary(template, boundary, start, FRUSTUM)
    assert placed.flat_cells >= 1 and placed.left_caps >= 1
    vertices = _with(fitted, boundary, placed.points)
    assert not _flat_on_a_cap(template, boundary, vertices, FRUSTUM)
    assert np.max(np.linalg.norm(FRUSTUM.project(placed.points) - placed.points, axis=1)) < 1e-9 * SIZE
    moved = np.flatnonzero(np.any(placed.points != closest, axis=1))
    assert moved.size == placed.left_caps  # only the vertices that left a cap moved
    assert np.all(np.abs(placed.points[moved, 2]) < 15 - 0.05)  # off both caps' planes, by a margin
    interior, _ = harmonic_interior(template, boundary, placed.points, repair_iterations=0)
    untangled = foldover_free(template, interior, boundary, FRUSTUM.project, inside=FRUSTUM)
    assert untangled.inverted == 0 and untangled.off_surface == 0 and untangled.outside == 0


@pytest.mark.slow
def test_the_closest_points_alone_need_the_untanglers_last_resort_there(block):
    template, boundary = block
    _, start = _squashed_start(template, boundary, FRUSTUM, 0.6)
    interior, _ = harmonic_interior(template, boundary, FRUSTUM.project(start), repair_iterations=0)
    untangled = foldover_free(template, interior, boundary, FRUSTUM.project, inside=FRUSTUM)
    assert untangled.inverted == 0 and untangled.off_surface > 0  # valid, but vertices left off the surface


def _with(vertices, boundary, points):
    out = vertices.copy()
    out[boundary] = points
    return out


SHAPES = {
    "cone": CONE,
    "frustum": FRUSTUM,
    "hyperboloid": HYPERBOLOID,
    "twisted prism": A.TwistedPrism(4, 15, 30, 45),
    "box": A.Box([30, 20, 30]),
}


@settings(max_examples=40, deadline=None)
@given(
    shape=st.sampled_from(sorted(SHAPES)),
    squash=st.floats(0.3, 1.0),
    lift=st.floats(-3.0, 3.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_no_corner_is_left_flat_on_a_cap_and_every_vertex_is_on_the_surface(block, shape, squash, lift, seed):
    template, boundary = block
    target = SHAPES[shape]
    fitted, start = _squashed_start(template, boundary, target, squash)
    start = start + np.array([0.0, 0.0, lift]) + np.random.default_rng(seed).normal(0.0, 1.0, start.shape)
    placed = place_boundary(template, boundary, start, target)
    assert np.max(np.linalg.norm(target.project(placed.points) - placed.points, axis=1)) < 1e-9 * SIZE
    # A flat corner is left only where no vertex of it could leave its cap, and then counted.
    flat = _flat_corners(template, boundary, _with(fitted, boundary, placed.points), target)
    assert bool(flat) == (placed.inside_caps > 0)
    assert placed.applied == (placed.left_caps > 0)
    if target.features().off is None:  # every move goes to the side, where no corner is flat
        assert placed.inside_caps <= placed.flat_cells
    # The vertices that left a cap are off its plane by the margin at least.
    for ids, off in placed.restriction() or ():
        mine = np.isin(boundary, ids)
        assert np.allclose(off(placed.points[mine]), placed.points[mine], atol=1e-9 * SIZE)
    if not placed.applied:
        assert np.array_equal(placed.points, target.project(start))


def test_features_of_the_shapes():
    assert [c.normal.tolist() for c in CONE.features().caps] == [[0.0, 0.0, -1.0]]  # the apex is no cap
    assert [c.radius for c in FRUSTUM.features().caps] == [15.0, 6.0]
    assert [c.radius for c in HYPERBOLOID.features().caps] == pytest.approx([14.0, 14.0])
    for shape in (A.Sphere(15), A.Ellipsoid([18, 13, 11]), A.Torus(14, 7)):
        assert shape.features() is None
    # The side: on the surface, off the caps by the margin, the closest point where that is allowed.
    points = np.array([[0.0, 0.0, -20.0], [20.0, 0.0, -14.9], [0.0, 9.0, 0.0], [3.0, 4.0, 16.0]])
    side = FRUSTUM.features().side(points, 1.0)
    assert np.allclose(FRUSTUM.project(side), side, atol=1e-12)
    assert np.all((side[:, 2] >= -14.0 - 1e-12) & (side[:, 2] <= 14.0 + 1e-12))
    assert np.array_equal(side[2], FRUSTUM.project(points[2:3])[0])


def test_a_moved_target_moves_its_features_and_the_placement(block):
    template, boundary = block
    rotation = rotation_matrix([30.0, -20.0, 75.0])
    moved = Transformed(FRUSTUM, rotation=rotation, translation=[5.0, -2.0, 7.0])
    caps = moved.features().caps
    assert np.allclose([c.normal for c in caps], [rotation @ [0, 0, -1.0], rotation @ [0, 0, 1.0]])
    assert np.allclose(caps[1].centre, rotation @ [0, 0, 15.0] + [5.0, -2.0, 7.0])
    _, start = _squashed_start(template, boundary, FRUSTUM, 0.6)
    here = place_boundary(template, boundary, start, FRUSTUM)
    there = place_boundary(template, boundary, start @ rotation.T + [5.0, -2.0, 7.0], moved)
    assert there.left_caps == here.left_caps >= 1
    assert np.allclose(there.points, here.points @ rotation.T + [5.0, -2.0, 7.0], atol=1e-9)


def test_positions_of_the_wrong_shape_are_refused(block):
    template, boundary = block
    with pytest.raises(MappingError, match=r"positions: expected \(\d+, 3\)"):
        place_boundary(template, boundary, np.zeros((3, 3)), FRUSTUM)


def _flat_corners(template, boundary, points, target):
    """(cell, vertex) pairs whose vertex and every edge neighbour in the cell lie in one cap's plane."""
    v = template.face_vertices
    w = v[template.corner_next]
    cell = template.face_cell[template.corner_face]
    flat = set()
    on_boundary = np.zeros(template.n_vertices, dtype=bool)
    on_boundary[boundary] = True
    for cap in target.features().caps:
        on = on_boundary & (np.abs((points - cap.centre) @ cap.normal) <= 1e-9 * SIZE)
        for c, a in set(zip(cell.tolist(), v.tolist(), strict=True)):
            if on[a] and on[w[(cell == c) & (v == a)]].all():
                flat.add((c, a))
    return flat


@pytest.fixture(scope="module")
def ball():
    """The #14 ball of radius 20 mm: its cube at each pole has every vertex on the boundary."""
    template = Honeycomb().build(HoneycombParams(number=14, ball={"radius": 20.0}, edge=10), Context())
    return template, boundary_vertices(template)


def test_a_pole_cube_wholly_inside_the_base_gets_the_base_to_itself_and_no_corner_is_flat(ball):
    template, boundary = ball
    fitted, _ = box_fit(template, CONE)
    start = fitted[boundary].copy()
    start[:, :2] *= 0.5  # the whole lower cap of the ball projects onto the cone's base
    closest = _with(fitted, boundary, CONE.project(start))
    assert _flat_corners(template, boundary, closest, CONE)  # the problem: deep inside the base
    placed = place_boundary(template, boundary, start, CONE)
    vertices = _with(fitted, boundary, placed.points)
    assert not _flat_corners(template, boundary, vertices, CONE)
    assert np.max(np.linalg.norm(CONE.project(placed.points) - placed.points, axis=1)) < 1e-9 * SIZE
    # Every vertex that left the base is off its plane by the margin at least, and is named.
    moved = np.flatnonzero(np.any(placed.points != CONE.project(start), axis=1))
    assert set(boundary[moved].tolist()) <= set(placed.off_caps.tolist()) and placed.left_caps == placed.off_caps.size
    assert np.all(placed.points[np.isin(boundary, placed.off_caps), 2] > -15 + 0.05)
    ((ids, side),) = placed.restriction()
    assert np.array_equal(ids, placed.off_caps)
    assert np.all(side(np.array([[0.0, 0.0, -20.0], [3.0, 0.0, -14.99]]))[:, 2] > -15 + 0.05)
    # What stays on the base is a union of whole boundary faces (no vertex alone among side ones).
    on_base = np.abs(vertices[:, 2] + 15) <= 1e-9 * SIZE
    faces = np.flatnonzero(template.boundary_faces)
    covered = set()
    for f in faces:
        ids_f = template.face_vertices[template.face_offsets[f] : template.face_offsets[f + 1]]
        if on_base[ids_f].all():
            covered |= set(ids_f.tolist())
    assert covered == set(np.flatnonzero(on_base).tolist()) and covered


def test_vertices_kept_off_a_cap_by_the_untangler_end_off_it(ball):
    template, boundary = ball
    fitted, _ = box_fit(template, CONE)
    start = fitted[boundary]
    placed = place_boundary(template, boundary, start, CONE)
    assert placed.off_caps.size  # the pole cube's top vertices
    interior, _ = harmonic_interior(template, boundary, placed.points, repair_iterations=0)
    untangled = foldover_free(template, interior, boundary, CONE.project, inside=CONE, restricted=placed.restriction())
    assert untangled.inverted == 0 and untangled.off_surface == 0 and untangled.outside == 0
    assert np.all(untangled.vertices[placed.off_caps, 2] > -15 + 0.05)


def test_the_twisted_prisms_ends_are_caps_and_its_side_keeps_off_them():
    prism = A.TwistedPrism(4, 15, 30, 45)
    caps = prism.features().caps
    assert [c.normal.tolist() for c in caps] == [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]
    points = np.random.default_rng(3).uniform(-20, 20, (200, 3))
    side = prism.features().side(points, 2.0)
    assert np.max(np.linalg.norm(prism.project(side) - side, axis=1)) < 1e-9 * SIZE
    assert np.all(np.abs(side[:, 2]) <= 13.0 + 1e-9)
    closest = prism.project(points)
    kept = np.abs(closest[:, 2]) <= 13.0
    assert np.array_equal(side[kept], closest[kept])  # the closest point wherever that is allowed
    # Elsewhere: no point of the side within the allowed heights is nearer (a sampled check).
    s, z = np.meshgrid(np.linspace(0, 1, 60), np.linspace(-13, 13, 60))
    a, b = prism.polygon, np.roll(prism.polygon, -1, axis=0)
    samples = np.concatenate([prism._side_point(a[k], b[k] - a[k], s.ravel(), z.ravel()) for k in range(4)])
    far = points[~kept]
    nearest = np.min(np.linalg.norm(far[:, None, :] - samples[None], axis=2), axis=1)
    assert np.all(np.linalg.norm(side[~kept] - far, axis=1) <= nearest + 1e-6)


def test_a_boxs_faces_are_caps_and_off_one_face_is_the_nearest_point_of_the_others_by_the_margin():
    box = A.Box([30, 20, 10])
    features = box.features()
    assert len(features.caps) == 6
    assert np.allclose(
        [c.centre for c in features.caps], [[-15, 0, 0], [15, 0, 0], [0, -10, 0], [0, 10, 0], [0, 0, -5], [0, 0, 5]]
    )
    points = np.random.default_rng(5).uniform(-18, 18, (300, 3))
    grid = np.linspace(-1, 1, 41)
    u, v = np.meshgrid(grid, grid)
    for k, cap in enumerate(features.caps):
        off = features.off_cap(points, k, 2.0)
        assert np.max(np.linalg.norm(box.project(off) - off, axis=1)) < 1e-12
        assert np.all(np.abs((off - cap.centre) @ cap.normal) >= 2.0 - 1e-12)
        # No sampled point of the surface off the face by the margin is nearer.
        samples = []
        for j, other in enumerate(features.caps):
            if j == k:
                continue
            axes = [a for a in range(3) if other.normal[a] == 0]
            s = np.tile(other.centre, (u.size, 1))
            s[:, axes[0]] = u.ravel() * box.half[axes[0]]
            s[:, axes[1]] = v.ravel() * box.half[axes[1]]
            samples.append(s[np.abs((s - cap.centre) @ cap.normal) >= 2.0])
        samples = np.concatenate(samples)
        nearest = np.min(np.linalg.norm(points[:, None] - samples[None], axis=2), axis=1)
        assert np.all(np.linalg.norm(off - points, axis=1) <= nearest + 1e-9)


def test_a_unions_caps_are_its_parts_and_off_a_cap_stays_on_the_unions_surface():
    union = NAMED_TARGETS["union"]  # a 30 x 15 x 15 box and a sphere of radius 10 at its x = 15 end
    features = union.features()
    assert len(features.caps) == 6  # the box's faces; the sphere has none
    points = np.random.default_rng(7).uniform([-20, -12, -12], [28, 12, 12], (300, 3))
    for k, cap in enumerate(features.caps):
        off = features.off_cap(points, k, 1.0)
        assert np.max(np.abs(union.signed_distance(off))) < 1e-9
        # Off the plane by the margin, except near the sphere, where the box's faces are covered and
        # the sphere's points nearest the plane may lie within the margin (a few percent of the points)
        distance = np.abs((off - cap.centre) @ cap.normal)
        short = distance < 1.0 - 1e-6
        sphere = union.shapes[1]
        assert np.mean(short) < 0.05 and np.all(np.abs(sphere.signed_distance(off[short])) < 1e-6)


def test_features_without_off_leave_a_cap_for_the_side_and_a_moved_box_moves_its_off():
    assert FRUSTUM.features().off is None
    points = np.array([[0.0, 0.0, -14.0], [3.0, 1.0, 14.5]])
    features = FRUSTUM.features()
    assert np.array_equal(features.off_cap(points, 0, 1.0), features.side(points, 1.0))
    rotation = rotation_matrix([10.0, 20.0, 30.0])
    box = A.Box([30, 20, 10])
    moved = Transformed(box, rotation=rotation, translation=[1.0, 2.0, 3.0])
    there = moved.features().off_cap(points @ rotation.T + [1.0, 2.0, 3.0], 3, 2.0)
    here = box.features().off_cap(points, 3, 2.0)
    assert np.allclose(there, here @ rotation.T + [1.0, 2.0, 3.0])


def test_a_block_of_1_maps_onto_a_cube_with_its_corner_tetrahedra_across_the_edges():
    from archcad_harmonic.mapping import Harmonic, HarmonicParams

    from archcad.structure.quality import mapping_quality

    template = Honeycomb().build(HoneycombParams(number=1, repeat=(2, 2, 2), edge=10), Context())
    cube = A.Box([30, 30, 30])
    result = Harmonic().map(template, cube, HarmonicParams(), Context())
    q = mapping_quality(template, result.template, cube)
    assert result.details["placement"]["left_caps"] > 0
    assert q.inverted_cells == 0 and q.min_scaled_jacobian > 0
    assert q.boundary_distance_max < 1e-6 * 30 and q.vertices_outside == 0 and q.cell_centres_outside == 0
