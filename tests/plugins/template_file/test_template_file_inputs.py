"""The ``file`` tessellation plugin on broken or hostile input: clear errors naming the key, the file, the cell."""

from __future__ import annotations

import json
import os
import re
import time

import pytest
from archcad_template_file.plugin import TemplateFromFileParams
from pydantic import ValidationError

from archcad.context import Context
from archcad.errors import SpecError, TemplateError
from archcad.plugins import Registry
from archcad.spec.loader import load_spec

CUBE_FACES = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [0, 4, 7, 3], [1, 2, 6, 5]]
CUBE = {
    "format": "archcad-template",
    "version": 1,
    "vertices": [[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0], [0, 0, 10], [10, 0, 10], [10, 10, 10], [0, 10, 10]],
    "cells": [CUBE_FACES],
}


@pytest.fixture(autouse=True)
def fast():
    start = time.perf_counter()
    yield
    assert time.perf_counter() - start < 15.0, "a hang guard, not a timing target"


@pytest.fixture(scope="module")
def plugin():
    return Registry().get("tessellation", "file").plugin


def sparse(path, size: int) -> None:
    with path.open("wb") as f:
        f.truncate(size)  # nothing is written


def build(plugin, folder, **params):
    return plugin.build(TemplateFromFileParams(**params), Context(base_dir=folder))


def write(path, data):
    path.write_text(json.dumps(data))
    return path


def test_a_bad_face_names_the_key_the_file_the_cell_and_the_face(plugin, tmp_path):
    data = CUBE | {"cells": [[*CUBE_FACES[:2], [0, 1, 5, 99], *CUBE_FACES[3:]]]}
    path = write(tmp_path / "t.json", data)
    with pytest.raises(TemplateError) as info:
        build(plugin, tmp_path, path="t.json")
    assert str(info.value) == (
        f"template.params.path: {path}: cell 0, face 2: vertex index 99 does not exist "
        "(the file has 8 vertices, numbered from 0 to 7)"
    )


def test_a_reversed_face(plugin, tmp_path):
    data = CUBE | {"cells": [[*CUBE_FACES[:3], CUBE_FACES[3][::-1], *CUBE_FACES[4:]]]}
    write(tmp_path / "t.json", data)
    with pytest.raises(TemplateError, match=r"t\.json: cell 0, face 3 is reversed: its normal points into the cell"):
        build(plugin, tmp_path, path="t.json")


def test_too_many_cells_name_max_cells(plugin, tmp_path):
    write(tmp_path / "many.json", CUBE | {"cells": [CUBE_FACES] * 5000})
    with pytest.raises(
        TemplateError, match=r"^template\.params\.max_cells: .*many\.json holds 5000 cells, more than max_cells = 1000"
    ):
        build(plugin, tmp_path, path="many.json")


def test_a_scale_that_overflows(plugin, tmp_path):
    write(tmp_path / "t.json", CUBE)
    with pytest.raises(
        TemplateError, match=r"^template\.params\.scale: scaled by 1e\+300, .* reaches 1e\+301 mm from the origin"
    ):
        build(plugin, tmp_path, path="t.json", scale=1e300)


def test_special_files(plugin, tmp_path):
    os.mkfifo(tmp_path / "pipe.json")
    with pytest.raises(TemplateError, match=r"^template\.params\.path: template file .*pipe\.json is a FIFO"):
        build(plugin, tmp_path, path="pipe.json")
    with pytest.raises(TemplateError, match=r"template file /dev/zero is a character device"):
        build(plugin, tmp_path, path="/dev/zero")


def test_parameters_check_the_file_only_with_the_loader_context(tmp_path):
    with pytest.raises(ValidationError, match=r"template file .*nowhere\.json does not exist"):
        TemplateFromFileParams.model_validate({"path": "nowhere.json"}, context={"base_dir": tmp_path})
    assert TemplateFromFileParams(path="nowhere.json").path == "nowhere.json"


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda folder: None, r"template file .*cells\.json does not exist"),
        (lambda folder: os.mkfifo(folder / "cells.json"), r"template file .*cells\.json is a FIFO \(named pipe\)"),
        (lambda folder: (folder / "cells.json").mkdir(), r"template file .*cells\.json is a directory"),
        (
            lambda folder: sparse(folder / "cells.json", 256 * 2**20 + 1),
            r"template file .*cells\.json is 256\.0 MiB, more than the limit of 256\.0 MiB",
        ),
    ],
)
def test_validate_reports_the_file_at_its_spec_location(tmp_path, make, message):
    make(tmp_path)
    spec = tmp_path / "spec.yaml"
    spec.write_text("version: 1\ntemplate:\n  plugin: file\n  params: {path: cells.json}\n")
    with pytest.raises(SpecError) as info:
        load_spec(spec, Registry())
    text = str(info.value)
    assert re.search(rf"^{re.escape(str(spec))}:4:\d+: template\.params\.path: {message}", text), text
