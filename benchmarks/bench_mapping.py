"""Benchmarks of the mappings.

``python benchmarks/bench_mapping.py foldover``: the foldover-free mappings. A #22
block of 3^3 and 4^3 cubes (edge 10 mm) onto every named target (sphere, ellipsoid,
cone, frustum, hyperboloid, twisted prism, torus and a box-and-sphere union, about
60 mm across): per mapping the cells inverted or flat, the minimum scaled Jacobian,
the volume CV, the largest boundary distance (relative to the target's size) and the
wall seconds, for ``ot`` (20,000 samples, snapped and repaired), ``harmonic`` (its
defaults) and the old harmonic (closest points of the volume-aligned template, the
linear solve with 10 rounds of reweighting), measured in the same run, and ratios of
the new harmonic to the old. Then ``harmonic`` on a 10^3 block (1,000 cells) onto the
sphere and the cone against a target of 10 s.

``python benchmarks/bench_mapping.py matrix [target or template ...]``: the test matrix
(tests/plugins/mapping/test_matrix.py): every named target, a union and a mesh file
x #22 blocks of 3^3, 4^3, 5^3, #1 2^3 and a #14 ball with and without its shell cells
(rings for the torus) x ``ot`` and
``harmonic``: inverted cells, minimum scaled Jacobian, volume CV, largest boundary
distance (relative to the target's size), cell centres and vertices outside, seconds.

``python benchmarks/bench_mapping.py harmonic1000``: ``harmonic`` on a #22 10^3 block
onto the twisted prism and, measured in the same run as baselines, the same with the
projection's derivative by finite differences everywhere and the sphere: wall and CPU
seconds, L-BFGS iterations and quality against the 10 s target.

``python benchmarks/bench_mapping.py star [seeds]``: the start along rays from the centre
(``archcad.mapping.star_chart``) for the #14 ball with its shell cells onto the test matrix's
box-and-sphere union, over seeds 0 .. seeds - 1 (default 20; the mappings use seed 0): per
seed whether a start was clean, the starts tried, the minimum scaled Jacobian, the volume CV,
the largest boundary distance (relative to the target's size) and seconds, then the
distribution; against, in the same run, ``harmonic`` with ``star_start: false`` (its own
start: box fit, placement, untangling) on the same case.

``python benchmarks/bench_mapping.py [samples ...]``: unit cube -> unit ball, 10 x 10 x 10 vertex grid (729 hexahedra).

Prints, per sample count (grid cells in the source), the wall and CPU time of the
``ot`` mapping with boundary snapping (the default), its iterations and grid, the
solver's mass errors (per grid cell, in units of a cell's mass: largest, largest
two cells inside the ball, L1 relative to the total), and for the mapped grid with
and without snapping: inverted hexahedra, the coefficient of variation of hex
volumes and the boundary vertices' distance to the sphere. The last rows compare
with the paper's tool (geogram's semi-discrete Newton solver, 400,000 samples, no
snapping) and with the targets: 60 s wall, CV 0.05, boundary 1e-6.

    python benchmarks/bench_mapping.py [samples ...]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from archcad_harmonic.mapping import Harmonic, HarmonicParams
from archcad_honeycombs import Honeycomb, HoneycombParams
from archcad_ot.mapping import OptimalTransport, OTParams
from archcad_shapes.analytic import Sphere

from archcad.context import Context
from archcad.mapping import align, boundary_vertices, harmonic_interior
from archcad.structure.quality import mapping_quality

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the test matrix's cases, one definition
from targets import MATRIX_BLOCKS, MATRIX_RINGS, NAMED_TARGETS, capsule_mesh, named_targets

BASELINE = {
    "tool": "geogram Newton (paper's tool), no snapping",
    "samples": 400_000,
    "cpu_s": 200.0,
    "inverted": 0,
    "volume_cv": 0.082,
    "boundary_mean": 0.014,
    "boundary_max": 0.040,
}
TARGET = {"wall_s": 60.0, "volume_cv": 0.05, "boundary_max": 1e-6}
PREVIOUS_CV = {10_000: 0.067, 100_000: 0.039, 400_000: 0.038}
"""Snapped volume CV of the cube -> ball map before the inside-keeping repair (docs/mapping.md), 0 inverted."""


def run(samples: int, snap: bool) -> dict:
    grid = Honeycomb().build(HoneycombParams(number=22, repeat=(9, 9, 9), edge=1 / 9), Context())
    ball = Sphere(1.0)
    params = OTParams(samples=samples, snap_boundary=snap)
    wall, cpu = time.perf_counter(), time.process_time()
    result = OptimalTransport().map(grid, ball, params, Context())
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    q = mapping_quality(grid, result.template, ball)
    return {"samples": samples, "snap": snap, "wall_s": wall, "cpu_s": cpu, **q.to_json(), **result.details}


def main(counts: list[int]) -> None:
    print(f"baseline: {BASELINE}")
    print(f"targets:  {TARGET}")
    print(
        f"{'samples':>8} {'grid':>12} {'it':>3} {'wall s':>7} {'cpu s':>7} {'max dm':>7} {'int dm':>7} {'L1 dm':>7} "
        f"| {'inv':>3} {'CV':>6} {'bd mean':>8} {'bd max':>8} "
        f"| no snap: {'inv':>3} {'CV':>6} {'bd mean':>7} {'bd max':>7}"
    )
    rows = []
    for n in counts:
        snapped, free = run(n, True), run(n, False)
        rows.append(snapped)
        grid = "x".join(str(v) for v in snapped["grid"])
        print(
            f"{n:>8} {grid:>12} {snapped['iterations']:>3} {snapped['wall_s']:7.1f} {snapped['cpu_s']:7.1f} "
            f"{snapped['max_mass_error']:7.3f} {snapped['interior_mass_error']:7.3f} {snapped['l1_mass_error']:7.3f} "
            f"| {snapped['inverted_cells']:>3} {snapped['volume_cv']:6.3f} {snapped['boundary_distance_mean']:8.1e} "
            f"{snapped['boundary_distance_max']:8.1e} | no snap: {free['inverted_cells']:>3} {free['volume_cv']:6.3f} "
            f"{free['boundary_distance_mean']:7.3f} {free['boundary_distance_max']:7.3f}"
        )
    for r in rows:
        print(
            f"{r['samples']:>8}: wall / {TARGET['wall_s']:.0f} s = {r['wall_s'] / TARGET['wall_s']:.2f}, "
            f"cpu / geogram's {BASELINE['cpu_s']:.0f} cpu-s = {r['cpu_s'] / BASELINE['cpu_s']:.2f}, "
            f"CV / geogram's {BASELINE['volume_cv']} = {r['volume_cv'] / BASELINE['volume_cv']:.2f}, "
            f"CV target met: {r['volume_cv'] <= TARGET['volume_cv']}, "
            f"boundary target met: {r['boundary_distance_max'] <= TARGET['boundary_max']}, "
            f"inverted: {r['inverted_cells']}"
        )
        if r["samples"] in PREVIOUS_CV:
            print(
                f"{'':>8}  CV now {r['volume_cv']:.3f} vs {PREVIOUS_CV[r['samples']]:.3f} before, "
                f"boundary max {r['boundary_distance_max']:.1e}, inverted {r['inverted_cells']} (before 0)"
            )


TARGETS = named_targets(2.0)
"""The named targets at about 60 mm (twice the test matrix's)."""
FOLDOVER_TARGET = {"seconds_1000_cells": 10.0, "inverted": 0, "boundary_max": 1e-6}


def _old_harmonic(block, target):
    """The harmonic mapping as it was: closest points of the aligned template, linear solve, 10 reweightings."""
    boundary = boundary_vertices(block)
    placed = target.project(align(block, target)(block.vertices[boundary]))
    vertices, _ = harmonic_interior(block, boundary, placed, repair_iterations=10)
    return block.with_vertices(vertices)


def _ot(block, target):
    return OptimalTransport().map(block, target, OTParams(samples=20_000), Context()).template


def _harmonic(block, target):
    return Harmonic().map(block, target, HarmonicParams(), Context()).template


MAPPINGS = {"ot": _ot, "harmonic": _harmonic, "old harmonic": _old_harmonic}


def _measure(name, block, target):
    wall = time.perf_counter()
    mapped = MAPPINGS[name](block, target)
    wall = time.perf_counter() - wall
    q = mapping_quality(block, mapped, target)
    lo, hi = target.bounds
    return {
        "mapping": name,
        "inverted": q.inverted_cells,
        "min_sj": q.min_scaled_jacobian,
        "cv": q.volume_cv,
        "boundary": q.boundary_distance_max / float(np.max(hi - lo)),
        "seconds": wall,
    }


def _row(label, cells, r):
    return (
        f"{label:>14} {cells:>5} {r['mapping']:>13} {r['inverted']:>4} {r['min_sj']:>8.3f} {r['cv']:>6.3f} "
        f"{r['boundary']:>9.1e} {r['seconds']:>7.2f}"
    )


def foldover() -> None:
    print(f"targets: {FOLDOVER_TARGET}")
    header = f"{'target':>14} {'cells':>5} {'mapping':>13} {'inv':>4} {'min SJ':>8} {'CV':>6} {'bd max':>9} {'s':>7}"
    print(header)
    ratios = []
    for n in (3, 4):
        block = Honeycomb().build(HoneycombParams(number=22, repeat=(n, n, n), edge=10), Context())
        for label, target in TARGETS.items():
            if label == "torus":  # a block is refused there (genus 1): the matrix maps rings onto it
                print(f"{label:>14} {block.n_cells:>5}  a block onto a torus is refused (mapping check_topology)")
                continue
            rows = {name: _measure(name, block, target) for name in MAPPINGS}
            for r in rows.values():
                print(_row(label, block.n_cells, r), flush=True)
            ratios.append((label, block.n_cells, rows["harmonic"], rows["old harmonic"]))
    print("\nnew / old harmonic: inverted cells, volume CV, seconds")
    for label, cells, new, old in ratios:
        print(
            f"{label:>14} {cells:>5}: inverted {new['inverted']} / {old['inverted']}, "
            f"CV {new['cv'] / old['cv']:.2f}, min SJ {new['min_sj']:.3f} vs {old['min_sj']:.3f}, "
            f"time x{new['seconds'] / max(old['seconds'], 1e-9):.0f}"
        )
    print("\nharmonic on 1,000 cells (10^3 block):")
    print(header)
    block = Honeycomb().build(HoneycombParams(number=22, repeat=(10, 10, 10), edge=10), Context())
    for label in ("sphere", "cone"):
        target = TARGETS[label]
        new, old = _measure("harmonic", block, target), _measure("old harmonic", block, target)
        print(_row(label, block.n_cells, new))
        print(_row(label, block.n_cells, old))
        print(
            f"{'':>14} seconds / target {FOLDOVER_TARGET['seconds_1000_cells']:.0f} s = "
            f"{new['seconds'] / FOLDOVER_TARGET['seconds_1000_cells']:.2f}, "
            f"inverted {new['inverted']} (old {old['inverted']})"
        )


MATRIX_TARGETS = {
    **{label: (lambda label=label: NAMED_TARGETS[label]) for label in NAMED_TARGETS},
    "mesh": lambda: _capsule_mesh(),
}
"""The targets of the test matrix (tests/targets.py) and its capsule mesh."""


def _capsule_mesh():
    """The matrix's mesh-file target, written into a temporary folder and read back."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        return capsule_mesh(Path(folder))


def matrix_templates(torus: bool) -> dict[str, HoneycombParams]:
    """The templates of the matrix: #22 blocks of 3^3, 4^3, 5^3, #1 2^3 and a #14 ball, with and without
    its shell cells (rings for the torus)."""
    return MATRIX_RINGS if torus else MATRIX_BLOCKS


def _harmonic_timed(block, target) -> dict:
    """``harmonic`` with its wall and CPU seconds, quality figures and the untangler's counts."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = Harmonic().map(block, target, HarmonicParams(), Context())
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    q = mapping_quality(block, result.template, target)
    lo, hi = target.bounds
    untangle = result.details["untangle"]
    return {
        "wall": wall,
        "cpu": cpu,
        "inverted": q.inverted_cells,
        "min_sj": q.min_scaled_jacobian,
        "cv": q.volume_cv,
        "boundary": q.boundary_distance_max / float(np.max(hi - lo)),
        "centres_out": q.cell_centres_outside,
        "slid": untangle["slid_vertices"],
        "iterations": untangle["iterations"],
    }


def harmonic_1000() -> None:
    """``harmonic`` on a #22 10^3 block (1,000 cells) onto the twisted prism against baselines of the same run.

    Baselines: the same mapping with the projection's derivative by finite differences
    everywhere (the untangler's path before the targets' normals), with the L-BFGS memory
    of 10 steps it had before (``m10``), and the sphere.
    """
    from archcad.mapping import foldover

    block = Honeycomb().build(HoneycombParams(number=22, repeat=(10, 10, 10), edge=10), Context())
    print(f"target: {FOLDOVER_TARGET['seconds_1000_cells']:.0f} s on 2 cores (single-threaded: CPU s)")
    print(
        f"{'target':>14} {'dP':>11} {'wall s':>7} {'cpu s':>7} {'inv':>4} {'min SJ':>7} {'CV':>6} {'bd max':>8} "
        f"{'c out':>5} {'slid':>5} {'L-BFGS':>6}"
    )
    rows = {}
    memory = foldover.LBFGS["maxcor"]
    runs = (("sphere", True, memory), ("twisted prism", False, memory), ("twisted prism", True, 10))
    for label, normals, maxcor in (*runs, ("twisted prism", True, memory)):
        foldover._ANALYTIC_DERIVATIVE = normals
        foldover.LBFGS["maxcor"] = maxcor
        try:
            r = _harmonic_timed(block, TARGETS[label])
        finally:
            foldover._ANALYTIC_DERIVATIVE = True
            foldover.LBFGS["maxcor"] = memory
        rows[label, normals, maxcor] = r
        method = ("normals" if normals else "FD") + ("" if maxcor == memory else f" m{maxcor}")
        print(
            f"{label:>14} {method:>11} {r['wall']:7.2f} {r['cpu']:7.2f} {r['inverted']:>4} "
            f"{r['min_sj']:7.3f} {r['cv']:6.3f} {r['boundary']:8.1e} {r['centres_out']:>5} {r['slid']:>5} "
            f"{r['iterations']:>6}",
            flush=True,
        )
    new, old = rows["twisted prism", True, memory], rows["twisted prism", False, memory]
    short, sphere = rows["twisted prism", True, 10], rows["sphere", True, memory]
    print(
        f"twisted prism, normals / finite differences: cpu x{new['cpu'] / old['cpu']:.2f}, "
        f"L-BFGS iterations {new['iterations']} / {old['iterations']}; "
        f"L-BFGS memory {memory} / 10: cpu x{new['cpu'] / short['cpu']:.2f}, "
        f"iterations {new['iterations']} / {short['iterations']}; "
        f"/ sphere: cpu x{new['cpu'] / sphere['cpu']:.1f}; "
        f"cpu / target = {new['cpu'] / FOLDOVER_TARGET['seconds_1000_cells']:.2f}, "
        f"wall / target = {new['wall'] / FOLDOVER_TARGET['seconds_1000_cells']:.2f}"
    )


def matrix(names: list[str]) -> None:
    """Every matrix target x template x {ot, harmonic}: the figures the matrix test asserts, and seconds.

    ``names`` keeps the targets and the templates named (all of either kind when it names none).
    """
    all_templates = {*matrix_templates(False), *matrix_templates(True)}
    targets = [name for name in names if name in MATRIX_TARGETS]
    templates = [name for name in names if name in all_templates]
    unknown = set(names) - set(targets) - set(templates)
    if unknown:
        raise SystemExit(f"unknown targets or templates: {sorted(unknown)}; targets {list(MATRIX_TARGETS)}")
    header = (
        f"{'target':>13} {'template':>24} {'cells':>5} {'mapping':>8} {'inv':>4} {'min SJ':>7} {'CV':>6} "
        f"{'bd max':>8} {'c out':>5} {'v out':>5} {'s':>6}"
    )
    print(header)
    for label, make in MATRIX_TARGETS.items():
        if targets and label not in targets:
            continue
        target = make()
        lo, hi = target.bounds
        size = float(np.max(hi - lo))
        for template_label, params in matrix_templates(label == "torus").items():
            if templates and template_label not in templates:
                continue
            block = Honeycomb().build(params, Context())
            for name in ("ot", "harmonic"):
                wall = time.perf_counter()
                mapped = MAPPINGS[name](block, target)
                wall = time.perf_counter() - wall
                q = mapping_quality(block, mapped, target)
                print(
                    f"{label:>13} {template_label:>24} {block.n_cells:>5} {name:>8} {q.inverted_cells:>4} "
                    f"{q.min_scaled_jacobian:>7.3f} {q.volume_cv:>6.3f} {q.boundary_distance_max / size:>8.1e} "
                    f"{q.cell_centres_outside:>5} {q.vertices_outside:>5} {wall:>6.2f}",
                    flush=True,
                )


def star(seeds: int) -> None:
    """The start along rays over seeds against harmonic's own start, the #14 ball onto the union."""
    from archcad.mapping import star_chart

    target = NAMED_TARGETS["union"]
    lo, hi = target.bounds
    size = float(np.max(hi - lo))
    ball = Honeycomb().build(MATRIX_BLOCKS["#14 ball"], Context())
    boundary = boundary_vertices(ball)
    wall = time.perf_counter()
    own = Harmonic().map(ball, target, HarmonicParams(star_start=False), Context())
    wall = time.perf_counter() - wall
    q = mapping_quality(ball, own.template, target)
    print(
        f"baseline, harmonic's own start: inverted {q.inverted_cells}, min SJ {q.min_scaled_jacobian:.3f}, "
        f"CV {q.volume_cv:.3f}, boundary max {q.boundary_distance_max / size:.1e} ({q.boundary_off_surface} "
        f"vertices off the surface), outside {q.cell_centres_outside}+{q.vertices_outside}, {wall:.1f} s"
    )
    print(f"{'seed':>4} {'clean':>5} {'tried':>5} {'min SJ':>7} {'CV':>6} {'bd max':>8} {'out':>5} {'s':>6}")
    rows = []
    for seed in range(seeds):
        wall = time.perf_counter()
        result = star_chart(ball, target, boundary, seed=seed)
        wall = time.perf_counter() - wall
        if result.vertices is None:
            print(f"{seed:>4} {'no':>5} {result.tried:>5} {'':>7} {'':>6} {'':>8} {'':>5} {wall:>6.1f}")
            continue
        q = mapping_quality(ball, ball.with_vertices(result.vertices), target)
        good = q.inverted_cells == 0 and q.boundary_distance_max < 1e-6 * size
        good = good and q.cell_centres_outside == 0 and q.vertices_outside == 0
        rows.append((good, q.min_scaled_jacobian, q.volume_cv, wall))
        print(
            f"{seed:>4} {'yes' if good else 'NO':>5} {result.tried:>5} {q.min_scaled_jacobian:>7.3f} "
            f"{q.volume_cv:>6.3f} {q.boundary_distance_max / size:>8.1e} "
            f"{q.cell_centres_outside + q.vertices_outside:>5} {wall:>6.1f}",
            flush=True,
        )
    if rows:
        sj, cv, seconds = (np.array([r[k] for r in rows]) for k in (1, 2, 3))
        print(
            f"clean {sum(r[0] for r in rows)} of {seeds}; min SJ {sj.min():.3f} .. {sj.max():.3f} "
            f"(median {np.median(sj):.3f}); CV {cv.min():.3f} .. {cv.max():.3f} (median {np.median(cv):.3f}); "
            f"seconds {seconds.min():.1f} .. {seconds.max():.1f} (median {np.median(seconds):.1f})"
        )


if __name__ == "__main__":
    if sys.argv[1:] == ["foldover"]:
        foldover()
    elif sys.argv[1:2] == ["star"]:
        star(int(sys.argv[2]) if len(sys.argv) > 2 else 20)
    elif sys.argv[1:2] == ["matrix"]:
        matrix(sys.argv[2:])
    elif sys.argv[1:] == ["harmonic1000"]:
        harmonic_1000()
    else:
        main([int(a) for a in sys.argv[1:]] or [10_000, 100_000, 400_000])
