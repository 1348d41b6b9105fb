"""The estimators: u(x0) and ∇u(x0) from a walk batch's sums.

For walks x_0 = x0, x_1, … with safe radii R_k (see ``_engine``):

    u(x0)  ≈ mean[U] + (first-ball term of the goal model),
    ∇u(x0) ≈ (W(R_0)/C(R_0))·mean[U·v - β·ω·v] + (its gradient),

where U is a walk's value sample after its first step, v its first direction, ω the first step's
weight (zero-mean control variate ω·v) and β the per-axis regression coefficient. The first-ball
term is deterministic (a point source's G_B(x0, z), zero for goal balls): ``GoalModel.first_ball``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .. import green
from ..errors import WosmanipWarning
from ..goals import GoalModel
from . import _engine as E
from .settings import WalkSettings
from .stats import WalkBatch, WalkStats

__all__ = ["Estimate", "finish"]

_WEIGHT_SHARE_WARN = 0.2


@dataclass(frozen=True)
class Estimate:
    """A WoS estimate at one point.

    Attributes:
        point: query point x0, shape (n,).
        value: estimate of u(x0).
        value_se: its standard error.
        gradient: estimate of ∇u(x0), shape (n,).
        gradient_se: per-component standard errors, shape (n,).
        safe_radius: radius R_0 of the first ball, [length].
        stats: walk statistics.
        batch: the raw mergeable sums (for adaptive budgets).
    """

    point: NDArray[np.float64]
    value: float
    value_se: float
    gradient: NDArray[np.float64]
    gradient_se: NDArray[np.float64]
    safe_radius: float
    stats: WalkStats
    batch: WalkBatch

    @property
    def direction(self) -> NDArray[np.float64]:
        """Unit gradient direction, shape (n,); zeros if the gradient is zero."""
        norm = float(np.linalg.norm(self.gradient))
        return self.gradient / norm if norm > 0 else np.zeros_like(self.gradient)

    @property
    def direction_se(self) -> float:
        """Angular standard error of the direction, ≈ |SE_⊥| / |∇u|, [rad]; inf if ∇u = 0."""
        norm = float(np.linalg.norm(self.gradient))
        if norm == 0 or not np.isfinite(norm):
            return float("inf")
        d = self.gradient / norm
        # Error components perpendicular to the estimate move its direction.
        perp2 = float(np.sum(self.gradient_se**2) - np.sum((d * self.gradient_se) ** 2))
        return float(np.sqrt(max(perp2, 0.0)) / norm)


def finish(
    batch: WalkBatch,
    x: NDArray[np.float64],
    goal: GoalModel,
    settings: WalkSettings,
    r0: float,
    box,
) -> Estimate:
    """The estimate at x from the sums of its walks (first ball of radius r0)."""
    n = x.shape[0]
    c = settings.screening
    t = batch.total()
    count = t[E.S_COUNT]
    mean_u = t[E.S_SUM_U] / count
    var_u = max(t[E.S_SUM_U2] / count - mean_u**2, 0.0)

    src_value, src_grad = goal.first_ball(x, r0, c, box)

    ratio = float(green.gradient_weight(r0, n, c) / green.poisson_kernel_mass(r0, n, c))
    v = E.S_VEC
    mean_a = t[v : v + n] / count
    var_a = np.maximum(t[v + n : v + 2 * n] / count - mean_a**2, 0.0)
    mean_c = t[v + 2 * n : v + 3 * n] / count
    var_c = np.maximum(t[v + 3 * n : v + 4 * n] / count - mean_c**2, 0.0)
    cov = t[v + 4 * n : v + 5 * n] / count - mean_a * mean_c
    if settings.control_variate:
        beta = np.where(var_c > 0, cov / np.where(var_c > 0, var_c, 1.0), 0.0)
        resid = np.maximum(var_a - beta * cov, 0.0)
        grad_walk = mean_a - beta * mean_c
    else:
        resid, grad_walk = var_a, mean_a

    stats = WalkStats.from_batch(batch)
    if stats.max_weight_share > _WEIGHT_SHARE_WARN and stats.n_walks >= 1000:
        warnings.warn(
            f"one walk carries {stats.max_weight_share:.0%} of the estimate at x0 = {x.tolist()}: "
            "the weights are heavy-tailed and the standard error is unreliable",
            WosmanipWarning,
            stacklevel=4,
        )
    return Estimate(
        point=x,
        value=float(src_value + mean_u),
        value_se=float(np.sqrt(var_u / count)),
        gradient=ratio * grad_walk + src_grad,
        gradient_se=ratio * np.sqrt(resid / count),
        safe_radius=r0,
        stats=stats,
        batch=batch,
    )
