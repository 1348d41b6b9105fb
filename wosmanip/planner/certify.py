"""Certified straight segments: chains of overlapping safe balls, and certified shortcutting.

A segment a -> b is free when points a = x_0, x_1, ..., x_m = b along it have safe radii r_i with
|x_{i+1} - x_i| < r_i + r_{i+1}: every point of the segment is then within r_i of some x_i. The
chain is built by bisection: every gap that the two end balls do not cover gets its midpoint,
until none is left (certified), a point reads a radius <= 0 (refuted by the distance, which can
only mean "not provably free"), or the point budget runs out.

The radii come from a ``RadiusFunction``: the compiled distance, raised by an exact one where the
compiled one reads small (near contact), both lower bounds on the C-space distance. The joint box
is convex, so a segment with both ends inside stays inside; its chain points are clipped to the
box the two ends span, so rounding cannot put one a hair outside a limit.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..domains.base import CompiledDistance, entry_point
from ..errors import InvalidInputError
from ._chain import chain_compiled

#: ``chain_compiled`` without the dispatcher's per-call typing (its arguments are built below).
_CHAIN = entry_point(chain_compiled)

__all__ = ["RadiusFunction", "certified_chain", "shortcut"]


@dataclass
class RadiusFunction:
    """Certified safe radii [rad] of configurations: max(fast, exact where fast is small).

    Attributes:
        fast: batched lower bound, points (m, n) -> (m,) [rad].
        exact: lower bound at one point, q (n,) -> [rad], or None.
        exact_below: fast radius under which ``exact`` is asked, [rad].
        max_exact: exact queries allowed in all.
        compiled: ``fast`` as a ``CompiledDistance`` (``fast`` is its batched form), or None.
            Without ``exact``, ``certified_chain`` then bisects in one compiled call
            (``wosmanip.planner._chain``), with the same result.
        n_fast, n_exact: queries made so far.
    """

    fast: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    exact: Callable[[NDArray[np.float64]], float] | None = None
    exact_below: float = 5e-3
    max_exact: int = 2_000
    compiled: CompiledDistance | None = None
    n_fast: int = field(default=0)
    n_exact: int = field(default=0)

    def __call__(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        r = np.asarray(self.fast(pts), dtype=float).copy()
        self.n_fast += len(pts)
        if self.exact is not None:
            for i in np.flatnonzero(r < self.exact_below):
                if self.n_exact >= self.max_exact:
                    break
                self.n_exact += 1
                r[i] = max(r[i], float(self.exact(pts[i])))
        return r


def certified_chain(
    radius: RadiusFunction,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    r_a: float | None = None,
    r_b: float | None = None,
    *,
    max_points: int = 512,
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Points and radii certifying the segment a -> b, or None (module docstring).

    Args:
        radius: the radius function.
        a, b: segment ends, shape (n,) [rad].
        r_a, r_b: their radii if known (else computed).
        max_points: most points of the chain.

    Returns:
        (points (m, n) from a to b, radii (m,)), consecutive balls overlapping; None when the
        segment could not be certified.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ends = [r_a, r_b]
    missing = [i for i, r in enumerate(ends) if r is None]
    if missing:
        got = radius(np.array([(a, b)[i] for i in missing]))
        for i, r in zip(missing, got, strict=True):
            ends[i] = float(r)
    if not (ends[0] > 0 and ends[1] > 0):
        return None
    length = float(np.linalg.norm(b - a))
    if radius.compiled is not None and radius.exact is None:
        return _compiled_chain(radius, a, b, float(ends[0]), float(ends[1]), length, max_points)
    ts, rs = [0.0, 1.0], [float(ends[0]), float(ends[1])]
    while True:
        gaps = [i for i in range(len(ts) - 1) if (ts[i + 1] - ts[i]) * length >= rs[i] + rs[i + 1]]
        if not gaps:
            break
        if len(ts) + len(gaps) > max_points:
            return None
        mids = np.array([0.5 * (ts[i] + ts[i + 1]) for i in gaps])
        r_mid = radius(_on_segment(a, b, mids))
        if np.any(~(r_mid > 0)):
            return None
        for k, i in enumerate(reversed(gaps)):  # insert from the back: indices stay valid
            j = len(gaps) - 1 - k
            ts.insert(i + 1, float(mids[j]))
            rs.insert(i + 1, float(r_mid[j]))
    return _on_segment(a, b, np.array(ts)), np.array(rs)


def _compiled_chain(radius: RadiusFunction, a, b, r_a: float, r_b: float, length: float,
                    max_points: int) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:  # fmt: skip
    """``certified_chain``'s rounds in one compiled call (``radius.compiled``, no exact)."""
    compiled = radius.compiled
    # Fresh contiguous copies: the entry point takes exactly the declared (writeable) arrays.
    a, b = np.array(a, dtype=np.float64, order="C"), np.array(b, dtype=np.float64, order="C")
    if a.ndim != 1 or a.shape != b.shape:
        raise InvalidInputError(f"chain ends must be two points of one shape (n,), got "
                                f"{a.shape} and {b.shape}", name="a", value=a)  # fmt: skip
    points = np.empty((max(max_points, 2), a.shape[0]))
    radii = np.empty(max(max_points, 2))
    counts = np.zeros(1, dtype=np.int64)
    m = _CHAIN(compiled.pointer, compiled.data, a, b, float(r_a), float(r_b), float(length),
               int(max_points), points, radii, counts)  # fmt: skip
    radius.n_fast += int(counts[0])
    if m < 0:
        return None
    return points[:m].copy(), radii[:m].copy()


def _on_segment(a: NDArray[np.float64], b: NDArray[np.float64], t: NDArray[np.float64]):
    """Points a + t·(b - a), (m, n), held inside the box spanned by a and b.

    a + t·(b - a) can round one ulp past b's coordinate (or a's), which puts a point on a joint
    limit just outside the closed joint box; clipping moves it by at most that ulp, and t = 0
    and t = 1 give a and b exactly.
    """
    pts = a + t[:, None] * (b - a)
    pts = np.clip(pts, np.minimum(a, b), np.maximum(a, b))
    pts[t == 0.0] = a
    pts[t == 1.0] = b
    return pts


def shortcut(
    radius: RadiusFunction,
    waypoints: NDArray[np.float64],
    radii: NDArray[np.float64],
    *,
    attempts: int = 200,
    time_budget: float = 1.0,
    seed: int = 0,
    max_points: int = 256,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Certified random shortcutting of a certified path.

    Repeatedly picks two waypoints i < j and replaces the path between them by the straight
    segment when ``certified_chain`` certifies it, it is shorter, and no ball of its chain is
    smaller than the smallest ball of the piece it replaces: a shortcut never passes closer to
    the obstacles than the path did there (straight segments otherwise graze them). The result
    is certified whenever the input is: untouched pieces keep their balls, replaced ones are
    chains.

    Args:
        radius: the radius function.
        waypoints: (k, n) certified path [rad]; radii: (k,) its radii.
        attempts: shortcut tries.
        time_budget: wall-clock budget [s].
        seed: seed of the choice of pairs.
        max_points: chain budget per try.

    Returns:
        (waypoints, radii) of the shortened path, same ends.
    """
    rng = np.random.default_rng(seed)
    w, r = np.array(waypoints, dtype=float), np.array(radii, dtype=float)
    t0 = time.perf_counter()
    cum = None  # arc length at each waypoint, recomputed when a shortcut changes the path
    for _ in range(attempts):
        if len(w) < 3 or time.perf_counter() - t0 > time_budget:
            break
        # Pairs spread along the length, not along the index (chains are dense in places).
        if cum is None:
            cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
        s = np.sort(rng.uniform(0.0, cum[-1], size=2))
        i = int(np.searchsorted(cum, s[0], side="right") - 1)
        j = int(np.searchsorted(cum, s[1], side="left"))
        i, j = max(0, min(i, len(w) - 1)), max(0, min(j, len(w) - 1))
        if j - i < 2:
            continue
        direct = float(np.linalg.norm(w[j] - w[i]))
        if direct >= cum[j] - cum[i] - 1e-12:
            continue
        chain = certified_chain(radius, w[i], w[j], r[i], r[j], max_points=max_points)
        if chain is None:
            continue
        pts, rad = chain
        if np.min(rad) < np.min(r[i : j + 1]) - 1e-12:
            continue
        w = np.vstack([w[:i], pts, w[j + 1 :]])
        r = np.concatenate([r[:i], rad, r[j + 1 :]])
        cum = None
    return w, r
