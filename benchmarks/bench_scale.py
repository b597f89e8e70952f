"""Scale benchmark: #22 blocks of 64 to 1,000 cells on a sphere, every stage timed.

For each size n^3 (edge 10 mm, mapped onto a sphere by ``ot``) one build runs
in its own process (so its peak memory is its own):

- mapping (``ot``);
- topology at n_bc = 25 % and 75 % of the template's bound, for ``greedy`` and
  ``ga``: the graph search alone (``graph``) and the modules for that graph
  (libraries and assembly, ``modules``);
- kinematics of the 25 % greedy design: DOF, independent hinge angles, finite versus
  infinitesimal DOFs and a short simulation driving one hinge (three steps);
- MultiJet STEP of that design.

A stage that fails is reported as failed with its message and the run carries on.
Growth exponents are fitted (least squares on log time against log cells) over
the sizes that ran. Peak memory is the process's maximum resident set size.

    python benchmarks/bench_scale.py [--sizes 4 6 8 10] [--strategies greedy ga] [--no-step]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

GOALS = "goals (2 cores): 1,000 cells end to end <= 180 s and <= 6 GB; topology <= 10 s at 216, <= 60 s at 1,000"


def spec_text(n: int, n_bc: int, step: bool) -> str:
    radius = 10 * n / 2 * 1.2
    # the plates and hinges of specs/large/sphere-1000-multijet.yaml: what fits the sphere's most distorted walls
    multijet = "{plugin: multijet, params: {plate_thickness: 0.3, hinge_thickness: 0.24, hinge_width: 0.1}}"
    fabrication = f"fabrication: {multijet}\noutput: {{formats: [step]}}\n" if step else "fabrication: null\n"
    return (
        "version: 1\nname: scale\nseed: 1\n"
        f"template: {{plugin: honeycomb, params: {{number: 22, repeat: [{n}, {n}, {n}], edge: 10}}}}\n"
        f"target: {{shape: sphere, params: {{radius: {radius:g}}}}}\n"
        "mapping: {plugin: ot}\n"
        "structure: {shrink: 0.5, boundary_tubes: true}\n"
        f"topology: {{strategy: greedy, params: {{n_bc: {n_bc}, time_limit: 120}}}}\n"
        "kinematics:\n  simulate: {hinges: [0], step: 0.03, max_steps: 3, frames: 2, both_directions: false}\n"
        + fabrication
    )


def timed(stages: dict[str, Any], name: str, work: Any) -> Any:
    start = time.perf_counter()
    try:
        value = work()
    except Exception as error:  # a failing stage is reported, the run goes on
        stages[name] = {"failed": f"{type(error).__name__}: {str(error)[:160]}", "s": time.perf_counter() - start}
        return None
    stages[name] = {"s": time.perf_counter() - start}
    return value


def topology_stages(design: Any, strategy: str, n_bc: int, stages: dict[str, Any], label: str) -> Any:
    """The graph search and the modules of one strategy, timed apart (as its reconstruct runs them)."""
    from archcad_reconstruct.cycles import CycleLists
    from archcad_reconstruct.problem import cactus_problem, check_reachable, finish
    from archcad_reconstruct.search import CYCLE_LISTS, DOF_CACHE, Search

    from archcad.context import Context
    from archcad.kinds import TopologyProblem
    from archcad.topology.modules import DofCache

    info = design.registry.get("topology", strategy)
    params = info.params(n_bc=n_bc, time_limit=120)
    template = design.mapping.template
    problem = TopologyProblem(template, 0.5, boundary_tubes=True)
    context = Context(seed=1)
    graph_problem = cactus_problem(template, params.keep)
    check_reachable(template, graph_problem, n_bc)
    search = Search(
        problem,
        graph_problem,
        params,
        rng=context.rng(strategy),
        progress=context.progress,
        start=time.perf_counter(),
        dof_cache=context.memo.get(DOF_CACHE, DofCache),
        cycle_lists=context.memo.get(CYCLE_LISTS, CycleLists),
    )
    graphs = info.plugin._graphs(search)
    cactus = timed(stages, f"{label} graph", lambda: next(graphs))
    if cactus is None:
        return None
    result = timed(stages, f"{label} modules", lambda: finish(search, cactus))
    if result is None and f"{label} modules" in stages and "failed" not in stages[f"{label} modules"]:
        stages[f"{label} modules"]["failed"] = "a cell had no admissible module (the strategy tries further graphs)"
    return result


def run_one(n: int, strategies: list[str], step: bool) -> dict[str, Any]:
    import archcad
    from archcad.topology import cycle_bound

    stages: dict[str, Any] = {}
    probe = archcad.Pipeline.from_text(spec_text(n, 1, step))
    mapping = timed(stages, "mapping", lambda: probe.mapping)
    if mapping is None:
        return {"cells": n**3, "stages": stages}
    bound = cycle_bound(mapping.template)
    low, high = max(1, round(0.25 * bound)), max(1, round(0.75 * bound))
    for strategy in strategies:
        for share, n_bc in (("25%", low), ("75%", high)):
            topology_stages(probe, strategy, n_bc, stages, f"{strategy} {share}")
    design = archcad.Pipeline.from_text(spec_text(n, low, step))
    design.__dict__["mapping"] = mapping  # the same mapped template
    topology = timed(stages, "topology (pipeline, greedy 25%)", lambda: design.topology)
    if topology is not None:
        kinematics = timed(stages, "kinematics", lambda: design.kinematics)
        if kinematics is not None:
            stages["kinematics"]["dof"] = int(kinematics.n_dof)
        if step:
            with tempfile.TemporaryDirectory() as out:
                timed(stages, "multijet step", lambda: design.fabricate(Path(out)))
    pipeline = ["mapping", "topology (pipeline, greedy 25%)", "kinematics", "multijet step"]
    end_to_end = sum(stages[name]["s"] for name in pipeline if name in stages)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # kB -> GB
    return {"cells": n**3, "bound": bound, "n_bc": [low, high], "stages": stages, "peak_gb": peak, "e2e": end_to_end}


def fit_exponent(cells: list[int], seconds: list[float]) -> float | None:
    pairs = [(c, s) for c, s in zip(cells, seconds, strict=True) if s > 0]
    if len(pairs) < 2:
        return None
    x, y = np.log([p[0] for p in pairs]), np.log([p[1] for p in pairs])
    return float(np.polyfit(x, y, 1)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 6, 8, 10], help="block sizes n (n^3 cells)")
    parser.add_argument("--strategies", nargs="+", default=["greedy", "ga"])
    parser.add_argument("--no-step", action="store_true", help="skip the MultiJet STEP")
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(run_one(args.one, args.strategies, not args.no_step)))
        return
    rows = []
    for n in args.sizes:
        command = [sys.executable, __file__, "--one", str(n), "--strategies", *args.strategies]
        if args.no_step:
            command.append("--no-step")
        start = time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - start
        if done.returncode != 0 or not done.stdout.strip():
            print(f"{n**3} cells: the run failed: {done.stderr.strip().splitlines()[-1:]}")
            continue
        row = json.loads(done.stdout.strip().splitlines()[-1])
        row["wall"] = wall
        rows.append(row)
        report(row)
    if len(rows) > 1:
        print("\ngrowth exponents (seconds ~ cells^p, stages that ran at every size):")
        names = [name for name in rows[0]["stages"] if all(name in r["stages"] for r in rows)]
        for name in [*names, "e2e"]:
            seconds = [r.get("e2e", 0.0) if name == "e2e" else r["stages"][name]["s"] for r in rows]
            p = fit_exponent([r["cells"] for r in rows], seconds)
            print(f"  {name:36s} p = {p:.2f}" if p is not None else f"  {name:36s} -")
    print(GOALS)


def report(row: dict[str, Any]) -> None:
    print(f"\n{row['cells']} cells, bound {row.get('bound')}, n_bc {row.get('n_bc')}")
    for name, stage in row["stages"].items():
        extra = f"  dof {stage['dof']}" if "dof" in stage else ""
        state = f"FAILED: {stage['failed']}" if "failed" in stage else "ok"
        print(f"  {name:36s} {stage['s']:8.2f} s  {state}{extra}")
    end_to_end, peak = row.get("e2e", 0.0), row.get("peak_gb", 0.0)
    print(f"  {'end to end (the four pipeline stages)':36s} {end_to_end:8.2f} s  peak {peak:.2f} GB")


if __name__ == "__main__":
    main()
