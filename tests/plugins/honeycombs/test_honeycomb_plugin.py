"""The ``honeycomb`` tessellation plugin: parameters, cuts, and the errors users see."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from archcad_honeycombs.catalogue import HONEYCOMBS, find, unit
from archcad_honeycombs.plugin import HoneycombParams, build_template
from pydantic import ValidationError

from archcad.context import Context
from archcad.errors import SpecError, TemplateError
from archcad.plugins import Registry
from archcad.spec import parse_spec
from archcad.structure.validate import validate_template


@pytest.fixture(scope="module")
def registry():
    return Registry()


def build(**params):
    return build_template(HoneycombParams(**params))


def spec_text(params: str) -> str:
    return f"""
version: 1
template:
  plugin: honeycomb
  params: {params}
mapping: {{plugin: identity}}
"""


def test_registered_through_the_entry_point(registry):
    info = registry.get("tessellation", "honeycomb")
    template = info.plugin.build(HoneycombParams(number=22, repeat=(2, 2, 2)), Context())
    assert template.n_cells == 8
    assert template.n_vertices == 27
    assert len(template.interior_face_pairs) == 12


@pytest.mark.parametrize("number", [1, 14, 27])
def test_repeat_gives_copies_of_the_unit(number):
    template = build(number=number, repeat=(2, 1, 3), edge=7.0)
    assert template.n_cells == 6 * unit(number).n_cells
    report = validate_template(template, edge=7.0)
    assert report.ok, report.problems
    assert report.volume == pytest.approx(6 * unit(number).volume * 7.0**3)
    assert template.name == f"#{number} {HONEYCOMBS[number].name} 2x1x3"
    np.testing.assert_allclose(template.lattice, unit(number).lattice * 7.0)


def _brute_force_centres(number, edge, keep):
    """Every cell centre of a large repeated block that ``keep`` accepts (mm)."""
    u = unit(number)
    template = build(number=number, repeat=(9, 9, 9), edge=edge, max_cells=10**5)
    shift = (np.array([4, 4, 4]) @ u.lattice) * edge  # move the block's middle copy to the origin
    centres = template.cell_centres - shift
    return np.sort(np.round(centres[keep(centres)], 6), axis=0)


@pytest.mark.parametrize("number", [5, 17, 28])
def test_ball_keeps_exactly_the_cells_with_centre_inside(number):
    centre, radius = np.array([3.0, -2.0, 1.0]), 26.0
    template = build(number=number, ball={"radius": radius, "centre": tuple(centre)}, edge=10.0)
    expected = _brute_force_centres(number, 10.0, lambda c: np.linalg.norm(c - centre, axis=1) <= radius)
    np.testing.assert_allclose(np.sort(np.round(template.cell_centres, 6), axis=0), expected, atol=1e-6)
    assert validate_template(template, edge=10.0).ok


def test_box_keeps_exactly_the_cells_with_centre_inside():
    low, high = np.array([-12.0, -20.0, -3.0]), np.array([25.0, 8.0, 14.0])
    template = build(number=10, box={"min": tuple(low), "max": tuple(high)}, edge=5.0)
    expected = _brute_force_centres(10, 5.0, lambda c: np.all((c >= low) & (c <= high), axis=1))
    np.testing.assert_allclose(np.sort(np.round(template.cell_centres, 6), axis=0), expected, atol=1e-6)


def test_cubic_box_centred_on_the_origin():
    template = build(number=22, box={"min": (-15, -15, -15), "max": (15, 15, 15)}, edge=10)
    assert template.n_cells == 27
    assert np.allclose(template.vertices.min(axis=0), -15) and np.allclose(template.vertices.max(axis=0), 15)


@pytest.mark.parametrize("name", ["Snub Square Prismatic", "snub-square-prismatic", "snub_square  prismatic"])
def test_names_ignore_case_and_separators(name):
    assert find(name=name).number == 14
    assert build(name=name).n_cells == 6


def test_aliases():
    assert find(name="octet").number == 1
    assert find(name="alternated cubic").number == 1
    assert find(name="truncated alternated cubic").number == 10


# ---------------------------------------------------------------------- bad input


def test_unknown_number_lists_the_valid_ones():
    with pytest.raises(ValidationError) as info:
        HoneycombParams(number=29)
    text = str(info.value)
    assert "there is no honeycomb #29; the 28 are: #1 tetrahedral-octahedral, #2 gyrated" in text
    assert "#28 bitruncated cubic" in text


def test_unknown_name_suggests_the_closest_and_lists_all():
    with pytest.raises(ValidationError) as info:
        HoneycombParams(name="bitruncated cubik")
    text = str(info.value)
    assert "no honeycomb is named 'bitruncated cubik'. Did you mean 'bitruncated cubic'?" in text
    assert "#14 snub square prismatic" in text


def test_number_and_name_that_disagree():
    with pytest.raises(ValidationError, match="number 3 is 'elongated alternated cubic' but name 'cubic' is #22"):
        HoneycombParams(number=3, name="cubic")
    assert HoneycombParams(number=22, name="cubic").number == 22


def test_neither_number_nor_name():
    with pytest.raises(ValidationError, match="give the honeycomb's 'number' \\(1-28\\) or 'name'"):
        HoneycombParams()


@pytest.mark.parametrize("repeat", [(0, 1, 1), (2, -1, 2)])
def test_non_positive_repetition_names_the_key(registry, repeat):
    with pytest.raises(SpecError) as info:
        parse_spec(spec_text(f"{{number: 22, repeat: {list(repeat)}}}"), registry)
    (issue,) = info.value.issues
    assert issue.key == "template.params.repeat"
    assert f"repetition counts must be at least 1, got {list(repeat)}" in issue.message


def test_unknown_number_in_a_spec_names_the_key(registry):
    with pytest.raises(SpecError) as info:
        parse_spec(spec_text("{number: 0}"), registry)
    (issue,) = info.value.issues
    assert issue.key == "template.params.number"
    assert "the 28 are: #1 tetrahedral-octahedral" in issue.message


def test_region_that_selects_no_cell():
    with pytest.raises(TemplateError) as info:
        build(number=22, ball={"radius": 1.0, "centre": (5.0, 5.0, 5.0)}, edge=10.0)
    assert str(info.value).startswith("template.params.ball: no cell of #22 has its centre in the ball of radius 1")
    assert "enlarge the region or move it" in str(info.value)
    with pytest.raises(TemplateError, match=r"^template\.params\.box: no cell of #28"):
        build(number=28, box={"min": (1, 1, 1), "max": (2, 2, 2)})


def test_more_cells_than_max_cells():
    with pytest.raises(ValidationError) as info:  # refused when the parameters are read, before any array
        build(number=14, repeat=(3, 3, 3), max_cells=40)
    assert (
        "3x3x3 copies of the 6-cell unit of #14 make 162 cells, more than max_cells = 40; "
        "take fewer cells or raise max_cells"
    ) in str(info.value)
    with pytest.raises(
        TemplateError,
        match=r"^template\.params\.max_cells: the ball of radius 40 mm .* holds 25\d cells of #22, more",
    ):
        build(number=22, ball={"radius": 40.0}, max_cells=40)


def test_huge_region_is_refused_before_it_is_enumerated():
    with pytest.raises(TemplateError, match=r"^template\.params\.ball: the ball of radius 1e\+06 mm .* holds about"):
        build(number=22, ball={"radius": 1e6}, edge=1.0)


def test_repeat_and_region_together():
    with pytest.raises(ValidationError, match="give either 'repeat' or a region"):
        HoneycombParams(number=22, repeat=(2, 2, 2), ball={"radius": 10})
    with pytest.raises(ValidationError, match=r"give one region \('box', 'ball' or 'ring'\), not box and ball"):
        HoneycombParams(number=22, box={"min": (0, 0, 0), "max": (1, 1, 1)}, ball={"radius": 10})
    with pytest.raises(ValidationError, match="not ball and ring"):
        HoneycombParams(number=22, ball={"radius": 10}, ring={"inner_radius": 1, "outer_radius": 2, "height": 1})
    with pytest.raises(ValidationError, match="give either 'repeat' or a region \\('ring'\\)"):
        HoneycombParams(number=22, repeat=(2, 2, 2), ring={"inner_radius": 1, "outer_radius": 2, "height": 1})


def test_bad_regions():
    with pytest.raises(ValidationError, match="each 'min' coordinate must be below 'max'"):
        HoneycombParams(number=22, box={"min": (0, 0, 5), "max": (1, 1, 1)})
    with pytest.raises(ValidationError, match="greater than 0"):
        HoneycombParams(number=22, ball={"radius": 0})
    with pytest.raises(ValidationError, match=r"outer_radius must be larger than inner_radius, got 5\.0 and 8\.0"):
        HoneycombParams(number=22, ring={"inner_radius": 8, "outer_radius": 5, "height": 10})


@pytest.mark.parametrize("number", [1, 14, 22])
def test_ring_keeps_exactly_the_cells_with_centre_inside(number):
    centre, inner, outer, height = np.array([2.0, -1.0, 3.0]), 11.0, 32.0, 21.0

    def keep(c):
        rho = np.hypot(c[:, 0] - centre[0], c[:, 1] - centre[1])
        return (rho >= inner) & (rho <= outer) & (np.abs(c[:, 2] - centre[2]) <= height / 2)

    ring = {"inner_radius": inner, "outer_radius": outer, "height": height, "centre": tuple(centre)}
    template = build(number=number, ring=ring, edge=10.0, max_cells=5000)
    expected = _brute_force_centres(number, 10.0, keep)
    np.testing.assert_allclose(np.sort(np.round(template.cell_centres, 6), axis=0), expected, atol=1e-6)
    assert validate_template(template, edge=10.0).ok
    assert "ring of radii 11-32 mm" in template.name


def test_an_empty_ring_names_the_key():
    with pytest.raises(TemplateError, match=r"^template\.params\.ring: no cell of #22 has its centre in the ring"):
        build(number=22, ring={"inner_radius": 1, "outer_radius": 2, "height": 1, "centre": (5, 5, 5)}, edge=10)


def test_unknown_parameter_in_a_spec(registry):
    with pytest.raises(SpecError, match=r"template\.params\.repeats: unknown key 'repeats'; did you mean 'repeat'"):
        parse_spec(spec_text("{number: 22, repeats: [2, 2, 2]}"), registry)


def test_importing_the_plugin_does_not_import_matplotlib():
    code = (
        "import sys, archcad_honeycombs, archcad_honeycombs.plugin, archcad_honeycombs.command;"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_shell_cells_drop_leaves_out_the_cells_with_no_vertex_inside_in_one_pass():
    kept = build(number=14, ball={"radius": 20.0})
    dropped = build(number=14, ball={"radius": 20.0}, shell_cells="drop")
    assert int(kept.shell_cells.sum()) == 10 and kept.n_cells == 49
    assert dropped.n_cells == 39 and not dropped.shell_cells.any()
    assert "10 shell cells dropped" in dropped.name
    # the kept cells, in their order and place
    keep = ~np.asarray(kept.shell_cells)
    np.testing.assert_allclose(dropped.cell_centres, kept.cell_centres[keep])
    # no shell cells at all: the same template
    block = build(number=22, repeat=(3, 3, 3), shell_cells="drop")
    assert block.n_cells == 27 and block.name == build(number=22, repeat=(3, 3, 3)).name


def test_shell_cells_drop_of_a_region_made_only_of_shell_cells_is_an_error():
    with pytest.raises(TemplateError, match=r"template\.params\.shell_cells: every one of the 9 cells"):
        build_template(
            HoneycombParams(number=1, ball={"radius": 8.0}, shell_cells="drop"), key=lambda k: f"template.params.{k}"
        )
