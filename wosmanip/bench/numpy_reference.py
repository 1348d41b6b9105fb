"""A plain vectorized-numpy walk-on-spheres estimator: the independent check of the engine.

This is the estimator of ``wosmanip.walk.engine`` written the way the paper wrote it: all walks
advance in lockstep as numpy arrays, random numbers come from ``np.random.default_rng(seed)``, the
kernels are the scipy ones from ``wosmanip.green`` and distances come from the batched
``domain.clearance``. It shares no code with the compiled engine (no random streams, no tables, no
block sums), so agreement within the standard errors checks the engine's estimator itself.

Problem: -Δu + c·u = strength·δ_z in Ω, u = 0 on ∂Ω. Walk model, for x_0 = x0 and R_k the clearance
at x_k (uniform sphere sampling, absorbing boundary):

- if R_k ≤ eps the walk stops (value 0 on the boundary);
- for k ≥ 1, if |x_k - z| < R_k it collects w_k · G_B(|x_k - z|, R_k);
- w_{k+1} = w_k · C(R_k) and x_{k+1} is uniform on the sphere of radius R_k around x_k.

With U the value collected after step 0 and v the first direction,

    u(x0)  ≈ mean[U] + G_B(|x0 - z|, R_0)·1{|x0 - z| < R_0},
    ∇u(x0) ≈ W(R_0)·mean[Û·v] + ∇G_B(x0, z)·1{|x0 - z| < R_0},   Û = U / C(R_0).

No control variate is used, so the gradient is unbiased for every N.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import green
from .._validate import as_point, positive, positive_int
from ..errors import InvalidInputError
from ..goals import PointSource

__all__ = ["ReferenceEstimate", "numpy_estimate"]

# The engine ends a walk whose weight drops below e^-700; its later terms are zero to double
# precision. Doing the same keeps the step counts of the two implementations comparable.
_MIN_WEIGHT = float(np.exp(-700.0))


class ReferenceEstimate(NamedTuple):
    """Result of ``numpy_estimate``; unpacks as (value, value_se, gradient, gradient_se, steps).

    Attributes:
        value: estimate of u(x0).
        value_se: its standard error.
        gradient: estimate of ∇u(x0), shape (n,).
        gradient_se: per-component standard errors, shape (n,).
        total_steps: sphere steps taken by all walks together.
    """

    value: float
    value_se: float
    gradient: NDArray[np.float64]
    gradient_se: NDArray[np.float64]
    total_steps: int


def numpy_estimate(
    domain: object,
    x0: ArrayLike,
    source: PointSource,
    *,
    n_walks: int,
    eps: float,
    screening: float,
    max_steps: int = 10_000,
    seed: int = 0,
) -> ReferenceEstimate:
    """Estimate u(x0) and ∇u(x0) for a point source with lockstep numpy walks.

    Args:
        domain: an object with ``clearance(points)``: points (m, n) -> distance lower bounds (m,),
            [length].
        x0: query point, shape (n,); its clearance must be > 0.
        source: the point source z (any strength).
        n_walks: number of walks N.
        eps: ε-shell width: a walk stops when its clearance is ≤ eps, [length].
        screening: c ≥ 0, [1/length²].
        max_steps: steps after which the remaining walks are truncated (their value so far counts).
        seed: seed of ``np.random.default_rng``.

    Returns:
        The estimate and its standard errors (population variance over the walks, divided by N).

    Raises:
        InvalidInputError: on bad arguments or a query point outside the domain.
    """
    n_walks = positive_int(n_walks, "n_walks")
    eps = positive(eps, "eps")
    c = positive(screening, "screening", allow_zero=True)
    max_steps = positive_int(max_steps, "max_steps")
    x = as_point(x0, "x0")
    n = x.shape[0]
    if not isinstance(source, PointSource) or source.dim != n:
        raise InvalidInputError(
            f"source must be a PointSource of dimension {n}, got {source!r}",
            name="source",
            value=source,
        )
    z, strength = source.position, source.strength
    rng = np.random.default_rng(seed)

    r0 = float(np.asarray(domain.clearance(x[None, :]), dtype=float)[0])
    if not r0 > 0:
        raise InvalidInputError(
            f"x0 = {x.tolist()} has clearance {r0:.3g} <= 0", name="x0", value=x0
        )

    acc = np.zeros(n_walks)  # U per walk
    first_dir = np.zeros((n_walks, n))  # v per walk
    total_steps = 0
    if r0 > eps:
        # Step 0 is the same ball for every walk: no source term (added exactly below).
        first_dir = _uniform_directions(rng, n_walks, n)
        weight = np.full(n_walks, float(green.poisson_kernel_mass(r0, n, c)))
        pos = x + r0 * first_dir
        walk = np.arange(n_walks)  # index of each active walk
        total_steps = n_walks
        for _ in range(1, max_steps):
            radius = np.asarray(domain.clearance(pos), dtype=float)
            alive = (radius > eps) & (weight >= _MIN_WEIGHT)
            if not alive.all():
                pos, weight, walk, radius = pos[alive], weight[alive], walk[alive], radius[alive]
            if walk.size == 0:
                break
            dist = np.linalg.norm(pos - z, axis=1)
            hit = dist < radius
            if hit.any():
                acc[walk[hit]] += (
                    strength * weight[hit] * green.green_ball(dist[hit], radius[hit], n, c)
                )
            weight = weight * green.poisson_kernel_mass(radius, n, c)
            pos = pos + radius[:, None] * _uniform_directions(rng, walk.size, n)
            total_steps += walk.size

    value_0, grad_0 = 0.0, np.zeros(n)
    if np.linalg.norm(z - x) < r0:
        value_0 = strength * float(green.green_ball(np.linalg.norm(z - x), r0, n, c))
        grad_0 = strength * green.green_ball_gradient(z - x, r0, n, c)

    # Gradient samples W(R_0)·Û·v with Û = U / C(R_0).
    scale = float(green.gradient_weight(r0, n, c) / green.poisson_kernel_mass(r0, n, c))
    grad_samples = scale * acc[:, None] * first_dir
    return ReferenceEstimate(
        value=float(value_0 + acc.mean()),
        value_se=float(acc.std() / np.sqrt(n_walks)),
        gradient=grad_0 + grad_samples.mean(axis=0),
        gradient_se=grad_samples.std(axis=0) / np.sqrt(n_walks),
        total_steps=int(total_steps),
    )


def _uniform_directions(rng: np.random.Generator, m: int, n: int) -> NDArray[np.float64]:
    """m directions uniform on the unit sphere in R^n (normalized Gaussians), shape (m, n)."""
    v = rng.standard_normal((m, n))
    return v / np.linalg.norm(v, axis=1, keepdims=True)
