"""The tessellation plugin ``honeycomb``: any of the 28 honeycombs, by number or name.

A template is ``repeat`` copies of the periodic unit along its lattice vectors, or the
cells whose centre lies in a ``box``, a ``ball`` or a ``ring`` (mm, in the honeycomb's own
frame: the unit's origin is the origin). A ring is a solid of genus 1, the template for
a torus. ``max_cells`` caps the count.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_validator

from archcad.context import Context
from archcad.errors import TemplateError
from archcad.kinds import PluginParams, Tessellation
from archcad.structure import Template
from archcad_honeycombs import catalogue
from archcad_honeycombs.cut import Ball, Box, Region, Ring, assemble, cells_in_region, region_candidates, repeat_cells
from archcad_honeycombs.units import Unit

__all__ = ["BallParams", "BoxParams", "Honeycomb", "HoneycombParams", "RingParams", "build_template"]

Vector3 = tuple[float, float, float]


class BoxParams(PluginParams):
    """An axis-aligned box (mm)."""

    min: Vector3 = Field(description="Lowest corner (mm).")
    max: Vector3 = Field(description="Highest corner (mm).")

    @model_validator(mode="after")
    def _ordered(self) -> BoxParams:
        if any(lo >= hi for lo, hi in zip(self.min, self.max, strict=True)):
            raise ValueError(
                f"each 'min' coordinate must be below 'max', got min {list(self.min)}, max {list(self.max)}"
            )
        return self


class BallParams(PluginParams):
    """A ball (mm)."""

    radius: float = Field(gt=0, description="Radius (mm).")
    centre: Vector3 = Field((0.0, 0.0, 0.0), description="Centre (mm).")


class RingParams(PluginParams):
    """An annulus about an axis parallel to z (mm): a solid with one hole, for a torus."""

    inner_radius: float = Field(gt=0, description="Radius of the hole (mm).")
    outer_radius: float = Field(gt=0, description="Outer radius (mm), larger than inner_radius.")
    height: float = Field(gt=0, description="Extent along z (mm).")
    centre: Vector3 = Field((0.0, 0.0, 0.0), description="Centre (mm).")

    @model_validator(mode="after")
    def _ordered(self) -> RingParams:
        if self.outer_radius <= self.inner_radius:
            raise ValueError(
                f"outer_radius must be larger than inner_radius, got {self.outer_radius} and {self.inner_radius}"
            )
        return self


class HoneycombParams(PluginParams):
    """Which honeycomb, how much of it, and how large."""

    number: int | None = Field(None, description="Honeycomb number as in Supplementary Fig. 5 (1-28).")
    name: str | None = Field(None, description="Honeycomb name, e.g. 'cubic' or 'snub square prismatic'.")
    repeat: tuple[int, int, int] = Field((1, 1, 1), description="Copies n_x, n_y, n_z of the unit.")
    box: BoxParams | None = Field(None, description="Keep the cells whose centre lies in this box.")
    ball: BallParams | None = Field(None, description="Keep the cells whose centre lies in this ball.")
    ring: RingParams | None = Field(None, description="Keep the cells whose centre lies in this ring (genus 1).")
    edge: float = Field(10.0, gt=0, description="Edge length (mm).")
    shell_cells: Literal["keep", "drop"] = Field(
        "keep",
        description=(
            "'drop' leaves out the cells with every vertex on the template's boundary, which a mapping "
            "would lay flat on any flat face of its target (docs/mapping.md)."
        ),
    )
    max_cells: int = Field(1000, ge=1, validate_default=True, description="Refuse templates with more cells than this.")

    @field_validator("number")
    @classmethod
    def _known_number(cls, number: int | None) -> int | None:
        if number is not None and number not in catalogue.HONEYCOMBS:
            raise ValueError(f"there is no honeycomb #{number}; the 28 are: {catalogue.listing()}")
        return number

    @field_validator("name")
    @classmethod
    def _known_name(cls, name: str | None) -> str | None:
        if name is not None:
            try:
                catalogue.find(name=name)
            except TemplateError as exc:
                raise ValueError(str(exc)) from None
        return name

    @field_validator("repeat")
    @classmethod
    def _positive(cls, repeat: tuple[int, int, int]) -> tuple[int, int, int]:
        if any(n <= 0 for n in repeat):
            raise ValueError(f"repetition counts must be at least 1, got {list(repeat)}")
        return repeat

    @field_validator("max_cells")
    @classmethod
    def _repeat_within_max_cells(cls, max_cells: int, info: ValidationInfo) -> int:
        # known before anything is built: validation refuses what the build would
        number, name, repeat = info.data.get("number"), info.data.get("name"), info.data.get("repeat")
        if repeat is None or (number is None and name is None):
            return max_cells  # reported by the other validators
        try:
            entry = catalogue.find(number, name)
        except TemplateError:
            return max_cells  # reported by _consistent
        per_unit = sum(entry.cells.values())
        total = per_unit * math.prod(repeat)
        regions = ("box", "ball", "ring")
        if total > max_cells and all(info.data.get(region) is None for region in regions):
            copies = "x".join(str(n) for n in repeat)
            raise ValueError(
                f"{copies} copies of the {per_unit}-cell unit of #{entry.number} make {total} cells, "
                f"more than max_cells = {max_cells}; take fewer cells or raise max_cells"
            )
        return max_cells

    @model_validator(mode="after")
    def _consistent(self) -> HoneycombParams:
        if self.number is None and self.name is None:
            raise ValueError(f"give the honeycomb's 'number' (1-28) or 'name'; the 28 are: {catalogue.listing()}")
        if self.number is not None and self.name is not None:
            try:
                catalogue.find(self.number, self.name)
            except TemplateError as exc:
                raise ValueError(str(exc)) from None
        regions = [name for name in ("box", "ball", "ring") if getattr(self, name) is not None]
        if len(regions) > 1:
            raise ValueError(f"give one region ('box', 'ball' or 'ring'), not {' and '.join(regions)}")
        if regions and "repeat" in self.model_fields_set:
            raise ValueError(f"give either 'repeat' or a region ('{regions[0]}'), not both")
        return self


def _spec_key(name: str) -> str:
    return f"template.params.{name}"


def build_template(params: HoneycombParams, key: Callable[[str], str] = _spec_key) -> Template:
    """The template ``params`` describe; errors name the offending key as ``key(name)``."""
    entry = catalogue.find(params.number, params.name)
    unit = catalogue.unit(entry.number)
    if params.box is not None or params.ball is not None or params.ring is not None:
        cells, offsets, label, what = _region_cells(entry, unit, params, key)
    else:
        cells, offsets = repeat_cells(unit, params.repeat)
        copies = "x".join(str(n) for n in params.repeat)
        label = f"#{entry.number} {entry.name} {copies}"
        what = f"{copies} copies of the {unit.n_cells}-cell unit of #{entry.number} make {cells.size} cells"
    if cells.size > params.max_cells:
        raise TemplateError(
            f"{key('max_cells')}: {what}, more than max_cells = {params.max_cells}; take fewer cells or raise max_cells"
        )
    template = assemble(unit, cells, offsets, params.edge, label)
    if params.shell_cells == "keep":
        return template
    return _without_shell_cells(template, unit, cells, offsets, params.edge, key)


def _without_shell_cells(
    template: Template, unit: Unit, cells: np.ndarray, offsets: np.ndarray, edge: float, key: Callable[[str], str]
) -> Template:
    """``template`` without its shell cells (:attr:`Template.shell_cells`), in one pass.

    One pass suffices: every cell around a vertex inside the template has that vertex,
    so none of them is a shell cell, none is dropped, and the vertex stays inside; the
    kept cells keep their inner vertices and none becomes a shell cell.
    """
    keep = ~np.asarray(template.shell_cells)
    if not keep.any():
        raise TemplateError(
            f"{key('shell_cells')}: every one of the {template.n_cells} cells has all its vertices on the "
            "template's boundary, so 'drop' would leave nothing; take a larger region or keep them"
        )
    if keep.all():
        return template
    label = f"{template.name}, {int((~keep).sum())} shell cells dropped"
    return assemble(unit, cells[keep], offsets[keep], edge, label)


def _region_cells(
    entry: catalogue.HoneycombEntry, unit: Unit, params: HoneycombParams, key: Callable[[str], str]
) -> tuple[np.ndarray, np.ndarray, str, str]:
    """Cells and lattice offsets in the box, ball or ring, the template's label and a count sentence."""
    edge = params.edge
    region: Region
    if params.box is not None:
        where = key("box")
        region = Box(np.array(params.box.min) / edge, np.array(params.box.max) / edge)
        described = f"box {list(params.box.min)}-{list(params.box.max)} mm"
    elif params.ring is not None:
        ring = params.ring
        where = key("ring")
        region = Ring(
            np.array(ring.centre) / edge, ring.inner_radius / edge, ring.outer_radius / edge, ring.height / edge
        )
        described = (
            f"ring of radii {ring.inner_radius:g}-{ring.outer_radius:g} mm and height {ring.height:g} mm "
            f"about {list(ring.centre)}"
        )
    else:
        ball = params.ball
        assert ball is not None  # build_template asks only for a box, a ball or a ring
        where = key("ball")
        region = Ball(np.array(ball.centre) / edge, ball.radius / edge)
        described = f"ball of radius {ball.radius:g} mm about {list(ball.centre)}"
    if region_candidates(unit, region) > 20 * params.max_cells + 10_000:
        raise TemplateError(
            f"{where}: the {described} holds about {region.volume / unit.volume * unit.n_cells:.0f} "
            f"cells of #{entry.number}, far more than {key('max_cells')} = {params.max_cells}; "
            "shrink the region or raise max_cells"
        )
    cells, offsets = cells_in_region(unit, region)
    if cells.size == 0:
        spacing = (unit.volume / unit.n_cells) ** (1 / 3) * edge
        raise TemplateError(
            f"{where}: no cell of #{entry.number} has its centre in the {described} (cells are about "
            f"{spacing:.3g} mm apart at edge {edge:g} mm); enlarge the region or move it"
        )
    label = f"#{entry.number} {entry.name} in a {described}"
    return cells, offsets, label, f"the {described} holds {cells.size} cells of #{entry.number}"


class Honeycomb(Tessellation):
    name = "honeycomb"
    description = "The 28 convex uniform honeycombs (Supplementary Fig. 5), repeated or cut by a box, ball or ring."
    Params = HoneycombParams

    def build(self, params: HoneycombParams, context: Context) -> Template:
        return build_template(params)
