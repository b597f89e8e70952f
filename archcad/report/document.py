"""The build report: a typed, frozen object, and its one JSON writer and one reader.

Every build writes ``report.json`` (format ``archcad.report``, version
:data:`REPORT_VERSION`). Inside the program the report is a
:class:`BuildReport`; everything that shows or reuses a build (the console
summary, ``report.html``, sweep metrics, ``archcad results``) reads its
attributes. :meth:`BuildReport.to_json` is the only place that writes the JSON
and :meth:`BuildReport.from_json` the only place that reads it, so a field is
added in one place and every consumer sees it typed.

Plugin-specific details (a mapping's solver statistics, a fabrication's bodies,
a strategy's attempts) stay free-form JSON under their section's ``details``:
they are the plugin's own, shown as they are and never read by the core.

Floats of the kinematics section are kept to 10 significant digits, so a report
read back equals the one written and rebuilds give byte-identical JSON.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from archcad.errors import ReportError
from archcad.kinds import PrintFinding, Quantity, TargetSearch, TopologyAttempt
from archcad.structure.quality import MappingQuality

if TYPE_CHECKING:
    from archcad.kinematics.analysis import KinematicsResult
    from archcad.kinematics.simulation import Trajectory

__all__ = [
    "REPORT_FORMAT",
    "REPORT_NAME",
    "REPORT_VERSION",
    "BuildReport",
    "CollisionRecord",
    "CollisionStopRecord",
    "ConfigurationSpaceSummary",
    "KinematicsSummary",
    "MappingSummary",
    "ModuleRecord",
    "MotionSummary",
    "OutputSummary",
    "PluginRecord",
    "StructureSummary",
    "TemplateSummary",
    "TopologySummary",
    "TrajectorySummary",
    "is_build_report",
    "kinematics_summary",
    "print_checks_summary",
    "read_report",
    "target_search_summary",
]

REPORT_FORMAT = "archcad.report"
REPORT_VERSION = 2
"""Version 2: typed topology section (``strategy``, ``n_bc``, ``u_bc``, ``N_bc``, ``nodes``,
``edges``, ``secondary_connections``, ``modules`` for every strategy, the rest under
``details``), mapping ``details`` beside ``quality``, ``kinematics_outputs``. Version 1
reports are read too (their plugin details are taken as they are)."""
REPORT_NAME = "report.json"
"""Every archcad build writes this file."""

DIGITS = 10
"""Significant digits of the kinematics section's floats."""


# ---------------------------------------------------------------------- sections


@dataclass(frozen=True)
class PluginRecord:
    """A plugin used by the build, as the registry knew it."""

    kind: str
    name: str
    version: str
    description: str
    origin: str
    source: str


@dataclass(frozen=True)
class TemplateSummary:
    """The reference template."""

    name: str
    cells: int
    faces: int
    vertices: int
    boundary_cells: int
    kinds: Mapping[str, int]
    """Cell kind -> count (``""`` for cells without a kind)."""


@dataclass(frozen=True)
class MappingSummary:
    """The mapping's quality (the same measure for every mapping) and the plugin's details."""

    plugin: str
    quality: MappingQuality | None
    details: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ModuleRecord:
    """One module: its cell, the faces it extrudes and, when counted, its DOF alone."""

    cell: int
    faces: tuple[int, ...]
    dof: int | None = None


@dataclass(frozen=True)
class TopologySummary:
    """The connection graph and modules the strategy chose."""

    strategy: str
    requested_cycles: int | None
    """n_bc asked for (None: the strategy takes none)."""
    cycles: int
    """u_bc: basic cycles of the graph."""
    assembly_cycles: int | None
    """N_bc: basic cycles of the assembled modules' connections."""
    nodes: int
    edges: int
    secondary: tuple[tuple[int, int], ...]
    modules: tuple[ModuleRecord, ...]
    details: Mapping[str, Any] = field(default_factory=dict)
    target_search: TargetSearch | None = None
    """What a search for a DOF or a motion tried and chose (None: n_bc given alone)."""


@dataclass(frozen=True)
class StructureSummary:
    """The thin-walled structure."""

    shrink: float
    walls: int
    hinges: int
    vertices: int
    tubes: Mapping[str, int]
    """Tube kind (``full``, ``half``, ``boundary``...) -> count."""
    modules: int
    connection_length: tuple[float, float] | None
    """Shortest and longest full tube (mm); None without full tubes."""
    mapped_extent: tuple[float, ...]
    """Extent of the mapped template along x, y, z (mm)."""


@dataclass(frozen=True)
class TrajectorySummary:
    """One simulated motion, without its vertex frames."""

    hinges: tuple[int, ...]
    direction: tuple[float | None, ...]
    steps: int
    stop: str
    stop_hinge: int
    stop_walls: tuple[tuple[int, int], ...]
    max_residual: float | None
    parameter: tuple[float | None, ...]
    angles: tuple[tuple[float | None, ...], ...]


@dataclass(frozen=True)
class ConfigurationSpaceSummary:
    """Configuration-space samples, without their vertices."""

    hinges: tuple[int, ...]
    directions: tuple[tuple[float | None, ...], ...]
    reach: tuple[float | None, ...]
    stops: tuple[str, ...]
    angles: tuple[tuple[float | None, ...], ...]
    extent: tuple[tuple[float | None, ...], ...]


@dataclass(frozen=True)
class CollisionRecord:
    """Walls found intersecting, and where (``initial``, ``trajectory``, ``configuration_space``)."""

    where: str
    index: int
    walls: tuple[tuple[int, int], ...]
    check: str = "walls"
    """``"walls"`` (zero thickness) or ``"plates"`` (thickened for printing)."""


@dataclass(frozen=True)
class CollisionStopRecord:
    """A simulated path a collision stopped: which, at which step, the two walls, where and why.

    ``point`` is the approximate contact point (mm) and ``depth`` the interpenetration
    (mm) in the rejected configuration just after step ``step``; ``parameter`` is t (rad)
    of the last valid one.
    """

    where: str
    index: int
    path: str
    step: int
    parameter: float | None
    walls: tuple[int, int]
    point: tuple[float | None, float | None, float | None]
    depth: float | None
    reason: str


@dataclass(frozen=True)
class MotionSummary:
    """How well the flexes realise ``kinematics.target_motion`` (:mod:`archcad.kinematics.motion`).

    Attributes
    ----------
    motion : the motion's description, e.g. ``"biaxial_expansion (plane xy)"``
    residual : relative least-squares residual of the best mode combination (0: exact, 1: none)
    modes : internal flexes combined
    points : boundary cells' centres compared
    hinges : the independent hinges the best combination is expressed in
    direction : unit rates of their angles along the best combination
    trajectories : how many of the first trajectories follow it
    """

    motion: str
    residual: float | None
    modes: int
    points: int
    hinges: tuple[int, ...]
    direction: tuple[float | None, ...]
    trajectories: int


@dataclass(frozen=True)
class KinematicsSummary:
    """What the kinematics core found (SI Section 1.4), as the report keeps it.

    Attributes
    ----------
    dof : n_DOF = 3 n_v - rank(J_v) - 6 per part, the linearised count
    dof_finite, dof_infinitesimal : its split by following paths (None: not examined)
    dof_hidden : DOFs that change no hinge angle
    rank : rank of J_v; ``rank_method`` how it was found
    parts : connected parts of the structure
    rank_margin : smallest kept over largest dropped singular value (None: infinite)
    rank_smallest_kept, rank_largest_dropped : those singular values
    rank_ambiguous : a singular value lies near the threshold
    collision_thickness : plate thickness (mm) the motion was checked with (None: thin walls)
    collision_stops : every path a collision stopped (older reports: none)
    """

    vertices: int
    walls: int
    hinges: int
    parts: int
    length_scale: float | None
    dof: int
    dof_finite: int | None
    dof_infinitesimal: int | None
    dof_hidden: int
    rank: int
    rank_method: str
    rank_smallest_kept: float | None
    rank_largest_dropped: float | None
    rank_margin: float | None
    rank_ambiguous: bool
    independent_hinges: tuple[int, ...]
    independence_conditioning: float | None
    mobility_paths: tuple[int, ...]
    initial_angles: tuple[float | None, ...]
    trajectories: tuple[TrajectorySummary, ...]
    configuration_space: ConfigurationSpaceSummary | None
    collisions: tuple[CollisionRecord, ...]
    hinge_angle_range: tuple[tuple[float | None, ...], ...] | None
    residual_tol: float | None
    collision_thickness: float | None = None
    collision_stops: tuple[CollisionStopRecord, ...] = ()
    motion: MotionSummary | None = None
    mobility_conclusive: bool | None = None


@dataclass(frozen=True)
class OutputSummary:
    """What one kinematics output plugin computed."""

    plugin: str
    title: str
    quantities: tuple[Quantity, ...]
    data: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class BuildReport:
    """Everything a build found, deterministic for the same spec and seed (no timings)."""

    name: str
    archcad: str
    spec: Mapping[str, Any]
    """The validated spec, as JSON (defaults filled in)."""
    plugins: Mapping[str, PluginRecord]
    """Stage kind -> the plugin that ran it."""
    template: TemplateSummary
    mapping: MappingSummary
    topology: TopologySummary
    structure: StructureSummary
    kinematics: KinematicsSummary | None
    kinematics_outputs: tuple[OutputSummary, ...] = ()
    fabrication: Mapping[str, Any] | None = None
    """The fabrication plugin's details (None: no fabrication)."""
    warnings: tuple[str, ...] = ()
    files: tuple[str, ...] | None = None
    """Files of the build directory (None: not written)."""
    print_checks: tuple[PrintFinding, ...] = ()
    """What the fabrication's print checks found (empty: all passed, none run or no fabrication)."""

    @property
    def seed(self) -> int:
        seed = self.spec.get("seed", 0)
        return seed if isinstance(seed, int) else 0

    # ------------------------------------------------------------------ the one writer
    def to_json(self) -> dict[str, Any]:
        """The JSON-ready document of ``report.json``."""
        doc: dict[str, Any] = {
            "format": REPORT_FORMAT,
            "version": REPORT_VERSION,
            "archcad": self.archcad,
            "name": self.name,
            "spec": dict(self.spec),
            "plugins": {kind: _plugin_json(p) for kind, p in self.plugins.items()},
            "template": _template_json(self.template),
            "mapping": _mapping_json(self.mapping),
            "topology": _topology_json(self.topology),
            "structure": _structure_json(self.structure),
            "kinematics": None if self.kinematics is None else _kinematics_json(self.kinematics),
            "kinematics_outputs": [_output_json(o) for o in self.kinematics_outputs],
            "warnings": list(self.warnings),
        }
        if self.fabrication is not None:
            doc["fabrication"] = dict(self.fabrication)
        if self.files is not None:
            doc["files"] = list(self.files)
        if self.fabrication is not None:
            doc["print_checks"] = [_finding_json(f) for f in self.print_checks]
        return doc

    # ------------------------------------------------------------------ the one reader
    @classmethod
    def from_json(cls, doc: Any, *, source: str = "the report") -> BuildReport:
        """Read a ``report.json`` document; :class:`ReportError` says what is wrong with it."""
        if not isinstance(doc, dict) or doc.get("format") != REPORT_FORMAT:
            raise ReportError(f"{source} is not an archcad build report (no format {REPORT_FORMAT!r})")
        version = doc.get("version")
        if not isinstance(version, int) or not 1 <= version <= REPORT_VERSION:
            raise ReportError(
                f"{source} has report version {version!r}; this archcad ({REPORT_VERSION}) reads versions "
                f"1 to {REPORT_VERSION} - rebuild it or upgrade archcad"
            )
        try:
            return cls(
                name=str(doc["name"]),
                archcad=str(doc.get("archcad", "")),
                spec=dict(doc.get("spec") or {}),
                plugins={kind: PluginRecord(**p) for kind, p in (doc.get("plugins") or {}).items()},
                template=_template_from(doc["template"]),
                mapping=_mapping_from(doc.get("mapping") or {}, doc, version),
                topology=_topology_from(doc.get("topology") or {}, doc, version),
                structure=_structure_from(doc["structure"]),
                kinematics=None if doc.get("kinematics") is None else _kinematics_from(doc["kinematics"]),
                kinematics_outputs=tuple(_output_from(o) for o in doc.get("kinematics_outputs") or ()),
                fabrication=doc.get("fabrication"),
                warnings=tuple(doc.get("warnings") or ()),
                files=None if doc.get("files") is None else tuple(doc["files"]),
                print_checks=tuple(_finding_from(f) for f in doc.get("print_checks") or ()),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ReportError(f"{source} is damaged: {type(exc).__name__}: {exc}") from None

    def write(self, path: Path) -> None:
        """Write ``report.json`` deterministically (sorted keys, two-space indent)."""
        text = json.dumps(self.to_json(), indent=2, sort_keys=True, allow_nan=False, ensure_ascii=False)
        Path(path).write_text(text + "\n", encoding="utf-8")


def read_report(path: str | Path) -> BuildReport:
    """The report at ``path`` (a ``report.json`` or a build directory)."""
    path = Path(path)
    if path.is_dir():
        path = path / REPORT_NAME
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReportError(f"{path} does not exist") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ReportError(f"cannot read {path}: {exc}") from None
    return BuildReport.from_json(doc, source=str(path))


def is_build_report(path: Path) -> bool:
    """Whether ``path`` is a file holding an archcad build report of any version."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("format") == REPORT_FORMAT


# ---------------------------------------------------------------------- from the kinematics core


def kinematics_summary(result: KinematicsResult) -> KinematicsSummary:
    """What the report keeps of the core's result (no vertex frames), floats to :data:`DIGITS` digits."""
    dof, independent, space, mobility = result.dof, result.independent, result.configuration_space, result.mobility
    return KinematicsSummary(
        vertices=result.n_vertices,
        walls=result.n_walls,
        hinges=result.n_hinges,
        parts=dof.n_parts,
        length_scale=_num(result.length_scale),
        dof=dof.n_dof,
        dof_finite=result.dof_finite,
        dof_infinitesimal=result.dof_infinitesimal,
        dof_hidden=result.hidden_dof,
        rank=dof.rank,
        rank_method=dof.method,
        rank_smallest_kept=_num(dof.kept),
        rank_largest_dropped=_num(dof.dropped),
        rank_margin=_num(dof.margin),
        rank_ambiguous=bool(dof.ambiguous),
        independent_hinges=() if independent is None else _ints(independent.hinges),
        independence_conditioning=None if independent is None else _num(independent.conditioning),
        mobility_paths=() if mobility is None else tuple(int(c) for c in mobility.path_counts),
        mobility_conclusive=None if mobility is None else bool(mobility.conclusive),
        initial_angles=_row(result.initial_angles),
        trajectories=tuple(_trajectory_summary(t) for t in result.trajectories),
        configuration_space=None
        if space is None
        else ConfigurationSpaceSummary(
            hinges=_ints(space.hinges),
            directions=_table(space.directions),
            reach=_row(space.reach),
            stops=tuple(space.stops),
            angles=_table(space.angles),
            extent=_table(space.extent),
        ),
        collisions=tuple(CollisionRecord(c.where, int(c.index), _pairs(c.walls), c.check) for c in result.collisions),
        hinge_angle_range=None if result.hinge_angle_range is None else _table(result.hinge_angle_range),
        residual_tol=_num(result.residual_tol),
        collision_thickness=None if result.collision_thickness is None else _num(result.collision_thickness),
        collision_stops=tuple(
            CollisionStopRecord(
                where=stop.where,
                index=int(stop.index),
                path=stop.path,
                step=int(stop.step),
                parameter=_num(stop.parameter),
                walls=(int(stop.walls[0]), int(stop.walls[1])),
                point=(_num(stop.point[0]), _num(stop.point[1]), _num(stop.point[2])),
                depth=_num(stop.depth),
                reason=stop.reason,
            )
            for stop in result.collision_stops
        ),
        motion=_motion_summary(result),
    )


def print_checks_summary(findings: Iterable[PrintFinding]) -> tuple[PrintFinding, ...]:
    """What the report keeps of the print checks' findings: their numbers to :data:`DIGITS` digits."""
    return tuple(
        replace(f, value=float(f"{f.value:.{DIGITS}g}"), limit=float(f"{f.limit:.{DIGITS}g}")) for f in findings
    )


def target_search_summary(search: TargetSearch | None) -> TargetSearch | None:
    """The search as the report keeps it: motion scores to :data:`DIGITS` digits (reads back equal)."""
    if search is None:
        return None
    attempts = tuple(
        replace(a, motion_residual=None if a.motion_residual is None else _num(a.motion_residual))
        for a in search.attempts
    )
    return replace(search, attempts=attempts)


def _motion_summary(result: KinematicsResult) -> MotionSummary | None:
    score = result.motion
    if score is None:
        return None
    hinges = result.independent_hinges
    rates = score.angle_rates[hinges] if hinges.size else score.angle_rates[:0]
    norm = float((rates**2).sum() ** 0.5)
    return MotionSummary(
        motion=score.motion.describe(),
        residual=_num(score.residual),
        modes=int(score.modes),
        points=int(score.points),
        hinges=_ints(hinges),
        direction=_row(rates / norm if norm > 1e-12 else rates * 0.0),
        trajectories=int(result.motion_trajectories),
    )


def _trajectory_summary(t: Trajectory) -> TrajectorySummary:
    return TrajectorySummary(
        hinges=_ints(t.hinges),
        direction=_row(t.direction),
        steps=int(t.steps),
        stop=t.stop,
        stop_hinge=int(t.stop_hinge),
        stop_walls=_pairs(t.stop_walls),
        max_residual=_num(t.max_residual),
        parameter=_row(t.parameter),
        angles=_table(t.angles),
    )


def _num(value: Any) -> float | None:
    value = float(value)
    return float(f"{value:.{DIGITS}g}") if math.isfinite(value) else None


def _row(values: Any) -> tuple[float | None, ...]:
    return tuple(_num(v) for v in _floats(values))


def _table(values: Any) -> tuple[tuple[float | None, ...], ...]:
    return tuple(_row(row) for row in values)


def _floats(values: Any) -> list[float]:
    return [float(v) for v in (values.tolist() if hasattr(values, "tolist") else values)]


def _ints(values: Any) -> tuple[int, ...]:
    return tuple(int(v) for v in (values.tolist() if hasattr(values, "tolist") else values))


def _pairs(values: Any) -> tuple[tuple[int, int], ...]:
    rows = values.tolist() if hasattr(values, "tolist") else values
    return tuple((int(a), int(b)) for a, b in rows)


# ---------------------------------------------------------------------- writer helpers


def _plugin_json(p: PluginRecord) -> dict[str, Any]:
    return {
        "kind": p.kind,
        "name": p.name,
        "version": p.version,
        "description": p.description,
        "origin": p.origin,
        "source": p.source,
    }


def _template_json(t: TemplateSummary) -> dict[str, Any]:
    return {
        "name": t.name,
        "cells": t.cells,
        "faces": t.faces,
        "vertices": t.vertices,
        "boundary_cells": t.boundary_cells,
        "kinds": dict(sorted(t.kinds.items())),
    }


def _mapping_json(m: MappingSummary) -> dict[str, Any]:
    return {
        "plugin": m.plugin,
        "quality": None if m.quality is None else m.quality.to_json(),
        "details": dict(m.details),
    }


def _topology_json(t: TopologySummary) -> dict[str, Any]:
    return {
        "strategy": t.strategy,
        "n_bc": t.requested_cycles,
        "u_bc": t.cycles,
        "N_bc": t.assembly_cycles,
        "nodes": t.nodes,
        "edges": t.edges,
        "secondary_connections": [list(pair) for pair in t.secondary],
        "modules": [_module_json(m) for m in t.modules],
        "details": dict(t.details),
        "target_search": None if t.target_search is None else _target_search_json(t.target_search),
    }


def _target_search_json(search: TargetSearch) -> dict[str, Any]:
    return {
        "dof": None if search.dof is None else list(search.dof),
        "motion": search.motion,
        "motion_residual": search.motion_residual,
        "counted": search.counted,
        "fixed_n_bc": search.fixed_n_bc,
        "chosen": search.chosen,
        "attempts": [
            {
                "n_bc": a.n_bc,
                "seed": a.seed,
                "modules": a.modules,
                "dof": a.dof,
                "dof_linearised": a.dof_linearised,
                "motion_residual": None if a.motion_residual is None else _num(a.motion_residual),
                "outcome": a.outcome,
            }
            for a in search.attempts
        ],
    }


def _module_json(m: ModuleRecord) -> dict[str, Any]:
    out: dict[str, Any] = {"cell": m.cell, "faces": list(m.faces)}
    if m.dof is not None:
        out["dof"] = m.dof
    return out


def _structure_json(s: StructureSummary) -> dict[str, Any]:
    return {
        "shrink": s.shrink,
        "walls": s.walls,
        "hinges": s.hinges,
        "vertices": s.vertices,
        "tubes": dict(sorted(s.tubes.items())),
        "modules": s.modules,
        "connection_length": None if s.connection_length is None else list(s.connection_length),
        "mapped_extent": list(s.mapped_extent),
    }


def _kinematics_json(k: KinematicsSummary) -> dict[str, Any]:
    space = k.configuration_space
    return {
        "structure": {
            "vertices": k.vertices,
            "walls": k.walls,
            "hinges": k.hinges,
            "parts": k.parts,
            "length_scale": k.length_scale,
        },
        "dof": {"total": k.dof, "finite": k.dof_finite, "infinitesimal": k.dof_infinitesimal, "hidden": k.dof_hidden},
        "rank": {
            "rank": k.rank,
            "method": k.rank_method,
            "smallest_kept": k.rank_smallest_kept,
            "largest_dropped": k.rank_largest_dropped,
            "margin": k.rank_margin,
            "ambiguous": k.rank_ambiguous,
        },
        "independent_hinges": list(k.independent_hinges),
        "independence_conditioning": k.independence_conditioning,
        "mobility_paths": list(k.mobility_paths),
        "mobility_conclusive": k.mobility_conclusive,
        "initial_angles": list(k.initial_angles),
        "trajectories": [_trajectory_json(t) for t in k.trajectories],
        "configuration_space": None
        if space is None
        else {
            "hinges": list(space.hinges),
            "directions": _lists(space.directions),
            "reach": list(space.reach),
            "stops": list(space.stops),
            "angles": _lists(space.angles),
            "extent": _lists(space.extent),
        },
        "collisions": [
            {"where": c.where, "index": c.index, "walls": _lists(c.walls), "check": c.check} for c in k.collisions
        ],
        "hinge_angle_range": None if k.hinge_angle_range is None else _lists(k.hinge_angle_range),
        "residual_tol": k.residual_tol,
        "collision_thickness": k.collision_thickness,
        "collision_stops": [
            {
                "where": c.where,
                "index": c.index,
                "path": c.path,
                "step": c.step,
                "parameter": c.parameter,
                "walls": list(c.walls),
                "point": list(c.point),
                "depth": c.depth,
                "reason": c.reason,
            }
            for c in k.collision_stops
        ],
        "target_motion": None if k.motion is None else _motion_json(k.motion),
    }


def _motion_json(m: MotionSummary) -> dict[str, Any]:
    return {
        "motion": m.motion,
        "residual": m.residual,
        "modes": m.modes,
        "points": m.points,
        "hinges": list(m.hinges),
        "direction": list(m.direction),
        "trajectories": m.trajectories,
    }


def _trajectory_json(t: TrajectorySummary) -> dict[str, Any]:
    return {
        "hinges": list(t.hinges),
        "direction": list(t.direction),
        "steps": t.steps,
        "stop": t.stop,
        "stop_hinge": t.stop_hinge,
        "stop_walls": _lists(t.stop_walls),
        "max_residual": t.max_residual,
        "parameter": list(t.parameter),
        "angles": _lists(t.angles),
    }


def _output_json(o: OutputSummary) -> dict[str, Any]:
    return {
        "plugin": o.plugin,
        "title": o.title,
        "quantities": [
            {"name": q.name, "value": q.value, "unit": q.unit, "description": q.description} for q in o.quantities
        ],
        "data": dict(o.data),
    }


def _finding_json(f: PrintFinding) -> dict[str, Any]:
    return {
        "rule": f.rule,
        "body": f.body,
        "value": f.value,
        "limit": f.limit,
        "unit": f.unit,
        "message": f.message,
        "fix": f.fix,
        "source": f.source,
        "severity": f.severity,
    }


def _lists(rows: Iterable[Iterable[Any]]) -> list[list[Any]]:
    return [list(row) for row in rows]


# ---------------------------------------------------------------------- reader helpers


def _template_from(doc: Mapping[str, Any]) -> TemplateSummary:
    return TemplateSummary(
        name=str(doc["name"]),
        cells=int(doc["cells"]),
        faces=int(doc["faces"]),
        vertices=int(doc["vertices"]),
        boundary_cells=int(doc["boundary_cells"]),
        kinds={str(k): int(v) for k, v in (doc.get("kinds") or {}).items()},
    )


def _plugin_name(report: Mapping[str, Any], kind: str) -> str:
    record = (report.get("plugins") or {}).get(kind) or {}
    return str(record.get("name", ""))


def _mapping_from(doc: Mapping[str, Any], report: Mapping[str, Any], version: int) -> MappingSummary:
    quality = doc.get("quality")
    if version == 1:  # the plugin's details and the quality side by side
        details = {k: v for k, v in doc.items() if k != "quality"}
    else:
        details = dict(doc.get("details") or {})
    return MappingSummary(
        plugin=str(doc.get("plugin", _plugin_name(report, "mapping"))),
        quality=None if quality is None else MappingQuality.from_json(quality),
        details=details,
    )


_TOPOLOGY_KEYS = frozenset(
    ("strategy", "n_bc", "u_bc", "N_bc", "nodes", "edges", "secondary_connections", "modules", "details")
)


def _topology_from(doc: Mapping[str, Any], report: Mapping[str, Any], version: int) -> TopologySummary:
    if version == 1:
        details = {k: v for k, v in doc.items() if k not in _TOPOLOGY_KEYS | {"n_nodes", "n_edges"}}
    else:
        details = dict(doc.get("details") or {})
    return TopologySummary(
        strategy=str(doc.get("strategy", _plugin_name(report, "topology"))),
        requested_cycles=_optional_int(doc.get("n_bc")),
        cycles=int(doc.get("u_bc", 0)),
        assembly_cycles=_optional_int(doc.get("N_bc")),
        nodes=int(doc.get("nodes", doc.get("n_nodes", 0))),
        edges=int(doc.get("edges", doc.get("n_edges", 0))),
        secondary=tuple((int(a), int(b)) for a, b in doc.get("secondary_connections") or ()),
        modules=tuple(
            ModuleRecord(int(m["cell"]), tuple(int(f) for f in m["faces"]), _optional_int(m.get("dof")))
            for m in doc.get("modules") or ()
        ),
        details=details,
        target_search=None if doc.get("target_search") is None else _target_search_from(doc["target_search"]),
    )


def _target_search_from(doc: Mapping[str, Any]) -> TargetSearch:
    dof = doc.get("dof")
    return TargetSearch(
        dof=None if dof is None else (int(dof[0]), int(dof[1])),
        motion=None if doc.get("motion") is None else str(doc["motion"]),
        motion_residual=_optional_float(doc.get("motion_residual")),
        counted=str(doc["counted"]),
        fixed_n_bc=bool(doc["fixed_n_bc"]),
        attempts=tuple(
            TopologyAttempt(
                n_bc=int(a["n_bc"]),
                seed=int(a["seed"]),
                modules=str(a["modules"]),
                dof=_optional_int(a.get("dof")),
                dof_linearised=_optional_int(a.get("dof_linearised")),
                motion_residual=_optional_float(a.get("motion_residual")),
                outcome=str(a["outcome"]),
            )
            for a in doc.get("attempts") or ()
        ),
        chosen=int(doc["chosen"]),
    )


def _structure_from(doc: Mapping[str, Any]) -> StructureSummary:
    length = doc.get("connection_length")
    return StructureSummary(
        shrink=float(doc["shrink"]),
        walls=int(doc["walls"]),
        hinges=int(doc["hinges"]),
        vertices=int(doc["vertices"]),
        tubes={str(k): int(v) for k, v in (doc.get("tubes") or {}).items()},
        modules=int(doc["modules"]),
        connection_length=None if length is None else (float(length[0]), float(length[1])),
        mapped_extent=tuple(float(v) for v in doc.get("mapped_extent") or ()),
    )


def _kinematics_from(doc: Mapping[str, Any]) -> KinematicsSummary:
    structure, dof, rank = doc["structure"], doc["dof"], doc["rank"]
    space = doc.get("configuration_space")
    ranges = doc.get("hinge_angle_range")
    return KinematicsSummary(
        vertices=int(structure["vertices"]),
        walls=int(structure["walls"]),
        hinges=int(structure["hinges"]),
        parts=int(structure["parts"]),
        length_scale=_optional_float(structure.get("length_scale")),
        dof=int(dof["total"]),
        dof_finite=_optional_int(dof.get("finite")),
        dof_infinitesimal=_optional_int(dof.get("infinitesimal")),
        dof_hidden=int(dof.get("hidden", 0)),
        rank=int(rank["rank"]),
        rank_method=str(rank["method"]),
        rank_smallest_kept=_optional_float(rank.get("smallest_kept")),
        rank_largest_dropped=_optional_float(rank.get("largest_dropped")),
        rank_margin=_optional_float(rank.get("margin")),
        rank_ambiguous=bool(rank.get("ambiguous", False)),
        independent_hinges=_ints(doc.get("independent_hinges") or ()),
        independence_conditioning=_optional_float(doc.get("independence_conditioning")),
        mobility_paths=_ints(doc.get("mobility_paths") or ()),
        mobility_conclusive=None if doc.get("mobility_conclusive") is None else bool(doc["mobility_conclusive"]),
        initial_angles=_read_row(doc.get("initial_angles") or ()),
        trajectories=tuple(_trajectory_from(t) for t in doc.get("trajectories") or ()),
        configuration_space=None
        if space is None
        else ConfigurationSpaceSummary(
            hinges=_ints(space["hinges"]),
            directions=_read_table(space["directions"]),
            reach=_read_row(space["reach"]),
            stops=tuple(str(s) for s in space["stops"]),
            angles=_read_table(space["angles"]),
            extent=_read_table(space["extent"]),
        ),
        collisions=tuple(
            CollisionRecord(str(c["where"]), int(c["index"]), _pairs(c["walls"]), str(c.get("check", "walls")))
            for c in doc.get("collisions") or ()
        ),
        hinge_angle_range=None if ranges is None else _read_table(ranges),
        residual_tol=_optional_float(doc.get("residual_tol")),
        collision_thickness=_optional_float(doc.get("collision_thickness")),
        collision_stops=tuple(_collision_stop_from(c) for c in doc.get("collision_stops") or ()),
        motion=None if doc.get("target_motion") is None else _motion_from(doc["target_motion"]),
    )


def _collision_stop_from(doc: Mapping[str, Any]) -> CollisionStopRecord:
    a, b = (int(w) for w in doc["walls"])
    x, y, z = _read_row(doc["point"])
    return CollisionStopRecord(
        where=str(doc["where"]),
        index=int(doc["index"]),
        path=str(doc.get("path", "")),
        step=int(doc["step"]),
        parameter=_optional_float(doc.get("parameter")),
        walls=(a, b),
        point=(x, y, z),
        depth=_optional_float(doc.get("depth")),
        reason=str(doc.get("reason", "")),
    )


def _motion_from(doc: Mapping[str, Any]) -> MotionSummary:
    return MotionSummary(
        motion=str(doc["motion"]),
        residual=_optional_float(doc.get("residual")),
        modes=int(doc["modes"]),
        points=int(doc["points"]),
        hinges=_ints(doc.get("hinges") or ()),
        direction=_read_row(doc.get("direction") or ()),
        trajectories=int(doc.get("trajectories", 0)),
    )


def _trajectory_from(doc: Mapping[str, Any]) -> TrajectorySummary:
    return TrajectorySummary(
        hinges=_ints(doc["hinges"]),
        direction=_read_row(doc["direction"]),
        steps=int(doc["steps"]),
        stop=str(doc["stop"]),
        stop_hinge=int(doc["stop_hinge"]),
        stop_walls=_pairs(doc.get("stop_walls") or ()),
        max_residual=_optional_float(doc.get("max_residual")),
        parameter=_read_row(doc["parameter"]),
        angles=_read_table(doc["angles"]),
    )


def _output_from(doc: Mapping[str, Any]) -> OutputSummary:
    return OutputSummary(
        plugin=str(doc["plugin"]),
        title=str(doc.get("title", doc["plugin"])),
        quantities=tuple(
            Quantity(str(q["name"]), q.get("value"), str(q.get("unit", "")), str(q.get("description", "")))
            for q in doc.get("quantities") or ()
        ),
        data=dict(doc.get("data") or {}),
    )


def _finding_from(doc: Mapping[str, Any]) -> PrintFinding:
    severity = doc.get("severity", "warning")
    return PrintFinding(
        rule=str(doc["rule"]),
        body=str(doc.get("body", "")),
        value=float(doc["value"]),
        limit=float(doc["limit"]),
        unit=str(doc.get("unit", "")),
        message=str(doc.get("message", "")),
        fix=str(doc.get("fix", "")),
        source=str(doc.get("source", "")),
        severity="error" if severity == "error" else "warning",
    )


def _optional_int(value: Any) -> int | None:
    return None if value is None else int(value)


def _optional_float(value: Any) -> float | None:
    return None if value is None else float(value)


def _read_row(values: Iterable[Any]) -> tuple[float | None, ...]:
    return tuple(_optional_float(v) for v in values)


def _read_table(rows: Iterable[Iterable[Any]]) -> tuple[tuple[float | None, ...], ...]:
    return tuple(_read_row(row) for row in rows)
