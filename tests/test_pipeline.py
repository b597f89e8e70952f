"""The Python API: stages on demand, typed results, atomic and reproducible output."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from cells import SPECS

import archcad
from archcad.errors import OutputError, PluginError
from archcad.kinds import MappingResult, TopologyResult
from archcad.structure import Structure, Template
from archcad.structure.structure_json import read_structure

SPEC = """\
version: 1
template: {plugin: honeycomb, params: {number: 22, repeat: [2, 1, 1], edge: 5}}
structure: {shrink: 0.5, boundary_tubes: false}
output: {formats: [obj]}
"""


def test_stages_are_typed_and_computed_once():
    design = archcad.Pipeline.from_text(SPEC)
    assert isinstance(design.template, Template) and design.template.n_cells == 2
    assert isinstance(design.mapping, MappingResult)
    assert isinstance(design.topology, TopologyResult)
    assert isinstance(design.structure, Structure)
    assert design.structure.n_walls == 4  # one full tube between the two cubes
    assert design.kinematics.n_dof == 1  # a square tube
    assert design.structure is design.structure
    assert set(design.timings) >= {"template", "mapping", "topology", "structure", "kinematics"}


def test_build_writes_structure_report_and_mesh(tmp_path):
    result = archcad.build(SPECS / "cube-block.yaml", output=tmp_path / "out")
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == [
        ".archcad-manifest.json",
        "graph.png",
        "report.html",
        "report.json",
        "structure.json",
        "timings.csv",
        "walls.obj",
        "walls.stl",
    ]
    assert [p.name for p in result.files] == names
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["format"] == "archcad.report" and report["files"] == names
    assert report["template"]["cells"] == 8 and report["kinematics"]["dof"]["total"] == 3
    structure, template, graph = read_structure(tmp_path / "out" / "structure.json")
    assert structure.n_walls == report["structure"]["walls"]
    assert template.n_cells == 8 and graph.number_of_edges() == 12
    obj = (tmp_path / "out" / "walls.obj").read_text().splitlines()
    assert sum(line.startswith("f ") for line in obj) == structure.n_walls


def test_same_spec_and_seed_give_byte_identical_json(tmp_path):
    archcad.build(SPECS / "cube-block.yaml", output=tmp_path / "a")
    archcad.build(SPECS / "cube-block.yaml", output=tmp_path / "b")
    for name in ("structure.json", "report.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_structure_json_round_trips(tmp_path):
    design = archcad.Pipeline.from_text(SPEC)
    design.write(tmp_path / "out")
    structure, template, _ = read_structure(tmp_path / "out" / "structure.json")
    for name in ("vertices", "wall_vertices", "hinge_walls", "hinge_vertices", "tube_kind", "tube_length"):
        assert np.array_equal(getattr(structure, name), getattr(design.structure, name))
    assert np.array_equal(template.face_vertices, design.template.face_vertices)
    assert structure.modules == design.structure.modules


def test_existing_build_is_replaced_only_when_asked(tmp_path):
    out = tmp_path / "out"
    archcad.build(SPECS / "cube-block.yaml", output=out)
    first = (out / "report.json").read_bytes()
    with pytest.raises(OutputError, match="already holds a build"):
        archcad.build(SPECS / "cube-block.yaml", output=out)
    archcad.build(SPECS / "cube-block.yaml", output=out, overwrite=True)
    assert (out / "report.json").read_bytes() == first


def test_a_users_file_inside_a_build_survives_every_overwrite(tmp_path):
    out = tmp_path / "out"
    archcad.build(SPECS / "cube-block.yaml", output=out)
    (out / "notes").mkdir()
    (out / "notes" / "measurements.txt").write_text("mine")
    (tmp_path / "beside.txt").write_text("mine too")
    for _ in range(2):
        with pytest.raises(
            OutputError, match=r"holds files archcad did not write there: notes/, notes/measurements.txt"
        ):
            archcad.build(SPECS / "cube-block.yaml", output=out, overwrite=True)
    assert (out / "notes" / "measurements.txt").read_text() == "mine"
    assert (tmp_path / "beside.txt").read_text() == "mine too"
    assert (out / "report.json").is_file()  # the build is left as it was


def test_a_build_file_the_user_edited_is_not_replaced(tmp_path):
    out = tmp_path / "out"
    archcad.build(SPECS / "cube-block.yaml", output=out)
    (out / "walls.obj").write_text("# my edits\n")
    with pytest.raises(OutputError, match=r"walls.obj \(changed since archcad wrote it\)"):
        archcad.build(SPECS / "cube-block.yaml", output=out, overwrite=True)
    assert (out / "walls.obj").read_text() == "# my edits\n"


def test_foreign_directory_is_never_touched(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    with pytest.raises(OutputError, match="does not hold an archcad build"):
        archcad.build(SPECS / "cube-block.yaml", output=out, overwrite=True)
    assert (out / "thesis.tex").read_text() == "precious"


def test_a_folder_with_a_copied_report_is_not_a_build(tmp_path):
    archcad.build(SPECS / "cube-block.yaml", output=tmp_path / "build")
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(tmp_path / "build" / "report.json", work / "report.json")
    (work / "thesis.tex").write_text("precious")
    with pytest.raises(OutputError, match="does not hold an archcad build"):
        archcad.build(SPECS / "cube-block.yaml", output=work, overwrite=True)
    assert sorted(p.name for p in work.iterdir()) == ["report.json", "thesis.tex"]


def test_stale_staging_of_a_killed_build_is_removed_by_the_next(tmp_path):
    out = tmp_path / "out"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)  # a process that has exited
    stale = tmp_path / f".out.partial-{pid}-abc123"
    stale.mkdir()
    (stale / ".archcad-staging").write_text("")
    (stale / "half.step").write_text("half")
    lookalike = tmp_path / f".out.partial-{pid}-mine"  # no marker: not archcad's
    lookalike.mkdir()
    archcad.build(SPECS / "cube-block.yaml", output=out)
    assert not stale.exists() and lookalike.is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == [lookalike.name, "out"]


def test_the_loser_of_two_builds_to_one_directory_leaves_no_staging(tmp_path, monkeypatch):
    out = tmp_path / "out"
    design = archcad.Pipeline.from_file(SPECS / "cube-block.yaml")
    original = design.fabricate

    def racing(staging):
        archcad.build(SPECS / "cube-block.yaml", output=out)  # another build finishes first
        return original(staging)

    monkeypatch.setattr(design, "fabricate", racing)
    with pytest.raises(OutputError, match="already holds a build"):
        design.write(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_output_path_that_is_a_file(tmp_path):
    (tmp_path / "out").write_text("x")
    with pytest.raises(OutputError, match="is not a directory"):
        archcad.build(SPECS / "cube-block.yaml", output=tmp_path / "out")


def _failing_fabrication(exc: BaseException):
    from archcad.kinds import Fabrication

    class Failing(Fabrication):
        name = "failing"
        description = "Writes half a file, then fails."
        formats = ("txt",)
        default_formats = ("txt",)

        def fabricate(self, job, params, context):
            (context.output_dir / "half.txt").write_text("half")
            raise exc

    class Local:
        @archcad.hookimpl
        def archcad_register_fabrications(self, register):
            register(Failing())

    return archcad.Registry(plugins=[Local()])


@pytest.mark.parametrize("exc", [RuntimeError("disk on fire"), KeyboardInterrupt()])
def test_failed_or_interrupted_build_leaves_nothing(tmp_path, exc):
    registry = _failing_fabrication(exc)
    design = archcad.Pipeline.from_text(
        SPEC.replace("output: {formats: [obj]}", "fabrication: {plugin: failing}"), registry
    )
    expected = PluginError if isinstance(exc, Exception) else KeyboardInterrupt
    with pytest.raises(expected):
        design.write(tmp_path / "out")
    assert not (tmp_path / "out").exists()
    assert not any(p.name.startswith(".out") for p in tmp_path.iterdir())  # no staging left


def test_plugin_failure_names_the_plugin(tmp_path):
    registry = _failing_fabrication(RuntimeError("disk on fire"))
    design = archcad.Pipeline.from_text(
        SPEC.replace("output: {formats: [obj]}", "fabrication: {plugin: failing}"), registry
    )
    with pytest.raises(PluginError) as info:
        design.write(tmp_path / "out")
    assert str(info.value) == "fabrication plugin 'failing' (local 0) failed: RuntimeError: disk on fire"
    assert isinstance(info.value.__cause__, RuntimeError)


def test_a_rebuild_from_the_mapping_cache_gives_the_same_bytes(tmp_path):
    cache = tmp_path / "cache"
    archcad.build(SPECS / "map-22-sphere.yaml", output=tmp_path / "a", cache_dir=cache)
    assert len(list((cache / "mapping").iterdir())) == 1
    archcad.build(SPECS / "map-22-sphere.yaml", output=tmp_path / "b", cache_dir=cache)
    archcad.build(SPECS / "map-22-sphere.yaml", output=tmp_path / "c")
    for name in ("structure.json", "report.json"):
        first = (tmp_path / "a" / name).read_bytes()
        assert first == (tmp_path / "b" / name).read_bytes() == (tmp_path / "c" / name).read_bytes()


def _folding_mappings():
    """Two mappings that fold the first cell: the default one warns, the strict one says fail_on_inverted_default."""
    from archcad.kinds import Mapping, PluginParams

    class Folding(Mapping):
        name = "folding"
        description = "Reflects vertex 0 through its cell's centre."
        Params = PluginParams
        requires_target = False

        def map(self, template, target, params, context):
            v = template.vertices.copy()
            v[0] = 2.2 * template.cell_centres[0] - 1.2 * v[0]
            return MappingResult(template.with_vertices(v), {})

    class Strict(Folding):
        name = "folding-strict"
        fail_on_inverted_default = True

    class Local:
        @archcad.hookimpl
        def archcad_register_mappings(self, register):
            register(Folding())
            register(Strict())

    return archcad.Registry(plugins=[Local()])


@pytest.mark.parametrize(
    ("plugin", "setting", "fails", "message"),
    [
        ("folding", "", False, "inverted or flattened 2 of 2 cells"),
        (
            "folding-strict",
            "",
            True,
            r"mapping\.fail_on_inverted is true \(the default of the 'folding-strict' mapping",
        ),
        ("folding-strict", ", fail_on_inverted: false", False, "inverted or flattened 2 of 2 cells"),
        ("folding", ", fail_on_inverted: true", True, r"^mapping\.fail_on_inverted is true and the mapping inverted"),
    ],
)
def test_inverted_cells_stop_the_build_as_the_spec_or_else_the_mapping_plugin_says(plugin, setting, fails, message):
    from archcad.errors import MappingError

    spec = SPEC + f"mapping: {{plugin: {plugin}{setting}}}\n"
    design = archcad.Pipeline.from_text(spec, _folding_mappings())
    if fails:
        with pytest.raises(MappingError, match=message):
            _ = design.mapping
    else:
        _ = design.mapping  # the pipeline records the stage's warnings for the report
        assert any(re.search(message, text) for text in design.warnings), design.warnings


def test_harmonic_fails_on_inverted_cells_by_default_and_ot_warns():
    registry = archcad.Registry()
    assert registry.get("mapping", "harmonic").plugin.fail_on_inverted_default is True
    assert registry.get("mapping", "ot").plugin.fail_on_inverted_default is False
    assert registry.get("mapping", "identity").plugin.fail_on_inverted_default is False


def test_a_mapping_that_leaves_the_boundary_off_its_target_s_surface_is_warned_about():
    from archcad.kinds import Mapping, PluginParams

    class Shrinking(Mapping):
        name = "shrinking"
        description = "Moves the vertices 10 % towards their centroid: the boundary leaves the surface."
        Params = PluginParams

        def map(self, template, target, params, context):
            v = template.vertices
            return MappingResult(template.with_vertices(v.mean(axis=0) + 0.9 * (v - v.mean(axis=0))), {})

    class Local:
        @archcad.hookimpl
        def archcad_register_mappings(self, register):
            register(Shrinking())

    spec = SPEC + "target: {shape: box, params: {size: [10, 5, 5]}}\nmapping: {plugin: shrinking}\n"
    design = archcad.Pipeline.from_text(spec, archcad.Registry(plugins=[Local()]))
    assert design.mapping.quality.boundary_off_surface == 12 and design.mapping.quality.shell_cells == 2
    assert any("'shrinking' mapping left 12 of 12 boundary vertices off" in text for text in design.warnings)
    # identity, which does not map onto the target, is not warned about it
    plain = archcad.Pipeline.from_text(SPEC + "target: {shape: box, params: {size: [10, 5, 5]}}\n")
    _ = plain.mapping
    assert not any("off the target's surface" in text for text in plain.warnings)
