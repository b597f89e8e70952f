import numpy as np
import pytest
from archcad_shapes import analytic as A  # noqa: N812 - short alias for many shapes
from archcad_shapes.plugins import SHAPES
from pydantic import ValidationError

from archcad.context import Context
from archcad.errors import GeometryError
from archcad.target import Difference, TargetShape, Transformed, Union, rotation_matrix, sobol_centroid

SHAPE_CASES = [
    A.Sphere(2.0),
    A.Ellipsoid([1, 2, 3]),
    A.Box([1, 2, 3]),
    A.Revolution([-1, 1], [1, 0], "cone"),
    A.Revolution([-1, 1], [1.5, 0.5], "frustum"),
    A.Hyperboloid(1, 2, 3),
    A.Torus(3, 1),
    A.TwistedPrism(4, 1, 3, 90),
    A.Extrusion([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], 0.5),
]


@pytest.mark.parametrize("shape", SHAPE_CASES, ids=repr)
def test_volume_matches_monte_carlo_and_samples_lie_inside(shape):
    rng = np.random.default_rng(0)
    lo, hi = shape.bounds
    u = rng.uniform(lo, hi, (400_000, 3))
    estimate = np.prod(hi - lo) * shape.contains(u).mean()
    assert estimate == pytest.approx(shape.volume, rel=0.01)
    assert shape.contains(shape.sample(5000, rng)).all()


@pytest.mark.parametrize(
    "shape",
    [*SHAPE_CASES, Transformed(A.Revolution([0, 2], [1, 0]), rotation_matrix([30, 0, 10]), [1, 2, 3])],
    ids=repr,
)
def test_the_exact_centroid_is_the_centre_of_mass(shape):
    # Against the generic quasi-Monte-Carlo estimate of the base class (~1e-4 of the box).
    estimate = sobol_centroid(shape.contains, shape.bounds, log2_points=20)
    assert np.abs(shape.centroid - estimate).max() < 1e-3 * np.ptp(shape.bounds, axis=0).max()
    assert type(shape).centroid is not TargetShape.centroid


@pytest.mark.parametrize("shape", SHAPE_CASES, ids=repr)
def test_projection_is_the_closest_surface_point(shape):
    rng = np.random.default_rng(1)
    lo, hi = shape.bounds
    points = rng.uniform(lo - 0.2, hi + 0.2, (300, 3))
    projected = shape.project(points)
    d = np.linalg.norm(projected - points, axis=1)
    # No sampled surface point is closer: compare with a dense cloud of near-surface points.
    cloud = rng.uniform(lo - 0.01, hi + 0.01, (200_000, 3))
    inside = shape.contains(cloud)
    near = shape.project(cloud[inside][:20_000])
    brute = np.min(np.linalg.norm(near[None, :, :] - points[:50, None, :], axis=2), axis=1)
    assert np.all(d[:50] <= brute + 1e-9)


def test_parameters_are_validated_with_the_key_named():
    by_name = {s.name: s for s in SHAPES}
    with pytest.raises(ValidationError, match="radius"):
        by_name["sphere"].Params(radius=0)
    with pytest.raises(ValidationError, match="height"):
        by_name["cone"].Params(radius=1, height=0)
    with pytest.raises(ValidationError, match="minor_radius"):
        by_name["torus"].Params(major_radius=1, minor_radius=2)
    with pytest.raises(ValidationError, match="outline"):
        by_name["extrusion"].Params(outline=[[0, 0], [1, 1], [2, 2]], height=1)


def test_every_shape_plugin_builds():
    ctx = Context()
    params = {
        "sphere": {"radius": 1},
        "ellipsoid": {"radii": [1, 2, 3]},
        "box": {"size": [1, 2, 3]},
        "cylinder": {"radius": 1, "height": 2},
        "cone": {"radius": 1, "height": 2},
        "frustum": {"bottom_radius": 2, "top_radius": 1, "height": 2},
        "hyperboloid": {"waist_radius": 1, "end_radius": 2, "height": 3},
        "torus": {"major_radius": 3, "minor_radius": 1},
        "twisted_prism": {"radius": 1, "height": 3},
        "extrusion": {"outline": [[0, 0], [1, 0], [0, 1]], "height": 1},
    }
    for plugin in SHAPES:
        if plugin.name in params:
            shape = plugin.build(plugin.Params(**params[plugin.name]), ctx)
            assert shape.volume > 0


def test_union_of_disjoint_shapes_has_the_exact_volume():
    from archcad.target import Transformed

    a = A.Sphere(1)
    b = Transformed(A.Sphere(1), translation=[3, 0, 0])
    assert Union([a, b]).volume == pytest.approx(2 * a.volume, rel=1e-12)
    assert Difference([A.Box([4, 4, 4]), A.Sphere(1)]).volume == pytest.approx(64 - a.volume, rel=5e-3)


def test_mesh_targets_need_a_watertight_mesh(tmp_path):
    import trimesh
    from archcad_shapes.meshes import load_mesh

    box = trimesh.creation.box(extents=[1, 2, 3])
    cone = trimesh.creation.cone(radius=1.0, height=2.0, sections=64)  # apex up, base at z = 0
    cone.export(tmp_path / "cone.stl")
    assert load_mesh(tmp_path / "cone.stl", "file").centroid == pytest.approx([0, 0, 0.5], abs=1e-9)
    good = tmp_path / "box.stl"
    box.export(good)
    shape = load_mesh(good, "target.params.file")
    assert shape.volume == pytest.approx(6.0)
    assert shape.contains(np.array([[0, 0, 0], [2, 0, 0]])).tolist() == [True, False]
    open_mesh = trimesh.Trimesh(box.vertices, box.faces[:-1], process=False)
    bad = tmp_path / "open.ply"
    open_mesh.export(bad)
    with pytest.raises(GeometryError, match=r"target.params.file: .* is not watertight"):
        load_mesh(bad, "target.params.file")


def test_twisted_prism_projection_of_far_points_is_the_closest():
    # Far from a twisted face its distance has several local minima; a fine grid of the
    # side faces and the caps is never closer than the projection.
    prism = A.TwistedPrism(4, 30, 60, 45)
    points = np.random.default_rng(3).uniform(-45, 45, (200, 3))
    d = np.linalg.norm(prism.project(points) - points, axis=1)
    s, z = (g.ravel() for g in np.meshgrid(np.linspace(0, 1, 200), np.linspace(-30, 30, 300)))
    faces = []
    for k in range(4):
        a = np.tile(prism.polygon[k], (s.size, 1))
        e = np.tile(prism.polygon[(k + 1) % 4] - prism.polygon[k], (s.size, 1))
        faces.append(prism._side_point(a, e, s, z))
    cloud = np.vstack(faces)
    brute = np.array([np.linalg.norm(cloud - p, axis=1).min() for p in points])
    assert np.all(d <= brute + 1e-9)
    assert np.allclose(prism.project(prism.project(points)), prism.project(points), atol=1e-9)


def test_the_projection_onto_a_union_is_the_closest_point_of_its_surface_seams_included():
    # The box-and-sphere of the mapping matrix: the sphere bulges out of the box's end and
    # sides. A point near the end face inside both has neither part's closest point on the
    # union's surface (the box's lies inside the sphere, the sphere's inside the box): its
    # closest point lies on the seam where the two surfaces meet, or elsewhere on a part.
    box, ball = A.Box([30, 15, 15]), Transformed(A.Sphere(10), translation=[15, 0, 0])
    union = Union([box, ball])
    rng = np.random.default_rng(5)
    u, w = (g.ravel() for g in np.meshgrid(np.linspace(0, 1, 400), np.linspace(0, 1, 400)))
    sphere = np.column_stack([np.cos(2 * np.pi * u) * np.sin(np.pi * w), np.sin(2 * np.pi * u) * np.sin(np.pi * w)])
    sphere = np.column_stack([sphere, np.cos(np.pi * w)])
    cloud = [np.array([15.0, 0.0, 0.0]) + 10 * sphere]
    for axis in range(3):
        for side in (-1, 1):
            face = rng.uniform(-0.5, 0.5, (60_000, 3)) * [30, 15, 15]
            face[:, axis] = side * [15, 7.5, 7.5][axis]
            cloud.append(face)
    cloud = np.vstack(cloud)
    cloud = cloud[np.abs(union.signed_distance(cloud)) <= 1e-9]  # the union's surface, densely
    # points within 1.5 mm of the surface near the seam, and one on the end face inside the sphere
    near = cloud[np.abs(cloud[:, 0] - 15) < 8]
    points = near[rng.choice(len(near), 400)] + rng.uniform(-1.5, 1.5, (400, 3))
    points = np.vstack([points, [[14.9, 2.7, -2.4], [15.0, 2.7, -2.4]]])
    projected = union.project(points)
    d_box, d_ball = box.signed_distance(projected), ball.signed_distance(projected)
    on_box, on_ball = np.abs(d_box) <= 1e-9, np.abs(d_ball) <= 1e-9
    assert np.all((on_box & (d_ball >= -1e-9)) | (on_ball & (d_box >= -1e-9)))  # on the union's surface
    d = np.linalg.norm(projected - points, axis=1)
    brute = np.array([np.linalg.norm(cloud - p, axis=1).min() for p in points])
    assert np.all(d[:-2] <= brute[:-2] + 1e-9)  # never farther than the nearest point of the dense surface
    # 6.4 mm deep the seam's distance has several local minima: one of them, within 0.1 %
    assert np.all(d[-2:] <= 1.001 * brute[-2:])
    assert np.allclose(union.project(projected), projected, atol=1e-9)
