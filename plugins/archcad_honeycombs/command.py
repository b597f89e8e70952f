"""The ``archcad templates`` command: list the 28 honeycombs, write a template as JSON or PNG.

::

    archcad templates                                   # the 28: number, name, kinds, ratio
    archcad templates --format json                     # the same, machine-readable
    archcad templates 14 --repeat 2 2 2 --json t.json   # a cut block as an archcad-template file
    archcad templates 28 --ball 30 --png t.png          # a picture of the cells in a ball
    archcad templates --file mine.json --png mine.png   # a picture of your own template file

A template written with ``--json`` is read back unchanged by the ``file`` tessellation
plugin; the unit itself (no ``--repeat``, ``--box`` or ``--ball``) is marked periodic.
Errors are :class:`~archcad.errors.ArchcadError` naming the command-line option.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

if TYPE_CHECKING:
    from archcad.structure import Template

__all__ = ["add_templates_command", "templates"]

_OPTION = {
    "number": "TEMPLATE",
    "name": "TEMPLATE",
    "repeat": "--repeat",
    "box": "--box",
    "ball": "--ball",
    "edge": "--edge",
    "max_cells": "--max-cells",
    "shell_cells": "--drop-shell-cells",
}


def _option(name: str) -> str:
    return _OPTION.get(name, f"--{name.replace('_', '-')}")


def _listing(output_format: str) -> str:
    from archcad_honeycombs.catalogue import HONEYCOMBS

    entries = [HONEYCOMBS[n] for n in sorted(HONEYCOMBS)]
    if output_format == "json":
        rows = [
            {
                "number": e.number,
                "name": e.name,
                "family": e.family,
                "kinds": e.cells,
                "ratio": e.ratio,
                "cells_per_unit": sum(e.cells.values()),
                "paper": e.paper,
                "note": e.note,
            }
            for e in entries
        ]
        return json.dumps(rows, indent=2)
    width = max(len(e.name) for e in entries)
    lines = [f"{'#':>3}  {'name':<{width}}  {'ratio':<8}  kinds (cells per unit)"]
    for e in entries:
        lines.append(f"{e.number:>3}  {e.name:<{width}}  {e.ratio:<8}  {e.kinds_text}")
    return "\n".join(lines)


def _honeycomb_template(
    template: str,
    repeat: tuple[int, int, int] | None,
    box: tuple[float, float, float, float, float, float] | None,
    ball: float | None,
    centre: tuple[float, float, float],
    edge: float,
    max_cells: int,
    drop_shell_cells: bool = False,
) -> tuple[Template, bool]:
    from pydantic import ValidationError

    from archcad.errors import TemplateError
    from archcad_honeycombs.plugin import HoneycombParams, build_template

    params: dict[str, Any] = {"edge": edge, "max_cells": max_cells}
    if drop_shell_cells:
        params["shell_cells"] = "drop"
    key = "number" if template.strip().lstrip("#").isdigit() else "name"
    params[key] = int(template.strip().lstrip("#")) if key == "number" else template
    if repeat is not None:
        params["repeat"] = repeat
    if box is not None:
        params["box"] = {"min": box[:3], "max": box[3:]}
    if ball is not None:
        params["ball"] = {"radius": ball, "centre": centre}
    try:
        model = HoneycombParams.model_validate(params)
    except ValidationError as exc:
        issues = []
        for err in exc.errors():
            where = _option(str(err["loc"][0])) if err["loc"] else "options"
            issues.append(f"{where}: {err['msg'].removeprefix('Value error, ')}")
        raise TemplateError("; ".join(issues)) from None
    periodic = repeat in (None, (1, 1, 1)) and box is None and ball is None
    return build_template(model, key=_option), periodic


def _summary(template: Template, periodic: bool = False) -> str:
    counts: dict[str, int] = {}
    for kind in template.cell_kinds:
        counts[kind or "cell"] = counts.get(kind or "cell", 0) + 1
    kinds = ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
    extent = template.vertices.max(axis=0) - template.vertices.min(axis=0)
    size = " x ".join(f"{x:.4g}" for x in extent)
    shells = int(template.shell_cells.sum())
    # a periodic unit's faces on its cell boundary are shared with the next copy: no shell cells to speak of
    shell = f", {shells} shell cells (every vertex on the boundary)" if shells and not periodic else ""
    return (
        f"{template.name or 'template'}: {template.n_cells} cells ({kinds}), {template.n_faces} cell faces, "
        f"{template.n_vertices} vertices, {len(template.interior_face_pairs)} shared faces{shell}; {size} mm"
    )


def templates(
    template: Annotated[
        str | None, typer.Argument(help="Honeycomb number (1-28) or name; omit to list all 28.")
    ] = None,
    repeat: Annotated[
        tuple[int, int, int] | None,
        typer.Option("--repeat", "-r", metavar="NX NY NZ", help="Copies of the unit along its lattice vectors."),
    ] = None,
    box: Annotated[
        tuple[float, float, float, float, float, float] | None,
        typer.Option(metavar="X0 Y0 Z0 X1 Y1 Z1", help="Keep the cells whose centre lies in this box (mm)."),
    ] = None,
    ball: Annotated[
        float | None, typer.Option(metavar="RADIUS", help="Keep the cells whose centre lies in a ball (mm).")
    ] = None,
    centre: Annotated[tuple[float, float, float], typer.Option(metavar="X Y Z", help="Centre of --ball (mm).")] = (
        0.0,
        0.0,
        0.0,
    ),
    edge: Annotated[float, typer.Option(help="Edge length (mm).")] = 10.0,
    max_cells: Annotated[int, typer.Option(help="Refuse templates with more cells than this.")] = 1000,
    drop_shell_cells: Annotated[
        bool,
        typer.Option(
            "--drop-shell-cells", help="Leave out the cells with every vertex on the boundary (shell_cells: drop)."
        ),
    ] = False,
    from_file: Annotated[
        Path | None,
        typer.Option("--file", exists=True, dir_okay=False, readable=True, help="Use this template file instead."),
    ] = None,
    json_path: Annotated[
        Path | None, typer.Option("--json", "-o", dir_okay=False, help="Write the template here (JSON).")
    ] = None,
    png_path: Annotated[
        Path | None, typer.Option("--png", dir_okay=False, help="Draw the template into this PNG file.")
    ] = None,
    output_format: Annotated[str, typer.Option("--format", help="Listing format: 'table' or 'json'.")] = "table",
) -> None:
    """List the 28 honeycomb templates, or build one and write it as JSON or a PNG picture."""
    from archcad.errors import TemplateError

    if template is None and from_file is None:
        if output_format not in ("table", "json"):
            raise TemplateError(f"--format: expected 'table' or 'json', got {output_format!r}")
        typer.echo(_listing(output_format))
        return
    if template is not None and from_file is not None:
        raise TemplateError("give a honeycomb (TEMPLATE) or --file, not both")
    if from_file is not None:
        from archcad.structure.template_json import read_template
        from archcad.structure.validate import check_template

        loaded = read_template(from_file)
        check_template(loaded.template, where=str(from_file), periodic=loaded.periodic, rtol=1e-6)
        built, periodic = loaded.template, loaded.periodic
    else:
        assert template is not None  # without --file a TEMPLATE is given (else the listing returned above)
        built, periodic = _honeycomb_template(template, repeat, box, ball, centre, edge, max_cells, drop_shell_cells)
    typer.echo(_summary(built, periodic))
    if json_path is not None:
        from archcad.structure.template_json import write_template

        write_template(json_path, built, periodic=periodic)
        typer.echo(f"wrote {json_path}")
    if png_path is not None:
        from archcad_honeycombs.picture import write_picture

        write_picture(built, png_path)
        typer.echo(f"wrote {png_path}")


def add_templates_command(cli: typer.Typer) -> None:
    """Register ``templates`` on the ``archcad`` command line."""
    cli.command("templates")(templates)
