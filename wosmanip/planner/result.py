"""The result of a plan: a certified path, why it ended, and what it cost."""

from __future__ import annotations

import enum
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..trajectory.core import Trajectory

__all__ = ["PlanMethod", "PlanResult", "PlanStatus", "strict_json", "write_atomic"]


class PlanStatus(str, enum.Enum):
    """Values of ``PlanResult.status`` (strings: ``status == "reached"`` holds)."""

    REACHED = "reached"  #: the goal entered a safe ball; the path ends exactly at the goal
    STALLED = "stalled"  #: the distance to the goal stopped improving over the stall window
    NO_GRADIENT = "no_gradient"  #: the gradient estimate stayed zero or non-finite after redraws
    MAX_STEPS = "max_steps"  #: the step (or tree node) budget ran out
    TIMEOUT = "timeout"  #: the time budget ran out
    INTERRUPTED = "interrupted"  #: stopped by Ctrl-C (SIGINT)

    def __str__(self) -> str:
        return self.value


class PlanMethod(str, enum.Enum):
    """How a path was found (``PlanResult.method``)."""

    ASCENT = "ascent"  #: gradient ascent on the WoS potential of the goal
    GUIDED_ASCENT = "guided_ascent"  #: WoS ascent through sub-goals on a certified guide
    TREE = "tree"  #: the certified ball-tree guide, where an ascent failed (a fallback)
    LIFT = "lift"  #: a held object lifted off its support, that contact allowed (wosmanip.lift)
    NONE = "none"  #: no path

    def __str__(self) -> str:
        return self.value


#: Documentation of every JSON field, written into path.json under "fields".
FIELD_DOCS: dict[str, str] = {
    "status": "why planning ended: " + ", ".join(s.value for s in PlanStatus),
    "method": "how the path was found: " + ", ".join(m.value for m in PlanMethod),
    "reason": "human-readable explanation of the status",
    "length": "path length in joint space, sum of segment lengths [rad]",
    "waypoints": "joint configurations q_0 = start, ..., q_K (= goal if reached), shape (K+1, n)",
    "safe_radii": "certified safe radius d(q_k) at each waypoint [rad], shape (K+1,)",
    "gradients": "WoS estimate of grad u at each waypoint but the last, shape (K, n) "
    "(zeros for segments that are not gradient steps)",
    "gradient_se": "standard error of each gradient component, shape (K, n)",
    "direction_se": "angular standard error of each step direction [rad], shape (K,)",
    "certified": "True when the path has at least one segment, the distance backend is a proven "
    "lower bound (metadata.lower_bound) and every segment q_k -> q_k+1 lies in the union of the safe balls of its two ends "
    "(|q_k+1 - q_k| < d(q_k) + d(q_k+1)) and every waypoint in the joint box",
    "start": "start configuration, shape (n,)",
    "goal": "goal configuration(s), shape (k, n)",
    "goal_index": "index of the goal reached (-1 if none)",
    "timings": "wall-clock seconds: total, estimating (walks) and per step mean",
    "n_walks": "walks run in total",
    "n_distance_queries": "clearance evaluations: walk steps plus the planner's own queries",
    "settings": "walk and planner settings used",
    "trajectory": "null, or a time law along the same waypoints (wosmanip time / plan --timing): "
    "times [s], positions [rad], velocities [rad/s], accelerations [rad/s^2] at every sample, "
    "the limits obeyed, the time of each waypoint and the trapezoidal baseline's duration",
    "metadata": "context: robot, scene, distance backend and whether it is a proven lower bound "
    "(lower_bound), goal region of a request's tolerances (goal_region), command line",
    "null": "a number that is not finite (an unlimited budget, an undefined value) is written "
    "as null: the file is strict JSON",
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
    method: PlanMethod = PlanMethod.ASCENT
    trajectory: Trajectory | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", PlanStatus(self.status))
        object.__setattr__(self, "method", PlanMethod(self.method))
        if self.trajectory is not None and self.trajectory.positions.shape[1] != self.dim:
            raise InvalidInputError(
                f"the trajectory has {self.trajectory.positions.shape[1]} joints, the path "
                f"{self.dim}",
                name="trajectory",
                value=None,
            )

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
    def lower_bound(self) -> bool:
        """Whether the path was planned with a distance that is a proven lower bound on the
        C-space distance (``metadata["lower_bound"]``; True when not recorded, except for the
        paper's approximate "ik" backend in files written before the flag existed)."""
        meta = self.metadata if isinstance(self.metadata, dict) else {}
        if "lower_bound" in meta:
            return bool(meta["lower_bound"])
        return meta.get("distance") != "ik"

    @property
    def certified(self) -> bool:
        """A proof that the path is collision-free: it has at least one segment, the distance is
        a proven lower bound (``lower_bound``) and the safe balls cover the path
        (``balls_cover``). A result of 0 segments (a failed, timed-out or empty plan) proves
        nothing: it is never certified (``uncertified_reason``)."""
        return self.uncertified_reason is None

    @property
    def uncertified_reason(self) -> str | None:
        """Why the result is not certified (one line), or None when it is."""
        if len(self.waypoints) < 2:
            return "the path has no segment (0 segments): nothing is certified"
        if not self.lower_bound:
            meta = self.metadata if isinstance(self.metadata, dict) else {}
            return f"approximate distance {meta.get('distance')!r}, not a proven bound"
        if not self.balls_cover:
            return "the stored safe radii do not cover every segment"
        return None

    @property
    def balls_cover(self) -> bool:
        """Every segment lies in the union of the safe balls of its two ends, and every waypoint
        lies in the joint box (when one was recorded).

        Two balls B(a, r_a), B(b, r_b) with |b - a| < r_a + r_b cover the segment between their
        centres; a step inside the ball it starts from is the special case |b - a| < r_a. This
        proves the path free only when the radii are lower bounds (``certified``).
        """
        seg = self.segment_lengths
        r = self.safe_radii
        if len(r) != len(self.waypoints) or np.any(np.isnan(r)):
            return False
        # A radius <= 0 (an end on a limit face, for a radius that counts the faces) covers
        # nothing: the other ball must then hold the whole segment.
        r = np.maximum(r, 0.0)
        if not np.all(seg < r[:-1] + r[1:]):
            return False
        box = self.settings.get("box") if isinstance(self.settings, dict) else None
        if box:
            lo, hi = np.asarray(box["lower"], float), np.asarray(box["upper"], float)
            if not np.all((self.waypoints >= lo) & (self.waypoints <= hi)):
                return False
        return True

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status.value,
            "method": self.method.value,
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
            "trajectory": None if self.trajectory is None else self.trajectory.to_dict(),
            "fields": FIELD_DOCS,
        }

    def to_json(self, path: str | Path) -> Path:
        """Write the result as strict JSON (non-finite numbers become null); returns the path.

        The file is written under a temporary name and renamed into place, so a reader never
        sees half a file and an interrupted write leaves the previous file or none.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps(strict_json(self.to_dict()), indent=1, allow_nan=False)
        write_atomic(path, text)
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
                method=str(data.get("method", PlanMethod.ASCENT.value)),
                trajectory=(
                    None
                    if data.get("trajectory") is None
                    else Trajectory.from_dict(data["trajectory"])
                ),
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


def strict_json(obj: Any) -> Any:
    """``obj`` with numpy values made plain and every non-finite float replaced by None, so that
    ``json.dumps(..., allow_nan=False)`` writes strict JSON (no NaN or Infinity)."""
    if isinstance(obj, dict):
        return {str(k): strict_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return strict_json(obj.tolist())
    if isinstance(obj, enum.Enum):
        return strict_json(obj.value)
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot serialize {type(obj).__name__} as JSON")


def write_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to a temporary file next to ``path`` and rename it onto ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
