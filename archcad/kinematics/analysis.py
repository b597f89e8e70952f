"""The kinematic analysis of a structure, as the pipeline runs it: :func:`analyse`.

Steps, each switched by a :class:`~archcad.kinematics.settings.KinematicsSettings`
(which the pipeline makes from the spec's ``kinematics:`` section):

1. DOF and the rank decision (:mod:`archcad.kinematics.dof`);
2. independent hinges (:mod:`archcad.kinematics.independent`);
3. finite versus infinitesimal DOFs (:mod:`archcad.kinematics.mobility`);
4. collisions in the initial configuration (:mod:`archcad.kinematics.collisions`):
   thin walls, and with ``collision_thickness`` also the plates fabrication prints;
   every simulated step below is checked the same way, and a path stops at the first
   collision (recorded as a :class:`CollisionStop`);
5. simulated trajectories driving hinges one at a time (``simulate``);
6. configuration-space samples along directions in the independent angles
   (``configuration_space``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from itertools import combinations
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from archcad.errors import KinematicsError
from archcad.kinematics.collisions import CollisionDetector, PlateCollisionDetector
from archcad.kinematics.dof import DofResult, dof_of, flex_space
from archcad.kinematics.independent import IndependentHinges, independent_hinges
from archcad.kinematics.linkage import Linkage
from archcad.kinematics.mobility import DIRECT_LIMIT as MOBILITY_DIRECT_LIMIT
from archcad.kinematics.mobility import Mobility, classify_mobility
from archcad.kinematics.motion import MotionScore, score_motion
from archcad.kinematics.settings import KinematicsSettings, SamplingSettings, SimulationSettings
from archcad.kinematics.simulation import DIRECT_LIMIT as SIMULATION_DIRECT_LIMIT
from archcad.kinematics.simulation import Detector, Trajectory, follow
from archcad.tolerances import COLLISION_TOL, RANK_BAND

if TYPE_CHECKING:
    from archcad.kinematics.linkage import StructureLike

__all__ = [
    "Collision",
    "CollisionStop",
    "ConfigurationSpace",
    "KinematicsResult",
    "ProgressLike",
    "analyse",
    "plate_insets",
    "sample_directions",
]


class ProgressLike(Protocol):
    """What the analysis reports long work to (an :class:`archcad.context.Progress`)."""

    def task(self, description: str, total: float | None = None) -> Any:
        """A context manager around one task, yielding an object with ``advance()``."""


@dataclass(frozen=True)
class Collision:
    """Walls found intersecting: where (``"initial"``, ``"trajectory"``, ``"configuration_space"``)."""

    where: str
    index: int
    """Trajectory or sample index; -1 for the initial configuration."""
    walls: np.ndarray
    """(c, 2) int wall pairs."""
    check: str = "walls"
    """What collided: ``"walls"`` (zero thickness) or ``"plates"`` (thickened for printing)."""


@dataclass(frozen=True)
class CollisionStop:
    """A simulated path stopped by a collision, one per colliding pair of walls or plates.

    Attributes
    ----------
    where : ``"trajectory"`` or ``"configuration_space"``
    index : the trajectory's or the sample's index
    path : what was driven, e.g. ``"trajectory 2: hinge 17 driven +"``
    step : accepted steps before the stop (the last valid frame is step ``step``)
    parameter : t (rad) of the last valid configuration
    walls : the two walls (plate w thickens wall w)
    point : approximate contact point (mm), in the rejected configuration just beyond
    depth : how deep they interpenetrate there (mm; 0 for thin walls, which cross)
    reason : one sentence
    """

    where: str
    index: int
    path: str
    step: int
    parameter: float
    walls: tuple[int, int]
    point: tuple[float, float, float]
    depth: float
    reason: str


@dataclass(frozen=True)
class ConfigurationSpace:
    """Valid configurations reached along directions in the independent angles.

    Attributes
    ----------
    hinges : (d,) int
        The independent hinges sampled.
    directions : (s, d) float
        Unit directions of the samples.
    reach : (s,) float
        How far (rad) each direction could be followed.
    stops : tuple of str
        Why each sample stopped (as :attr:`Trajectory.stop`).
    angles : (s, n_h) float
        All hinge angles at each sample's farthest valid configuration.
    vertices : (s, n_v, 3) float
        Structure vertices there (mm).
    extent : (d, 2) float
        Smallest and largest angle of each independent hinge over the samples.
    angle_range : (n_h, 2) float
        Smallest and largest angle of every hinge over every step of every sample.
    """

    hinges: np.ndarray
    directions: np.ndarray
    reach: np.ndarray
    stops: tuple[str, ...]
    angles: np.ndarray
    vertices: np.ndarray
    extent: np.ndarray
    angle_range: np.ndarray


@dataclass(frozen=True)
class KinematicsResult:
    """Everything the kinematic analysis found; :meth:`to_json` for the build report.

    Attributes
    ----------
    dof : DofResult
        Linearised count and rank decision.
    dof_finite, dof_infinitesimal : int or None
        Split of ``dof.n_dof`` (None when not examined).
    hidden_dof : int
        DOFs that change no hinge angle (walls spinning about a single shared vertex).
    independent : IndependentHinges or None
    initial_angles : (n_h,) float
    trajectories : tuple of Trajectory
    configuration_space : ConfigurationSpace or None
    collisions : tuple of Collision
    hinge_angle_range : (n_h, 2) float or None
        Smallest and largest angle of every hinge over all simulated configurations
        (None when nothing was simulated): what fabrication must allow.
    mobility : Mobility or None
    length_scale : float
        The characteristic length (mm) tolerances are relative to.
    residual_tol : float
    n_vertices, n_walls, n_hinges : int
    collision_stops : tuple of CollisionStop
        Every path that a collision stopped, where and why.
    collision_thickness : float or None
        The plate thickness (mm) configurations were checked with (None: thin walls only).
    motion : MotionScore or None
        How well the flexes realise ``settings.target_motion`` (None: no target motion).
    motion_trajectories : int
        How many of the first trajectories follow the motion's best mode combination.
    """

    dof: DofResult
    dof_finite: int | None
    dof_infinitesimal: int | None
    hidden_dof: int
    independent: IndependentHinges | None
    initial_angles: np.ndarray
    trajectories: tuple[Trajectory, ...]
    configuration_space: ConfigurationSpace | None
    collisions: tuple[Collision, ...]
    hinge_angle_range: np.ndarray | None
    mobility: Mobility | None
    length_scale: float
    residual_tol: float
    n_vertices: int
    n_walls: int
    n_hinges: int
    collision_stops: tuple[CollisionStop, ...] = ()
    collision_thickness: float | None = None
    motion: MotionScore | None = None
    motion_trajectories: int = 0

    @property
    def n_dof(self) -> int:
        return self.dof.n_dof

    @property
    def independent_hinges(self) -> np.ndarray:
        """(d,) int: the independent hinges (empty when not computed)."""
        return self.independent.hinges if self.independent is not None else np.zeros(0, dtype=np.int64)

    @property
    def frames(self) -> tuple[np.ndarray, ...]:
        """Vertex arrays (k, n_v, 3) mm along each trajectory, then the configuration-space samples."""
        out = tuple(t.vertices for t in self.trajectories)
        if self.configuration_space is not None:
            out += (self.configuration_space.vertices,)
        return out


def analyse(
    structure: StructureLike,
    settings: KinematicsSettings | None = None,
    progress: ProgressLike | None = None,
    *,
    motion_points: tuple[np.ndarray, np.ndarray] | None = None,
) -> KinematicsResult:
    """The kinematic analysis of ``structure`` as ``settings`` asks for (default: the defaults).

    ``structure`` is anything with the attributes of :class:`~archcad.structure.Structure`
    (vertices, wall_vertices, wall_offsets, hinge_walls, hinge_vertices); ``progress``
    an :class:`archcad.Progress` or None. ``motion_points`` are the vertex groups (ids,
    offsets) whose centres ``settings.target_motion`` moves, e.g. the boundary cells'
    (:func:`~archcad.kinematics.motion.cell_centre_groups`). Raises
    :class:`~archcad.errors.KinematicsError` on unusable input (naming the element).
    """
    settings = settings if settings is not None else KinematicsSettings()
    tol = float(settings.rank_tol)
    residual_tol = float(settings.residual_tol)
    simulate = settings.simulate
    sampling = settings.configuration_space
    linkage = Linkage.from_structure(structure)
    base = np.asarray(structure.vertices, dtype=float)
    with _task(progress, "kinematics: degrees of freedom"):
        space = flex_space(linkage, tol=tol, band=RANK_BAND)
        dof = dof_of(linkage, space)
    assert space.basis is not None
    initial = linkage.angles(linkage.reference)
    independent = None
    if settings.independent_angles or simulate is not None or sampling is not None:
        with _task(progress, "kinematics: independent hinges"):
            independent = independent_hinges(linkage.angle_jacobian(linkage.reference), space.basis, tol)
    mobility = None
    if settings.finite_mobility:
        with _task(progress, "kinematics: finite mobility"):
            mobility = _mobility(linkage, space.basis, dof.n_dof, tol, residual_tol)
    detectors: list[Detector] = []
    collisions: list[Collision] = []
    stops: list[CollisionStop] = []
    thickness = settings.collision_thickness
    if settings.collisions:
        detectors.append(
            CollisionDetector(linkage.wall_vertices, linkage.wall_offsets, linkage.n_vertices, COLLISION_TOL)
        )
        if thickness is not None:
            detectors.append(_plate_detector(linkage, initial, thickness, settings.collision_inset))
        for detector, check in zip(detectors, ("walls", "plates"), strict=False):
            found = detector.find(linkage.reference)
            if found.size:
                collisions.append(Collision("initial", -1, found, check))
    motion = None
    if settings.target_motion is not None:
        if motion_points is None:
            raise KinematicsError("kinematics.target_motion needs the points it moves (motion_points)")
        with _task(progress, "kinematics: target motion"):
            try:
                motion = score_motion(structure, *motion_points, settings.target_motion, tol=tol, basis=space.basis)
            except ValueError as exc:
                raise KinematicsError(f"kinematics.target_motion: {exc}") from None
    # above the simulation's direct limit LSMR stalls on reconstructed designs (a 1,000-cell
    # one: not converged at the first step); a direct factor with exact solves follows them
    large = linkage.n_coordinates > SIMULATION_DIRECT_LIMIT
    run = partial(
        follow,
        linkage,
        linkage.reference,
        residual_tol=residual_tol,
        detector=tuple(detectors),
        base_vertices=base,
        direct_limit=MOBILITY_DIRECT_LIMIT if large else SIMULATION_DIRECT_LIMIT,
        exact=large,
    )
    trajectories: list[Trajectory] = []
    if simulate is not None and independent is not None:
        plan = _simulation_plan(linkage, space.basis, tol, independent, simulate)
        along = [] if motion is None else _motion_plan(linkage, motion, independent, simulate)
        trajectories = _simulate(run, along + plan, simulate, progress, collisions, stops)
    configuration = None
    if sampling is not None and independent is not None and independent.rank:
        configuration = _sample(run, independent.hinges, sampling, settings.seed, initial, progress, collisions, stops)
    ranges = [t.angle_range for t in trajectories]
    if configuration is not None:
        ranges.append(configuration.angle_range)
    return KinematicsResult(
        dof=dof,
        dof_finite=None if mobility is None else mobility.finite,
        dof_infinitesimal=None if mobility is None else mobility.infinitesimal,
        hidden_dof=max(dof.n_dof - independent.rank, 0) if independent is not None else 0,
        independent=independent,
        initial_angles=initial,
        trajectories=tuple(trajectories),
        configuration_space=configuration,
        collisions=tuple(collisions),
        hinge_angle_range=_angle_range(ranges, initial),
        mobility=mobility,
        length_scale=linkage.length,
        residual_tol=residual_tol,
        n_vertices=int(base.shape[0]),
        n_walls=linkage.n_walls,
        n_hinges=linkage.n_hinges,
        collision_stops=tuple(stops),
        collision_thickness=None if not settings.collisions else thickness,
        motion=motion,
        motion_trajectories=len(along) if simulate is not None and independent is not None else 0,
    )


def plate_insets(initial: np.ndarray, thickness: float, inset: float) -> np.ndarray:
    """(n_h,) mm: the least inset of the printed plates at each hinge, ``inset`` + (t/2) cot(phi/2).

    phi is the printed angle; fabrication sizes the inset for the smallest angle of the
    fold range, which is at most phi, so the real plates are never larger than these.
    """
    half = 0.5 * np.asarray(initial, dtype=float)
    with np.errstate(divide="ignore"):
        clearance = np.where(half > 0, 0.5 * thickness * np.cos(half) / np.sin(half), np.inf)
    out: np.ndarray = inset + np.maximum(clearance, 0.0)
    return out


def _plate_detector(linkage: Linkage, initial: np.ndarray, thickness: float, inset: float) -> PlateCollisionDetector:
    """The thick check of ``linkage``'s walls, in its normalised length unit."""
    return PlateCollisionDetector(
        linkage.reference,
        linkage.wall_vertices,
        linkage.wall_offsets,
        linkage.hinge_walls,
        linkage.hinge_vertices,
        thickness / linkage.length,
        plate_insets(initial, thickness, inset) / linkage.length,
        COLLISION_TOL,
    )


def _collision_stops(where: str, index: int, path: str, trajectory: Trajectory) -> list[CollisionStop]:
    """One record per pair that stopped ``trajectory`` (none unless it stopped at a collision)."""
    if trajectory.stop != "collision":
        return []
    parameter = float(trajectory.parameter[-1])

    def reason(text: str, depth: float) -> str:
        deeper = f" by {depth:.3g} mm" if trajectory.stop_check == "plates" else ""
        return f"{text}{deeper} just beyond t = {parameter:.4g} rad"

    return [
        CollisionStop(
            where,
            index,
            path,
            int(trajectory.steps),
            parameter,
            (int(a), int(b)),
            (float(point[0]), float(point[1]), float(point[2])),
            float(depth),
            reason(text, float(depth)),
        )
        for (a, b), point, depth, text in zip(
            trajectory.stop_walls.tolist(),
            trajectory.stop_points,
            trajectory.stop_depths.tolist(),
            trajectory.stop_reasons,
            strict=True,
        )
    ]


def _driven(trajectory: Trajectory) -> str:
    moving = np.flatnonzero(trajectory.direction != 0)
    if moving.size == 1:
        sign = "+" if trajectory.direction[moving[0]] > 0 else "-"
        return f"hinge {int(trajectory.hinges[moving[0]])} driven {sign}"
    values = ", ".join(f"{v:.3g}" for v in trajectory.direction.tolist())
    return f"hinges {trajectory.hinges.tolist()} along ({values})"


def _motion_plan(
    linkage: Linkage, motion: MotionScore, independent: IndependentHinges, simulate: SimulationSettings
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
    """Trajectories along the motion's best mode: its independent-angle rates, and the flex as first tangent."""
    hinges = independent.hinges
    rates = motion.angle_rates[hinges] if hinges.size else np.zeros(0)
    norm = float(np.linalg.norm(rates))
    if norm <= 1e-12:
        return []
    tangent = motion.flex[linkage.used]
    signs = (1.0, -1.0) if simulate.both_directions else (1.0,)
    return [(hinges, sign * rates / norm, sign * tangent / norm) for sign in signs]


def _mobility(linkage: Linkage, basis: np.ndarray, dof: int, tol: float, residual_tol: float) -> Mobility:
    return classify_mobility(linkage, basis, dof, tol=tol, band=RANK_BAND, residual_tol=residual_tol)


def _simulate(
    run: Any,
    plan: list[tuple[np.ndarray, np.ndarray, np.ndarray | None]],
    simulate: SimulationSettings,
    progress: ProgressLike | None,
    collisions: list[Collision],
    stops: list[CollisionStop],
) -> list[Trajectory]:
    """Every planned trajectory; collisions that stopped one are added to ``collisions``."""
    trajectories: list[Trajectory] = []
    with _task(progress, "kinematics: simulation", len(plan)) as task:
        for hinges, direction, tangent in plan:
            trajectory = run(
                hinges,
                direction,
                step=simulate.step,
                max_steps=simulate.max_steps,
                frames=simulate.frames,
                tangent=tangent,
            )
            trajectories.append(trajectory)
            if trajectory.stop == "collision":
                number = len(trajectories) - 1
                collisions.append(
                    Collision("trajectory", number, trajectory.stop_walls, trajectory.stop_check or "walls")
                )
                path = f"trajectory {number}: {_driven(trajectory)}"
                stops.extend(_collision_stops("trajectory", number, path, trajectory))
            task.advance()
    return trajectories


def _angle_range(ranges: list[np.ndarray], initial: np.ndarray) -> np.ndarray | None:
    """(n_h, 2) smallest and largest angle over the given ranges and the start; None if none."""
    if not ranges:
        return None
    stacked = np.stack(ranges)
    low = np.minimum(stacked[:, :, 0].min(axis=0), initial)
    high = np.maximum(stacked[:, :, 1].max(axis=0), initial)
    return np.column_stack([low, high])


def _simulation_plan(
    linkage: Linkage,
    basis: np.ndarray,
    tol: float,
    independent: IndependentHinges,
    simulate: SimulationSettings,
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
    """(coordinate hinges, direction, first tangent: None) of every trajectory to simulate."""
    if simulate.hinges == "independent":
        driven = [int(h) for h in independent.hinges]
    else:
        driven = [int(h) for h in simulate.hinges]
        bad = [h for h in driven if not 0 <= h < linkage.n_hinges]
        if bad:
            raise KinematicsError(
                f"kinematics.simulate.hinges: hinge {bad[0]} does not exist; "
                f"the structure has hinges 0 to {linkage.n_hinges - 1}"
            )
    signs = (1.0, -1.0) if simulate.both_directions else (1.0,)
    plan: list[tuple[np.ndarray, np.ndarray, np.ndarray | None]] = []
    J_h = None
    for hinge in driven:
        hinges = independent.hinges
        if hinge not in set(hinges.tolist()):
            J_h = linkage.angle_jacobian(linkage.reference) if J_h is None else J_h
            hinges = independent_hinges(J_h, basis, tol, prefer=np.array([hinge])).hinges
        if hinge not in set(hinges.tolist()):
            hinges = np.concatenate([[hinge], hinges]).astype(np.int64)  # locked: will not converge
        position = int(np.flatnonzero(hinges == hinge)[0])
        for sign in signs:
            direction = np.zeros(hinges.size)
            direction[position] = sign
            plan.append((hinges, direction, None))
    return plan


def sample_directions(count: int, dimension: int, method: str, seed: int = 0) -> np.ndarray:
    """(count, dimension) unit directions: ``"random"`` (seeded) or ``"grid"``.

    The grid takes the axis directions first, then the diagonals
    :math:`(\\pm e_i \\pm e_j)/\\sqrt 2`, then triple diagonals, ..., in a fixed order,
    up to ``count``; in one dimension it is just +1 and -1, in two dimensions ``count``
    equally spaced angles.
    """
    if dimension == 1:
        return np.array([[1.0], [-1.0]])[: max(1, min(count, 2))]
    if method == "random":
        directions = np.random.default_rng(seed).standard_normal((count, dimension))
        unit: np.ndarray = directions / np.linalg.norm(directions, axis=1, keepdims=True)
        return unit
    if dimension == 2:
        angles = 2.0 * np.pi * np.arange(count) / count
        return np.column_stack([np.cos(angles), np.sin(angles)])
    out: list[np.ndarray] = []
    for size in range(1, dimension + 1):
        for combo in combinations(range(dimension), size):
            for signs in _sign_patterns(size):
                vector = np.zeros(dimension)
                vector[list(combo)] = signs / math.sqrt(size)
                out.append(vector)
                if len(out) == count:
                    return np.stack(out)
    return np.stack(out)


def _sign_patterns(k: int) -> Iterator[np.ndarray]:
    for bits in range(2**k):
        yield np.array([1.0 if (bits >> i) & 1 == 0 else -1.0 for i in range(k)])


def _sample(
    run: Any,
    hinges: np.ndarray,
    sampling: SamplingSettings,
    seed: int,
    initial: np.ndarray,
    progress: ProgressLike | None,
    collisions: list[Collision],
    collision_stops: list[CollisionStop],
) -> ConfigurationSpace:
    directions = sample_directions(sampling.samples, hinges.size, sampling.method, seed)
    reach, stops, angles, vertices, ranges = [], [], [], [], []
    with _task(progress, "kinematics: configuration space", len(directions)) as task:
        for index, direction in enumerate(directions):
            trajectory = run(hinges, direction, step=sampling.step, max_steps=sampling.max_steps, frames=2)
            reach.append(trajectory.parameter[-1])
            stops.append(trajectory.stop)
            angles.append(trajectory.angles[-1])
            vertices.append(trajectory.vertices[-1])
            ranges.append(trajectory.angle_range)
            if trajectory.stop == "collision":
                collisions.append(
                    Collision("configuration_space", index, trajectory.stop_walls, trajectory.stop_check or "walls")
                )
                path = f"configuration-space sample {index}: {_driven(trajectory)}"
                collision_stops.extend(_collision_stops("configuration_space", index, path, trajectory))
            task.advance()
    angle_table = np.stack(angles)
    chosen = np.vstack([angle_table[:, hinges], initial[hinges][None, :]])
    return ConfigurationSpace(
        hinges=hinges,
        directions=directions,
        reach=np.asarray(reach),
        stops=tuple(stops),
        angles=angle_table,
        vertices=np.stack(vertices),
        extent=np.column_stack([chosen.min(axis=0), chosen.max(axis=0)]),
        angle_range=np.column_stack(
            [np.min([r[:, 0] for r in ranges], axis=0), np.max([r[:, 1] for r in ranges], axis=0)]
        ),
    )


class _SilentTask:
    def advance(self, amount: float = 1.0) -> None:
        """Nothing to report to."""


@contextmanager
def _task(progress: ProgressLike | None, description: str, total: float | None = None) -> Iterator[Any]:
    if progress is None:
        yield _SilentTask()
        return
    with progress.task(description, total) as task:
        yield task
