"""The untangler's energy and its gradient in one pass over the elements (numba).

:func:`energy_and_gradient` evaluates ``Σ_t w_t f_ε(J_t)`` (the energy of
:mod:`archcad.mapping.foldover`) and its gradient with respect to the positions of the
elements' points (the vertices and the centres they share). Each element's Jacobian comes
from its four points and its reference inverse, so the edge matrix, the Jacobian, the
energy and the gradient's way back run in one loop with the element's 3 x 3 matrices in
registers, instead of a dozen whole-array numpy expressions that each allocate a
temporary: on a 1,000-cell block (32,000 elements) an evaluation of the untangler went
from about 11 ms to about 5 ms. Deterministic (serial, fixed order).

Imported lazily: numba's import and the load of the compiled loop (about 0.7 s once per
process; the compile itself once per install, cached on disk) are paid only by a mapping
that untangles.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["energy_and_gradient"]


@numba.njit(cache=True, nogil=True)
def _energy_and_gradient(
    corners: np.ndarray,
    inverse: np.ndarray,
    points: np.ndarray,
    weight: np.ndarray,
    eps: float,
    lam: float,
    gradient: np.ndarray,
) -> float:  # pragma: no cover - compiled
    d = np.empty((3, 3))
    j = np.empty((3, 3))
    g = np.empty((3, 3))
    eps2 = eps * eps
    total = 0.0
    for t in range(weight.size):
        p0 = corners[t, 0]
        for k in range(3):
            pk = corners[t, k + 1]
            for i in range(3):
                d[i, k] = points[pk, i] - points[p0, i]
        r = inverse[t]
        for i in range(3):
            for k in range(3):
                j[i, k] = d[i, 0] * r[0, k] + d[i, 1] * r[1, k] + d[i, 2] * r[2, k]
        # ∂ det / ∂ J: the columns b x c, c x a, a x b of J = [a, b, c].
        g[0, 0] = j[1, 1] * j[2, 2] - j[2, 1] * j[1, 2]
        g[1, 0] = j[2, 1] * j[0, 2] - j[0, 1] * j[2, 2]
        g[2, 0] = j[0, 1] * j[1, 2] - j[1, 1] * j[0, 2]
        g[0, 1] = j[1, 2] * j[2, 0] - j[2, 2] * j[1, 0]
        g[1, 1] = j[2, 2] * j[0, 0] - j[0, 2] * j[2, 0]
        g[2, 1] = j[0, 2] * j[1, 0] - j[1, 2] * j[0, 0]
        g[0, 2] = j[1, 0] * j[2, 1] - j[2, 0] * j[1, 1]
        g[1, 2] = j[2, 0] * j[0, 1] - j[0, 0] * j[2, 1]
        g[2, 2] = j[0, 0] * j[1, 1] - j[1, 0] * j[0, 1]
        det = j[0, 0] * g[0, 0] + j[1, 0] * g[1, 0] + j[2, 0] * g[2, 0]
        trace = 0.0
        for i in range(3):
            for k in range(3):
                trace += j[i, k] * j[i, k]
        root = np.sqrt(eps2 + det * det)
        chi = 0.5 * (det + root) if det >= 0.0 else 0.5 * eps2 / (root - det)  # no cancellation for det < 0
        dchi = chi / root
        shape = chi ** (-2.0 / 3.0)
        volume = (det * det + 1.0) / chi
        w = weight[t]
        total += w * (trace * shape + lam * volume)
        # ∂f/∂J = 2 χ^(-2/3) J + (∂f/∂det) ∂det/∂J, then ∂f/∂D = ∂f/∂J R^-T.
        a = 2.0 * shape * w
        b = w * (-2.0 / 3.0 * trace * shape * dchi + lam * (2.0 * det - volume * dchi)) / chi
        for i in range(3):
            for k in range(3):
                j[i, k] = a * j[i, k] + b * g[i, k]
        for i in range(3):
            back = 0.0
            for k in range(3):
                dk = j[i, 0] * r[k, 0] + j[i, 1] * r[k, 1] + j[i, 2] * r[k, 2]
                gradient[corners[t, k + 1], i] += dk
                back += dk
            gradient[p0, i] -= back
    return total


def energy_and_gradient(
    corners: np.ndarray,
    inverse: np.ndarray,
    points: np.ndarray,
    weight: np.ndarray,
    eps: float,
    lam: float,
) -> tuple[float, np.ndarray]:
    """``Σ_t w_t f_ε(J_t)`` and its gradient (m, 3) with respect to the point positions ``points`` (m, 3).

    Element ``t`` has the points ``corners[t]`` (n, 4) int and ``J_t = [p_1 - p_0, p_2 - p_0,
    p_3 - p_0] inverse[t]`` (n, 3, 3); ``weight`` (n,) the elements' weights; ``eps`` ε, ``lam`` λ.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    gradient = np.zeros_like(points)
    total = _energy_and_gradient(corners, inverse, points, weight, float(eps), float(lam), gradient)
    return float(total), gradient
