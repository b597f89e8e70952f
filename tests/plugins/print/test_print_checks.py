"""Print checks: each rule on a design made to break it (body, value, limit, a fix that passes),
the check modes, and the findings in the build report and warnings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from archcad_print.checks import check_print, corner_pairs, fill_scales, plate_fill, plate_widths, width_scales
from archcad_print.multijet import MultiJet
from archcad_print.params import MultiJetParams, SLAParams
from archcad_print.solids import lay_out
from hypothesis import example, given, settings
from hypothesis import strategies as st
from print_shapes import cube_block

from archcad.errors import FabricationError
from archcad.kinds import FabricationJob
from archcad.pipeline import Pipeline
from archcad.structure import Structure

PLATES, HINGES = "plates (VisiJet CR-CL)", "hinges (VisiJet CE-BK)"


def findings(structure: Structure, params, rule: str | None = None):
    layout = lay_out(FabricationJob(structure, ()), params)
    found = check_print(structure, layout, params, PLATES, HINGES)
    return [f for f in found if rule is None or f.rule == rule], layout


def only(structure, params, rule):
    found, layout = findings(structure, params, rule)
    assert len(found) == 1, f"expected one {rule} finding, got {found}"
    return found[0], layout


def wall_areas(structure: Structure) -> np.ndarray:
    quads = structure.vertices[structure.quads()]
    return 0.5 * np.linalg.norm(np.cross(quads[:, 2] - quads[:, 0], quads[:, 3] - quads[:, 1]), axis=1)


def scaled(structure: Structure, factor: float) -> Structure:
    return structure.with_vertices(structure.vertices * factor)


def fix_number(fix: str, before: str) -> float:
    """The number after ``before`` in a finding's fix."""
    return float(fix.split(before, 1)[1].split()[0])


@pytest.fixture(scope="module")
def block() -> Structure:
    return cube_block()


# ---------------------------------------------------------------------- one test per rule


def test_plates_thinner_than_the_process_allows_are_reported(block):
    finding, _ = only(block, MultiJetParams(plate_thickness=0.4), "min_plate_thickness")
    assert (finding.body, finding.value, finding.limit, finding.unit) == (PLATES, 0.4, 0.5, "mm")
    assert "plate_thickness to 0.5 mm" in finding.fix
    assert "material jetting" in finding.source
    assert findings(block, MultiJetParams(plate_thickness=0.5), "min_plate_thickness")[0] == []


def test_sla_hinges_of_0_3_mm_are_thinner_than_flexible_walls_need(block):
    finding, _ = only(block, SLAParams(plate_thickness=1.0, hinge_thickness=0.3), "min_hinge_thickness")
    assert (finding.body, finding.value, finding.limit) == (HINGES, 0.3, 0.5)
    assert "hinge_thickness to 0.5 mm" in finding.fix
    # t_h <= 0.5 t_p in SLA: thin plates need to grow too, and the fix says by how much.
    thin, _ = only(block, SLAParams(plate_thickness=0.8, hinge_thickness=0.3), "min_hinge_thickness")
    assert "plate_thickness to 1 mm" in thin.fix
    assert findings(block, SLAParams(plate_thickness=1.0, hinge_thickness=0.5), "min_hinge_thickness")[0] == []


def test_narrow_plates_are_reported_with_the_scale_that_widens_them(block):
    params = MultiJetParams(min_fold_angle=60)
    finding, layout = only(block, params, "min_plate_width")
    # The plates are rectangles: the narrowest width is the shortest side.
    base = layout.solids.plates.base
    sides = np.linalg.norm(np.roll(base, -1, axis=1) - base, axis=2).min(axis=1)
    worst = int(np.argmin(sides))
    assert finding.body == f"{PLATES} {worst}"
    assert finding.value == pytest.approx(sides.min())
    assert finding.limit == 3.0
    factor = fix_number(finding.fix, "scale the design by ")
    assert findings(scaled(block, factor), params, "min_plate_width")[0] == []
    assert findings(scaled(block, 0.98 * factor), params, "min_plate_width")[0] != []


def test_hinges_narrower_than_the_limit_are_reported_with_the_hinge_width_that_passes(block):
    params = MultiJetParams(hinge_width=0.5, check_limits={"min_hinge_width": 1.6})
    finding, _ = only(block, params, "min_hinge_width")
    # The printed hinges are at 90 degrees: the gap is 2 (t_p/2 cot 45° + w/2) = t_p + w.
    assert finding.value == pytest.approx(1.0 + 0.5)
    assert finding.limit == 1.6
    assert finding.body.startswith(HINGES + " ")
    width = fix_number(finding.fix, "hinge_width to ")
    assert width == pytest.approx(0.6)
    passing = MultiJetParams(hinge_width=width, check_limits={"min_hinge_width": 1.6})
    assert findings(block, passing, "min_hinge_width")[0] == []


def test_hinge_strips_that_would_fuse_at_plate_corners_are_reported(block):
    finding, _ = only(block, MultiJetParams(), "min_gap")
    # Square plate corners: two strips each keep hinge_end_gap e from the corner, e·sqrt(2) apart.
    assert finding.value == pytest.approx(0.05 * math.sqrt(2), rel=1e-9)
    assert finding.limit == 0.1
    assert finding.body.startswith(HINGES + " ")
    gap = fix_number(finding.fix, "hinge_end_gap to ")
    assert findings(block, MultiJetParams(hinge_end_gap=gap), "min_gap")[0] == []
    assert findings(block, MultiJetParams(hinge_end_gap=0.99 * gap), "min_gap")[0] != []


def test_plates_that_fill_little_of_their_walls_are_reported_with_the_scale_that_fills_them(block):
    params = MultiJetParams(min_fold_angle=60)
    finding, layout = only(block, params, "min_plate_fill")
    fill = layout.solids.plates.base_areas() / wall_areas(block)
    assert finding.value == pytest.approx(fill.min())
    assert finding.body == f"{PLATES} {int(np.argmin(fill))}"
    assert finding.limit == 0.5
    assert "hinge material by volume" in finding.message
    factor = fix_number(finding.fix, "scale the design by ")
    assert findings(scaled(block, factor), params, "min_plate_fill")[0] == []
    assert findings(scaled(block, 0.98 * factor), params, "min_plate_fill")[0] != []


# ---------------------------------------------------------------------- modes and measures


def test_a_design_within_every_limit_has_no_findings(block):
    big = scaled(block, 3.0)
    params = MultiJetParams(hinge_end_gap=0.1)
    assert findings(big, params)[0] == []


def test_checks_off_reports_nothing(block):
    assert findings(block, MultiJetParams(plate_thickness=0.4, checks="off"))[0] == []


def test_checks_error_stops_the_build_before_any_file(block, tmp_path):
    from archcad.context import Context

    out = tmp_path / "out"
    out.mkdir()
    job = FabricationJob(block, ("step", "stl", "3mf", "package"), "block")
    with pytest.raises(FabricationError, match=r"print checks fail \(fabrication.params.checks: error.*min_gap"):
        MultiJet().fabricate(job, MultiJetParams(checks="error"), Context(output_dir=out))
    assert list(out.iterdir()) == []


def test_warnings_come_back_in_the_fabrication_result(block, tmp_path):
    from archcad.context import Context

    job = FabricationJob(block, ("stl",), "block")
    result = MultiJet().fabricate(job, MultiJetParams(plate_thickness=0.4), Context(output_dir=tmp_path))
    rules = [f.rule for f in result.findings]
    assert "min_plate_thickness" in rules
    assert all(f.severity == "warning" for f in result.findings)
    assert result.details["checks"]["limits"]["min_plate_thickness"] == 0.5


def test_corner_pairs_are_the_hinges_meeting_at_each_wall_corner(block):
    pairs = corner_pairs(block)
    # Every plate corner of the block joins two hinged edges: each wall corner gives one pair,
    # and the two walls of a hinge share its two ends.
    assert len(pairs) > 0
    assert (pairs[:, 0] < pairs[:, 1]).all()
    assert len(np.unique(pairs, axis=0)) == len(pairs)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.1, 50),
    st.floats(0.1, 50),
    st.floats(0, 2 * math.pi),
    st.floats(-1, 1),
)
def test_the_narrowest_width_of_a_rectangle_is_its_short_side(a, b, angle, tilt):
    corners = np.array([[0, 0, 0], [a, 0, 0], [a, b, 0], [0, b, 0]], dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    spin = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    t = math.asin(tilt)
    lean = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    rotated = corners @ (lean @ spin).T + np.array([1.0, -2.0, 3.0])
    assert plate_widths(rotated[None])[0] == pytest.approx(min(a, b), rel=1e-9)


# ---------------------------------------------------------------------- in the build


SPEC = """
version: 1
name: checked
template: {plugin: honeycomb, params: {number: 22, repeat: [1, 1, 1], edge: 10}}
kinematics: {enabled: false}
fabrication: {plugin: multijet, params: {checks: CHECKS}}
output: {formats: [stl], pictures: false}
"""


def test_findings_are_in_the_build_report_and_its_warnings(tmp_path):
    result = Pipeline.from_text(SPEC.replace("CHECKS", "warn")).write(tmp_path / "build")
    report = result.report
    by_rule = {f.rule: f for f in report.print_checks}
    assert "min_gap" in by_rule
    finding = by_rule["min_gap"]
    assert finding.value == pytest.approx(0.05 * math.sqrt(2))
    assert any(w.startswith("fabrication: print check min_gap") and finding.fix in w for w in report.warnings)
    from archcad.report.document import read_report

    assert read_report(tmp_path / "build").print_checks == report.print_checks


def test_checks_error_in_a_build_leaves_no_output_directory(tmp_path):
    with pytest.raises(FabricationError, match="min_gap"):
        Pipeline.from_text(SPEC.replace("CHECKS", "error")).write(tmp_path / "build")
    assert list(tmp_path.iterdir()) == []


def _inset_rectangle(a, b, insets, angle):
    """A wall a x b and its plate inset by ``insets`` from its four edges, turned by ``angle`` in 3D."""
    d0, d1, d2, d3 = insets
    wall = np.array([[0, 0, 0], [a, 0, 0], [a, b, 0], [0, b, 0]], dtype=float)
    plate = np.array([[d3, d0, 0], [a - d1, d0, 0], [a - d1, b - d2, 0], [d3, b - d2, 0]], dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]]) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return (wall @ turn.T)[None], (plate @ turn.T)[None]


@settings(max_examples=60, deadline=None)
@example(a=4.0, b=2.5, insets=[0.0, 0.0, 0.0, 0.0], angle=7.2e-103, fill_limit=0.5, width_limit=1.0)
@given(
    st.floats(1, 20),
    st.floats(1, 20),
    st.lists(st.floats(0, 0.4), min_size=4, max_size=4),
    st.floats(0, 2 * math.pi),
    st.floats(0.05, 0.95),
    st.floats(0.1, 30),
)
def test_the_fix_scales_bring_plates_exactly_to_the_limits(a, b, insets, angle, fill_limit, width_limit):
    wall, plate = _inset_rectangle(a, b, insets, angle)
    offset = plate - wall
    for scales, measure, limit in (
        (fill_scales, lambda s: plate_fill(s * wall, s * wall + offset)[0], fill_limit),
        (width_scales, lambda s: plate_widths(s * wall + offset)[0], width_limit),
    ):
        factor = float(scales(wall, plate, limit)[0])
        assert factor >= 1
        if factor > 1:
            assert measure(factor) == pytest.approx(limit, rel=1e-7)
            assert measure(factor * (1 - 1e-6)) < limit
        else:
            assert measure(1.0) >= limit * (1 - 1e-9)


@pytest.mark.parametrize(
    "params, message",
    [
        ("{checks: strict}", r"fabrication.params.checks: .*'warn', 'error' or 'off'"),
        ("{check_limits: {min_gapp: 0.1}}", r"fabrication.params.check_limits.min_gapp: "),
        ("{check_limits: {min_plate_fill: 1.5}}", r"fabrication.params.check_limits.min_plate_fill: "),
    ],
)
def test_bad_check_options_are_spec_errors_naming_the_key(params, message, tmp_path):
    from archcad.errors import SpecError
    from archcad.plugins import Registry
    from archcad.spec.loader import load_spec

    spec = tmp_path / "bad.yaml"
    spec.write_text(SPEC.replace("{checks: CHECKS}", params))
    with pytest.raises(SpecError, match=r"bad.yaml:\d+:\d+: " + message):
        load_spec(spec, Registry())
