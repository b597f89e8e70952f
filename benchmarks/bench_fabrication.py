"""Build + export time and peak memory of the fabrication plugins at about 50, 200 and 800 walls.

Targets (issue: fabrication): 800 walls (a 40-cell design) written as MultiJet STEP in
<= 5 s on 2 cores, fused for SLA in <= 10 s. Baseline, measured in the same run on the
same solids: build123d's generic path (labelled, coloured ``Solid``s in a ``Compound``,
``export_step`` with its defaults, which write pcurves).

Each case runs in a fresh interpreter so its peak memory (max RSS) is its own; the
import-only RSS is printed for reference. Run: ``python benchmarks/bench_fabrication.py``.

``--sizes 216,512,1000`` instead measures the fabrication stage of #22 blocks of that
many cells (n x n x n) mapped onto a sphere (``ot``, every tube kept): the structure is
built once per size, then each case (MultiJet STEP, MultiJet STEP+STL+3MF, SLA STEP and
STL with the fuse chosen by size) runs in a fresh process on it; the baseline is
MultiJet's STEP through OCCT's writer (``--occt-up-to`` cells, default 512: beyond it
OCCT's writer needs several GB).

``--layout SPEC ...`` times the thickening of each spec's structure (its printed
configuration and fold range from the spec's own stages): ``lay_out`` (plates, strips and
the trims at shared vertices) and ``checked_layout`` (the same plus the overlap check of
all solids), three runs each (the best is printed), against a baseline measured in the
same run: the same solids laid out from the strip extents found, without searching for
conflicts ("geometry"). It prints the number of strip and plate trims and the
overlapping pairs left (0 unless the build is refused). ``--set KEY=YAML``
replaces a spec key (dotted, e.g. ``mapping={plugin: harmonic}``) and ``--drop KEY``
removes one, for every spec given.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

SIZES = {"~50 walls": (1, 1, 2), "~200 walls": (3, 2, 2), "~800 walls": (5, 5, 2)}

CASE = textwrap.dedent(
    """
    import json, resource, sys, tempfile, time
    from pathlib import Path
    from archcad.context import Context
    from archcad.kinds import FabricationJob
    from archcad.structure import assemble, full_modules
    from archcad_honeycombs.plugin import Honeycomb, HoneycombParams
    from archcad_print.multijet import MultiJet
    from archcad_print.params import MultiJetParams, SLAParams
    from archcad_print.sla import SLA
    import OCP.STEPCAFControl, OCP.BRepAlgoAPI, manifold3d  # import cost is not build time

    repeat, case = json.loads(sys.argv[1]), sys.argv[2]
    template = Honeycomb().build(HoneycombParams(number=22, repeat=repeat, edge=10), Context())
    structure = assemble(template, full_modules(template), 0.5)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    out = Path(tempfile.mkdtemp())
    start = time.perf_counter()
    if case == "baseline":
        from build123d import Color, Compound, Solid, export_step
        from archcad_print.brep import prism_solids
        from archcad_print.solids import lay_out
        solids = lay_out(FabricationJob(structure, ("step",)), MultiJetParams()).solids
        children = []
        groups = (("plates", solids.plates, "#cfe3f2"), ("hinges", solids.hinges, "#262626"))
        for name, prisms, color in groups:
            parts = [Solid(s) for s in prism_solids(prisms)]
            for part in parts:
                part.color = Color(color)
            children.append(Compound(parts, label=name))
        export_step(Compound(children=children, label="design"), out / "design.step")
    else:
        plugin, params, formats = {
            "multijet-step": (MultiJet(), MultiJetParams(), ("step",)),
            "multijet-all": (MultiJet(), MultiJetParams(), ("step", "stl", "3mf")),
            "sla-step": (SLA(), SLAParams(), ("step",)),
            "sla-step-parts": (SLA(), SLAParams(fuse_step=False), ("step",)),
            "sla-stl": (SLA(), SLAParams(), ("stl",)),
        }[case]
        plugin.fabricate(FabricationJob(structure, formats, "design"), params, Context(output_dir=out))
    seconds = time.perf_counter() - start
    size = sum(p.stat().st_size for p in out.iterdir())
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"walls": structure.n_walls, "hinges": structure.n_hinges, "seconds": seconds,
                      "rss_before_mb": rss0 / 1024, "peak_mb": peak / 1024, "file_mb": size / 2**20}))
    """
)

CASES = ["baseline", "multijet-step", "multijet-all", "sla-step", "sla-step-parts", "sla-stl"]
TARGETS = {"multijet-step": 5.0, "sla-step": 10.0}


def run(repeat: tuple[int, int, int], case: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", CASE, json.dumps(list(repeat)), case],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


SPHERE_SPEC = """
version: 1
name: sphere-{cells}
template: {{plugin: honeycomb, params: {{number: 22, repeat: [{n}, {n}, {n}], edge: 20}}}}
target: {{shape: sphere, params: {{radius: {radius}}}}}
mapping: {{plugin: ot, params: {{samples: 8000}}}}
structure: {{shrink: 0.5, boundary_tubes: true}}
"""

SPHERE_CASE = textwrap.dedent(
    """
    import json, pickle, resource, sys, tempfile, time, warnings
    from pathlib import Path
    from archcad.context import Context
    from archcad.kinds import FabricationJob
    from archcad_print import stepstream
    from archcad_print.multijet import MultiJet
    from archcad_print.params import MultiJetParams, SLAParams
    from archcad_print.sla import SLA
    import OCP.STEPCAFControl, OCP.BRepAlgoAPI, manifold3d, scipy.spatial  # import cost is not build time

    structure = pickle.loads(Path(sys.argv[1]).read_bytes())
    case = sys.argv[2]
    thin = {"plate_thickness": 0.5, "hinge_width": 0.2}
    plugin, params, formats = {
        "multijet-step": (MultiJet(), MultiJetParams(**thin, hinge_thickness=0.4), ("step",)),
        "multijet-step-occt": (MultiJet(), MultiJetParams(**thin, hinge_thickness=0.4), ("step",)),
        "multijet-all": (MultiJet(), MultiJetParams(**thin, hinge_thickness=0.4), ("step", "stl", "3mf")),
        "sla-step+stl": (SLA(), SLAParams(**thin), ("step", "stl")),
    }[case]
    if case == "multijet-step-occt":
        stepstream.STREAM_SOLIDS_LIMIT = 10**9
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    out = Path(tempfile.mkdtemp())
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = plugin.fabricate(FabricationJob(structure, formats, "design"), params, Context(output_dir=out))
    seconds = time.perf_counter() - start
    size = sum(p.stat().st_size for p in out.iterdir())
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    what = result.details.get("step_writer") or result.details["fused"]["step_holds"]
    print(json.dumps({"walls": structure.n_walls, "hinges": structure.n_hinges, "seconds": seconds,
                      "rss_before_mb": rss0 / 1024, "peak_mb": peak / 1024, "file_mb": size / 2**20,
                      "step": what, "trims": len(result.details["hinge_trims"])}))
    """
)

SPHERE_CASES = ["multijet-step-occt", "multijet-step", "multijet-all", "sla-step+stl"]


def sphere_structure(cells: int, folder: Path) -> Path:
    """Build the mapped sphere of ``cells`` cells in a subprocess and pickle its structure."""
    n = round(cells ** (1 / 3))
    if n**3 != cells:
        raise SystemExit(f"--sizes: {cells} is not a cube number of cells (n x n x n)")
    path = folder / f"sphere-{cells}.pickle"
    code = (
        "import pickle, sys; from archcad.pipeline import Pipeline; "
        "open(sys.argv[2], 'wb').write(pickle.dumps(Pipeline.from_text(sys.argv[1]).structure))"
    )
    spec = SPHERE_SPEC.format(cells=cells, n=n, radius=0.6 * n * 20)
    subprocess.run([sys.executable, "-c", code, spec, str(path)], check=True, capture_output=True, text=True)
    return path


def run_spheres(sizes: list[int], occt_up_to: int) -> None:
    print("Fabrication stage of #22 blocks mapped onto a sphere, each case in a fresh process")
    print(f"{'cells':>5} {'walls':>6} {'hinges':>6} {'case':>18} {'time s':>7} {'x occt':>7} "
          f"{'peak MB':>8} {'(before)':>8} {'files MB':>8}  step")  # fmt: skip
    with tempfile.TemporaryDirectory() as folder:
        for cells in sizes:
            path = sphere_structure(cells, Path(folder))
            baseline = None
            for case in SPHERE_CASES:
                if case == "multijet-step-occt" and cells > occt_up_to:
                    continue
                out = subprocess.run(
                    [sys.executable, "-c", SPHERE_CASE, str(path), case], capture_output=True, text=True
                )
                if out.returncode:
                    print(f"{cells:>5} {'':>6} {'':>6} {case:>18} failed: {out.stderr.strip().splitlines()[-1]}")
                    continue
                r = json.loads(out.stdout.strip().splitlines()[-1])
                trims = f", {r['trims']} trims" if r["trims"] else ""
                baseline = r["seconds"] if case == "multijet-step-occt" else baseline
                ratio = r["seconds"] / baseline if baseline else float("nan")
                print(
                    f"{cells:>5} {r['walls']:>6} {r['hinges']:>6} {case:>18} {r['seconds']:>7.1f} {ratio:>7.2f} "
                    f"{r['peak_mb']:>8.0f} {r['rss_before_mb']:>8.0f} {r['file_mb']:>8.1f}  {r['step']}"
                    f"{trims}"
                )


def _edited_spec(path: Path, sets: list[str], drops: list[str]) -> str:
    """The spec's text with ``--set`` keys replaced and ``--drop`` keys removed."""
    import yaml

    data = yaml.safe_load(path.read_text())
    for item in sets:
        key, _, value = item.partition("=")
        *parents, last = key.split(".")
        node = data
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = yaml.safe_load(value)
    for key in drops:
        *parents, last = key.split(".")
        node = data
        for part in parents:
            node = node[part]
        node.pop(last)
    return yaml.safe_dump(data, sort_keys=False)


def run_layouts(specs: list[str], sets: list[str], drops: list[str], repeats: int = 3) -> None:
    import time
    import warnings

    from archcad_print.overlap import overlapping_pairs
    from archcad_print.solids import checked_layout, lay_out

    from archcad.errors import FabricationError
    from archcad.kinds import FabricationJob
    from archcad.pipeline import Pipeline

    print("Thickening of each spec's structure (best of 3 runs, seconds; the machine's current load)")
    print(f"{'spec':>36} {'walls':>6} {'hinges':>6} {'geometry':>8} {'lay_out':>8} {'x geom':>6} {'checked':>8} "
          f"{'strip':>6} {'plate':>6} {'overlaps':>8}")  # fmt: skip
    for spec in specs:
        pipeline = Pipeline.from_text(_edited_spec(Path(spec), sets, drops))
        section = pipeline.spec.fabrication
        if section is None:
            raise SystemExit(f"{spec}: the spec has no fabrication section")
        kinematics = pipeline.kinematics
        job = FabricationJob(
            pipeline.structure, ("step",), pipeline.name, None if kinematics is None else kinematics.hinge_angle_range
        )
        laid, geometry, checked, refused = [], [], [], ""
        for _ in range(repeats):
            start = time.perf_counter()
            layout = lay_out(job, section.params)
            laid.append(time.perf_counter() - start)
            start = time.perf_counter()
            lay_out(job, section.params, extents=layout.solids.extents)
            geometry.append(time.perf_counter() - start)
            start = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    checked_layout(job, section.params)
            except FabricationError as error:
                refused = str(error)
            checked.append(time.perf_counter() - start)
        trims = layout.solids.trims
        reasons = [trim.reason for trim in trims]
        pairs = overlapping_pairs([("plate", layout.solids.plates), ("hinge", layout.solids.hinges)])
        print(
            f"{Path(spec).stem:>36} {job.structure.n_walls:>6} {job.structure.n_hinges:>6} {min(geometry):>8.2f} "
            f"{min(laid):>8.2f} {min(laid) / min(geometry):>6.1f} {min(checked):>8.2f} {reasons.count('strip'):>6} "
            f"{reasons.count('plate'):>6} {len(pairs):>8}"
        )
        if refused:
            print(f"{'':>36} refused: {refused[:300]}")
        for name_a, name_b, shared in pairs[:5]:
            print(f"{'':>36} {name_a} and {name_b}: {shared:.3g} mm³")
        if trims:
            cut = [trim.trimmed_mm for trim in trims]
            print(f"{'':>36} cuts {min(cut):.3g}-{max(cut):.3g} mm, shortest strip left "
                  f"{min(trim.length_mm for trim in trims):.3g} mm")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", help="cells of mapped spheres to measure, e.g. 216,512,1000")
    parser.add_argument("--occt-up-to", type=int, default=512, help="largest size also written by OCCT")
    parser.add_argument("--layout", nargs="+", metavar="SPEC", help="time the thickening of these specs")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=YAML", help="replace a spec key")
    parser.add_argument("--drop", action="append", default=[], metavar="KEY", help="remove a spec key")
    args = parser.parse_args()
    if args.layout:
        run_layouts(args.layout, args.set, args.drop)
        return
    if args.sizes:
        run_spheres([int(x) for x in args.sizes.split(",")], args.occt_up_to)
        return
    print("Fabrication: build + export, each case in a fresh process (times under the machine's current load)")
    print(f"{'size':>11} {'walls':>5} {'hinges':>6} {'case':>15} {'time s':>7} {'x base':>7} "
          f"{'peak MB':>8} {'(import)':>8} {'files MB':>8} {'target':>7}")  # fmt: skip
    for label, repeat in SIZES.items():
        baseline = None
        for case in CASES:
            r = run(repeat, case)
            baseline = r["seconds"] if case == "baseline" else baseline
            ratio = r["seconds"] / baseline if baseline else float("nan")
            target = TARGETS.get(case) if label == "~800 walls" else None
            verdict = "" if target is None else ("ok" if r["seconds"] <= target else f">{target:g}s")
            print(
                f"{label:>11} {r['walls']:>5} {r['hinges']:>6} {case:>15} {r['seconds']:>7.2f} {ratio:>7.2f} "
                f"{r['peak_mb']:>8.0f} {r['rss_before_mb']:>8.0f} {r['file_mb']:>8.1f} {verdict:>7}"
            )


if __name__ == "__main__":
    main()
