"""Planner settings: step sizes, stopping rules and budgets."""

from __future__ import annotations

from dataclasses import dataclass

from .._validate import positive, positive_int
from ..errors import InvalidInputError

__all__ = ["PlannerSettings"]


@dataclass(frozen=True, kw_only=True)
class PlannerSettings:
    """Settings of gradient-ascent planning on the WoS potential.

    The step is q_{k+1} = q_k + s·∇u/|∇u| with s = min(step_max, step_fraction·d(q_k)), where d is
    the safe radius at q_k (obstacles and every joint-limit face). step_fraction < 1 keeps every
    segment strictly inside the safe ball it starts from.

    Attributes:
        step_max: nominal step s_ub, [rad] (or the configuration unit).
        step_fraction: fraction of the safe radius a step may take, in (0, 1).
        max_steps: gradient steps before giving up with status "max_steps".
        time_budget: wall-clock budget, [s]; status "timeout" when exceeded.
        stall_window: steps over which the distance to the goal must improve.
        stall_tolerance: least improvement of the distance to the goal over the window, [rad].
        gradient_retries: fresh redraws of a zero or non-finite gradient before "no_gradient".
        max_walks: walk budget of one gradient estimate. Above the walk settings' n_walks, an
            estimate whose direction is zero or less certain than ``target_direction_se`` gets
            n_walks more walks at a time (merged, not restarted) until it is certain enough or
            the budget is spent. None means no adaptation.
        target_direction_se: angular standard error a direction must reach, [rad].
        progress: show a progress bar (steps done, distance to the goal) on stderr.
    """

    step_max: float = 0.1
    step_fraction: float = 0.5
    max_steps: int = 2_000
    time_budget: float = float("inf")
    stall_window: int = 100
    stall_tolerance: float = 1e-3
    gradient_retries: int = 3
    max_walks: int | None = None
    target_direction_se: float = 0.35
    progress: bool = False

    def __post_init__(self) -> None:
        positive(self.step_max, "step_max")
        if not 0.0 < self.step_fraction < 1.0:
            raise InvalidInputError(
                f"step_fraction must lie in (0, 1), got {self.step_fraction!r}",
                name="step_fraction",
                value=self.step_fraction,
            )
        positive_int(self.max_steps, "max_steps")
        positive(self.time_budget, "time_budget", allow_inf=True)
        positive_int(self.stall_window, "stall_window")
        positive(self.stall_tolerance, "stall_tolerance", allow_zero=True)
        positive_int(self.gradient_retries, "gradient_retries", minimum=0)
        if self.max_walks is not None:
            positive_int(self.max_walks, "max_walks")
        positive(self.target_direction_se, "target_direction_se")
