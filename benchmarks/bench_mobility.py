"""Benchmark of the finite/infinitesimal split on reconstructed designs of 216 to 1,000 cells.

Each design is a #22 block of n^3 cells (edge 10 mm) mapped onto a sphere by
``harmonic``, reconstructed by ``greedy`` at n_bc = 75 % of the template's bound (1,000
cells: n_bc = 250), as the pipeline builds it. Timed on each, in the same run:

- DOF count (the flex space at the reference, with its basis, as the analysis needs it);
- independent hinge angles (from that basis);
- finite split (:func:`archcad.kinematics.mobility.classify_mobility`);
- baseline split: the same paths with the end points counted by the full rank decision
  (``flex_space(..., basis=False)``, O(n k^2) for k flexes), the count used before;
- the split with the plain shifted minimum-norm solve (the corrections used before):
  its answer, to show what it got wrong;
- one simulation step (mean over three steps driving the first independent hinge), as
  the analysis runs it: above 15,000 coordinates with a direct factor and exact solves
  (LSMR, used there before, did not converge at the first step on the 1,000-cell design).

Growth exponents (seconds ~ cells^p) are fitted by least squares over the sizes run.

    python benchmarks/bench_mobility.py [--sizes 6 8 10]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time
from typing import Any

import numpy as np

import archcad
from archcad.kinematics import mobility
from archcad.kinematics.dof import flex_space
from archcad.kinematics.independent import independent_hinges
from archcad.kinematics.linkage import Linkage
from archcad.kinematics.simulation import DIRECT_LIMIT as SIMULATION_DIRECT_LIMIT
from archcad.kinematics.simulation import follow
from archcad.tolerances import RANK_BAND, RANK_TOL, RESIDUAL_TOL
from archcad.topology import cycle_bound


def spec_text(n: int, n_bc: int) -> str:
    return (
        "version: 1\nname: bench-mobility\nseed: 1\n"
        f"template: {{plugin: honeycomb, params: {{number: 22, repeat: [{n}, {n}, {n}], edge: 10}}}}\n"
        f"target: {{shape: sphere, params: {{radius: {6 * n:g}}}}}\n"
        "mapping: {plugin: harmonic}\n"
        "structure: {shrink: 0.5, boundary_tubes: true}\n"
        f"topology: {{strategy: greedy, params: {{n_bc: {n_bc}, time_limit: 120}}}}\n"
        "fabrication: null\n"
    )


def design(n: int) -> tuple[Any, int]:
    probe = archcad.Pipeline.from_text(spec_text(n, 1))
    n_bc = 250 if n == 10 else max(1, round(0.75 * cycle_bound(probe.mapping.template)))
    pipeline = archcad.Pipeline.from_text(spec_text(n, n_bc))
    pipeline.__dict__["mapping"] = probe.mapping  # the same mapped template
    return pipeline.structure, n_bc


def timed(work: Any) -> tuple[float, Any]:
    start = time.perf_counter()
    value = work()
    return time.perf_counter() - start, value


def split(linkage: Linkage, basis: np.ndarray, dof: int, exact: bool, end_count: str) -> mobility.Mobility:
    mobility._EXACT, mobility._END_COUNT = exact, end_count
    try:
        return mobility.classify_mobility(linkage, basis, dof, tol=RANK_TOL, band=RANK_BAND, residual_tol=RESIDUAL_TOL)
    finally:
        mobility._EXACT, mobility._END_COUNT = True, "inertia"


def run(n: int) -> dict[str, Any]:
    structure, n_bc = design(n)
    linkage = Linkage.from_structure(structure)
    row: dict[str, Any] = {"cells": n**3, "n_bc": n_bc, "coordinates": linkage.n_coordinates}
    row["dof count"], space = timed(lambda: flex_space(linkage))
    dof = space.nullity - 6 * linkage.n_parts
    row["dof"] = dof
    J_h = linkage.angle_jacobian(linkage.reference)
    row["independent angles"], independent = timed(lambda: independent_hinges(J_h, space.basis, RANK_TOL))
    row["finite split"], found = timed(lambda: split(linkage, space.basis, dof, True, "inertia"))
    row["split"] = found
    row["baseline split (full end count)"], baseline = timed(
        lambda: split(linkage, space.basis, dof, True, "flex_space")
    )
    row["baseline answer"] = baseline
    row["plain-solve split"], plain = timed(lambda: split(linkage, space.basis, dof, False, "inertia"))
    row["plain answer"] = plain
    hinges = independent.hinges
    large = linkage.n_coordinates > SIMULATION_DIRECT_LIMIT  # as the analysis runs it
    direction = np.zeros(hinges.size)
    direction[0] = 1.0
    seconds, trajectory = timed(
        lambda: follow(
            linkage,
            linkage.reference,
            hinges,
            direction,
            step=0.03,
            max_steps=3,
            residual_tol=RESIDUAL_TOL,
            frames=2,
            direct_limit=mobility.DIRECT_LIMIT if large else SIMULATION_DIRECT_LIMIT,
            exact=large,
        )
    )
    row["simulation step"] = seconds / max(trajectory.steps, 1)
    row["simulation stop"] = f"{trajectory.steps} steps, {trajectory.stop}"
    return row


TIMED = ("dof count", "independent angles", "finite split", "baseline split (full end count)", "simulation step")


def describe(m: mobility.Mobility) -> str:
    return (
        f"{m.finite} finite + {m.infinitesimal} infinitesimal (paths {list(m.path_counts)}, conclusive {m.conclusive})"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[6, 8, 10], help="block sizes n (n^3 cells)")
    args = parser.parse_args()
    rows = []
    for n in args.sizes:
        row = run(n)
        rows.append(row)
        print(f"\n{row['cells']} cells, n_bc {row['n_bc']}, {row['coordinates']} coordinates, {row['dof']} DOF")
        for name in TIMED:
            print(f"  {name:34s} {row[name]:8.3f} s")
        print(f"  {'simulation':34s} {row['simulation stop']}")
        ratio = row["baseline split (full end count)"] / max(row["finite split"], 1e-9)
        print(f"  split vs baseline: {ratio:.1f}x faster")
        print(f"  split:          {describe(row['split'])}")
        print(f"  baseline:       {describe(row['baseline answer'])}")
        print(f"  plain solves:   {describe(row['plain answer'])}")
    if len(rows) > 1:
        cells = np.log([r["cells"] for r in rows])
        dofs = np.log([r["dof"] for r in rows])
        print("\ngrowth exponents (seconds ~ cells^p; ~ DOF^q):")
        for name in TIMED:
            seconds = np.log([r[name] for r in rows])
            p, q = np.polyfit(cells, seconds, 1)[0], np.polyfit(dofs, seconds, 1)[0]
            print(f"  {name:34s} p = {p:.2f}  q = {q:.2f}")


if __name__ == "__main__":
    main()
