"""The motion the printed part can make: the kinematics checks it with the plates' thickness.

The example specs' simulated motions are checked on the solids fabrication makes:
every recorded frame's plates (thickened as fabrication does, with the insets sized
for the simulated range) may touch but never share volume (manifold3d union).
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from archcad_print.fold_clearance import printed_fold_angles
from archcad_print.meshes import prism_manifolds, union
from archcad_print.overlap import RELATIVE_TOLERANCE
from archcad_print.solids import lay_out
from archcad_print.thickening import thicken

from archcad.errors import FabricationError
from archcad.kinds import FabricationJob
from archcad.pipeline import Pipeline

SPECS = Path(__file__).resolve().parents[3] / "specs"
EXAMPLES = ("cube-block-multijet.yaml", "cube-block-sla.yaml", "sphere-multijet.yaml")


def _pipeline(text: str) -> Pipeline:
    return Pipeline.from_text(text, cache_dir=None)


def test_the_pipeline_checks_the_motion_with_the_fabrications_plate_thickness():
    text = (SPECS / "cube-block-multijet.yaml").read_text()
    settings = _pipeline(text).kinematics_settings()
    assert (settings.collision_thickness, settings.collision_inset) == (1.0, 0.25)  # t_p, hinge_width / 2
    fixed = text.replace("hinge_width: 0.5 ", "hinge_gap: 3.0 ")
    assert _pipeline(fixed).kinematics_settings().collision_inset == 0.0  # gap / 2 covers the clearance
    unchecked = text.replace("kinematics:\n", "kinematics:\n  collisions: false\n")
    assert _pipeline(unchecked).kinematics_settings().collision_thickness is None
    mesh = text[: text.index("fabrication:")] + "fabrication: {plugin: mesh}\noutput: {formats: [stl]}\n"
    assert _pipeline(mesh).kinematics_settings().collision_thickness is None  # thin walls


def _overlapping_frames(pipeline: Pipeline, kinematics, sized_by=None) -> tuple[int, float, int]:
    """(frames, largest plate overlap volume mm^3, frames with overlap) of the plates along the motion.

    The plates are printed as fabrication sizes them for ``sized_by``'s range (default: ``kinematics``).
    """
    sized_by = kinematics if sized_by is None else sized_by
    structure, params = pipeline.structure, pipeline.spec.fabrication.params
    with warnings.catch_warnings():  # a min_fold_angle above the simulated minimum warns (tested below)
        warnings.simplefilter("ignore")
        layout = lay_out(FabricationJob(structure, ("stl",), pipeline.name, sized_by.hinge_angle_range), params)
    printed, sides = printed_fold_angles(structure)
    frames = [frame for t in kinematics.trajectories for frame in t.vertices]
    overlaps = []
    for frame in frames:
        try:
            solids = thicken(
                structure.with_vertices(frame),
                params.plate_thickness,
                params.hinge_thickness_mm,
                layout.solids.insets,
                printed,
                sides,
                params.hinge_end_gap,
            )
        except FabricationError as error:  # hinge strips of the frame already share volume
            assert "overlap" in str(error)
            overlaps.append(np.inf)
            continue
        total = float(solids.plates.volumes().sum())
        overlaps.append((total - float(union(prism_manifolds(solids.plates)).volume())) / total)
    worst = np.asarray(overlaps)
    return len(frames), float(worst.max()), int((worst > RELATIVE_TOLERANCE).sum())  # inf: strips overlap


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLES)
def test_the_examples_motions_keep_the_printed_plates_apart_in_every_frame(name):
    pipeline = Pipeline.from_file(SPECS / name, cache_dir=None)
    kinematics = pipeline.kinematics
    assert kinematics.collision_thickness == pipeline.spec.fabrication.params.plate_thickness
    assert not [c for c in kinematics.collisions if c.where == "initial"]
    frames, worst, overlapping = _overlapping_frames(pipeline, kinematics)
    assert frames >= 100
    assert overlapping == 0, f"{overlapping} frames overlap, largest {worst:.3g} of the plate volume"


@pytest.mark.slow
def test_followed_further_the_spheres_paths_stop_on_plates_where_thin_walls_go_on():
    from archcad.kinematics import analyse

    # sphere-multijet followed for 30 steps instead of its 10 (within 10 no plates meet: see above)
    text = (SPECS / "sphere-multijet.yaml").read_text().replace("max_steps: 10", "max_steps: 30")
    assert "max_steps: 30" in text
    pipeline = _pipeline(text)
    thick = pipeline.kinematics
    thin = analyse(pipeline.structure, replace(pipeline.kinematics_settings(), collision_thickness=None))
    assert thick.collision_stops and all(s.reason.startswith("plates of walls") for s in thick.collision_stops)
    assert len(thick.trajectories) == len(thin.trajectories)
    stopped = [(a, b) for a, b in zip(thick.trajectories, thin.trajectories, strict=True) if a.stop_check == "plates"]
    assert len(stopped) == len(thick.collision_stops)
    assert all(a.steps < b.steps for a, b in stopped)  # the thin walls go on past the contact
    assert thick.hinge_angle_range[:, 0].min() >= thin.hinge_angle_range[:, 0].min() - 1e-12


@pytest.mark.slow
def test_the_sla_example_is_sized_for_its_simulated_range_and_a_higher_min_fold_angle_warns():
    text = (SPECS / "cube-block-sla.yaml").read_text()
    pipeline = _pipeline(text)
    kinematics = pipeline.kinematics
    lowest = float(np.degrees(kinematics.hinge_angle_range[:, 0].min()))
    hinge = int(kinematics.hinge_angle_range[:, 0].argmin())
    job = FabricationJob(pipeline.structure, ("stl",), pipeline.name, kinematics.hinge_angle_range)
    layout = lay_out(job, pipeline.spec.fabrication.params)
    assert layout.angle_source == "simulated motion"
    assert float(np.degrees(layout.clearance.min())) == pytest.approx(lowest)
    assert lowest < 50  # the motion folds further than the 60 degrees the example was once sized for
    params = pipeline.spec.fabrication.params.model_copy(update={"min_fold_angle": 60.0})
    with pytest.warns(UserWarning, match=rf"min_fold_angle = 60° is above .*hinge {hinge} folds to {lowest:.4g}°"):
        sized = lay_out(job, params)
    np.testing.assert_allclose(sized.clearance, layout.clearance)  # the simulated range still rules
