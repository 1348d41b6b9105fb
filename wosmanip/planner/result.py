"""The result of a plan: a certified path, why it ended, and what it cost."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError

__all__ = ["PlanResult", "PlanStatus"]


class PlanStatus:
    """Values of ``PlanResult.status``."""

    REACHED = "reached"  #: the goal entered a safe ball; the path ends exactly at the goal
    STALLED = "stalled"  #: the distance to the goal stopped improving over the stall window
    NO_GRADIENT = "no_gradient"  #: the gradient estimate stayed zero or non-finite after redraws
    MAX_STEPS = "max_steps"  #: the step budget ran out
    TIMEOUT = "timeout"  #: the time budget ran out

    ALL = (REACHED, STALLED, NO_GRADIENT, MAX_STEPS, TIMEOUT)


#: Documentation of every JSON field, written into path.json under "fields".
FIELD_DOCS: dict[str, str] = {
    "status": "why planning ended: " + ", ".join(PlanStatus.ALL),
    "reason": "human-readable explanation of the status",
    "length": "path length in joint space, sum of segment lengths [rad]",
    "waypoints": "joint configurations q_0 = start, ..., q_K (= goal if reached), shape (K+1, n)",
    "safe_radii": "certified safe radius d(q_k) at each waypoint [rad], shape (K+1,)",
    "gradients": "WoS estimate of grad u at each waypoint but the last, shape (K, n)",
    "gradient_se": "standard error of each gradient component, shape (K, n)",
    "direction_se": "angular standard error of each step direction [rad], shape (K,)",
    "certified": "True when every segment q_k -> q_k+1 lies inside the safe ball of q_k",
    "start": "start configuration, shape (n,)",
    "goal": "goal configuration(s), shape (k, n)",
    "goal_index": "index of the goal reached (-1 if none)",
    "timings": "wall-clock seconds: total, estimating (walks) and per step mean",
    "n_walks": "walks run in total",
    "n_distance_queries": "clearance evaluations: walk steps plus the planner's own queries",
    "settings": "walk and planner settings used",
    "metadata": "free-form context: robot, scene, distance backend, command line",
}


@dataclass(frozen=True)
class PlanResult:
    """A planned path with its certificate and costs (see ``FIELD_DOCS`` for every field)."""

    status: str
    reason: str
    waypoints: NDArray[np.float64]
    safe_radii: NDArray[np.float64]
    gradients: NDArray[np.float64]
    gradient_se: NDArray[np.float64]
    direction_se: NDArray[np.float64]
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    goal_index: int
    timings: dict[str, float]
    n_walks: int
    n_distance_queries: int
    settings: dict[str, Any]
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == PlanStatus.REACHED

    @property
    def dim(self) -> int:
        return int(self.waypoints.shape[1])

    @property
    def segment_lengths(self) -> NDArray[np.float64]:
        """Length of each segment, shape (K,), [rad]."""
        return np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)

    @property
    def length(self) -> float:
        """Path length in joint space, [rad]."""
        return float(self.segment_lengths.sum())

    @property
    def certified(self) -> bool:
        """Every segment lies strictly inside the safe ball of the waypoint it starts from."""
        seg = self.segment_lengths
        return bool(np.all(seg < self.safe_radii[: seg.shape[0]]))

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "reason": self.reason,
            "length": self.length,
            "certified": self.certified,
            "waypoints": self.waypoints.tolist(),
            "safe_radii": self.safe_radii.tolist(),
            "gradients": self.gradients.tolist(),
            "gradient_se": self.gradient_se.tolist(),
            "direction_se": self.direction_se.tolist(),
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "goal_index": self.goal_index,
            "timings": dict(self.timings),
            "n_walks": self.n_walks,
            "n_distance_queries": self.n_distance_queries,
            "settings": self.settings,
            "metadata": self.metadata,
            "fields": FIELD_DOCS,
        }

    def to_json(self, path: str | Path) -> Path:
        """Write the result as JSON; returns the path written."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=1, default=_jsonable))
        return path

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PlanResult:
        try:
            n = len(data["start"])
            return cls(
                status=str(data["status"]),
                reason=str(data["reason"]),
                waypoints=np.asarray(data["waypoints"], dtype=float).reshape(-1, n),
                safe_radii=np.asarray(data["safe_radii"], dtype=float),
                gradients=np.asarray(data["gradients"], dtype=float).reshape(-1, n),
                gradient_se=np.asarray(data["gradient_se"], dtype=float).reshape(-1, n),
                direction_se=np.asarray(data["direction_se"], dtype=float),
                start=np.asarray(data["start"], dtype=float),
                goal=np.asarray(data["goal"], dtype=float).reshape(-1, n),
                goal_index=int(data["goal_index"]),
                timings=dict(data["timings"]),
                n_walks=int(data["n_walks"]),
                n_distance_queries=int(data["n_distance_queries"]),
                settings=dict(data["settings"]),
                metadata=dict(data.get("metadata", {})),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"not a wosmanip path: {exc.__class__.__name__}: {exc}", name="path", value=None
            ) from exc

    @classmethod
    def from_json(cls, path: str | Path) -> PlanResult:
        """Read a path.json written by ``to_json``."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except OSError as exc:
            raise InvalidInputError(
                f"cannot read {path}: {exc.strerror}", name="path", value=str(path)
            ) from exc
        except json.JSONDecodeError as exc:
            raise InvalidInputError(
                f"{path} is not valid JSON: {exc}", name="path", value=str(path)
            ) from exc
        if not isinstance(data, dict):
            raise InvalidInputError(
                f"{path} does not hold a JSON object", name="path", value=str(path)
            )
        try:
            return cls.from_dict(data)
        except InvalidInputError as exc:
            raise InvalidInputError(f"{path}: {exc}", name="path", value=str(path)) from exc


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"cannot serialize {type(obj).__name__}")
