"""A timed joint trajectory: samples of position, velocity and acceleration against time.

Plain data (numpy only), so ``PlanResult`` can hold one without importing a robot library.
``wosmanip.trajectory.timing`` makes them; ``wosmanip.trajectory.export`` writes them as MoveIt
YAML and CSV.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError

__all__ = ["Trajectory"]


@dataclass(frozen=True, kw_only=True)
class Trajectory:
    """Samples of a time law along a path.

    Every waypoint of the path is a sample (where the motion stops at a corner, or passes a
    waypoint between collinear segments), so linear interpolation of the samples stays on the
    piecewise-linear path.

    Attributes:
        joint_names: the n planning joints, in column order.
        times: (m,) sample times from the start, increasing, times[0] = 0 [s].
        positions: (m, n) joint positions [rad] (or [m], prismatic).
        velocities: (m, n) joint velocities [rad/s].
        accelerations: (m, n) joint accelerations [rad/s²] (of the piece that starts at the
            sample; the last sample takes the last piece's).
        velocity_limits: (n,) the limits the law obeys [rad/s].
        acceleration_limits: (n,) [rad/s²].
        waypoint_times: (K+1,) when the path passes each waypoint [s].
        method: the time law: "toppra" or "trapezoid".
        baseline_duration: duration of the trapezoidal baseline with the same limits [s], or None.
        info: how it was made: limit sources, scales, sample period, solver settings.
    """

    joint_names: tuple[str, ...]
    times: NDArray[np.float64]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    accelerations: NDArray[np.float64]
    velocity_limits: NDArray[np.float64]
    acceleration_limits: NDArray[np.float64]
    waypoint_times: NDArray[np.float64]
    method: str
    baseline_duration: float | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = tuple(str(j) for j in self.joint_names)
        n = len(names)
        times = np.asarray(self.times, dtype=float).reshape(-1)
        m = times.size
        arrays = {}
        for key in ("positions", "velocities", "accelerations"):
            arr = np.asarray(getattr(self, key), dtype=float)
            if arr.shape != (m, n):
                raise InvalidInputError(
                    f"trajectory {key} must have shape ({m}, {n}) (samples, joints), got "
                    f"{arr.shape}",
                    name=key,
                    value=None,
                )
            arrays[key] = arr
        for key in ("velocity_limits", "acceleration_limits"):
            arr = np.asarray(getattr(self, key), dtype=float).reshape(-1)
            if arr.shape != (n,):
                raise InvalidInputError(
                    f"trajectory {key} must have {n} entries, got {arr.size}", name=key, value=arr
                )
            arrays[key] = arr
        arrays["times"] = times
        arrays["waypoint_times"] = np.asarray(self.waypoint_times, dtype=float).reshape(-1)
        if m == 0 or times[0] != 0.0 or np.any(np.diff(times) <= 0):
            raise InvalidInputError(
                "trajectory times must start at 0 and increase strictly", name="times", value=None
            )
        if not all(np.all(np.isfinite(a)) for a in arrays.values()):
            raise InvalidInputError(
                "trajectory samples and limits must be finite", name="trajectory", value=None
            )
        object.__setattr__(self, "joint_names", names)
        for key, arr in arrays.items():
            arr.flags.writeable = False
            object.__setattr__(self, key, arr)

    @property
    def duration(self) -> float:
        """Time of the last sample [s]."""
        return float(self.times[-1])

    def limit_excess(self) -> tuple[float, float]:
        """Largest excess over the limits at any sample: (max |v| - v_max [rad/s],
        max |a| - a_max [rad/s²]); <= 0 when every limit holds."""
        dv = np.abs(self.velocities) - self.velocity_limits
        da = np.abs(self.accelerations) - self.acceleration_limits
        return float(dv.max()), float(da.max())

    def limit_usage(self) -> tuple[float, float]:
        """Largest fraction of the velocity and acceleration limits used at any sample."""
        v = np.abs(self.velocities) / self.velocity_limits
        a = np.abs(self.accelerations) / self.acceleration_limits
        return float(v.max()), float(a.max())

    def at(self, t: ArrayLike) -> NDArray[np.float64]:
        """Positions at times ``t`` (clipped to [0, duration]) by linear interpolation of the
        samples, which stays on the path (every waypoint is a sample).

        Args:
            t: (k,) or scalar times [s].

        Returns:
            (k, n) or (n,) positions.
        """
        tt = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        flat = np.atleast_1d(tt)
        out = np.stack(
            [
                np.interp(flat, self.times, self.positions[:, j])
                for j in range(len(self.joint_names))
            ],
            axis=-1,
        )
        return out[0] if tt.ndim == 0 else out

    @classmethod
    def concatenate(cls, parts: list[Trajectory]) -> Trajectory:
        """One trajectory that runs ``parts`` one after the other: each starts where and when
        the one before it stops (at rest, as a time law of a path does at its end), so their
        joint samples merge into one (the later one's, which carries its first acceleration).

        Raises:
            InvalidInputError: no parts, or parts of other joints or limits, or one that does
                not start where the one before it ends.
        """
        if not parts:
            raise InvalidInputError("nothing to concatenate", name="parts", value=None)
        first = parts[0]
        times, waypoint_times = first.times.copy(), first.waypoint_times.copy()
        rows = {k: getattr(first, k).copy() for k in ("positions", "velocities", "accelerations")}
        for k, part in enumerate(parts[1:], start=1):
            same = (part.joint_names == first.joint_names
                    and np.array_equal(part.velocity_limits, first.velocity_limits)
                    and np.array_equal(part.acceleration_limits, first.acceleration_limits))  # fmt: skip
            if not same:
                raise InvalidInputError(
                    f"trajectory {k} has other joints or limits than the first",
                    name="parts",
                    value=k,
                )
            gap = float(np.max(np.abs(part.positions[0] - rows["positions"][-1])))
            if gap > 1e-9:
                raise InvalidInputError(
                    f"trajectory {k} starts {gap:.3g} rad from where trajectory {k - 1} ends",
                    name="parts",
                    value=k,
                )
            offset = float(times[-1])
            for key in ("velocities", "accelerations"):
                rows[key][-1] = getattr(part, key)[0]
            for key in rows:
                rows[key] = np.concatenate([rows[key], getattr(part, key)[1:]])
            times = np.concatenate([times, part.times[1:] + offset])
            waypoint_times = np.concatenate([waypoint_times, part.waypoint_times[1:] + offset])
        base = [p.baseline_duration for p in parts]
        return cls(
            joint_names=first.joint_names,
            times=times,
            **rows,
            velocity_limits=first.velocity_limits,
            acceleration_limits=first.acceleration_limits,
            waypoint_times=waypoint_times,
            method=first.method,
            baseline_duration=None if None in base else float(sum(base)),
            info={**first.info, "parts": len(parts)},
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (finite floats only)."""
        return {
            "method": self.method,
            "duration": self.duration,
            "baseline_duration": self.baseline_duration,
            "joint_names": list(self.joint_names),
            "velocity_limits": self.velocity_limits.tolist(),
            "acceleration_limits": self.acceleration_limits.tolist(),
            "waypoint_times": self.waypoint_times.tolist(),
            "times": self.times.tolist(),
            "positions": self.positions.tolist(),
            "velocities": self.velocities.tolist(),
            "accelerations": self.accelerations.tolist(),
            "info": dict(self.info),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Trajectory:
        """Read ``to_dict``'s form.

        Raises:
            InvalidInputError: a missing field or inconsistent shapes.
        """
        try:
            return cls(
                joint_names=tuple(data["joint_names"]),
                times=data["times"],
                positions=np.asarray(data["positions"], dtype=float).reshape(
                    -1, len(data["joint_names"])
                ),
                velocities=np.asarray(data["velocities"], dtype=float).reshape(
                    -1, len(data["joint_names"])
                ),
                accelerations=np.asarray(data["accelerations"], dtype=float).reshape(
                    -1, len(data["joint_names"])
                ),
                velocity_limits=data["velocity_limits"],
                acceleration_limits=data["acceleration_limits"],
                waypoint_times=data["waypoint_times"],
                method=str(data["method"]),
                baseline_duration=(
                    None
                    if data.get("baseline_duration") is None
                    else float(data["baseline_duration"])
                ),
                info=dict(data.get("info") or {}),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"not a wosmanip trajectory: {exc.__class__.__name__}: {exc}",
                name="trajectory",
                value=None,
            ) from exc
