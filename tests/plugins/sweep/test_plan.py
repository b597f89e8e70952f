"""Sweep files: designs from grid and random axes, validated up front with file:line:col errors."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
import yaml
from archcad_sweep import load_sweep, parse_sweep

from archcad.errors import SpecError
from archcad.spec import parse_spec

BASE = """\
  version: 1
  template: {plugin: honeycomb, params: {number: 22, repeat: [1, 1, 1], edge: 5}}
  structure: {shrink: 0.5, boundary_tubes: false}
  output: {formats: [obj], directory: somewhere}
"""


def sweep_text(axes: str, base: str = BASE) -> str:
    return f"version: 1\nname: t\nspec:\n{base}{textwrap.dedent(axes)}"


def write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_grid_is_the_product_of_its_axes_first_axis_slowest(registry):
    plan = parse_sweep(
        sweep_text(
            "grid:\n  structure.shrink: [0.3, 0.6]\n  template.params.repeat: [[1, 1, 1], [2, 1, 1], [3, 1, 1]]\n"
        ),
        registry,
    )
    assert len(plan) == 6 and plan.axes == ("structure.shrink", "template.params.repeat")
    assert [d.params["structure.shrink"] for d in plan.designs] == [0.3] * 3 + [0.6] * 3
    assert [d.params["template.params.repeat"][0] for d in plan.designs] == [1, 2, 3] * 2
    spec = parse_spec(plan.designs[4].spec_text, registry).spec
    assert spec.structure.shrink == 0.6 and spec.template.params.repeat == (2, 1, 1)
    assert spec.template.params.edge == 5  # the rest of the base is kept
    assert spec.name == "t-0004" and spec.output.directory is None  # the sweep places every design


def test_random_draws_are_combined_with_every_grid_point_and_reproducible(registry):
    text = sweep_text(
        """\
        grid:
          template.params.number: [22]
          structure.shrink: [0.4, 0.5]
        random:
          samples: 5
          seed: 7
          axes:
            seed: {integers: [0, 3]}
            structure.boundary_tubes: {choice: [true, false]}
        """
    )
    plan, again = parse_sweep(text, registry), parse_sweep(text, registry)
    assert len(plan) == 10
    first, second = plan.designs[:5], plan.designs[5:]
    assert [d.params["seed"] for d in first] == [d.params["seed"] for d in second]  # the same draws per grid point
    assert all(0 <= d.params["seed"] <= 3 for d in plan.designs)
    assert {d.params["structure.boundary_tubes"] for d in plan.designs} <= {True, False}
    assert [d.key for d in plan.designs] == [d.key for d in again.designs] and plan.digest == again.digest
    other = parse_sweep(text.replace("seed: 7", "seed: 8"), registry)
    assert other.digest != plan.digest


def test_uniform_axis_stays_in_its_bounds(registry):
    plan = parse_sweep(
        sweep_text("random:\n  samples: 50\n  axes:\n    structure.shrink: {uniform: [0.2, 0.3]}\n"), registry
    )
    values = [d.params["structure.shrink"] for d in plan.designs]
    assert all(0.2 <= v < 0.3 for v in values) and len(set(values)) == 50


def test_mapping_values_merge_into_the_base_and_flatten_into_params(registry):
    plan = parse_sweep(
        sweep_text("grid:\n  template.params:\n    - {repeat: [2, 1, 1]}\n    - {repeat: [1, 2, 1], edge: 7}\n"),
        registry,
    )
    assert plan.designs[1].params == {"template.params.repeat": [1, 2, 1], "template.params.edge": 7}
    params = yaml.safe_load(plan.designs[0].spec_text)["template"]["params"]
    assert params == {"number": 22, "repeat": [2, 1, 1], "edge": 5}


def test_base_spec_from_a_file_resolves_against_the_sweep_file(tmp_path, registry):
    (tmp_path / "specs").mkdir()
    write(tmp_path / "specs", textwrap.dedent(BASE), "base.yaml")
    path = write(tmp_path, "version: 1\nspec: specs/base.yaml\ngrid:\n  seed: [1, 2]\n")
    plan = load_sweep(path, registry)
    assert plan.name == "sweep" and plan.spec_file == tmp_path / "specs" / "base.yaml" and len(plan) == 2


def test_axis_with_an_unknown_key_fails_at_the_axis(tmp_path, registry):
    path = write(tmp_path, sweep_text("grid:\n  template.params.numbr: [22, 14]\n"))
    with pytest.raises(SpecError) as info:
        load_sweep(path, registry)
    assert str(info.value) == (
        f"{path}:9:3: template.params.numbr: unknown key 'numbr'; did you mean 'number'? "
        "(allowed: number, name, repeat, box, ball, ring, edge, shell_cells, max_cells) (axis template.params.numbr)"
    )


def test_axis_value_naming_an_unknown_plugin_fails_at_that_value(tmp_path, registry):
    path = write(tmp_path, sweep_text("grid:\n  topology.strategy: [full, gaa]\n"))
    with pytest.raises(SpecError) as info:
        load_sweep(path, registry)
    (issue,) = info.value.issues
    assert (issue.location.line, issue.location.column) == (9, 29)
    assert issue.message.startswith("no topology plugin named 'gaa'; installed: full")


def test_every_bad_value_is_reported_once_with_its_position(tmp_path, registry):
    path = write(
        tmp_path,
        sweep_text(
            "grid:\n  structure.shrink: [0.5, 1.5, -1]\nrandom:\n  samples: 30\n  axes:\n    seed: {integers: [0, 3]}\n"
        ),
    )
    with pytest.raises(SpecError) as info:
        load_sweep(path, registry)
    positions = [(i.location.line, i.location.column) for i in info.value.issues]
    assert positions == [(9, 27), (9, 32)]  # 60 failing designs, two distinct problems


def test_problem_of_the_base_spec_is_reported_in_the_base_spec(tmp_path, registry):
    base = "version: 1\ntemplate: {plugin: honeycomb, params: {number: 22}}\nmapping: {plugin: nope}\n"
    write(tmp_path, base, "b.yaml")
    path = write(tmp_path, "version: 1\nspec: b.yaml\ngrid:\n  seed: [1, 2]\n")
    with pytest.raises(SpecError) as info:
        load_sweep(path, registry)
    (issue,) = info.value.issues
    assert str(issue.location) == f"{tmp_path / 'b.yaml'}:3:11"


def test_axis_through_a_scalar_of_the_base_is_an_error(tmp_path, registry):
    path = write(tmp_path, sweep_text("grid:\n  structure.shrink.value: [1]\n"))
    expected = r":9:3: structure.shrink.value: cannot set this key: structure.shrink is a float"
    with pytest.raises(SpecError, match=expected):
        load_sweep(path, registry)


@pytest.mark.parametrize(
    ("axes", "message"),
    [
        ("grid: {}\n", "a sweep needs at least one axis"),
        ("grid:\n  seed: []\n", "grid axis 'seed' has no values"),
        ("grid:\n  name: [a]\n", "the sweep sets 'name' of every design itself"),
        ("grid:\n  Bad key: [1]\n", "is not a dotted spec key"),
        ("grid:\n  structure: [{shrink: 0.3}]\n  structure.shrink: [0.2]\n", "set the same spec key"),
        ("random:\n  samples: 2\n  axes:\n    seed: {integers: [3, 1]}\n", "low 3 is above high 1"),
        ("random:\n  samples: 2\n  axes:\n    seed: {integers: [0, 1], choice: [1]}\n", "exactly one of"),
        ("gird:\n  seed: [1]\n", "unknown key 'gird'; did you mean 'grid'?"),
    ],
)
def test_malformed_sweep_files_are_located_errors(tmp_path, registry, axes, message):
    path = write(tmp_path, sweep_text(axes))
    with pytest.raises(SpecError) as info:
        load_sweep(path, registry)
    assert message in str(info.value) and str(info.value).startswith(f"{path}:")


def test_missing_sweep_file(tmp_path, registry):
    with pytest.raises(SpecError, match="does not exist"):
        load_sweep(tmp_path / "nope.yaml", registry)


@pytest.mark.parametrize(
    ("name", "problem"),
    [
        ('"../../outside"', "'../../outside' contains the path separator '/'"),
        ("/tmp/absolute", "'/tmp/absolute' contains the path separator '/'"),
        ('"back\\\\slash"', "'back\\\\slash' contains the path separator '\\\\'"),
        ('".."', "'..' contains '..'"),
        ("a..b", "'a..b' contains '..'"),
        ('"."', "'.' is '.'"),
        ('""', "'' is empty"),
        ('"  "', "'  ' is empty"),
        ('"nul\\0byte"', "'nul\\x00byte' contains the control character '\\x00'"),
        ('"tab\\there"', "'tab\\there' contains the control character '\\t'"),
        ('"right\\u202eleft"', "'right\\u202eleft' contains the control character '\\u202e'"),
        ("x" * 101, f"'{'x' * 101}' has 101 characters; at most 100"),
        ("y" * 96, f"'{'y' * 96}' is too long for its designs' names: '{'y' * 96}-0001' has 101 characters"),
    ],
)
def test_unsafe_sweep_names_are_refused_at_the_name(tmp_path, registry, name, problem):
    text = sweep_text("grid:\n  seed: [1, 2]\n").replace("name: t\n", f"name: {name}\n")
    path = write(tmp_path, text)
    with pytest.raises(SpecError) as info:
        load_sweep(path, registry)
    message = str(info.value)
    assert message.startswith(f"{path}:2:7: name: {problem}")
    assert "a sweep name has at most 100 characters, without '/', '\\', '..' or control characters" in message


def test_a_name_taken_from_the_file_name_is_checked_too(tmp_path, registry):
    path = write(tmp_path, sweep_text("grid:\n  seed: [1]\n").replace("name: t\n", ""), name="v1..v2.yaml")
    with pytest.raises(SpecError) as info:
        load_sweep(path, registry)
    assert str(info.value).startswith(
        f"{path}:1:1: the sweep is named after its file, 'v1..v2', which contains '..'; give it a name with 'name:'"
    )


def test_safe_names_pass(registry):
    for name in ("fig4", "Fig 4 (sphere)", "n_bc-2..12".replace("..", "-"), "x" * 95, "é-ü"):
        plan = parse_sweep(sweep_text("grid:\n  seed: [1]\n").replace("name: t\n", f"name: {name}\n"), registry)
        assert plan.name == name and plan.designs[0].spec_text.startswith("version: 1\n")
