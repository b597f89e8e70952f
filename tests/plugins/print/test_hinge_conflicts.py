"""Hinge strips that meet at a vertex and overlap there (another strip, or another hinge's plate):
trimmed clear, reported, or refused."""

from __future__ import annotations

import json
import math
import re
import warnings

import numpy as np
import pytest
from archcad_print.meshes import prism_manifolds, union
from archcad_print.multijet import MultiJet
from archcad_print.overlap import DEPTH_TOLERANCE, convex_pieces, overlapping_pairs, penetration_depths
from archcad_print.params import MultiJetParams, SLAParams
from archcad_print.prisms import Prisms
from archcad_print.sla import SLA
from archcad_print.solids import checked_layout, lay_out
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from archcad.context import Context
from archcad.errors import FabricationError
from archcad.kinds import FabricationJob
from archcad.structure.model import Structure, TubeKind

LENGTH, WIDTH = 6.0, 4.0
PARAMS = {"plate_thickness": 0.8, "hinge_thickness": 0.6, "hinge_width": 0.4}


def two_hinges_at_a_vertex(gamma: float, phi: float = 40.0, phi_other: float | None = None) -> Structure:
    """Two hinges on edges from the origin at ``gamma`` degrees in the xy plane, folded to ``phi`` degrees
    (the second to ``phi_other``, if given).

    Each hinge joins two LENGTH x WIDTH walls that open away from the other hinge, so
    the walls never meet and the folds' outer sides (where a sharp fold's mitred strip
    sticks out most) face each other across the angle ``gamma``.
    """
    g = math.radians(gamma)
    z = np.array([0.0, 0.0, 1.0])
    edges = [np.array([1.0, 0.0, 0.0]), np.array([math.cos(g), math.sin(g), 0.0])]
    away = [np.array([0.0, -1.0, 0.0]), np.array([-math.sin(g), math.cos(g), 0.0])]
    vertices = [np.zeros(3), LENGTH * edges[0], LENGTH * edges[1]]
    walls = []
    for i, fold in enumerate((phi, phi if phi_other is None else phi_other)):
        half = math.radians(fold) / 2
        corners = []
        for sign in (1, -1):
            w = math.cos(half) * away[i] + sign * math.sin(half) * z
            vertices += [LENGTH * edges[i] + WIDTH * w, WIDTH * w]
            corners.append((len(vertices) - 2, len(vertices) - 1))
        (qa, ra), (qb, rb) = corners
        walls += [[0, 1 + i, qa, ra], [0, rb, qb, 1 + i]]  # the edge 0 -> 1 + i, then 1 + i -> 0
    n_w = len(walls)
    return Structure(
        vertices=np.array(vertices),
        wall_vertices=np.array(walls).ravel(),
        wall_offsets=np.arange(0, 4 * n_w + 1, 4),
        hinge_walls=np.array([[0, 1], [2, 3]]),
        hinge_vertices=np.array([[0, 1], [0, 2]]),
        wall_tube=np.arange(n_w),
        tube_face=np.zeros(n_w, dtype=int),
        tube_cells=np.tile([0, -1], (n_w, 1)),
        tube_kind=np.full(n_w, int(TubeKind.HALF)),
        tube_length=np.ones(n_w),
        vertex_cell=np.zeros(len(vertices), dtype=int),
        shrink=0.5,
    )


def _layout(structure, extents=None, **params):
    return lay_out(FabricationJob(structure, ("step",)), MultiJetParams(**{**PARAMS, **params}), extents=extents)


def _untrimmed(structure, end_gap=0.05):
    """The strips' extents before any trim: the walls' corners at the hinges are right
    angles and their other edges free, so each strip spans its whole edge less the end gaps."""
    return np.array([[end_gap, LENGTH - end_gap]] * structure.n_hinges)


def _overlap(prisms: Prisms) -> float:
    solids = prism_manifolds(prisms)
    return float(sum(s.volume() for s in solids) - union(solids).volume())


def _strip_overlap(solids) -> float:
    """Volume (mm³) the strips share with each other or with any plate, exactly (manifold3d).

    The toy's plates, not inset at the shared vertex, may meet each other there: each
    strip is measured against the union of the plates, whatever the plates share.
    """
    plates = union(prism_manifolds(solids.plates))
    into_plates = sum(
        plates.volume() + strip.volume() - union([plates, strip]).volume() for strip in prism_manifolds(solids.hinges)
    )
    return float(into_plates + _overlap(solids.hinges))


def _conflicts(structure, solids) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """(hinge, hinge) and (hinge, wall) pairs whose strip penetrates the other strip, or a plate
    that is not one of its own two, by the separating-axis depth."""
    strips, plates = convex_pieces(solids.hinges), convex_pieces(solids.plates)
    n_h, n_w = structure.n_hinges, structure.n_walls
    a, b = np.triu_indices(n_h, 1)
    deep = penetration_depths(strips, strips, a, b) > DEPTH_TOLERANCE
    h, w = (x.ravel() for x in np.meshgrid(np.arange(n_h), np.arange(n_w), indexing="ij"))
    foreign = ~(structure.hinge_walls[h] == w[:, None]).any(axis=1)
    h, w = h[foreign], w[foreign]
    enters = penetration_depths(strips, plates, h, w) > DEPTH_TOLERANCE
    strip_pairs = list(zip(a[deep].tolist(), b[deep].tolist(), strict=True))
    return strip_pairs, list(zip(h[enters].tolist(), w[enters].tolist(), strict=True))


def test_the_sharp_pair_overlaps_untrimmed_and_is_trimmed_clear():
    structure = two_hinges_at_a_vertex(30)
    before = _layout(structure, extents=_untrimmed(structure)).solids
    assert _overlap(before.hinges) > 0.01  # mm³: the outer mitres cross near the vertex
    solids = _layout(structure).solids
    (trim,) = solids.trims
    assert (trim.vertex, set(trim.others) | {trim.hinge}) == (0, {0, 1})
    assert trim.depth_mm > 0.1
    assert trim.length_mm == pytest.approx(LENGTH - 0.1 - trim.trimmed_mm)
    assert np.linalg.norm(solids.hinges.sweep[trim.hinge]) == pytest.approx(trim.length_mm)
    # Only the strip named is shortened, and only at the vertex named (the start of its edge).
    other = 1 - trim.hinge
    assert solids.extents[other] == pytest.approx(_untrimmed(structure)[other])
    assert solids.extents[trim.hinge, 1] == pytest.approx(LENGTH - 0.05)
    assert _overlap(solids.hinges) < 1e-9
    check = union(prism_manifolds(solids.plates) + prism_manifolds(solids.hinges))
    total = solids.plates.volumes().sum() + solids.hinges.volumes().sum()
    assert check.volume() == pytest.approx(total, rel=1e-9)


def test_the_trim_is_the_least_that_clears_plus_the_end_gap():
    structure = two_hinges_at_a_vertex(30)
    solids = _layout(structure).solids
    (trim,) = solids.trims
    h = trim.hinge
    for shortfall, overlaps in ((0.05 - 1e-4, False), (0.05 + 0.02, True)):
        extents = solids.extents.copy()
        extents[h, 0] -= shortfall
        strips = _layout(structure, extents=extents).solids.hinges
        assert (_overlap(strips) > 1e-9) == overlaps


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gamma=st.floats(5, 150), phi=st.floats(30, 120), phi_other=st.one_of(st.none(), st.floats(30, 300)))
@example(gamma=25.0, phi=116.0, phi_other=None)  # a strip that enters the other hinge's plate, found by hypothesis
@example(gamma=45.0, phi=45.0, phi_other=180.0)  # a sharp fold's strip deep in a flat hinge's plates
def test_resolved_strips_never_overlap_and_stay_printable(gamma, phi, phi_other):
    structure = two_hinges_at_a_vertex(gamma, phi, phi_other)
    try:
        solids = _layout(structure).solids
    except FabricationError as error:
        # The one refusal: a strip that no cut of at least its thickness clears.
        assert re.search(r"less than its thickness 0\.6 mm.*no printable resolution", str(error)), error
        return
    # No strip overlaps another strip or any plate (the toy's plates, not inset at the vertex, may meet there).
    assert _conflicts(structure, solids) == ([], [])
    assert _strip_overlap(solids) < 1e-9
    lengths = np.linalg.norm(solids.hinges.sweep, axis=1)
    assert (lengths >= PARAMS["hinge_thickness"]).all()
    untrimmed = _layout(structure, extents=_untrimmed(structure)).solids
    strip_pairs, plate_pairs = _conflicts(structure, untrimmed)
    assert bool(solids.trims) == bool(strip_pairs or plate_pairs)  # trimmed exactly when they overlapped
    # Each plate trim names the plates its strip entered, none of them its own.
    assert {(t.hinge, w) for t in solids.trims if t.reason == "plate" for w in t.others} == set(plate_pairs)
    if not overlapping_pairs([("plate", solids.plates)]):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the trims' warning
            checked_layout(FabricationJob(structure, ("step",)), MultiJetParams(**PARAMS))  # the build goes on


def test_a_strip_entering_another_hinges_plate_is_trimmed_clear_there():
    # Found by hypothesis: 25° apart, folded to 116°, each strip enters the other hinge's
    # two plates at the vertex by a sliver (about 2e-7 mm³ each).
    structure = two_hinges_at_a_vertex(25, 116)
    before = _layout(structure, extents=_untrimmed(structure)).solids
    entered = [(a, b) for a, b, _ in overlapping_pairs([("plate", before.plates), ("hinge", before.hinges)])]
    assert {("plate 2", "hinge 0"), ("plate 0", "hinge 1")} <= set(entered)
    assert _strip_overlap(before) > 1e-7
    solids = _layout(structure).solids
    plate_trims = {t.hinge: t for t in solids.trims if t.reason == "plate"}
    assert {h: t.others for h, t in plate_trims.items()} == {0: (2, 3), 1: (0, 1)}
    assert all(t.vertex == 0 and t.depth_mm > DEPTH_TOLERANCE for t in plate_trims.values())
    # Exact volumes: the strips share nothing with each other or with any plate.
    assert _strip_overlap(solids) < 1e-12
    assert _conflicts(structure, solids) == ([], [])
    # Hinge 1 is cut for the plates alone: by the least cut that clears them plus the end gap.
    assert not [t for t in solids.trims if t.hinge == 1 and t.reason == "strip"]
    trim = plate_trims[1]
    assert solids.extents[1, 0] == pytest.approx(0.05 + trim.trimmed_mm)
    assert np.linalg.norm(solids.hinges.sweep[1]) == pytest.approx(trim.length_mm)
    for shortfall, enters in ((0.05 - 1e-4, False), (0.05 + 0.02, True)):
        extents = solids.extents.copy()
        extents[1, 0] -= shortfall
        _, plate_pairs = _conflicts(structure, _layout(structure, extents=extents).solids)
        assert bool([w for h, w in plate_pairs if h == 1]) == enters
    described = trim.describe()
    assert described.startswith("hinge 1 entered plate 0, 1 by ") and "at vertex 0: its strip is trimmed" in described
    assert trim.as_dict()["reason"] == "plate" and trim.as_dict()["overlapped_plates"] == [0, 1]


def test_a_strip_too_deep_in_a_plate_to_trim_is_an_error_saying_why():
    # Edges 5° apart: the sharp fold's strip lies in the flat hinge's plates along most of its length.
    with pytest.raises(FabricationError, match=r"hinge 0 enters plate 2 by .* at vertex 0 \(a plate of hinge 1, "
                       r"whose edge meets its edge there at 5\.0°\).*less than its thickness 0\.6 mm.*"
                       r"no printable resolution"):  # fmt: skip
        _layout(two_hinges_at_a_vertex(5, 30, 180))


def test_a_pair_too_sharp_to_trim_is_an_error_saying_why():
    with pytest.raises(FabricationError, match=r"hinges 0 and 1 overlap .* at vertex 0, where their edges meet at "
                       r"10\.0°.*less than its thickness 0\.6 mm.*no printable resolution"):  # fmt: skip
        _layout(two_hinges_at_a_vertex(10))


def test_multijet_reports_the_trim_and_writes_solids_that_do_not_overlap(tmp_path):
    from archcad_print.brep import solids_of, volume
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_Reader

    structure = two_hinges_at_a_vertex(30)
    with pytest.warns(UserWarning, match=r"1 hinge strip ends overlapped .* at vertex 0: its strip is trimmed"):
        result = MultiJet().fabricate(
            FabricationJob(structure, ("step", "stl"), "pair"), MultiJetParams(**PARAMS), Context(output_dir=tmp_path)
        )
    (trim,) = result.details["hinge_trims"]
    assert trim["vertex"] == 0 and sorted([trim["hinge"], *trim["overlapped_hinges"]]) == [0, 1]
    reader = STEPControl_Reader()
    assert reader.ReadFile(str(tmp_path / "pair.step")) == IFSelect_ReturnStatus.IFSelect_RetDone
    reader.TransferRoots()
    solids = solids_of(reader.OneShape())
    assert len(solids) == structure.n_walls + structure.n_hinges
    for i in range(len(solids)):
        for j in range(i + 1, len(solids)):
            assert volume(BRepAlgoAPI_Common(solids[i], solids[j]).Shape()) < 1e-9


def test_multijet_reports_a_plate_trim_and_writes_solids_that_do_not_overlap(tmp_path):
    from archcad_print.brep import solids_of, volume
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_Reader

    structure = two_hinges_at_a_vertex(45, 45, 180)  # a sharp fold beside a flat one: no plates meet
    with pytest.warns(UserWarning, match=r"hinge 0 entered plate 2, 3 by .* at vertex 0: its strip is trimmed"):
        result = MultiJet().fabricate(
            FabricationJob(structure, ("step",), "pair"), MultiJetParams(**PARAMS), Context(output_dir=tmp_path)
        )
    trims = result.details["hinge_trims"]
    (plate,) = [t for t in trims if t["reason"] == "plate"]
    assert (plate["hinge"], plate["vertex"], plate["overlapped_plates"]) == (0, 0, [2, 3])
    assert plate["depth_mm"] > 0.1 and plate["trimmed_mm"] > 0.05 and plate["length_mm"] >= 0.6
    json.dumps(result.details)  # report.json takes it as it is
    reader = STEPControl_Reader()
    assert reader.ReadFile(str(tmp_path / "pair.step")) == IFSelect_ReturnStatus.IFSelect_RetDone
    reader.TransferRoots()
    solids = solids_of(reader.OneShape())
    assert len(solids) == structure.n_walls + structure.n_hinges
    for i in range(len(solids)):
        for j in range(i + 1, len(solids)):
            assert volume(BRepAlgoAPI_Common(solids[i], solids[j]).Shape()) < 1e-9


def test_sla_reuses_the_trims_for_its_fused_body(tmp_path):
    structure = two_hinges_at_a_vertex(30)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = SLA().fabricate(
            FabricationJob(structure, ("step", "stl"), "pair"),
            SLAParams(plate_thickness=0.8, hinge_width=0.4),
            Context(output_dir=tmp_path),
        )
    assert len(result.details["hinge_trims"]) == 1
    assert result.details["fused"]["parts"] == 2


@settings(max_examples=60, deadline=None)
@given(
    shift=st.tuples(*[st.floats(-3, 3)] * 3),
    turn=st.floats(0, math.pi),
    tilt=st.floats(-1, 1),
)
def test_the_separating_axis_depth_is_positive_exactly_when_solids_share_volume(shift, turn, tilt):
    from archcad_print.overlap import convex_pieces, penetration_depths

    square = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]], dtype=float)
    c, s = math.cos(turn), math.sin(turn)
    rotated = square @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) + np.array(shift)
    prisms = Prisms(
        np.stack([square, rotated]), np.array([[0, 0, 1.0], [tilt, 0, 1.5]]), np.array([[0, 1, 2], [0, 2, 3]])
    )
    pieces = convex_pieces(prisms)
    depth = penetration_depths(pieces, pieces, np.array([0]), np.array([1]))[0]
    a, b = prism_manifolds(prisms)
    shared = (a ^ b).volume()
    if depth > 1e-3:
        assert shared > 0
    elif depth <= 0:
        assert shared < 1e-9


@pytest.mark.slow
def test_the_fig3_spheres_crossing_strips_are_trimmed_and_its_printed_meshes_do_not_overlap(tmp_path):
    import json
    from pathlib import Path

    import manifold3d
    import trimesh

    import archcad

    spec = Path(__file__).resolve().parents[3] / "specs" / "hinge-trims-sphere.yaml"
    archcad.build(spec, output=tmp_path / "out")
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    trims = report["fabrication"]["hinge_trims"]
    assert trims and all(t["length_mm"] >= 0.8 and t["trimmed_mm"] > 0 for t in trims)
    assert any("trimmed" in w and f"vertex {trims[0]['vertex']}" in w for w in report["warnings"])
    bodies = []
    for name in ("hinge-trims-sphere-plates.stl", "hinge-trims-sphere-hinges.stl"):
        mesh = trimesh.load_mesh(tmp_path / "out" / name)
        mesh.merge_vertices()
        bodies += mesh.split(only_watertight=True)
    assert len(bodies) == report["structure"]["walls"] + report["structure"]["hinges"]
    solids = [
        manifold3d.Manifold(
            manifold3d.Mesh(vert_properties=b.vertices.astype(np.float32), tri_verts=b.faces.astype(np.uint32))
        )
        for b in bodies
    ]
    total = sum(s.volume() for s in solids)
    # float32 STL corners: touching faces may cross by rounding (~1e-6 mm), never by a strip's overlap
    assert total - union(solids).volume() < 1e-4
