"""A content-addressed disk cache of mapping results: mapped vertex positions and the details.

Entries live in ``Context.cache_dir / "mapping"``, one ``<key>.npz`` file each. The
key is a SHA-256 of the template's arrays, the target's full description (its repr,
which names every parameter and, for files, their content hash), the mapping's
parameters, its name and a code version. The mappings use no random numbers, so the
seed is not part of it: a rebuild, or a sweep over later stages (S, n_bc) or seeds,
finds the mapping again. Writes go to a temporary file that is renamed into place,
so a crash never leaves a half-written entry; an unreadable entry is a miss.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from archcad.context import Context
from archcad.structure.template import Template

__all__ = ["CODE_VERSION", "cache_key", "cached", "load_cached", "store_cached"]

CODE_VERSION = "13"
"""Part of every key; raised when a built-in mapping's results change."""

FOLDER = "mapping"


def cache_key(plugin: str, template: Template, target: Any, params: Any, *, version: str = "") -> str:
    """The hex SHA-256 that names a mapping result.

    ``plugin`` is the mapping's name, ``params`` its parameters (a pydantic model or
    a JSON-serialisable value). ``version`` is your mapping's own code version: change
    it when the same inputs give different results (an empty one leaves it out).
    """
    digest = hashlib.sha256()
    for array in (template.vertices, template.face_vertices, template.face_offsets, template.cell_offsets):
        digest.update(np.ascontiguousarray(array).tobytes())
    dumped = params.model_dump_json() if hasattr(params, "model_dump_json") else json.dumps(params, sort_keys=True)
    code = f"{CODE_VERSION}:{version}" if version else CODE_VERSION
    digest.update(f"|{plugin}|{code}|{target!r}|{dumped}".encode())
    return digest.hexdigest()


def load_cached(cache_dir: Path | None, key: str) -> tuple[np.ndarray, dict[str, Any]] | None:
    """The stored (vertices (n_v, 3) float, details) under ``key``, or None (no cache, no entry, unreadable)."""
    if cache_dir is None:
        return None
    path = Path(cache_dir) / FOLDER / f"{key}.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            return data["vertices"].copy(), json.loads(str(data["report"]))
    except (OSError, ValueError, KeyError):
        return None


def store_cached(cache_dir: Path | None, key: str, vertices: np.ndarray, details: Mapping[str, Any]) -> None:
    """Store ``vertices`` (n_v, 3) and ``details`` (JSON values) under ``key``, atomically; no-op without a cache."""
    if cache_dir is None:
        return
    folder = Path(cache_dir) / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, vertices=vertices, report=np.array(json.dumps(details)))
        os.replace(tmp, folder / f"{key}.npz")
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def cached(
    plugin: str,
    template: Template,
    target: Any,
    params: Any,
    context: Context,
    compute: Callable[[], tuple[np.ndarray, dict[str, Any]]],
    *,
    version: str = "",
) -> tuple[np.ndarray, dict[str, Any]]:
    """``compute()`` -> (vertices (n_v, 3) float, details), or the stored result for the same inputs.

    The key is :func:`cache_key` of the arguments; ``context.cache_dir`` None means no
    cache. A hit is only logged (``context.progress``), not written into the details,
    so a rebuild gives the same report bytes as the first build.
    """
    key = cache_key(plugin, template, target, params, version=version)
    hit = load_cached(context.cache_dir, key)
    if hit is not None:
        context.progress.log(f"{plugin} mapping read from the cache ({key[:12]})")
        return hit
    vertices, details = compute()
    store_cached(context.cache_dir, key, vertices, details)
    return vertices, details
