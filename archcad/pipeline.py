"""Orchestration: run the stages of one design through its plugins.

``Pipeline`` computes each stage on first access and keeps the result, so a
notebook can look at the template, change nothing, and ask for the structure
without recomputing the mapping. ``build`` runs everything and writes the
output directory atomically.

    template -> mapping -> topology (graph + modules) -> structure -> kinematics -> fabrication
"""

from __future__ import annotations

import math
import os
import re
import time
import warnings
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar, cast

import numpy as np

from archcad import __version__
from archcad.context import Context, Memo, Progress
from archcad.errors import ArchcadError, PluginError
from archcad.kinds import (
    Fabrication,
    FabricationJob,
    FabricationResult,
    KinematicsOutput,
    KinematicsOutputResult,
    Mapping,
    MappingResult,
    PrintFinding,
    Quantity,
    Shape,
    Tessellation,
    Topology,
    TopologyProblem,
    TopologyResult,
)
from archcad.output import MANIFEST_NAME, STAGING_MARKER, StagedOutput, write_json
from archcad.plugins import PluginInfo, Registry
from archcad.report.document import (
    REPORT_NAME,
    BuildReport,
    MappingSummary,
    ModuleRecord,
    OutputSummary,
    PluginRecord,
    StructureSummary,
    TemplateSummary,
    TopologySummary,
    kinematics_summary,
    print_checks_summary,
    target_search_summary,
)
from archcad.report.html import write_report_html
from archcad.spec.loader import LoadedSpec, load_spec, parse_spec
from archcad.spec.models import ShapeNode, Spec
from archcad.structure.model import Structure, TubeKind
from archcad.structure.structure_json import structure_to_json
from archcad.structure.template import Template
from archcad.structure.tubes import assemble
from archcad.target import Difference, Intersection, TargetShape, Transformed, Union, rotation_matrix

if TYPE_CHECKING:
    from archcad.kinematics.analysis import KinematicsResult
    from archcad.kinematics.settings import KinematicsSettings

__all__ = ["BuildResult", "Pipeline", "build", "default_cache_dir"]

T = TypeVar("T")


def default_cache_dir() -> Path | None:
    """``$ARCHCAD_CACHE_DIR``, else ``$XDG_CACHE_HOME/archcad`` or ``~/.cache/archcad``.

    Setting ``ARCHCAD_CACHE_DIR`` to an empty string disables caching.
    """
    env = os.environ.get("ARCHCAD_CACHE_DIR")
    if env is not None:
        return Path(env) if env else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "archcad"


@dataclass(frozen=True)
class BuildResult:
    """What ``build`` wrote: the output directory, its files and the report."""

    output_dir: Path
    files: tuple[Path, ...]
    report: BuildReport
    timings: dict[str, float] = field(default_factory=dict)


class Pipeline:
    """The stages of one design, computed lazily through the registry's plugins."""

    def __init__(
        self,
        loaded: LoadedSpec,
        registry: Registry,
        *,
        progress: Progress | None = None,
        cache_dir: Path | None = None,
        memo: Memo | None = None,
    ):
        self.loaded = loaded
        self.spec: Spec = loaded.spec
        self.registry = registry
        self.progress = progress or Progress()
        self.cache_dir = cache_dir
        self.memo = memo if memo is not None else Memo()
        self.timings: dict[str, float] = {}
        self.warnings: list[str] = []

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_file(cls, path: str | Path, registry: Registry | None = None, **kwargs: Any) -> Pipeline:
        """Load and validate the spec at ``path``."""
        registry = registry or Registry()
        return cls(load_spec(path, registry), registry, **kwargs)

    @classmethod
    def from_text(cls, text: str, registry: Registry | None = None, **kwargs: Any) -> Pipeline:
        """Validate spec ``text`` (YAML); relative paths resolve against the working directory."""
        registry = registry or Registry()
        return cls(parse_spec(text, registry), registry, **kwargs)

    @property
    def name(self) -> str:
        return self.loaded.name

    def context(self, output_dir: Path | None = None) -> Context:
        return Context(
            base_dir=self.loaded.base_dir,
            output_dir=output_dir,
            cache_dir=self.cache_dir,
            seed=self.spec.seed,
            progress=self.progress,
            registry=self.registry,
            memo=self.memo,
        )

    # ------------------------------------------------------------------ running plugins
    def plugin(self, kind: str, name: str) -> PluginInfo:
        return self.registry.get(kind, name)

    @contextmanager
    def _stage(self, stage: str) -> Iterator[None]:
        start = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with self.progress.task(stage):
                yield
        for warning in caught:
            text = f"{stage}: {warning.message}"
            if text not in self.warnings:
                self.warnings.append(text)
        self.timings[stage] = self.timings.get(stage, 0.0) + time.perf_counter() - start

    def _call(self, info: PluginInfo, expected: type, method: Callable[..., T], *args: Any) -> T:
        """Call a plugin's ``method`` and check that it returns an ``expected`` (plugins are outside code).

        Anything but an ArchcadError raised by the plugin becomes a PluginError naming it.
        """
        try:
            result = method(*args)
        except ArchcadError:
            raise
        except Exception as exc:
            raise PluginError(
                f"{info.kind} plugin {info.name!r} ({info.origin} {info.version}) failed: {type(exc).__name__}: {exc}"
            ) from exc
        if not isinstance(result, expected):
            raise PluginError(
                f"{info.kind} plugin {info.name!r} returned {type(result).__name__}, not a {expected.__name__}"
            )
        return result

    # ------------------------------------------------------------------ stages
    @cached_property
    def template(self) -> Template:
        """The reference template from the tessellation plugin."""
        section = self.spec.template
        info = self.plugin("tessellation", section.plugin)
        tessellation = cast(Tessellation, info.plugin)  # the registry checked it is a Tessellation
        with self._stage("template"):
            template = self._call(info, Template, tessellation.build, section.params, self.context())
            if template.n_cells == 0:
                raise PluginError(f"tessellation plugin {info.name!r} returned a template with no cells")
        return template

    @cached_property
    def target(self) -> TargetShape | None:
        """The target shape, or None when the spec has no target."""
        if self.spec.target is None:
            return None
        with self._stage("target"):
            return self._target(self.spec.target)

    def _target(self, node: Any) -> TargetShape:
        if isinstance(node, ShapeNode):
            info = self.plugin("shape", node.shape)
            plugin = cast(Shape, info.plugin)  # the registry checked it is a Shape
            shape = self._call(info, TargetShape, plugin.build, node.params, self.context())
        else:
            for op, combine in (("union", Union), ("difference", Difference), ("intersection", Intersection)):
                children = getattr(node, op, None)
                if children is not None:
                    shape = combine([self._target(child) for child in children])
                    break
        if any(node.rotate) or any(node.translate):
            shape = Transformed(shape, rotation_matrix(node.rotate), np.asarray(node.translate, dtype=float))
        return shape

    @cached_property
    def mapping(self) -> MappingResult:
        """The mapped template and the mapping's report."""
        section = self.spec.mapping
        info = self.plugin("mapping", section.plugin)
        mapping = cast(Mapping, info.plugin)  # the registry checked it is a Mapping
        template, target = self.template, self.target
        with self._stage("mapping"):
            result = self._call(info, MappingResult, mapping.map, template, target, section.params, self.context())
            mapped = result.template
            if mapped.n_cells != template.n_cells or mapped.n_faces != template.n_faces:
                raise PluginError(f"mapping plugin {info.name!r} changed the template's cells or faces")
        with self._stage("mapping quality"):
            from archcad.structure.quality import check_inverted, check_on_surface, mapping_quality

            quality = mapping_quality(template, mapped, target)
            explicit = section.fail_on_inverted  # None: the mapping plugin's own default
            fail = mapping.fail_on_inverted_default if explicit is None else explicit
            check_inverted(quality, fail=fail, default_of=info.name if explicit is None else None)
            if mapping.requires_target:  # such a mapping puts the boundary on the target's surface
                check_on_surface(quality, info.name)
        return replace(result, quality=quality)

    @cached_property
    def topology(self) -> TopologyResult:
        """The connection graph and one module per kept cell."""
        section = self.spec.topology
        info = self.plugin("topology", section.strategy)
        topology = cast(Topology, info.plugin)  # the registry checked it is a Topology
        kinematics = self.spec.kinematics
        problem = TopologyProblem(
            self.mapping.template,
            self.spec.structure.shrink,
            self.spec.structure.boundary_tubes,
            kinematics=kinematics.settings(self.spec.seed) if kinematics.enabled else None,
        )
        with self._stage("topology"), _one_blas_thread():
            result = self._call(info, TopologyResult, topology.reconstruct, problem, section.params, self.context())
        return result

    @cached_property
    def structure(self) -> Structure:
        """The thin-walled structure of the chosen modules on the mapped template."""
        topology = self.topology
        with self._stage("structure"):
            return assemble(self.mapping.template, topology.modules, self.spec.structure.shrink)

    @cached_property
    def kinematics(self) -> KinematicsResult | None:
        """DOF, independent hinges and simulated motion (None when disabled in the spec).

        Runs with one BLAS thread (see :func:`_one_blas_thread`).
        """
        if not self.spec.kinematics.enabled:
            return None
        structure = self.structure
        with self._stage("kinematics"), _one_blas_thread():
            from archcad.kinematics import analyse
            from archcad.kinematics.motion import cell_centre_groups

            settings = self.kinematics_settings()
            points = None
            if settings.target_motion is not None:  # the motion moves the kept boundary cells' centres
                boundary = np.flatnonzero(self.mapping.template.boundary_cells)
                _, vertices, offsets = cell_centre_groups(structure.vertex_cell, boundary)
                points = (vertices, offsets)
            return analyse(structure, settings, self.progress, motion_points=points)

    def kinematics_settings(self) -> KinematicsSettings:
        """The spec's kinematics settings, checking collisions with the printed plates' thickness.

        The fabrication plugin says how thick its plates are
        (:meth:`~archcad.kinds.Fabrication.wall_thickness`); None keeps thin walls.
        """
        settings = self.spec.kinematics.settings(self.spec.seed)
        section = self.spec.fabrication
        if section is None or not settings.collisions:
            return settings
        info = self.plugin("fabrication", section.plugin)
        fabrication = cast(Fabrication, info.plugin)  # the registry checked it is a Fabrication
        thickness = self._call(info, object, fabrication.wall_thickness, section.params)
        if thickness is None:
            return settings
        inset = self._call(info, object, fabrication.hinge_clearance, section.params)
        for what, value, positive in (("wall_thickness", thickness, True), ("hinge_clearance", inset, False)):
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if not number or not math.isfinite(value) or value < 0 or (positive and value == 0):
                raise PluginError(
                    f"fabrication plugin {info.name!r} gave {what} = {value!r}; "
                    f"expected a finite number {'> 0' if positive else '>= 0'} (mm)"
                )
        return replace(settings, collision_thickness=float(thickness), collision_inset=float(inset))

    @cached_property
    def kinematics_outputs(self) -> tuple[OutputSummary, ...]:
        """What each plugin of ``kinematics.outputs`` computed, in the spec's order."""
        kinematics = self.kinematics
        if kinematics is None:
            return ()
        summaries = []
        for node in self.spec.kinematics.outputs:
            info = self.plugin("kinematics_output", node.plugin)
            output = cast(KinematicsOutput, info.plugin)  # the registry checked it is a KinematicsOutput
            with self._stage(f"kinematics output {info.name}"):
                result = self._call(
                    info,
                    KinematicsOutputResult,
                    output.compute,
                    self.structure,
                    kinematics,
                    node.params,
                    self.context(),
                )
            summaries.append(_output_summary(info, result))
        return tuple(summaries)

    def frames(self) -> dict[str, Any] | None:
        """The simulated trajectories as one sequence of frames for animations (None if none)."""
        kinematics = self.kinematics
        if kinematics is None or not kinematics.trajectories:
            return None
        vertices, labels = [], []
        for number, trajectory in enumerate(kinematics.trajectories):
            driven = ",".join(str(h) for h in trajectory.hinges[trajectory.direction != 0].tolist())
            for t, frame in zip(trajectory.parameter.tolist(), trajectory.vertices, strict=True):
                vertices.append(frame)
                labels.append(f"path {number} (hinges {driven}) t = {t:.3f}")
        return {"vertices": np.stack(vertices), "labels": labels, "title": "simulated motion"}

    def fabricate(self, output_dir: Path) -> FabricationResult | None:
        """Run the fabrication plugin, writing into ``output_dir`` (None without a section)."""
        section = self.spec.fabrication
        if section is None:
            return None
        info = self.plugin("fabrication", section.plugin)
        fabrication = cast(Fabrication, info.plugin)  # the registry checked it is a Fabrication
        formats = tuple(self.spec.output.formats or fabrication.default_formats)
        kinematics = self.kinematics
        job = FabricationJob(
            self.structure,
            formats,
            self.name,
            None if kinematics is None else kinematics.hinge_angle_range,
            author=self.spec.output.author,
            organization=self.spec.output.organization,
        )
        with self._stage("fabrication"):
            result = self._call(
                info, FabricationResult, fabrication.fabricate, job, section.params, self.context(output_dir)
            )
        for finding in _print_findings(info, result):
            text = f"fabrication: print check {finding.rule} ({finding.body}): {finding.message}; fix: {finding.fix}"
            if text not in self.warnings:
                self.warnings.append(text)
        return result

    # ------------------------------------------------------------------ report
    def report(self, fabrication: FabricationResult | None = None, files: list[str] | None = None) -> BuildReport:
        """The build report: deterministic for the same spec and seed (no timings)."""
        template, mapped, structure, topology = self.template, self.mapping.template, self.structure, self.topology
        tube_kinds = Counter(TubeKind(k).name.lower() for k in structure.tube_kind.tolist())
        used = {
            "tessellation": self.spec.template.plugin,
            "mapping": self.spec.mapping.plugin,
            "topology": self.spec.topology.strategy,
        }
        if self.spec.fabrication is not None:
            used["fabrication"] = self.spec.fabrication.plugin
        modules = [ModuleRecord(m.cell, tuple(m.sorted_faces())) for m in topology.modules]
        if topology.module_dofs is not None:
            modules = [replace(m, dof=int(d)) for m, d in zip(modules, topology.module_dofs, strict=True)]
        kinematics = self.kinematics
        length = _range(structure.tube_length[structure.tube_kind == TubeKind.FULL])
        return BuildReport(
            name=self.name,
            archcad=__version__,
            spec=self.spec.model_dump(mode="json"),
            plugins={kind: _plugin_record(self.plugin(kind, name)) for kind, name in used.items()},
            template=TemplateSummary(
                name=template.name,
                cells=template.n_cells,
                faces=int(template.interior_face_pairs.shape[0] + template.boundary_faces.sum()),
                vertices=template.n_vertices,
                boundary_cells=int(template.boundary_cells.sum()),
                kinds=dict(sorted(Counter(template.cell_kinds).items())),
            ),
            mapping=MappingSummary(self.spec.mapping.plugin, self.mapping.quality, dict(self.mapping.details)),
            topology=TopologySummary(
                strategy=self.spec.topology.strategy,
                requested_cycles=topology.requested_cycles,
                cycles=topology.cycles,
                assembly_cycles=topology.assembly_cycles,
                nodes=topology.graph.number_of_nodes(),
                edges=topology.graph.number_of_edges(),
                secondary=tuple((int(a), int(b)) for a, b in topology.secondary),
                modules=tuple(modules),
                details=dict(topology.details),
                target_search=target_search_summary(topology.target_search),
            ),
            structure=StructureSummary(
                shrink=structure.shrink,
                walls=structure.n_walls,
                hinges=structure.n_hinges,
                vertices=structure.n_vertices,
                tubes=dict(sorted(tube_kinds.items())),
                modules=len(structure.modules),
                connection_length=None if length is None else (length[0], length[1]),
                mapped_extent=tuple((mapped.vertices.max(axis=0) - mapped.vertices.min(axis=0)).tolist()),
            ),
            kinematics=None if kinematics is None else kinematics_summary(kinematics),
            kinematics_outputs=self.kinematics_outputs,
            fabrication=None if fabrication is None else dict(fabrication.details),
            print_checks=() if fabrication is None else print_checks_summary(fabrication.findings),
            warnings=tuple(self.warnings),
            files=None if files is None else tuple(sorted(files)),
        )

    # ------------------------------------------------------------------ writing
    def write(self, directory: str | Path | None = None, *, overwrite: bool | None = None) -> BuildResult:
        """Run every stage and write the output directory atomically."""
        destination = Path(directory) if directory is not None else self.default_output_dir()
        overwrite = self.spec.output.overwrite if overwrite is None else overwrite
        staged = StagedOutput(destination, overwrite=overwrite)
        staged.check()  # fail before any work when the destination is unusable
        _ = self.kinematics  # every stage before any file is written
        with staged as staging:
            fabrication = self.fabricate(staging)
            structure_doc = structure_to_json(self.structure, self.mapping.template, self.topology.graph, self.name)
            write_json(staging / "structure.json", structure_doc)
            write_report_html(
                staging,
                self.report(fabrication),
                structure_doc,
                reference=self.template,
                frames=self.frames(),
                fabrication=fabrication,
            )
            if self.spec.output.pictures:
                self._draw_graph(staging / "graph.png")
            written = sorted(
                p.relative_to(staging).as_posix()
                for p in staging.rglob("*")
                if p.is_file() and p.name != STAGING_MARKER
            )
            files = sorted({*written, REPORT_NAME, "timings.csv", MANIFEST_NAME})
            report = self.report(fabrication, files)
            report.write(staging / REPORT_NAME)
            _write_timings(staging / "timings.csv", self.timings)
        return BuildResult(destination, tuple(destination / f for f in files), report, dict(self.timings))

    def _draw_graph(self, path: Path) -> None:
        from archcad.topology.plot import draw_graph

        topology = self.topology
        title = f"{self.name}: {topology.graph.number_of_nodes()} cells, u_bc = {topology.cycles}"
        secondary = topology.secondary
        with self._stage("pictures"):
            draw_graph(self.mapping.template, self.topology.graph, path, secondary=secondary, title=title)

    def default_output_dir(self) -> Path:
        """``output.directory`` of the spec, else ``build/<name>`` (relative to the working directory)."""
        if self.spec.output.directory:
            return Path(self.spec.output.directory).expanduser()
        return Path("build") / self.name


@contextmanager
def _one_blas_thread() -> Iterator[None]:
    """Limit BLAS to one thread: topology and kinematics do many small decompositions,
    which threaded BLAS makes several times slower (measured 5-30x on 2 busy cores)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _plugin_record(info: PluginInfo) -> PluginRecord:
    return PluginRecord(info.kind, info.name, info.version, info.description, info.origin, info.source)


_QUANTITY_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def _output_summary(info: PluginInfo, result: KinematicsOutputResult) -> OutputSummary:
    """The report's record of a kinematics output, after checking what the plugin returned."""
    names: set[str] = set()
    records = []
    for quantity in result.quantities:
        problem = _quantity_problem(quantity, names)
        if problem:
            raise PluginError(f"kinematics_output plugin {info.name!r} {problem}")
        names.add(quantity.name)
        value = quantity.value
        if isinstance(value, float) and not math.isfinite(value):
            value = None
        records.append(replace(quantity, value=value))
    title = getattr(info.plugin, "title", "") or info.name
    return OutputSummary(info.name, title, tuple(records), dict(result.data))


def _quantity_problem(quantity: object, names: set[str]) -> str | None:
    """What is wrong with a quantity a plugin returned (its types are not trusted), or None."""
    if not isinstance(quantity, Quantity):
        return f"returned {type(quantity).__name__} among its quantities, not an archcad.kinds.Quantity"
    name: object = quantity.name
    if not isinstance(name, str) or not _QUANTITY_NAME.match(name):
        return f"returned a quantity named {name!r} (lower-case letters, digits and '_')"
    if name in names:
        return f"returned the quantity {name!r} twice"
    value: object = quantity.value
    if not isinstance(value, (int, float, str, bool, type(None))):
        return f"returned {type(value).__name__} as the value of {name!r}, not a number or text"
    return None


def _print_findings(info: PluginInfo, result: FabricationResult) -> tuple[PrintFinding, ...]:
    """The print checks' findings a fabrication plugin returned, after checking their types."""
    findings = tuple(result.findings)
    for finding in findings:
        if not isinstance(finding, PrintFinding):
            raise PluginError(
                f"fabrication plugin {info.name!r} returned {type(finding).__name__} among its findings, "
                "not an archcad.kinds.PrintFinding"
            )
    return findings


def _range(values: np.ndarray) -> list[float] | None:
    return [float(values.min()), float(values.max())] if values.size else None


def _write_timings(path: Path, timings: dict[str, float]) -> None:
    """Wall-clock seconds per stage; kept out of the JSON so rebuilds give identical JSON."""
    rows = ["stage,seconds", *(f"{stage},{seconds:.6f}" for stage, seconds in timings.items())]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")


def build(
    spec: str | Path | LoadedSpec,
    *,
    output: str | Path | None = None,
    overwrite: bool | None = None,
    registry: Registry | None = None,
    progress: Progress | None = None,
    cache_dir: Path | None = None,
) -> BuildResult:
    """Load ``spec`` (a path or a loaded spec), run every stage and write the outputs."""
    registry = registry or Registry()
    loaded = spec if isinstance(spec, LoadedSpec) else load_spec(spec, registry)
    pipeline = Pipeline(loaded, registry, progress=progress, cache_dir=cache_dir)
    return pipeline.write(output, overwrite=overwrite)
