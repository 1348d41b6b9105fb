"""IK-based C-space distance for the planar RR arm and a point obstacle (paper, "IK-based Distance
Function").

The configurations in collision with a point obstacle p (|p| = r, polar angle θ_p) form curves in
C-space, given in closed form by the RR inverse kinematics:

- link 2 through p at arc length s ∈ [0, l2] from joint 2: |p|² = l1² + s² + 2 l1 s cos q2, so
  q2 = ±acos((r² - l1² - s²) / (2 l1 s)), q1 = θ_p - atan2(s sin q2, l1 + s cos q2), for s in
  [|r - l1|, min(r + l1, l2)]; the two elbow branches meet where q2 = 0 (s = |r - l1|);
- link 1 through p (only if r ≤ l1): q1 = θ_p, any q2.

The curves are clipped to the joint box (and shifted by 2π in q1 where that brings them in): parts
outside the box are never closer to a configuration inside it than the nearest box face, so with
absorbing faces they do not change the safe radius. For the paper's set-up (unit links,
p = (0, 1.3), q2 ∈ [0, π]) only link 2 can hit and the curve runs from (q1, q2) = (π/2, 0)
(s = 0.3, arm straight) to (0.7076, 1.7264) (s = 1, the tip touches).

``IKPointsDomain`` replaces the curve by N nearly equidistant points (equal C-space arc length) and
returns the distance to the nearest one, as the paper does. That overestimates the distance to the
curve by at most half the arc spacing h; ``conservative=True`` subtracts h/2 to make it a certified
lower bound. The module needs numpy only (no Pinocchio), except ``IKPointsDomain.from_robot``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import as_point, positive, positive_int
from ..errors import InvalidInputError
from .base import CompiledDistance, batched, distance_function

if TYPE_CHECKING:
    from ..robot.model import Robot
    from ..scene.scene import Scene

__all__ = ["RR_LOWER", "RR_UPPER", "IKPointsDomain", "rr_collision_curve", "rr_collision_pieces"]

#: Joint limits of robots/rr.urdf [rad]; the lower bounds are our reconstruction (see the URDF).
RR_LOWER = (-0.5 * np.pi, 0.0)
RR_UPPER = (1.5 * np.pi, np.pi)

_GRID = 4001  # samples per curve to locate the box crossings
_FINE = 20001  # samples per piece for the arc-length table
_BISECT = 60  # bisection steps for a box crossing (resolves τ to 2^-60)


@distance_function
def _point_set_distance(x, data):
    # data = [n_points, dim, margin, p_0 (dim), p_1 (dim), ...]
    n = int(data[0])
    dim = int(data[1])
    best = np.inf
    for i in range(n):
        b = 3 + i * dim
        d2 = 0.0
        for a in range(dim):
            diff = x[a] - data[b + a]
            d2 += diff * diff
        if d2 < best:
            best = d2
    return np.sqrt(best) - data[2]


@distance_function
def _cell_list_distance(x, data):
    # data = [n_points, 2, margin, p_0 (2), ..., p_{n-1} (2), nx, ny, x0, y0, hx, hy,
    #         start (nx·ny + 1), candidate indices (m), their squared cell distances (m)]:
    # ``_cell_lists``. The same minimum as ``_point_set_distance``, bit for bit, over the cell's
    # candidates in order of their distance to the cell, up to the first that cannot beat the
    # best so far; outside the grid, over every point.
    n = int(data[0])
    g = 3 + 2 * n
    nx, ny = int(data[g]), int(data[g + 1])
    fx = (x[0] - data[g + 2]) / data[g + 4]
    fy = (x[1] - data[g + 3]) / data[g + 5]
    best = np.inf
    if 0.0 <= fx <= nx and 0.0 <= fy <= ny:
        c = min(int(fx), nx - 1) * ny + min(int(fy), ny - 1)
        starts = g + 6
        base = starts + nx * ny + 1
        m = int(data[starts + nx * ny])
        for k in range(int(data[starts + c]), int(data[starts + c + 1])):
            if data[base + m + k] >= best:
                break
            b = 3 + 2 * int(data[base + k])
            d0 = x[0] - data[b]
            d1 = x[1] - data[b + 1]
            d2 = d0 * d0 + d1 * d1
            if d2 < best:
                best = d2
        return np.sqrt(best) - data[2]
    return _point_set_distance(x, data)


def _cell_lists(
    points: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64], cells: int
) -> NDArray[np.float64]:
    """The grid part of ``_cell_list_distance``'s data: a cells × cells grid over the box and,
    per cell, every point that can be the nearest one to a query in the cell.

    With U the least distance from a point to the cell's farthest corner, the nearest point to
    any query in the cell is within U of it, so only points whose distance to the cell is at most
    U can be nearest. Cells are widened by a millionth of their size on each side, so a query
    rounded into a neighbouring cell is still covered.
    """
    h = (upper - lower) / cells
    pad = 1e-6 * h
    i = np.arange(cells)
    x0 = (lower[0] + i * h[0] - pad[0])[:, None].repeat(cells, 1).reshape(-1)
    y0 = (lower[1] + i * h[1] - pad[1])[None, :].repeat(cells, 0).reshape(-1)
    x1, y1 = x0 + h[0] + 2 * pad[0], y0 + h[1] + 2 * pad[1]
    px, py = points[None, :, 0], points[None, :, 1]
    near_x = np.maximum(np.maximum(x0[:, None] - px, px - x1[:, None]), 0.0)
    near_y = np.maximum(np.maximum(y0[:, None] - py, py - y1[:, None]), 0.0)
    far_x = np.maximum(np.abs(px - x0[:, None]), np.abs(px - x1[:, None]))
    far_y = np.maximum(np.abs(py - y0[:, None]), np.abs(py - y1[:, None]))
    reach = np.sqrt(far_x**2 + far_y**2).min(axis=1)
    near2 = near_x**2 + near_y**2
    candidate = np.sqrt(near2) <= reach[:, None] * (1 + 1e-9)
    counts = candidate.sum(axis=1)
    starts = np.concatenate([[0], np.cumsum(counts)])
    # Per cell, nearest to the cell first: the scan stops at the first candidate whose distance
    # to the cell (a bound below its distance to any query there) cannot beat the best so far.
    # The bound is shrunk by a relative 1e-9 so rounding never stops the scan too early.
    key = np.where(candidate, near2, np.inf)
    order = np.argsort(key, axis=1, kind="stable")
    keep = np.arange(points.shape[0])[None, :] < counts[:, None]
    indices = order[keep]
    bound2 = np.take_along_axis(near2, order, axis=1)[keep] * (1 - 1e-9)
    header = [cells, cells, lower[0], lower[1], h[0], h[1]]
    return np.concatenate([header, starts, indices, bound2]).astype(np.float64)


@dataclass(frozen=True)
class _Piece:
    """A part of a collision curve inside the box: curve(τ) for τ in [ta, tb]."""

    curve: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    ta: float
    tb: float

    def resample(self, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """n points equally spaced in arc length, endpoints included.

        Returns:
            (points (n, 2) [rad], arc length between consecutive points (n - 1,) [rad]). The points
            lie exactly on the curve; the arcs are measured on 64 sub-samples per step, so they are
            the spacing actually achieved rather than the target L / (n - 1).
        """
        tau = np.linspace(self.ta, self.tb, max(_FINE, 20 * n))
        pts = self.curve(tau)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        if n == 1 or arc[-1] == 0.0:
            return pts[:1].repeat(n, axis=0), np.zeros(n - 1)
        # Invert the arc-length table, then evaluate the exact curve: the points lie on the curve.
        knots = np.interp(np.linspace(0.0, arc[-1], n), arc, tau)
        sub = knots[:-1, None] + np.linspace(0.0, 1.0, 65)[None, :] * np.diff(knots)[:, None]
        fine = self.curve(sub.reshape(-1)).reshape(n - 1, 65, 2)
        steps = np.sum(np.linalg.norm(np.diff(fine, axis=1), axis=2), axis=1)
        return self.curve(knots), steps

    def length(self) -> float:
        pts = self.curve(np.linspace(self.ta, self.tb, _FINE))
        return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def _check_setup(obstacle: ArrayLike, lengths: ArrayLike, lower: ArrayLike, upper: ArrayLike):
    p = as_point(obstacle, "obstacle", 2)
    ls = as_point(lengths, "lengths", 2)
    for k in range(2):
        positive(ls[k], f"lengths[{k}]")
    lo = as_point(lower, "lower", 2)
    hi = as_point(upper, "upper", 2)
    if np.any(lo >= hi):
        raise InvalidInputError(
            f"need lower < upper, got {lo.tolist()} and {hi.tolist()}", name="lower", value=lower
        )
    r = float(np.hypot(*p))
    l1, l2 = float(ls[0]), float(ls[1])
    if r < 1e-9:
        raise InvalidInputError(
            "obstacle at the base: every configuration is in collision; move it off the origin",
            name="obstacle",
            value=obstacle,
        )
    if abs(r - l1) < 1e-9:
        raise InvalidInputError(
            f"obstacle at distance |p| = l1 = {l1} from the base is degenerate "
            "(joint 2 passes through it); move it off that circle",
            name="obstacle",
            value=obstacle,
        )
    if abs(r - l1) > l2:
        raise InvalidInputError(
            f"obstacle at distance {r} [m] is out of reach of link 2 "
            f"(reachable: |p| in [{max(l1 - l2, 0.0)}, {l1 + l2}] with l1 = "
            f"{l1}, l2 = {l2}); no configuration collides",
            name="obstacle",
            value=obstacle,
        )
    return p, l1, l2, lo, hi


def _link2_curve(p: NDArray[np.float64], l1: float, l2: float):
    """Both elbow branches as one curve of τ ∈ [-1, 1] (τ = 0: the q2 = 0 turning point)."""
    r2 = float(p @ p)
    r = np.sqrt(r2)
    theta = float(np.arctan2(p[1], p[0]))
    s_lo, s_hi = abs(r - l1), min(r + l1, l2)

    def curve(tau: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = np.asarray(tau, dtype=float)
        # s - s_lo ∝ τ² near τ = 0 undoes the sqrt singularity of acos at the turning point.
        s = s_lo + (s_hi - s_lo) * 0.5 * (1.0 - np.cos(np.pi * np.abs(tau)))
        c = np.clip((r2 - l1 * l1 - s * s) / (2.0 * l1 * s), -1.0, 1.0)
        q2 = np.where(tau < 0, -1.0, 1.0) * np.arccos(c)
        q1 = theta - np.arctan2(s * np.sin(q2), l1 + s * np.cos(q2))
        return np.column_stack([q1, q2])

    return curve


def _link1_curve(p: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]):
    theta = float(np.arctan2(p[1], p[0]))

    def curve(tau: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = np.asarray(tau, dtype=float)
        return np.column_stack([np.full(tau.shape, theta), lo[1] + tau * (hi[1] - lo[1])])

    return curve


def _shifted(curve, k: int):
    return lambda tau: curve(tau) + np.array([2.0 * np.pi * k, 0.0])


def _clip(curve, t0: float, t1: float, lo, hi) -> list[_Piece]:
    """The parts of curve([t0, t1]) inside the closed box, with bisected end points."""

    def inside(tau):
        q = curve(np.atleast_1d(tau))
        return np.all((q >= lo - 1e-12) & (q <= hi + 1e-12), axis=1)

    def crossing(a: float, b: float) -> float:  # inside(a) != inside(b); returns the inside end
        ia = bool(inside(a)[0])
        for _ in range(_BISECT):
            m = 0.5 * (a + b)
            if bool(inside(m)[0]) == ia:
                a = m
            else:
                b = m
        return a if ia else b

    tau = np.linspace(t0, t1, _GRID)
    mask = inside(tau)
    pieces = []
    k = 0
    while k < len(tau):
        if not mask[k]:
            k += 1
            continue
        start = k
        while k + 1 < len(tau) and mask[k + 1]:
            k += 1
        ta = tau[start] if start == 0 else crossing(tau[start - 1], tau[start])
        tb = tau[k] if k == len(tau) - 1 else crossing(tau[k + 1], tau[k])
        pieces.append(_Piece(curve, float(ta), float(tb)))
        k += 1
    return pieces


def _pieces(obstacle, lengths, lower, upper) -> list[_Piece]:
    p, l1, l2, lo, hi = _check_setup(obstacle, lengths, lower, upper)
    base = [(_link2_curve(p, l1, l2), -1.0, 1.0)]
    if np.hypot(*p) < l1:
        base.append((_link1_curve(p, lo, hi), 0.0, 1.0))
    # q1 of the raw curves lies in [θ_p - π, θ_p + π]; shifts by 2πk cover any finite box.
    kmax = int(np.ceil((max(abs(lo[0]), abs(hi[0])) + 2 * np.pi) / (2 * np.pi)))
    pieces = []
    for curve, t0, t1 in base:
        for k in range(-kmax, kmax + 1):
            pieces += _clip(_shifted(curve, k), t0, t1, lo, hi)
    if not pieces:
        raise InvalidInputError(
            f"no configuration inside the joint box [{lo.tolist()}, "
            f"{hi.tolist()}] collides with the obstacle {p.tolist()}",
            name="obstacle",
            value=obstacle,
        )
    return pieces


def _allocate(lengths: list[float], n: int) -> list[int]:
    """Split n points over pieces in proportion to their length, at least 2 each (1 if length 0)."""
    least = [1 if L == 0.0 else 2 for L in lengths]
    extra = n - sum(least)
    if extra < 0:
        raise InvalidInputError(
            f"n_points = {n} is too few for {len(lengths)} curve pieces "
            f"(need at least {sum(least)})",
            name="n_points",
            value=n,
        )
    total = sum(lengths)
    share = np.array([extra * L / total if total > 0 else 0.0 for L in lengths])
    counts = np.array(least) + np.floor(share).astype(int)
    # Largest remainders take the points that flooring left over.
    for j in np.argsort(np.floor(share) - share)[: n - int(counts.sum())]:
        counts[j] += 1
    return [int(c) for c in counts]


def _sampled(obstacle, n_points, lengths, lower, upper):
    """(point sets, largest arc spacing per piece) of the clipped curve."""
    n = positive_int(n_points, "n_points", minimum=1)
    pieces = _pieces(obstacle, lengths, lower, upper)
    arcs = [pc.length() for pc in pieces]
    counts = _allocate(arcs, n)
    out = [pc.resample(c) for pc, c in zip(pieces, counts, strict=True)]
    return [o[0] for o in out], [float(o[1].max()) if o[1].size else 0.0 for o in out]


def rr_collision_pieces(
    obstacle: ArrayLike = (0.0, 1.3),
    n_points: int = 20000,
    *,
    lengths: ArrayLike = (1.0, 1.0),
    lower: ArrayLike = RR_LOWER,
    upper: ArrayLike = RR_UPPER,
) -> list[NDArray[np.float64]]:
    """The RR collision curve inside the joint box, as equal-arc-length point sets per piece.

    Args:
        obstacle: (2,) point obstacle in the arm's plane [m].
        n_points: total number of points, split over the pieces by length.
        lengths: (2,) link lengths l1, l2 [m].
        lower, upper: (2,) joint box [rad].

    Returns:
        One (k_i, 2) array per connected piece [rad], endpoints included, points exactly on the
        curve and equally spaced in arc length along it.
    """
    return _sampled(obstacle, n_points, lengths, lower, upper)[0]


def rr_collision_curve(
    obstacle: ArrayLike = (0.0, 1.3),
    n_points: int = 20000,
    *,
    lengths: ArrayLike = (1.0, 1.0),
    lower: ArrayLike = RR_LOWER,
    upper: ArrayLike = RR_UPPER,
) -> NDArray[np.float64]:
    """``rr_collision_pieces`` stacked into one (n_points, 2) array [rad]."""
    return np.vstack(
        rr_collision_pieces(obstacle, n_points, lengths=lengths, lower=lower, upper=upper)
    )


@dataclass(frozen=True, eq=False)
class IKPointsDomain:
    """Distance to N nearly equidistant points of the RR arm's C-space collision curve.

    Attributes:
        obstacle: (2,) point obstacle [m].
        lengths: (2,) link lengths [m].
        lower, upper: (2,) joint box the curve is clipped to [rad].
        n_points: N.
        conservative: whether half the largest arc spacing is subtracted (certified bound).
        points: (N, 2) the collision points [rad].
        piece_sizes: number of points in each connected piece, in order.
        margin: subtracted from every distance [rad] (0 unless conservative).
        arc_step: largest arc-length spacing of consecutive points [rad].
        cells: grid cells per axis of the nearest-point search (0: a scan of every point).
    """

    obstacle: NDArray[np.float64]
    lengths: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    n_points: int
    conservative: bool
    points: NDArray[np.float64] = field(repr=False)
    piece_sizes: tuple[int, ...]
    margin: float
    arc_step: float
    cells: int
    compiled: CompiledDistance = field(repr=False, compare=False)

    def __init__(
        self,
        obstacle: ArrayLike = (0.0, 1.3),
        *,
        n_points: int = 200,
        lengths: ArrayLike = (1.0, 1.0),
        lower: ArrayLike = RR_LOWER,
        upper: ArrayLike = RR_UPPER,
        conservative: bool = False,
        cells: int = 64,
    ) -> None:
        """Build the point set.

        Args:
            obstacle: (2,) point obstacle in the arm's plane [m]; the paper uses (0, 1.3).
            n_points: N_col, the paper uses 200.
            lengths: (2,) link lengths [m].
            lower, upper: (2,) joint box [rad] (default: robots/rr.urdf's limits).
            conservative: subtract half the largest arc spacing so the clearance never exceeds
                the distance to the curve (the paper does not).
            cells: the nearest point is searched among the candidates of a cells × cells grid
                over the box (the same value as a scan of every point, over the cell's
                candidates only); 0 scans every point, as the paper does.
        """
        n = positive_int(n_points, "n_points", minimum=2)
        pieces, steps = _sampled(obstacle, n, lengths, lower, upper)
        pts = np.vstack(pieces)
        # Every curve point is within half an arc step of a sample. The sub-sampled polyline
        # underestimates each arc by ~(h/64)²κ²/24 relative, far below the 1e-6 added.
        margin = 0.5 * max(steps) * (1 + 1e-6) if conservative else 0.0
        values = {
            "obstacle": as_point(obstacle, "obstacle", 2),
            "lengths": as_point(lengths, "lengths", 2),
            "lower": as_point(lower, "lower", 2),
            "upper": as_point(upper, "upper", 2),
            "n_points": n,
            "conservative": bool(conservative),
            "points": pts,
            "piece_sizes": tuple(len(pc) for pc in pieces),
            "margin": margin,
            "arc_step": max(steps),
        }
        for key, v in values.items():
            if isinstance(v, np.ndarray):
                v.flags.writeable = False
            object.__setattr__(self, key, v)
        cells = positive_int(cells, "cells", minimum=0)
        object.__setattr__(self, "cells", cells)
        data = np.concatenate([[len(pts), 2, margin], pts.reshape(-1)])
        if cells:
            lo, hi = values["lower"], values["upper"]
            data = np.concatenate([data, _cell_lists(pts, lo, hi, cells)])
            compiled = CompiledDistance(_cell_list_distance, data)
        else:
            compiled = CompiledDistance(_point_set_distance, data)
        object.__setattr__(self, "compiled", compiled)

    @classmethod
    def from_robot(cls, robot: Robot, scene: Scene, **kwargs) -> IKPointsDomain:
        """The domain of a planar RR robot and a one-point scene (e.g. robots/rr.urdf and
        robots/rr_scene.yaml): link lengths from the model, box from the joint limits.

        Args:
            robot: a 2-joint robot whose chain is planar (``planar_chain``) with the end-effector
                frame at the tip of link 2.
            scene: exactly one sphere obstacle of radius 0 in the arm's plane.
            **kwargs: ``n_points``, ``conservative``.
        """
        point, lengths = _rr_setup(robot, scene)
        return cls(point, lengths=lengths, lower=robot.lower, upper=robot.upper, **kwargs)

    @staticmethod
    def applies(robot: Robot, scene: Scene) -> bool:
        """Whether ``from_robot`` can build the domain of ``robot`` in ``scene``."""
        try:
            _rr_setup(robot, scene)
        except InvalidInputError:
            return False
        return True

    @property
    def dim(self) -> int:
        return 2

    @property
    def lower_bound(self) -> bool:
        """True when ``conservative``: only then is the clearance a proven lower bound."""
        return self.conservative

    @property
    def spacing(self) -> NDArray[np.float64]:
        """Euclidean distances between consecutive points within each piece, (N - pieces,) [rad]."""
        out, start = [], 0
        for size in self.piece_sizes:
            pc = self.points[start : start + size]
            out.append(np.linalg.norm(np.diff(pc, axis=0), axis=1))
            start += size
        return np.concatenate(out)

    def collision_curve(self, n_points: int = 20000) -> NDArray[np.float64]:
        """A dense version of the same curve, (n_points, 2) [rad], for checks and plots."""
        return rr_collision_curve(
            self.obstacle, n_points, lengths=self.lengths, lower=self.lower, upper=self.upper
        )

    def clearance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distance to the nearest collision point minus ``margin``; (m, 2) -> (m,) [rad]."""
        return batched(self.compiled)(points)


def _rr_setup(robot: Robot, scene: Scene) -> tuple[tuple[float, float], tuple[float, float]]:
    """(point obstacle (x, y) [m], link lengths (l1, l2) [m]) of a planar RR arm in a one-point
    scene; raises ``InvalidInputError`` saying why it is not one."""
    from .lipschitz import planar_chain

    chain = planar_chain(robot) if robot.dim == 2 else None
    if chain is None or len(chain.parents) != 2 or robot.ee_frame is None:
        raise InvalidInputError(
            f"robot {robot.name!r} is not a planar RR arm with an end-effector frame",
            name="robot",
            value=robot.name,
        )
    l1 = float(np.linalg.norm(chain.offsets[1, :3]))
    tip = robot.model.frames[robot.frame_id(robot.ee_frame)].placement.translation
    l2 = float(np.linalg.norm(tip))
    obs = scene.obstacles
    if len(obs) != 1 or obs[0].type != "sphere" or obs[0].radius != 0.0:
        raise InvalidInputError(
            f"scene {scene.name!r}: the IK-points domain needs exactly one "
            "point obstacle (a sphere of radius 0)",
            name="scene",
            value=scene.name,
        )
    x, y, z = obs[0].position
    if abs(z) > 1e-12:
        raise InvalidInputError(
            f"scene {scene.name!r}: the point obstacle must lie in the "
            f"arm's plane z = 0, got z = {z}",
            name="scene",
            value=z,
        )
    return (float(x), float(y)), (l1, l2)
