"""Time laws along a certified path: the same polyline, now with velocities and accelerations.

The path stays exactly what the planner certified: q(s) is the piecewise-linear interpolation
of the waypoints in joint-space arc length s, and only the law s(t) is chosen. Every sampled
position is a point of a certified segment (every waypoint is itself a sample), so the
certificate holds unchanged.

**Corners.** Where two segments meet at an angle the path direction q'(s) jumps from d_in to
d_out, and the joint velocity q'(s)·ṡ jumps by (d_out - d_in)·ṡ. A law that follows the
polyline exactly with bounded acceleration must stop there, unless the jump is negligible:
the law passes a corner at a path speed of at most ``corner_tolerance`` / max_j |d_out,j -
d_in,j|, so no joint velocity jumps by more than ``corner_tolerance`` (1e-6 rad/s by default;
an exactly collinear waypoint is passed at full speed, a real corner is a stop). Planner
paths hold long runs of nearly collinear short steps (escape chains near contact), which this
passes at speed.

**Segments.** On a segment with unit direction d, the box limits |q̇_j| <= v_j and
|q̈_j| <= a_j read ṡ <= V = min_j v_j/|d_j| and |s̈| <= A = min_j a_j/|d_j|.

**Methods.** ``method="toppra"`` (the default) solves the whole path as one TOPP-RA problem
(toppra 0.6, MIT): a grid that holds every waypoint, the joint acceleration limits along each
segment's own direction and the speed bounds (V and the corner caps) as toppra canonical
linear constraints, rest to rest. ``"trapezoid"`` is the *baseline* every trajectory also
reports (``Trajectory.baseline_duration``): a synchronized trapezoidal profile per segment
(every joint starts and stops together, straight in joint space), stopping at every waypoint,
with the same limits: L/V + V/A when L >= V²/A, else 2·sqrt(L/A). Why toppra: it is the
reference implementation of time-optimal path parameterization, it is maintained, and its
constraint interface takes more than box limits (joint torques through the robot's inverse
dynamics, velocity-dependent bounds) in the same call; the closed form is the oracle it is
tested against (on a straight line the two agree up to toppra's grid).

**Limits.** Velocity limits come from the URDF (``robot.model.velocityLimit``). URDFs carry
no acceleration limits, so they come from ``TimingSettings.acceleration_limits`` or the
per-robot default ``DEFAULT_ACCELERATION_LIMITS``. Both may be scaled down by MoveIt-style
factors in (0, 1]. The toppra law is taken from its grid (ṡ² linear in s between grid points:
a constant s̈ on each interval); if rounding leaves any piece over a limit, the law is slowed
uniformly (t -> f·t) by the smallest factor that restores every limit, recorded in
``info["time_scale"]``.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import positive, positive_int
from ..errors import InvalidInputError, WosmanipError
from .core import Trajectory

if TYPE_CHECKING:
    from ..planner.result import PlanResult
    from ..robot.model import Robot

__all__ = [
    "DEFAULT_ACCELERATION_LIMITS",
    "TIMING_METHODS",
    "TimingSettings",
    "joint_limits",
    "time_result",
    "time_waypoints",
    "trapezoid_duration",
]

log = logging.getLogger(__name__)

#: Per-robot default joint acceleration limits [rad/s²], in planning-joint order.
#: panda: the values of MoveIt's panda_moveit_config (config/joint_limits.yaml), a quarter of
#: the Franka datasheet's (15, 7.5, 10, 12.5, 15, 20, 20) rad/s².
#: rr: our planar test arm has no hardware; 2 rad/s² per joint (its URDF velocity limit,
#: 2 rad/s, reached in one second).
#: xarm7 and URDF files have no default: pass the limits.
DEFAULT_ACCELERATION_LIMITS: dict[str, tuple[float, ...]] = {
    "panda": (3.75, 1.875, 2.5, 3.125, 3.75, 5.0, 5.0),
    "rr": (2.0, 2.0),
}

#: Time laws: name -> what it is.
TIMING_METHODS = {
    "toppra": "TOPP-RA (toppra) on each straight run, rest to rest",
    "trapezoid": "the closed-form synchronized trapezoid on each straight run (the baseline)",
}


@dataclass(frozen=True, kw_only=True)
class TimingSettings:
    """How a path is timed.

    Attributes:
        method: "toppra" or "trapezoid" (``TIMING_METHODS``).
        velocity_limits: (n,) or one value for all joints [rad/s] in place of the URDF's;
            None: the URDF's.
        acceleration_limits: (n,) or one value [rad/s²]; None: the robot's default
            (``DEFAULT_ACCELERATION_LIMITS``).
        velocity_scale: factor in (0, 1] on the velocity limits (MoveIt's
            max_velocity_scaling_factor).
        acceleration_scale: factor in (0, 1] on the acceleration limits.
        dt: sample period [s] (every waypoint is a sample as well).
        grid: toppra grid intervals along the whole path (each segment gets at least two;
            a grid toppra fails on is retried about twice and four times finer).
        corner_tolerance: largest joint velocity jump allowed where the path turns [rad/s],
            > 0 (module docstring); 1e-12 stops wherever the direction changes beyond
            rounding.
    """

    method: str = "toppra"
    velocity_limits: tuple[float, ...] | None = None
    acceleration_limits: tuple[float, ...] | None = None
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    dt: float = 0.01
    grid: int = 1000
    corner_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        if self.method not in TIMING_METHODS:
            raise InvalidInputError(
                f"timing method must be one of {sorted(TIMING_METHODS)}, got {self.method!r}",
                name="method",
                value=self.method,
            )
        for name, unit in (("velocity_limits", "rad/s"), ("acceleration_limits", "rad/s²")):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _limit_values(value, name, unit))
        for name in ("velocity_scale", "acceleration_scale"):
            v = positive(getattr(self, name), name)
            if v > 1.0:
                raise InvalidInputError(
                    f"{name} must be in (0, 1], got {v!r}", name=name, value=getattr(self, name)
                )
        positive(self.dt, "dt")
        positive_int(self.grid, "grid", minimum=2)
        positive(self.corner_tolerance, "corner_tolerance")


def _limit_values(value: Any, name: str, unit: str) -> tuple[float, ...]:
    arr = np.atleast_1d(np.asarray(value, dtype=float)) if _numeric(value) else None
    if arr is None or arr.ndim != 1 or arr.size == 0:
        raise InvalidInputError(
            f"{name} must be one number or one per joint [{unit}], got {value!r}",
            name=name,
            value=value,
        )
    bad = np.flatnonzero(~(np.isfinite(arr) & (arr > 0)))
    if bad.size:
        j = int(bad[0])
        raise InvalidInputError(
            f"{name}[{j}] = {arr[j]:g} is not a valid limit: limits must be finite numbers "
            f"> 0 [{unit}]",
            name=name,
            value=value,
        )
    return tuple(float(x) for x in arr)


def _numeric(value: Any) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def joint_limits(
    robot: Robot, settings: TimingSettings | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], dict[str, str]]:
    """The velocity and acceleration limits of the planning joints, scaled.

    Args:
        robot: the robot.
        settings: limits, scales.

    Returns:
        velocity limits (n,) [rad/s], acceleration limits (n,) [rad/s²], and where each came
        from.

    Raises:
        InvalidInputError: a limit of the wrong length, a URDF without a velocity limit, or a
            robot without default acceleration limits when none are given.
    """
    settings = TimingSettings() if settings is None else settings
    n, names = robot.dim, list(robot.planning_joints)

    def sized(values: tuple[float, ...], what: str) -> NDArray[np.float64]:
        arr = np.asarray(values, dtype=float)
        if arr.size == 1:
            return np.full(n, float(arr[0]))
        if arr.size != n:
            raise InvalidInputError(
                f"{what} has {arr.size} values; robot {robot.name!r} has {n} planning joints "
                f"{names} (give one value for all or one per joint)",
                name=what,
                value=values,
            )
        return arr

    if settings.velocity_limits is not None:
        vel, vsrc = sized(settings.velocity_limits, "velocity_limits"), "given"
    else:
        vel, vsrc = np.array(robot.model.velocityLimit[robot.v_index], dtype=float), "URDF"
        bad = np.flatnonzero(~(np.isfinite(vel) & (vel > 0)))
        if bad.size:
            j = int(bad[0])
            raise InvalidInputError(
                f"the URDF of robot {robot.name!r} gives joint {names[j]!r} no usable velocity "
                f"limit ({vel[j]:g}); pass velocity limits [rad/s]",
                name="velocity_limits",
                value=vel[j],
            )
    if settings.acceleration_limits is not None:
        acc, asrc = sized(settings.acceleration_limits, "acceleration_limits"), "given"
    elif (
        robot.name in DEFAULT_ACCELERATION_LIMITS
        and len(DEFAULT_ACCELERATION_LIMITS[robot.name]) == n
    ):
        acc = np.array(DEFAULT_ACCELERATION_LIMITS[robot.name], dtype=float)
        asrc = f"default for {robot.name}"
    else:
        raise InvalidInputError(
            f"robot {robot.name!r} has no default acceleration limits (URDFs carry none; "
            f"defaults exist for {sorted(DEFAULT_ACCELERATION_LIMITS)}); pass acceleration "
            f"limits [rad/s²], one value or one per joint {names}",
            name="acceleration_limits",
            value=None,
        )
    sources = {
        "velocity_limits": vsrc,
        "acceleration_limits": asrc,
        "velocity_scale": f"{settings.velocity_scale:g}",
        "acceleration_scale": f"{settings.acceleration_scale:g}",
    }
    return vel * settings.velocity_scale, acc * settings.acceleration_scale, sources


# ------------------------------------------------------------------------------ the polyline
@dataclass(frozen=True)
class _Polyline:
    """The path by arc length: cumulative length of each waypoint, segment directions and the
    path-speed and path-acceleration bounds of each segment."""

    waypoints: NDArray[np.float64]  # (K+1, n)
    cum: NDArray[np.float64]  # (K+1,) arc length of each waypoint [rad]
    direction: NDArray[np.float64]  # (K, n) unit directions (zero rows for repeated points)
    speed: NDArray[np.float64]  # (K,) V of each segment [rad/s]
    accel: NDArray[np.float64]  # (K,) A of each segment [rad/s²]

    @classmethod
    def build(cls, w, vel, acc) -> _Polyline:
        seg = np.diff(w, axis=0)
        length = np.linalg.norm(seg, axis=1)
        moving = length > 0
        direction = np.zeros_like(seg)
        direction[moving] = seg[moving] / length[moving, None]
        d = np.abs(direction)
        with np.errstate(divide="ignore"):
            speed = np.min(np.where(d > 0, vel / np.where(d > 0, d, 1.0), np.inf), axis=1)
            accel = np.min(np.where(d > 0, acc / np.where(d > 0, d, 1.0), np.inf), axis=1)
        return cls(w, np.concatenate([[0.0], np.cumsum(length)]), direction, speed, accel)

    @property
    def moving(self) -> NDArray[np.intp]:
        """Indices of the segments of nonzero length."""
        return np.flatnonzero(np.diff(self.cum) > 0)

    def corner_caps(self, tolerance: float) -> NDArray[np.float64]:
        """Largest path speed at the end of each moving segment but the last [rad/s]: the
        turn to the next moving segment makes no joint velocity jump more than ``tolerance``."""
        mov = self.moving
        jump = np.max(np.abs(self.direction[mov[1:]] - self.direction[mov[:-1]]), axis=1)
        with np.errstate(divide="ignore"):
            return np.where(jump > 0, tolerance / np.where(jump > 0, jump, 1.0), np.inf)


def _trapezoid_pieces(length: float, v: float, a: float) -> list[tuple[float, float]]:
    """(duration [s], s̈ [rad/s²]) of the time-optimal rest-to-rest law on a line."""
    if length >= v * v / a:
        return [(v / a, a), ((length - v * v / a) / v, 0.0), (v / a, -a)]
    t = float(np.sqrt(length / a))
    return [(t, a), (t, -a)]


def trapezoid_duration(
    waypoints: ArrayLike, velocity_limits: ArrayLike, acceleration_limits: ArrayLike
) -> float:
    """Duration of the baseline: a synchronized trapezoid per segment, stopping at every
    waypoint, within the same limits (module docstring) [s].

    Args:
        waypoints: (K+1, n) the path [rad].
        velocity_limits: (n,) [rad/s].
        acceleration_limits: (n,) [rad/s²].
    """
    line = _Polyline.build(
        np.asarray(waypoints, float),
        np.asarray(velocity_limits, float),
        np.asarray(acceleration_limits, float),
    )
    return float(sum(_segment_duration(line, k) for k in line.moving))


def _segment_duration(line: _Polyline, k: int) -> float:
    pieces = _trapezoid_pieces(float(line.cum[k + 1] - line.cum[k]), line.speed[k], line.accel[k])
    return sum(t for t, _ in pieces)


def _baseline_pieces(line: _Polyline) -> list[tuple[int, float, float]]:
    out = []
    for k in line.moving:
        length = float(line.cum[k + 1] - line.cum[k])
        out += [(int(k), t, u) for t, u in _trapezoid_pieces(length, line.speed[k], line.accel[k])]
    return out


def _toppra_pieces(
    line: _Polyline, acc: NDArray[np.float64], settings: TimingSettings
) -> tuple[list[tuple[int, float, float]], int]:
    """(segment, duration, s̈) per grid interval of TOPP-RA's rest-to-rest law, and the grid
    size used.

    toppra's reachability passes are numerically fragile where many grid points are pinned at
    rest (a polyline with hundreds of corners); a grid it cannot solve is retried finer, twice.

    Raises:
        WosmanipError: toppra found no law on any of the grids.
    """
    sizes = (settings.grid, 2 * settings.grid + 1, 4 * settings.grid + 3)
    for size in sizes:
        pieces = _toppra_on_grid(line, acc, settings, size)
        if pieces is not None:
            return pieces, size
    raise WosmanipError(
        f"toppra found no time law along this path of {float(line.cum[-1]):.4g} rad on grids of "
        f"{list(sizes)} intervals (a numerical failure of its reachability passes); time it "
        "with method 'trapezoid', or a larger corner_tolerance"
    )


def _toppra_on_grid(
    line: _Polyline, acc: NDArray[np.float64], settings: TimingSettings, size: int
) -> list[tuple[int, float, float]] | None:
    """One TOPP-RA solve on a grid of about ``size`` intervals; None when toppra fails."""
    import toppra.algorithm

    mov = line.moving
    total = float(line.cum[-1])
    # Grid: every waypoint, and each moving segment split into at least two intervals (a
    # segment between two stops needs an interior point to move at all).
    grid, owner = [], []
    for k in mov:
        length = float(line.cum[k + 1] - line.cum[k])
        m = max(2, int(np.ceil(size * length / total)))
        grid.append(np.linspace(line.cum[k], line.cum[k + 1], m + 1)[:-1])
        owner.append(np.full(m, k))
    s = np.concatenate([*grid, [total]])
    seg = np.concatenate(owner)  # the segment of each interval
    # Path-speed bounds at the grid points: the segment's V inside it; at a waypoint between
    # two moving segments the smaller V and the corner cap; rest at both ends.
    xmax = np.empty(len(s))
    xmax[:-1] = line.speed[seg] ** 2
    starts = np.flatnonzero(np.r_[True, seg[1:] != seg[:-1]])
    caps = line.corner_caps(settings.corner_tolerance)
    for c, i in enumerate(starts[1:]):
        xmax[i] = min(line.speed[seg[i - 1]], line.speed[seg[i]], caps[c]) ** 2
    xmax[0] = xmax[-1] = 0.0
    speed_bounds, segment_acceleration = _constraint_classes()
    instance = toppra.algorithm.TOPPRA(
        [speed_bounds(xmax, acc.size), segment_acceleration(line.direction[seg], acc)],
        _PolylinePath(line, seg, s),
        gridpoints=s,
        solver_wrapper="seidel",
    )
    with np.errstate(invalid="ignore"):  # toppra takes sqrt of its NaNs when it fails
        _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        log.info("toppra failed on a grid of %d intervals", len(s) - 1)
        return None
    # Between grid points, ṡ² is linear in s (toppra's discretization): a constant s̈.
    x = np.minimum(np.maximum(np.asarray(sd, dtype=float), 0.0) ** 2, xmax)
    ds = np.diff(s)
    rate = np.sqrt(x)
    dur = 2.0 * ds / (rate[:-1] + rate[1:])
    u = np.diff(x) / (2.0 * ds)
    return [(int(k), float(t), float(a)) for k, t, a in zip(seg, dur, u, strict=True)]


@functools.cache
def _constraint_classes():
    """toppra constraint classes for a polyline, built on first use (importing toppra takes
    about two seconds: it loads matplotlib)."""
    from toppra.constraint import DiscretizationType, LinearConstraint

    class SpeedBounds(LinearConstraint):
        """0 <= ṡ² <= xmax[i] at grid point i."""

        def __init__(self, xmax: NDArray[np.float64], dof: int):
            super().__init__()
            self.xmax, self.dof = xmax, dof

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            xbound = np.stack([np.zeros(len(gridpoints)), self.xmax], axis=1)
            return None, None, None, None, None, None, xbound

    class SegmentAcceleration(LinearConstraint):
        """|d_i,j·s̈| <= a_j on grid interval i, d_i the direction of its segment.

        Collocation on the interval's own direction is exact for a polyline (q'' = 0 inside a
        segment); toppra's joint-acceleration constraint would read q'(s) at the grid point,
        which at a corner is one side's only."""

        def __init__(self, directions: NDArray[np.float64], acc: NDArray[np.float64]):
            super().__init__()
            self.directions, self.acc = directions, acc
            self.dof = directions.shape[1]
            self.identical = True
            self.set_discretization_type(DiscretizationType.Collocation)

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            n = self.dof
            a = np.vstack([self.directions, self.directions[-1:]])  # one row per grid point
            zeros = np.zeros_like(a)
            f = np.vstack([np.eye(n), -np.eye(n)])
            return a, zeros, zeros, f, np.concatenate([self.acc, self.acc]), None, None

    return SpeedBounds, SegmentAcceleration


class _PolylinePath:
    """The polyline for toppra (positions and derivatives by arc length, right-continuous)."""

    def __init__(self, line: _Polyline, seg: NDArray[np.intp], s: NDArray[np.float64]):
        self.line, self.seg, self.s = line, seg, s

    def _segment(self, ss: NDArray[np.float64]) -> NDArray[np.intp]:
        i = np.clip(np.searchsorted(self.s, ss, side="right") - 1, 0, len(self.seg) - 1)
        return self.seg[i]

    def __call__(self, s: Any, order: int = 0) -> NDArray[np.float64]:
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        k = self._segment(ss)
        d = self.line.direction[k]
        if order == 0:
            out = self.line.waypoints[k] + (ss - self.line.cum[k])[:, None] * d
        elif order == 1:
            out = d
        else:
            out = np.zeros_like(d)
        return out[0] if np.ndim(s) == 0 else out

    @property
    def dof(self) -> int:
        return int(self.line.waypoints.shape[1])

    @property
    def path_interval(self) -> NDArray[np.float64]:
        return np.array([0.0, float(self.line.cum[-1])])

    @property
    def duration(self) -> float:
        return float(self.line.cum[-1])

    def eval(self, s: Any) -> NDArray[np.float64]:
        return self(s, 0)

    def evald(self, s: Any) -> NDArray[np.float64]:
        return self(s, 1)

    def evaldd(self, s: Any) -> NDArray[np.float64]:
        return self(s, 2)


# ------------------------------------------------------------------------------- the sampler
#: Most samples of a trajectory (``time_waypoints``): about 170 MB for a 7-joint arm's positions,
#: velocities and accelerations. A Panda path at its URDF limits takes a few hundred at 0.01 s.
MAX_SAMPLES = 10**6


def time_waypoints(
    waypoints: ArrayLike,
    velocity_limits: ArrayLike,
    acceleration_limits: ArrayLike,
    *,
    settings: TimingSettings | None = None,
    joint_names: tuple[str, ...] | None = None,
    info: dict[str, Any] | None = None,
) -> Trajectory:
    """Time a piecewise-linear path within box limits (module docstring).

    Args:
        waypoints: (K+1, n) the path [rad].
        velocity_limits: (n,) [rad/s], > 0.
        acceleration_limits: (n,) [rad/s²], > 0.
        settings: the method, sample period, toppra grid and corner tolerance (its limits and
            scales are not used here: ``joint_limits`` applies them).
        joint_names: names of the n joints; None: q1..qn.
        info: extra context to record in ``Trajectory.info``.

    Returns:
        The trajectory, sampled every ``dt`` and at every waypoint.

    Raises:
        InvalidInputError: non-finite waypoints, limits of the wrong size or not > 0, or limits
            so small (or ``dt`` so short) that the trajectory would have more than
            ``MAX_SAMPLES`` samples.
        WosmanipError: toppra found no law (``_toppra_pieces``); the trapezoid always does.
    """
    settings = TimingSettings() if settings is None else settings
    t_start = time.perf_counter()
    w = np.asarray(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[0] < 1 or not np.all(np.isfinite(w)):
        raise InvalidInputError(
            f"waypoints must be a finite (K+1, n) array, got shape {w.shape}",
            name="waypoints",
            value=None,
        )
    n = w.shape[1]
    vel = np.asarray(_limit_values(velocity_limits, "velocity_limits", "rad/s"))
    acc = np.asarray(_limit_values(acceleration_limits, "acceleration_limits", "rad/s²"))
    for name, arr in (("velocity_limits", vel), ("acceleration_limits", acc)):
        if arr.size != n:
            raise InvalidInputError(
                f"{name} has {arr.size} values for a path of {n} joints", name=name, value=arr
            )
    names = tuple(joint_names) if joint_names is not None else tuple(f"q{j + 1}" for j in range(n))

    line = _Polyline.build(w, vel, acc)
    moves = len(line.moving) > 0
    grid_used = None
    if not moves:
        pieces = []
    elif settings.method == "toppra":
        pieces, grid_used = _toppra_pieces(line, acc, settings)
    else:
        pieces = _baseline_pieces(line)
    pieces = [p for p in pieces if p[1] > 0]
    law = _Law(line, pieces)
    scale = 1.0
    if settings.method == "toppra" and pieces:
        # Rounding in toppra's passes may leave a piece a hair over a limit: slow down by the
        # smallest uniform factor that restores them all (v/f and a/f² after t -> f·t).
        v_peak, a_peak = law.peaks()
        scale = max(1.0, float(np.max(v_peak / vel)), float(np.sqrt(np.max(a_peak / acc))))
        if scale > 1.0:
            law = _Law(line, [(k, t * scale, u / scale**2) for k, t, u in pieces])
    n_samples = law.total / settings.dt + len(w)
    if not n_samples <= MAX_SAMPLES:
        slow = np.flatnonzero(vel == vel.min())[0]
        raise InvalidInputError(
            f"velocity_limits (the smallest {vel.min():g} rad/s, joint {names[slow]}) and "
            f"acceleration limits (the smallest {acc.min():g} rad/s²) make the trajectory last "
            f"{law.total:.3g} s, {n_samples:.3g} samples every {settings.dt:g} s: more than "
            f"the limit of {MAX_SAMPLES:.0e} samples; raise the limits or the sample period",
            name="velocity_limits",
            value=float(vel.min()),
        )
    times = law.sample_times(settings.dt)
    q, dq, ddq = law.evaluate(times)
    traj_info = {
        "dt": settings.dt,
        "grid": grid_used,
        "corner_tolerance": settings.corner_tolerance,
        "time_scale": scale,
        "stops": _stops(line, settings),
        "max_corner_jump": law.corner_jump(),
        "seconds": time.perf_counter() - t_start,
        **(info or {}),
    }
    return Trajectory(
        joint_names=names,
        times=times,
        positions=q,
        velocities=dq,
        accelerations=ddq,
        velocity_limits=vel,
        acceleration_limits=acc,
        waypoint_times=law.waypoint_times(),
        method=settings.method,
        baseline_duration=trapezoid_duration(w, vel, acc),
        info=traj_info,
    )


def _stops(line: _Polyline, settings: TimingSettings) -> int:
    """Waypoints where the law (nearly) stops: every interior one for the baseline; for toppra
    the corners whose cap is below 1 % of the neighbouring segments' speed bounds."""
    mov = line.moving
    if len(mov) < 2:
        return 0
    if settings.method == "trapezoid":
        return len(mov) - 1
    bound = np.minimum(line.speed[mov[1:]], line.speed[mov[:-1]])
    return int(np.sum(line.corner_caps(settings.corner_tolerance) < 0.01 * bound))


class _Law:
    """A piecewise-constant path acceleration s̈ along a polyline, each piece inside one
    segment: (segment, duration [s], s̈ [rad/s²]) in time order."""

    def __init__(self, line: _Polyline, pieces: list[tuple[int, float, float]]):
        self.line = line
        self.seg = np.array([p[0] for p in pieces], dtype=np.intp)
        self.dur = np.array([p[1] for p in pieces], dtype=float)
        self.u = np.array([p[2] for p in pieces], dtype=float)
        self.t0 = np.concatenate([[0.0], np.cumsum(self.dur)])
        self.total = float(self.t0[-1])
        # Path speed at each piece boundary, and arc length from the segment's start at each
        # piece's start (a piece never crosses a waypoint).
        self.sd = np.concatenate([[0.0], np.cumsum(self.u * self.dur)])
        self.sd = np.maximum(self.sd, 0.0)
        gain = self.sd[:-1] * self.dur + 0.5 * self.u * self.dur**2
        self.s0 = np.zeros(len(pieces))
        for i in range(1, len(pieces)):
            if self.seg[i] == self.seg[i - 1]:
                self.s0[i] = self.s0[i - 1] + gain[i - 1]

    def peaks(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Largest |q̇_j| and |q̈_j| over the law (ṡ is monotone on each piece)."""
        d = np.abs(self.line.direction[self.seg])
        fastest = np.maximum(self.sd[:-1], self.sd[1:])
        return np.max(d * fastest[:, None], axis=0), np.max(d * np.abs(self.u)[:, None], axis=0)

    def corner_jump(self) -> float:
        """Largest joint velocity jump where the law crosses from one segment to the next
        [rad/s]."""
        change = np.flatnonzero(self.seg[1:] != self.seg[:-1]) + 1
        if not change.size:
            return 0.0
        turn = self.line.direction[self.seg[change]] - self.line.direction[self.seg[change - 1]]
        return float(np.max(np.abs(turn) * self.sd[change, None]))

    def sample_times(self, dt: float) -> NDArray[np.float64]:
        """Every ``dt`` and at every waypoint; grid times within 1 µs of a waypoint's are
        dropped (the waypoint is the sample there)."""
        must = np.unique(np.concatenate([self.waypoint_times(), [0.0, self.total]]))
        grid = np.arange(0.0, self.total, dt) if self.total > 0 else np.zeros(0)
        j = np.clip(np.searchsorted(must, grid), 1, max(len(must) - 1, 1))
        near = np.minimum(
            np.abs(grid - must[j - 1]), np.abs(must[np.minimum(j, len(must) - 1)] - grid)
        )
        return np.unique(np.concatenate([must, grid[near > 1e-6]]))

    def evaluate(self, times: NDArray[np.float64]):
        """Positions, velocities and accelerations (m, n) at ``times``: the piece that starts at
        a time holds it (right-continuous); the last time takes the last piece, at rest."""
        w, line = self.line.waypoints, self.line
        m, n = len(times), w.shape[1]
        if not len(self.dur):  # a path that does not move
            return np.repeat(w[-1:], m, axis=0), np.zeros((m, n)), np.zeros((m, n))
        i = np.clip(np.searchsorted(self.t0, times, side="right") - 1, 0, len(self.dur) - 1)
        tau = np.clip(times - self.t0[i], 0.0, self.dur[i])
        k = self.seg[i]
        length = line.cum[k + 1] - line.cum[k]
        s = np.clip(self.s0[i] + self.sd[i] * tau + 0.5 * self.u[i] * tau**2, 0.0, length)
        sd = np.maximum(self.sd[i] + self.u[i] * tau, 0.0)
        # Positions interpolate the two waypoints of the segment, so each waypoint is exact.
        frac = (s / length)[:, None]
        q = w[k] + frac * (w[k + 1] - w[k])
        q[frac[:, 0] >= 1.0] = w[k + 1][frac[:, 0] >= 1.0]
        dq = line.direction[k] * sd[:, None]
        ddq = line.direction[k] * self.u[i][:, None]
        end = times >= self.total
        q[end], dq[end] = w[-1], 0.0
        return q, dq, ddq

    def waypoint_times(self) -> NDArray[np.float64]:
        """When the law first reaches each waypoint [s]."""
        line = self.line
        out = np.zeros(len(line.waypoints))
        if not len(self.dur):
            return out
        # Waypoint k is reached when the first moving segment j >= k starts (repeated
        # waypoints share a time), or at the end of the law after the last moving segment.
        start_of = np.full(len(line.waypoints), self.total)
        for i in range(len(self.seg) - 1, -1, -1):
            start_of[self.seg[i]] = self.t0[i]
        nxt = self.total
        for k in range(len(line.waypoints) - 1, -1, -1):
            if k < len(line.direction) and np.diff(line.cum)[k] > 0:
                nxt = start_of[k]
            out[k] = nxt
        return out


def time_result(
    result: PlanResult, robot: Robot, settings: TimingSettings | None = None
) -> PlanResult:
    """The result with a trajectory along its path, within the robot's joint limits.

    Args:
        result: a plan of ``robot`` that reached its goal.
        robot: the robot (its planning joints name the columns; its URDF gives the velocity
            limits).
        settings: the timing settings.

    Raises:
        InvalidInputError: a plan that did not reach its goal, a joint-count mismatch, or bad
            limits (``joint_limits``).
    """
    settings = TimingSettings() if settings is None else settings
    if not result.success:
        raise InvalidInputError(
            f"only a path that reached its goal is timed; this one ended with status "
            f"{result.status.value!r}",
            name="result",
            value=result.status.value,
        )
    if result.dim != robot.dim:
        raise InvalidInputError(
            f"the path has {result.dim} joints but robot {robot.name!r} plans {robot.dim} "
            f"({list(robot.planning_joints)})",
            name="result",
            value=result.dim,
        )
    vel, acc, sources = joint_limits(robot, settings)
    traj = time_waypoints(
        result.waypoints,
        vel,
        acc,
        settings=settings,
        joint_names=robot.planning_joints,
        info={"limits": sources, "robot": robot.name},
    )
    log.info("timed %d waypoints: %.3f s (baseline %.3f s)", len(result.waypoints),
             traj.duration, traj.baseline_duration or 0.0)  # fmt: skip
    return dataclasses.replace(result, trajectory=traj)
