from contextlib import contextmanager

import numpy as np
import pytest
from archcad_harmonic.mapping import Harmonic, HarmonicParams
from archcad_honeycombs import Honeycomb, HoneycombParams
from archcad_ot.mapping import OptimalTransport, OTParams
from archcad_shapes import analytic as A  # noqa: N812 - short alias for many shapes
from pydantic import ValidationError
from targets import NAMED_TARGETS

import archcad
from archcad.context import Context, Progress, ProgressTask
from archcad.errors import ConvergenceError, MappingError
from archcad.kinds import Mapping, MappingResult, PluginParams
from archcad.mapping import align, boundary_vertices, box_fit
from archcad.plugins import Registry
from archcad.structure.geometry import cell_volumes
from archcad.structure.quality import mapping_quality
from archcad.structure.template import Template
from archcad.target import Difference, Transformed

FAST = OTParams(samples=4000)


@pytest.fixture(scope="module")
def block():
    return Honeycomb().build(HoneycombParams(number=22, repeat=(2, 2, 2), edge=10), Context())


def _centre(template: Template) -> np.ndarray:
    return (template.vertices.min(axis=0) + template.vertices.max(axis=0)) / 2


def test_ot_onto_the_same_cube_is_nearly_the_identity(block):
    cube = Transformed(A.Box([20, 20, 20]), translation=_centre(block))
    result = OptimalTransport().map(block, cube, FAST, Context())
    assert np.abs(result.template.vertices - block.vertices).max() < 0.3  # mm, edge 10
    assert result.details["solver"] == "back-and-forth"


def test_harmonic_onto_the_same_cube_is_the_identity(block):
    cube = Transformed(A.Box([20, 20, 20]), translation=_centre(block))
    mapped = Harmonic().map(block, cube, HarmonicParams(), Context()).template
    assert np.abs(mapped.vertices - block.vertices).max() < 0.2


def test_harmonic_with_the_transport_boundary_map(block):
    sphere = A.Sphere(12.0)
    result = Harmonic().map(block, sphere, HarmonicParams(boundary="ot", samples=4000), Context())
    q = mapping_quality(block, result.template, sphere)
    assert q.inverted_cells == 0
    assert q.boundary_distance_max < 1e-9
    assert result.details["ot"]["solver"] == "back-and-forth"


def test_ot_onto_a_sphere_keeps_volume_fractions_and_snaps_the_boundary(block):
    sphere = A.Sphere(12.0)
    result = OptimalTransport().map(block, sphere, FAST, Context())
    q = mapping_quality(block, result.template, sphere)
    assert q.inverted_cells == 0
    # Each of the 8 cubes maps to an eighth of the ball: fractions within 5 %.
    fractions = cell_volumes(result.template) / cell_volumes(result.template).sum()
    assert np.abs(fractions * 8 - 1).max() < 0.05
    assert q.boundary_distance_max < 1e-9
    report = result.details
    assert report["l1_mass_error"] <= FAST.max_l1_error
    assert report["mass_error_unit"] == "grid cell"
    assert report["max_mass_error"] >= report["interior_mass_error"]
    # samples are the grid cells the source covers
    assert 0.8 * FAST.samples < report["source_cells"] < 1.5 * FAST.samples


def test_a_cube_maps_onto_a_ball_with_the_symmetry_of_both():
    # Source and target are symmetric under every mirror x_k -> -x_k: so is the optimal map.
    grid = Honeycomb().build(HoneycombParams(number=22, repeat=(4, 4, 4), edge=5), Context())
    sphere = A.Sphere(12.0)
    params = OTParams(samples=8000, snap_boundary=False)
    images = OptimalTransport().map(grid, sphere, params, Context()).template.vertices
    centre = grid.vertices.mean(axis=0)
    index = {tuple(np.rint((v - centre) / 2.5).astype(int)): i for i, v in enumerate(grid.vertices)}
    for axis in range(3):
        mirror = np.array([index[(*k[:axis], -k[axis], *k[axis + 1 :])] for k in index])
        reflected = images[mirror] * np.where(np.arange(3) == axis, -1.0, 1.0)
        assert np.abs(images[list(index.values())] - reflected).max() < 1e-5 * sphere.radius


def test_nearest_sample_images_without_snapping_stay_near_the_surface(block):
    sphere = A.Sphere(12.0)
    params = OTParams(samples=4000, interpolation="nearest", snap_boundary=False)
    result = OptimalTransport().map(block, sphere, params, Context())
    q = mapping_quality(block, result.template, sphere)
    step = result.details["grid_step"]
    assert q.inverted_cells == 0
    assert q.boundary_distance_mean < step
    assert q.boundary_distance_max < 2 * step  # the cube's corners: the map is singular there


def test_same_seed_same_result_and_the_cache_is_used(block, tmp_path):
    sphere = A.Sphere(12.0)

    def run(params=FAST, seed=3, cache_dir=tmp_path):
        log = _Recorder()
        result = OptimalTransport().map(block, sphere, params, Context(seed=seed, cache_dir=cache_dir, progress=log))
        return result, any("from the cache" in message for message in log.messages)

    (a, a_hit), (b, b_hit), (c, c_hit) = run(), run(), run(cache_dir=None)
    assert (a_hit, b_hit, c_hit) == (False, True, False)
    assert len(list((tmp_path / "mapping").iterdir())) == 1
    assert np.array_equal(a.template.vertices, b.template.vertices)
    assert np.array_equal(a.template.vertices, c.template.vertices)
    # A hit gives the same report, so a rebuild writes the same report bytes.
    assert a.details == b.details
    # No random numbers: another seed (a sweep over seeds) finds the same entry.
    d, d_hit = run(seed=4)
    assert d_hit and np.array_equal(a.template.vertices, d.template.vertices)
    _, other_hit = run(params=OTParams(samples=5000))
    assert not other_hit and len(list((tmp_path / "mapping").iterdir())) == 2


class _Recorder(Progress):
    """A progress sink that keeps every update."""

    def __init__(self):
        self.updates = []
        self.messages = []

    def log(self, message):
        self.messages.append(message)

    @contextmanager
    def task(self, description, total=None):
        recorder = self

        class Task(ProgressTask):
            def update(self, *, completed=None, total=None, description=None):
                recorder.updates.append((completed, description))

        yield Task()


def test_progress_reports_every_iteration(block):
    progress = _Recorder()
    result = OptimalTransport().map(block, A.Sphere(12.0), FAST, Context(progress=progress))
    assert len(progress.updates) == result.details["iterations"] + 1
    assert "largest cell error" in progress.updates[-1][1]


def test_bad_input_names_the_spec_key(block):
    with pytest.raises(ValidationError, match="samples"):
        OTParams(samples=10)
    with pytest.raises(ValidationError, match="lines"):
        OTParams(lines=3)
    with pytest.raises(MappingError, match="target"):
        OptimalTransport().map(block, None, FAST, Context())
    with pytest.raises(MappingError, match=r"mapping\.params\.samples"):
        from archcad_ot.mapping import _check_memory

        _check_memory(1e13)
    with pytest.raises(ConvergenceError, match=r"mapping\.params"):
        strict = OTParams(samples=4000, max_iterations=2, max_l1_error=1e-6)
        OptimalTransport().map(block, A.Sphere(12), strict, Context())
    empty = Template(np.zeros((0, 3)), [], [0], [0])
    with pytest.raises(MappingError, match="template"):
        OptimalTransport().map(empty, A.Sphere(1), FAST, Context())


def test_harmonic_box_start_of_a_flat_template_names_the_spec_key(block):
    flat = block.with_vertices(block.vertices * [1.0, 1.0, 0.0])
    with pytest.raises(MappingError, match=r"^mapping\.params\.boundary: 'box': .*extent along x, y and z"):
        Harmonic().map(flat, A.Sphere(10.0), HarmonicParams(), Context())


def test_planar_mapping_onto_a_convex_outline():
    layer = Honeycomb().build(HoneycombParams(number=22, repeat=(3, 3, 1), edge=10), Context())
    hexagon = [[20 * np.cos(a), 20 * np.sin(a)] for a in np.linspace(0, 2 * np.pi, 7)[:-1]]
    outline = A.Extrusion(hexagon, 5.0)
    params = OTParams(samples=4000, planar=True)
    mapped = OptimalTransport().map(layer, outline, params, Context()).template
    q = mapping_quality(layer, mapped, outline)
    assert q.inverted_cells == 0
    assert q.vertices_outside == 0
    assert np.allclose(np.unique(np.round(mapped.vertices[:, 2], 9)), [-2.5, 2.5])


def test_planar_mapping_onto_an_l_shaped_outline_repairs_the_cell_over_the_notch():
    # The optimal map tears at the notch of an L and folds the cell over it; the repair
    # untangles it with every vertex on the extruded outline's surface and pulls its centre
    # back inside the outline.
    layer = Honeycomb().build(HoneycombParams(number=22, repeat=(3, 3, 1), edge=10), Context())
    outline = A.Extrusion([[0, 0], [40, 0], [40, 20], [20, 20], [20, 40], [0, 40]], 5.0)
    params = OTParams(samples=4000, planar=True)
    result = OptimalTransport().map(layer, outline, params, Context())
    q = mapping_quality(layer, result.template, outline)
    repair = result.details["snap_repair"]
    assert repair["inverted_after_snap"] > 0 and repair["outside_after_snap"] > 0
    assert q.inverted_cells == 0
    assert q.cell_centres_outside == 0 and repair["outside_after_repair"] == 0
    assert q.vertices_outside == 0 and q.boundary_distance_max < 1e-9
    assert np.allclose(np.unique(np.round(result.template.vertices[:, 2], 9)), [-2.5, 2.5])


NAMED = NAMED_TARGETS


def _size(target) -> float:
    lo, hi = target.bounds
    return float(np.max(hi - lo))


def test_cells_inverted_by_snapping_are_repaired():
    # A cube block in a cone: the closest points of vertices near the apex fold a cell.
    block = Honeycomb().build(HoneycombParams(number=22, repeat=(2, 2, 2), edge=10), Context())
    cone = NAMED["cone"]
    result = OptimalTransport().map(block, cone, OTParams(samples=8000), Context())
    repair = result.details["snap_repair"]
    assert repair["inverted_after_snap"] > 0
    assert repair["inverted_after_repair"] == 0
    q = mapping_quality(block, result.template, cone)
    assert q.inverted_cells == 0
    assert q.boundary_distance_max < 1e-6


@pytest.mark.parametrize("second_is_clean", [True, False])
def test_a_failed_repair_after_snapping_starts_again_from_the_bounding_box(block, monkeypatch, second_is_clean):
    # The first repair is made to report a vertex left off the surface: the boundary is placed
    # again from the box fit and that result kept only when it is clean.
    import archcad_ot.mapping as ot

    sphere = A.Sphere(12.0)
    calls = []
    real_repair = ot._repair

    def repair(template, vertices, surface, target, restricted=None):
        out, details = real_repair(template, vertices, surface, target, restricted)
        calls.append((vertices[surface].copy(), out))
        if len(calls) == 1 or not second_is_clean:
            details = {**details, "off_surface": 1}
        return out, details

    monkeypatch.setattr(ot, "_repair", repair)
    progress = _Recorder()
    params = FAST.model_copy(update={"star_start": False})  # the third start has its own test
    images, report = ot.transport_vertices(block, sphere, params, Context(progress=progress))
    assert any("vertices off the surface: 1" in m and "bounding box" in m for m in progress.messages)
    second = report["snap_repair"]["second_start"]
    assert len(calls) == 2 and second["boundary"] == "bounding box" and second["kept"] is second_is_clean
    fitted, _ = box_fit(block, sphere)
    boundary = boundary_vertices(block)
    assert np.allclose(calls[1][0], sphere.project(fitted[boundary]))  # the second start's placed boundary
    assert not np.allclose(calls[0][0], calls[1][0])
    assert np.array_equal(images, calls[1][1] if second_is_clean else calls[0][1])


def test_a_clean_repair_after_snapping_needs_no_second_start(block, monkeypatch):
    import archcad_ot.mapping as ot

    _, report = ot.transport_vertices(block, A.Sphere(12.0), FAST, Context())
    assert "second_start" not in report["snap_repair"]
    # and the designer can turn it off: a failed repair is then kept as it is
    real_repair = ot._repair

    def failing_repair(*args):
        out, details = real_repair(*args)
        return out, {**details, "off_surface": 1}

    monkeypatch.setattr(ot, "_repair", failing_repair)
    params = FAST.model_copy(update={"second_start": False, "star_start": False})
    _, report = ot.transport_vertices(block, A.Sphere(12.0), params, Context())
    assert report["snap_repair"]["off_surface"] == 1 and "second_start" not in report["snap_repair"]
    assert "star_start" not in report["snap_repair"]


def test_where_both_repairs_fail_ot_maps_along_rays_from_the_centre(block, monkeypatch):
    import archcad_ot.mapping as ot

    sphere = A.Sphere(12.0)
    real_repair = ot._repair

    def failing_repair(*args):
        out, details = real_repair(*args)
        return out, {**details, "off_surface": 1}

    monkeypatch.setattr(ot, "_repair", failing_repair)
    progress = _Recorder()
    images, report = ot.transport_vertices(block, sphere, FAST, Context(progress=progress))
    star = report["snap_repair"]["star_start"]
    assert report["snap_repair"]["second_start"]["kept"] is False
    assert star["kept"] is True and star["tried"] >= 1 and np.allclose(star["centre"], 0.0, atol=0.5)
    assert any("rays from the target's centre" in m for m in progress.messages)
    assert any("rays from the target's centre, start 1 of" in (d or "") for _, d in progress.updates)
    q = mapping_quality(block, block.with_vertices(images), sphere)
    assert q.inverted_cells == 0 and q.boundary_distance_max < 1e-9 * 24 and q.cell_centres_outside == 0


def _untangling_left_a_vertex_off(monkeypatch) -> list[np.ndarray]:
    """Make harmonic's untangling report one vertex off the surface; returns the untangled vertices it gave."""
    import dataclasses

    import archcad_harmonic.mapping as harmonic

    real = harmonic.foldover_free
    untangled = []

    def unclean(*args, **kwargs):
        result = dataclasses.replace(real(*args, **kwargs), off_surface=1)
        untangled.append(result.vertices)
        return result

    monkeypatch.setattr(harmonic, "foldover_free", unclean)
    return untangled


@pytest.mark.parametrize("star_start", [True, False])
def test_where_the_untangled_map_is_not_clean_harmonic_maps_along_rays_from_the_centre(block, monkeypatch, star_start):
    sphere = A.Sphere(12.0)
    untangled = _untangling_left_a_vertex_off(monkeypatch)
    progress = _Recorder()
    params = HarmonicParams(star_start=star_start)
    vertices, report = Harmonic()._map(block, sphere, params, Context(progress=progress))
    if not star_start:
        assert "star_start" not in report and np.array_equal(vertices, untangled[0])
        return
    assert report["star_start"]["kept"] is True and not np.array_equal(vertices, untangled[0])
    assert any("vertices off the surface: 1" in m and "rays" in m for m in progress.messages)
    q = mapping_quality(block, block.with_vertices(vertices), sphere)
    assert q.inverted_cells == 0 and q.boundary_distance_max < 1e-9 * 24 and q.cell_centres_outside == 0


def test_a_target_that_is_not_star_shaped_keeps_the_untangled_map_and_says_why(monkeypatch):
    ring = Honeycomb().build(
        HoneycombParams(number=22, ring={"inner_radius": 10, "outer_radius": 30, "height": 20}, edge=10), Context()
    )
    torus = NAMED["torus"]
    untangled = _untangling_left_a_vertex_off(monkeypatch)
    vertices, report = Harmonic()._map(ring, torus, HarmonicParams(), Context())
    assert report["star_start"]["kept"] is False and "not star-shaped" in report["star_start"]["reason"]
    assert np.array_equal(vertices, untangled[0])


def test_the_14_ball_with_its_shell_cells_maps_onto_the_box_and_sphere_union_along_rays():
    # Every boundary vertex of this ball is the apex of a corner made of boundary vertices only: the
    # closest points and the untangler's sliding leave some flat on the box's faces (both mappings'
    # own starts fail here); along rays from the centre every vertex stays on the surface and passes
    # over the box's edges.
    from targets import MATRIX_BLOCKS

    from archcad.mapping import star_chart

    ball = Honeycomb().build(MATRIX_BLOCKS["#14 ball"], Context())
    union = NAMED["union"]
    result = star_chart(ball, union, boundary_vertices(ball))
    assert result.clean
    q = mapping_quality(ball, ball.with_vertices(result.vertices), union)
    assert q.inverted_cells == 0 and q.min_fan_ratio > 0 and q.min_scaled_jacobian > 0
    assert q.boundary_distance_max < 1e-6 * 40
    assert q.cell_centres_outside == 0 and q.vertices_outside == 0


def test_a_cell_folded_over_a_sharp_edge_is_repaired_on_the_surface():
    # A cube's corner snapped onto a face of the prism instead of its edge: the repair
    # slides the surface vertices of the folded cells along the surface.
    block = Honeycomb().build(HoneycombParams(number=22, repeat=(4, 4, 4), edge=10), Context())
    prism = NAMED["twisted prism"]
    result = OptimalTransport().map(block, prism, OTParams(samples=8000), Context())
    repair = result.details["snap_repair"]
    q = mapping_quality(block, result.template, prism)
    assert repair["inverted_after_snap"] > 0
    assert q.inverted_cells == repair["inverted_after_repair"] == 0
    assert 0 < repair["slid_vertices"] < 5**3 - 3**3  # fewer than the block's boundary vertices
    assert q.boundary_distance_max < 1e-6 * 30


@pytest.mark.slow
def test_a_non_convex_union_maps_without_cells_leaving_it():
    block = Honeycomb().build(HoneycombParams(number=22, repeat=(3, 3, 3), edge=10), Context())
    target = NAMED["union"]
    mapped = OptimalTransport().map(block, target, OTParams(samples=20_000), Context()).template
    q = mapping_quality(block, mapped, target)
    assert q.cell_centres_outside == 0
    assert q.vertices_outside == 0


class _ProjectingOT(Mapping):
    """A stand-in 'ot' plugin: every aligned vertex onto the surface, so its boundary is the projection's."""

    name = "ot"
    description = "Closest points of the aligned template."

    class Params(PluginParams):
        samples: int = 100

    def __init__(self):
        self.samples = []

    def map(self, template, target, params, context):
        self.samples.append(params.samples)
        moved = target.project(align(template, target)(template.vertices))
        return MappingResult(template.with_vertices(moved), {"plugin": self.name, "solver": "closest point"})


def _registry(*mappings):
    class Local:
        @archcad.hookimpl
        def archcad_register_mappings(self, register):
            for mapping in mappings:
                register(mapping)

    return Registry(entry_points=False, plugins=[Local()])


def test_the_transport_boundary_comes_from_the_registered_ot_plugin(block):
    sphere = A.Sphere(12.0)
    stand_in = _ProjectingOT()
    context = Context(registry=_registry(Harmonic(), stand_in))
    result = Harmonic().map(block, sphere, HarmonicParams(boundary="ot", samples=4000), context)
    assert stand_in.samples == [4000]
    assert result.details["ot"] == {"solver": "closest point"}
    projected = Harmonic().map(block, sphere, HarmonicParams(boundary="project"), Context()).template
    np.testing.assert_array_equal(result.template.vertices, projected.vertices)


def test_the_transport_boundary_without_an_ot_plugin_names_the_spec_key(block):
    context = Context(registry=_registry(Harmonic()))
    with pytest.raises(MappingError, match=r"^mapping\.params\.boundary: .*'ot' mapping plugin.*not installed"):
        Harmonic().map(block, A.Sphere(12.0), HarmonicParams(boundary="ot"), context)
    assert Harmonic().map(block, A.Sphere(12.0), HarmonicParams(), context).template.n_cells == block.n_cells


@pytest.mark.parametrize("mapping", [OptimalTransport(), Harmonic()], ids=["ot", "harmonic"])
def test_a_block_onto_a_torus_is_refused_before_any_work(mapping, block, monkeypatch):
    # Topologies differ (a ball against a solid torus): a clear error naming both, what to use
    # instead, and nothing computed (the target's surface is never asked for).
    torus = NAMED["torus"]
    monkeypatch.setattr(type(torus), "project", lambda self, points: pytest.fail("mapping started"))
    with pytest.raises(MappingError) as error:
        mapping.map(block, torus, mapping.Params(), Context())
    message = str(error.value)
    assert message.startswith("template:")
    assert "genus 0" in message and "genus 1" in message and "Euler characteristic" in message
    assert "ring" in message


def test_a_ring_onto_a_ball_is_refused_naming_the_topologies():
    ring = Honeycomb().build(
        HoneycombParams(number=22, ring={"inner_radius": 10, "outer_radius": 30, "height": 20}, edge=10), Context()
    )
    with pytest.raises(MappingError, match=r"genus 1.*genus 0.*block"):
        Harmonic().map(ring, A.Sphere(20), HarmonicParams(), Context())


def test_harmonic_maps_a_block_onto_a_cube_with_a_corner_bitten_off_by_a_sphere():
    # A difference: its surface is the cube's faces outside the sphere, the sphere inside the cube and their seam.
    target = Difference([A.Box([30, 30, 30]), Transformed(A.Sphere(12), translation=[15, 15, 15])])
    template = Honeycomb().build(HoneycombParams(number=22, repeat=(3, 3, 3), edge=10), Context())
    result = Harmonic().map(template, target, HarmonicParams(), Context())
    q = mapping_quality(template, result.template, target)
    assert q.inverted_cells == 0 and q.min_scaled_jacobian > 0
    assert q.boundary_off_surface == 0 and q.boundary_distance_max < 1e-6 * 30
    assert q.cell_centres_outside == 0 and q.vertices_outside == 0
