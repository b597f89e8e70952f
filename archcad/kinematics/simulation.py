"""Transformation simulation (S9): drive hinge angles and follow the mechanism.

A chosen set I of independent hinges gives the configuration coordinates: the
driven ones move by ``step`` per step along a direction u, the others of I are held.
Each step solves, for the vertex positions x (normalised, see
:mod:`archcad.kinematics.linkage`),

.. math:: r_v(x) = 0, \\qquad \\phi_I(x) = \\phi_I^0 + t\\, u

by a predictor (the flex that changes :math:`\\phi_I` by the increment at the first
step, the secant through the last two configurations after) and Newton corrections,
each the minimum-norm solution of the linearised system
:math:`M\\, dx = -R`, :math:`M = [J_v; J_h[I]]` - the paper's
:math:`-J^+ r + (I - J^+ J)[0; d\\phi_0]` with the driven angles imposed exactly
rather than by projection. Minimum-norm solves come from a sparse LU factor of
:math:`M^T M + \\mu I` (:math:`\\mu` tiny: it removes only the rigid motions, which
M cannot see), reused over steps while Newton converges fast with it and refreshed
otherwise; for large structures from LSMR (:class:`MinimumNormSolver`). A step is
accepted when every constraint residual and driven-angle error
is below ``residual_tol``; it is halved when Newton fails. The trajectory stops at
the first configuration where a hinge angle would leave [0, pi] (after refining the
step towards that limit), where walls would collide, where Newton fails even with
a small step, or after ``max_steps`` steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Protocol

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import lsmr, splu

from archcad.kinematics.collisions import Contacts
from archcad.kinematics.linkage import Linkage
from archcad.tolerances import GRAM_SHIFT

if TYPE_CHECKING:
    from scipy.sparse.linalg import SuperLU

__all__ = ["Detector", "MinimumNormSolver", "Trajectory", "follow"]

REFINEMENTS = 3
"""Halvings of the step allowed when approaching an angle limit or a collision."""
NEWTON_ITERATIONS = 8
DIRECT_LIMIT = 15000
"""Above this many coordinates minimum-norm solves are iterative (LSMR)."""
LSMR_ITERATIONS = 2000
REFINE_ITERATIONS = 60
"""Most conjugate-gradient refinements of one exact minimum-norm solve (``exact=True``)."""


class Detector(Protocol):
    """A collision check: :class:`~archcad.kinematics.collisions.CollisionDetector` (thin walls)
    or :class:`~archcad.kinematics.collisions.PlateCollisionDetector` (thick plates)."""

    def find(self, positions: np.ndarray) -> np.ndarray:
        """(c, 2) int wall pairs that collide at normalised ``positions``."""

    def contacts(self, positions: np.ndarray, pairs: np.ndarray) -> Contacts:
        """Contact points, depths and reasons of ``pairs`` at ``positions``."""


class MinimumNormSolver:
    """Minimum-norm solutions of M dx = b, M frozen at :meth:`factorise`.

    Up to :data:`DIRECT_LIMIT` columns through a sparse LU factor of M^T M + mu I (the
    right-hand side is always mapped by the same M^T, so it lies in the row space of the
    factorised matrix and the tiny shift never amplifies it); above, where that factor
    fills in like any 3D problem, by LSMR from zero, which converges to the
    minimum-norm least-squares solution in about as many iterations as M's condition
    number (tens for a mechanism away from singular configurations).
    """

    def __init__(self, *, direct_limit: int = DIRECT_LIMIT, exact: bool = False) -> None:
        """``direct_limit``: most columns factorised directly; ``exact``: refine each solve (below)."""
        self._factor: SuperLU | None = None
        self._matrix: sp.csr_matrix | None = None
        self.factorisations = 0
        self.direct_limit = int(direct_limit)
        self.exact = bool(exact)

    @property
    def ready(self) -> bool:
        return self._matrix is not None

    def factorise(self, matrix: sp.spmatrix) -> None:
        self._matrix = sp.csr_matrix(matrix)
        self.factorisations += 1
        if matrix.shape[1] > self.direct_limit:
            self._factor = None
            return
        gram = (matrix.T @ matrix).tocsc()
        mu = GRAM_SHIFT * max(float(gram.diagonal().mean()), np.finfo(float).tiny)
        self._factor = splu(
            (gram + mu * sp.identity(gram.shape[0], format="csc")).tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """The minimum-norm dx with M dx = rhs (least squares), M as factorised."""
        assert self._matrix is not None, "factorise before solving"
        dx: np.ndarray
        if self._factor is None:
            dx = lsmr(self._matrix, rhs, atol=1e-12, btol=1e-12, maxiter=LSMR_ITERATIONS)[0]
        elif self.exact:
            dx = self._refined(np.asarray(rhs))
        else:
            dx = self._factor.solve(np.asarray(self._matrix.T @ rhs))
        return dx

    def _refined(self, rhs: np.ndarray) -> np.ndarray:
        """Minimum-norm least squares M dx = rhs: conjugate gradients on M^T M dx = M^T rhs,
        preconditioned with the shifted factor.

        The shift mu damps every direction of M with sigma^2 below about mu (sigma below
        1.7e-5 for J_v): the plain solve shrinks its component by sigma^2 / (sigma^2 + mu),
        and Newton with it converges only linearly (a ratio of 0.5 at sigma^2 = mu). The
        preconditioned operator has eigenvalues sigma^2 / (sigma^2 + mu): all near 1 but
        those few, so conjugate gradients removes the damping in about as many iterations
        as there are such directions. The iterates stay in the row space (minimum norm).
        Each iterate lowers ||M dx - rhs|| in exact arithmetic; once rounding dominates
        (the preconditioner amplifies it along the null space by 1 / mu) it no longer
        does, and the iteration stops with the best iterate.
        """
        assert self._factor is not None and self._matrix is not None
        matrix, factor = self._matrix, self._factor
        normal_rhs = np.asarray(matrix.T @ rhs)
        x = factor.solve(normal_rhs)
        misfit = float(np.linalg.norm(matrix @ x - rhs))
        residual = normal_rhs - matrix.T @ (matrix @ x)
        z = factor.solve(residual)
        rz = float(residual @ z)
        direction = z
        for _ in range(REFINE_ITERATIONS):
            product = matrix.T @ (matrix @ direction)
            curvature = float(direction @ product)
            if not (rz > 0 and curvature > 0):
                break
            alpha = rz / curvature
            candidate = x + alpha * direction
            candidate_misfit = float(np.linalg.norm(matrix @ candidate - rhs))
            if not candidate_misfit < misfit:  # rounding dominates: keep the best iterate
                break
            x, misfit = candidate, candidate_misfit
            residual = residual - alpha * product
            z = factor.solve(residual)
            next_rz = float(residual @ z)
            direction, rz = z + (next_rz / rz) * direction, next_rz
        return np.asarray(x)


@dataclass(frozen=True)
class Trajectory:
    """One simulated motion.

    Attributes
    ----------
    hinges : (d,) int
        The coordinate hinges (independent set) of the motion.
    direction : (d,) float
        Unit rate of change of their angles per unit of the parameter t (rad/rad);
        zero entries are held hinges.
    parameter : (k,) float
        t at each recorded frame (rad); frame 0 is the start.
    angles : (k, n_h) float
        All hinge angles at the recorded frames (rad).
    vertices : (k, n_v, 3) float
        Structure vertices at the recorded frames (mm).
    steps : int
        Accepted steps.
    stop : str
        ``"max_steps"``, ``"angle_limit"``, ``"collision"`` or ``"not_converged"``.
    stop_hinge : int
        The hinge that would leave [0, pi] (``"angle_limit"``), else -1.
    stop_walls : (c, 2) int
        The colliding walls (``"collision"``), else empty.
    max_residual : float
        Largest constraint residual over all accepted steps (characteristic lengths).
    angle_range : (n_h, 2) float
        Smallest and largest angle of every hinge over all accepted steps.
    stop_points : (c, 3) float
        Contact point of each pair of ``stop_walls`` (mm), in the rejected configuration
        one refined step beyond the last frame.
    stop_depths : (c,) float
        How deep each pair interpenetrates there (mm; 0 for crossing thin walls).
    stop_reasons : tuple of str
        One sentence per pair of ``stop_walls``.
    stop_check : str
        The check that found them: ``"walls"`` (zero thickness), ``"plates"`` (thick), else "".
    """

    hinges: np.ndarray
    direction: np.ndarray
    parameter: np.ndarray
    angles: np.ndarray
    vertices: np.ndarray
    steps: int
    stop: str
    stop_hinge: int
    stop_walls: np.ndarray
    max_residual: float
    angle_range: np.ndarray
    stop_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    stop_depths: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stop_reasons: tuple[str, ...] = ()
    stop_check: str = ""


class _DrivenSystem:
    """Constraints plus prescribed angles of the coordinate hinges."""

    def __init__(self, linkage: Linkage, hinges: np.ndarray):
        self.linkage = linkage
        self.hinges = hinges
        self.n_rows = linkage.constraints.n_rows

    def angles(self, x: np.ndarray) -> np.ndarray:
        return self.linkage.angles(x)

    def residual(self, x: np.ndarray, target: np.ndarray) -> np.ndarray:
        if not self.hinges.size:
            return self.linkage.residual(x)
        error = _wrap(self.linkage.angles(x, self.hinges) - target)
        return np.concatenate([self.linkage.residual(x), error])

    def jacobian(self, x: np.ndarray) -> sp.csr_matrix:
        parts = [self.linkage.constraint_jacobian(x)]
        if self.hinges.size:
            parts.append(self.linkage.angle_jacobian(x, self.hinges))
        return sp.vstack(parts, format="csr")


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def newton(
    system: _DrivenSystem, solver: MinimumNormSolver, x: np.ndarray, target: np.ndarray, tol: float
) -> tuple[np.ndarray | None, float, int]:
    """Minimum-norm Newton (chord) iterations; (x or None on failure, final error, iterations)."""
    error = np.inf
    for iteration in range(NEWTON_ITERATIONS + 1):
        residual = system.residual(x, target)
        previous, error = error, float(np.abs(residual).max())
        if error <= tol:
            return x, error, iteration
        if iteration == NEWTON_ITERATIONS or (iteration >= 2 and error > 0.5 * previous):
            break
        x = x - solver.solve(residual).reshape(-1, 3)
    return None, error, NEWTON_ITERATIONS


def follow(
    linkage: Linkage,
    start: np.ndarray,
    hinges: np.ndarray,
    direction: np.ndarray,
    *,
    step: float,
    max_steps: int,
    residual_tol: float,
    frames: int,
    detector: Detector | Sequence[Detector] | None = None,
    base_vertices: np.ndarray | None = None,
    tangent: np.ndarray | None = None,
    direct_limit: int = DIRECT_LIMIT,
    exact: bool = False,
) -> Trajectory:
    """Drive the coordinate ``hinges`` along ``direction`` from normalised ``start`` (n, 3).

    ``step`` is the increment of the parameter t per step (rad); ``frames`` the number
    of configurations kept (evenly spaced, first and last included); ``detector`` the
    collision checks (the first that finds a pair stops the path); ``base_vertices``
    the structure vertices (mm) unused vertices are copied from. ``tangent`` (n, 3), a
    flex whose driven-angle rates are ``direction``, is the first step's predictor
    (default: the minimum-norm flex with those rates). ``direct_limit`` and ``exact`` are
    the :class:`MinimumNormSolver`'s.
    """
    detectors: tuple[Detector, ...] = (
        () if detector is None else tuple(detector) if isinstance(detector, Sequence) else (detector,)
    )
    contacts: Contacts | None = None
    hinges = np.asarray(hinges, dtype=np.int64)
    direction = np.asarray(direction, dtype=float)
    norm = np.linalg.norm(direction)
    direction = direction / norm if norm > 0 else direction
    first = None if tangent is None else np.asarray(tangent, dtype=float).reshape(-1, 3) / (norm if norm > 0 else 1.0)
    system = _DrivenSystem(linkage, hinges)
    solver = MinimumNormSolver(direct_limit=direct_limit, exact=exact)
    history = _History(linkage, np.asarray(start, dtype=float).reshape(-1, 3))
    origin = history.phi[hinges].copy()
    h, refined, fresh = float(step), 0, False
    stop: tuple[str, int, np.ndarray] = ("max_steps", -1, np.zeros((0, 2), dtype=np.int64))
    while history.steps < max_steps:
        target = origin + (history.t + h) * direction
        if not solver.ready or not fresh:
            solver.factorise(system.jacobian(history.x))
        predicted = _predict(history, system, solver, target, h, first)
        candidate, _, iterations = newton(system, solver, predicted, target, residual_tol)
        if candidate is None:
            if fresh:  # the reused factor may be stale: refactorise here and retry
                fresh = False
            elif refined < REFINEMENTS + 2:
                h, refined = 0.5 * h, refined + 1
            else:
                stop = ("not_converged", -1, stop[2])
                break
            continue
        fresh = iterations <= 4  # keep the factor while Newton converges fast with it
        phi = system.angles(candidate)
        invalid = _invalid(candidate, phi, detectors)
        if invalid is not None:
            if refined < REFINEMENTS:  # approach the limit with smaller steps first
                h, refined = 0.5 * h, refined + 1
                continue
            stop, found_by = invalid[:3], invalid[3]
            if found_by is not None:
                contacts = found_by.contacts(candidate, stop[2])
            break
        history.add(candidate, phi, h)
        h = min(float(step), 2.0 * h)
    trajectory = history.trajectory(hinges, direction, stop, frames, base_vertices)
    if contacts is None:
        return trajectory
    return replace(
        trajectory,
        stop_points=contacts.points * linkage.length + linkage.centre,
        stop_depths=contacts.depths * linkage.length,
        stop_reasons=contacts.reasons,
        stop_check=contacts.check,
    )


def _predict(
    history: _History,
    system: _DrivenSystem,
    solver: MinimumNormSolver,
    target: np.ndarray,
    h: float,
    tangent: np.ndarray | None = None,
) -> np.ndarray:
    """Secant through the last two configurations (second-order accurate), else the tangent flex."""
    predicted: np.ndarray
    if history.previous is not None and history.previous_h > 0:
        predicted = history.x + (h / history.previous_h) * (history.x - history.previous)
    elif tangent is not None:
        predicted = history.x + h * tangent
    else:
        increment = np.concatenate([np.zeros(system.n_rows), _wrap(target - history.phi[system.hinges])])
        predicted = history.x + solver.solve(increment).reshape(-1, 3)
    return predicted


def _invalid(
    x: np.ndarray, phi: np.ndarray, detectors: tuple[Detector, ...]
) -> tuple[str, int, np.ndarray, Detector | None] | None:
    """Why configuration x is not valid - (reason, hinge, walls, the detector) - or None when it is."""
    outside = (phi < 0.0) | (phi > np.pi)
    if outside.any():
        return ("angle_limit", int(np.flatnonzero(outside)[0]), np.zeros((0, 2), dtype=np.int64), None)
    for detector in detectors:
        walls = detector.find(x)
        if walls.size:
            return ("collision", -1, walls, detector)
    return None


class _History:
    """The accepted configurations of one trajectory and running extremes."""

    def __init__(self, linkage: Linkage, x: np.ndarray):
        self.linkage = linkage
        self.x, self.phi, self.t = x, linkage.angles(x), 0.0
        self.previous: np.ndarray | None = None
        self.previous_h = 0.0
        self.steps = 0
        self.positions, self.angles, self.parameters = [x], [self.phi], [0.0]
        self.low, self.high = self.phi.copy(), self.phi.copy()
        self.max_residual = float(np.abs(linkage.residual(x)).max())

    def add(self, x: np.ndarray, phi: np.ndarray, h: float) -> None:
        self.previous, self.previous_h = self.x, h
        self.x, self.phi, self.t = x, phi, self.t + h
        self.steps += 1
        np.minimum(self.low, phi, out=self.low)
        np.maximum(self.high, phi, out=self.high)
        self.max_residual = max(self.max_residual, float(np.abs(self.linkage.residual(x)).max()))
        self.positions.append(x)
        self.angles.append(phi)
        self.parameters.append(self.t)

    def trajectory(
        self,
        hinges: np.ndarray,
        direction: np.ndarray,
        stop: tuple[str, int, np.ndarray],
        frames: int,
        base_vertices: np.ndarray | None,
    ) -> Trajectory:
        keep = np.unique(np.linspace(0, len(self.positions) - 1, max(2, frames)).round().astype(np.int64))
        base = np.zeros((self.linkage.n_all, 3)) if base_vertices is None else base_vertices
        return Trajectory(
            hinges=hinges,
            direction=direction,
            parameter=np.asarray(self.parameters)[keep],
            angles=np.stack([self.angles[i] for i in keep]),
            vertices=np.stack([self.linkage.structure_vertices(self.positions[i], base) for i in keep]),
            steps=self.steps,
            stop=stop[0],
            stop_hinge=stop[1],
            stop_walls=stop[2],
            max_residual=self.max_residual,
            angle_range=np.column_stack([self.low, self.high]),
        )
