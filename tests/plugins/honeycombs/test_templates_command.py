"""``archcad templates``, registered through the plugin's command hook on a fresh app."""

from __future__ import annotations

import json

import numpy as np
import pytest
import typer
from archcad_honeycombs import archcad_register_commands
from archcad_honeycombs.catalogue import HONEYCOMBS
from archcad_honeycombs.plugin import HoneycombParams, build_template
from archcad_template_file.plugin import TemplateFromFile, TemplateFromFileParams
from typer.testing import CliRunner

from archcad.context import Context
from archcad.errors import TemplateError
from archcad.structure.template_json import read_template


@pytest.fixture
def app() -> typer.Typer:
    cli = typer.Typer()

    @cli.callback()
    def main() -> None:
        """archcad (test app)."""

    archcad_register_commands(cli)
    return cli


def run(app, *args):
    return CliRunner().invoke(app, ["templates", *args])


def test_lists_the_28_with_number_name_and_kinds(app):
    result = run(app)
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 29
    assert lines[0].split() == ["#", "name", "ratio", "kinds", "(cells", "per", "unit)"]
    assert lines[10].split()[:4] == ["10", "cantic", "cubic", "1:2:1"]
    assert "1 cuboctahedron + 2 truncated tetrahedron + 1 truncated octahedron" in lines[10]
    assert "1 cube + 1 octagonal prism" in lines[24]


def test_lists_as_json(app):
    result = run(app, "--format", "json")
    rows = json.loads(result.output)
    assert [row["number"] for row in rows] == list(range(1, 29))
    assert rows[13] == {
        "number": 14,
        "name": "snub square prismatic",
        "family": "prismatic",
        "kinds": {"triangular prism": 4, "cube": 2},
        "ratio": "2:1",
        "cells_per_unit": 6,
        "paper": HONEYCOMBS[14].paper,
        "note": HONEYCOMBS[14].note,
    }


def test_unit_written_as_json_is_periodic_and_round_trips_through_the_file_plugin(app, tmp_path):
    path = tmp_path / "unit.json"
    result = run(app, "20", "--edge", "5", "--json", str(path))
    assert result.exit_code == 0, result.output
    assert f"wrote {path}" in result.output
    assert "#20 runcitruncated cubic 1x1x1: 8 cells" in result.output
    loaded = read_template(path)
    assert loaded.periodic
    original = build_template(HoneycombParams(number=20, edge=5))
    via_plugin = TemplateFromFile().build(TemplateFromFileParams(path=path.name), Context(base_dir=tmp_path))
    for template in (loaded.template, via_plugin):
        np.testing.assert_array_equal(template.vertices, original.vertices)
        np.testing.assert_array_equal(template.face_vertices, original.face_vertices)
        np.testing.assert_array_equal(template.cell_offsets, original.cell_offsets)
        assert template.cell_kinds == original.cell_kinds
        np.testing.assert_array_equal(template.lattice, original.lattice)


def test_cut_block_written_as_json(app, tmp_path):
    path = tmp_path / "ball.json"
    result = run(app, "bitruncated cubic", "--ball", "25", "--centre", "1", "0", "0", "--json", str(path))
    assert result.exit_code == 0, result.output
    loaded = read_template(path)
    assert not loaded.periodic
    assert (
        loaded.template.n_cells
        == build_template(HoneycombParams(number=28, ball={"radius": 25, "centre": (1, 0, 0)})).n_cells
    )


def test_box_and_repeat_options(app, tmp_path):
    result = run(app, "22", "--box", "-15", "-15", "-5", "15", "15", "5")
    assert result.exit_code == 0, result.output
    assert ": 9 cells (9 cube)" in result.output
    result = run(app, "#14", "--repeat", "2", "2", "1")
    assert ": 24 cells (8 cube, 16 triangular prism)" in result.output


def test_picture(app, tmp_path):
    path = tmp_path / "t.png"
    result = run(app, "14", "--repeat", "2", "2", "1", "--png", str(path))
    assert result.exit_code == 0, result.output
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_picture_of_a_template_file(app, tmp_path):
    source = tmp_path / "mine.json"
    assert run(app, "7", "--json", str(source)).exit_code == 0
    result = run(app, "--file", str(source), "--png", str(tmp_path / "mine.png"))
    assert result.exit_code == 0, result.output
    assert (tmp_path / "mine.png").stat().st_size > 10_000


def test_errors_name_the_option(app):
    result = run(app, "29")
    assert isinstance(result.exception, TemplateError)
    assert str(result.exception).startswith("TEMPLATE: there is no honeycomb #29; the 28 are: #1")
    result = run(app, "14", "--repeat", "0", "2", "2")
    assert str(result.exception) == "--repeat: repetition counts must be at least 1, got [0, 2, 2]"
    result = run(app, "22", "--ball", "1", "--centre", "5", "5", "5")
    assert str(result.exception).startswith("--ball: no cell of #22 has its centre in the ball")
    result = run(app, "22", "--repeat", "10", "10", "10", "--max-cells", "40")
    assert str(result.exception).startswith("--max-cells: 10x10x10 copies")
    result = run(app, "cubik")
    assert "Did you mean 'cubic'?" in str(result.exception)
    result = run(app, "--format", "xml")
    assert str(result.exception) == "--format: expected 'table' or 'json', got 'xml'"


def test_template_and_file_together(app, tmp_path):
    source = tmp_path / "t.json"
    run(app, "22", "--json", str(source))
    result = run(app, "22", "--file", str(source))
    assert str(result.exception) == "give a honeycomb (TEMPLATE) or --file, not both"


def test_the_summary_counts_shell_cells_and_drop_shell_cells_leaves_them_out(app, tmp_path):
    result = run(app, "14", "--ball", "20")
    assert result.exit_code == 0, result.output
    assert "49 cells" in result.output and "10 shell cells (every vertex on the boundary)" in result.output
    out = tmp_path / "ball.json"
    result = run(app, "14", "--ball", "20", "--drop-shell-cells", "--json", str(out))
    assert result.exit_code == 0, result.output
    assert "39 cells" in result.output and "(every vertex" not in result.output
    assert read_template(out).template.n_cells == 39
    assert "shell cells" not in run(app, "22").output  # a periodic unit has none to speak of
