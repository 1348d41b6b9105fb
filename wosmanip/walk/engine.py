"""One-shot WoS estimates: ``estimate`` and ``safe_radius``, thin wrappers of ``Walker``.

A caller that asks at many points with one domain, goal model and settings (a planner) holds a
``wosmanip.walk.Walker`` instead: it is validated and packed once. The estimators themselves are
described in ``wosmanip.walk.estimate``, the hot loop in ``_engine``.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from ..box import Box
from ..goals import GoalModel
from .estimate import Estimate
from .settings import WalkSettings
from .walker import DistanceLike, Walker

__all__ = ["DistanceLike", "Estimate", "estimate", "safe_radius"]


def safe_radius(
    domain: DistanceLike,
    x0: ArrayLike,
    goal: GoalModel,
    *,
    box: Box | None = None,
    eps: float = 0.0,
    max_radius: float = float("inf"),
) -> float:
    """Radius of the first walk ball at x0: min(clearance, absorbing faces, goal distance).

    Reflecting faces do not count, but the radius is capped at the narrowest reflecting axis.
    ``eps`` and ``max_radius`` are accepted for the walk settings they belong to; neither
    changes the radius.
    """
    settings = WalkSettings(n_walks=1, eps=max(eps, 1e-300), max_radius=max_radius)
    return Walker(domain, goal, settings, box=box).safe_radius(x0)


def estimate(
    domain: DistanceLike,
    x0: ArrayLike,
    goal: GoalModel,
    settings: WalkSettings | None = None,
    *,
    box: Box | None = None,
    walk_offset: int = 0,
    previous: Estimate | None = None,
    deadline: float | None = None,
) -> Estimate:
    """Estimate u(x0) and ∇u(x0) for -Δu + c·u = f with walk-on-spheres.

    The same as ``Walker(domain, goal, settings, box=box).estimate(x0, walk_offset=…,
    previous=…, deadline=…)``; see ``Walker`` and ``Walker.estimate`` for the arguments, the
    result and the errors.
    """
    walker = Walker(domain, goal, settings, box=box)
    return walker.estimate(x0, walk_offset=walk_offset, previous=previous, deadline=deadline)
