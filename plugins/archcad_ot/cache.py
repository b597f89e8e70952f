"""A content-addressed disk cache of mapped vertex positions.

The key hashes the template's arrays, the target's full description (its repr,
which names every parameter and, for files, their content hash), the mapping's
parameters and the code version (the mappings use no random numbers, so the seed
is not part of it), so a rebuild or a sweep over later
stages (S, n_bc) finds the mapping again. Writes go to a temporary file that is
renamed into place, so a crash never leaves a half-written entry.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from archcad.structure.template import Template

__all__ = ["cache_key", "cached", "load", "store"]

CODE_VERSION = "4"


def cache_key(plugin: str, template: Template, target: Any, params: Any) -> str:
    digest = hashlib.sha256()
    for array in (template.vertices, template.face_vertices, template.face_offsets, template.cell_offsets):
        digest.update(np.ascontiguousarray(array).tobytes())
    dumped = params.model_dump_json() if hasattr(params, "model_dump_json") else json.dumps(params, sort_keys=True)
    digest.update(f"|{plugin}|{CODE_VERSION}|{target!r}|{dumped}".encode())
    return digest.hexdigest()


def load(cache_dir: Path | None, key: str) -> tuple[np.ndarray, dict] | None:
    if cache_dir is None:
        return None
    path = Path(cache_dir) / "mapping" / f"{key}.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            return data["vertices"].copy(), json.loads(str(data["report"]))
    except (OSError, ValueError, KeyError):
        return None


def store(cache_dir: Path | None, key: str, vertices: np.ndarray, report: dict) -> None:
    if cache_dir is None:
        return
    folder = Path(cache_dir) / "mapping"
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, vertices=vertices, report=np.array(json.dumps(report)))
        os.replace(tmp, folder / f"{key}.npz")
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def cached(
    plugin: str, template: Template, target: Any, params: Any, context: Any, compute: Callable[[], tuple]
) -> tuple[np.ndarray, dict]:
    """``compute()`` -> (vertices, report), or the stored result for the same inputs.

    A hit is only logged, not written into the report, so a rebuild gives the same
    report bytes as the first build.
    """
    key = cache_key(plugin, template, target, params)
    hit = load(context.cache_dir, key)
    if hit is not None:
        context.progress.log(f"{plugin} mapping read from the cache ({key[:12]})")
        return hit
    vertices, report = compute()
    store(context.cache_dir, key, vertices, report)
    return vertices, report
