"""Certified ball trees: a bidirectional RRT-Connect whose every edge lies in a safe ball.

Each node c of a tree carries a safe radius r(c): a lower bound on the C-space distance to
collision (obstacles and self pairs; the joint limits are kept by clipping instead). A tree grows
toward a target t from the node whose ball comes closest to it (least |t - c| - r(c)): the new
node is c + s·(t - c)/|t - c| with s = min(|t - c|, step_fraction·r(c)), projected onto the joint
box. The projection onto a convex set that holds c moves no point farther from c, so the new node
stays inside the ball of c and the edge c -> new is free; it is in the box because both ends are.
An EXTEND repeats that step toward the same target up to ``extend_steps`` times, as
RRT-Connect's range carries one edge far: the first step leaves from the node whose ball comes
closest, each next one from the node just added. The other tree then CONNECTs greedily toward
the last node added, in the same way: from its node whose ball comes closest, then on from each
node it adds. Stepping on from the new node saves a k-d search per step: on a Fetch bookshelf
problem with about 50,000 nodes per tree, a step (a search and a distance) took 37 µs with the
search and 21 µs without it. Two nodes a, b whose balls overlap (|a - b| < r(a) + r(b)) certify
the segment between them: each point of it is within r(a) of a or within r(b) of b. The trees
connect through such a pair.

So every path a tree returns is a chain of safe balls, each segment certified by the balls of its
two ends (``PlanResult.certified`` checks exactly that).

Radii come from a compiled distance (the sphere cover, ~1-2 µs), or from a Python point distance
(say the exact Coal distance over a Lipschitz constant, ~1-3 ms) that the compiled search calls
through an object-mode bridge (``_python_distance``): the same search, the same bits for the same
radii, only slower per query. Near a start or goal that is close to contact the compiled
distance reads tiny or ≤ 0 while the exact one reads a few mm. There the compiled search does not
add the node: it files it as a request (configuration, tree, parent) and goes on; between chunks
the Python driver asks the exact oracle (``ExactDistance``, ~1 ms) and adds each requested node
whose exact radius is large enough, under the parent it was grown from (it lies inside that
parent's ball). Both distances are lower bounds of the same C-space
distance, so their maximum is one too.

The search runs in compiled chunks of iterations; the Python driver checks the time budget and
Ctrl-C between chunks, so neither waits for more than one chunk.
"""
# numba-stamp: domains/base.py=4cdefd327b8a walk/_random.py=5b81ce100f2a

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import as_point, positive, positive_int
from ..domains.base import DISTANCE_SIGNATURE, CompiledDistance
from ..errors import InvalidInputError
from ..walk._random import next_uniform, stream_seed, uniform_direction

#: Python point distances the compiled search calls through ``_python_distance``: key -> q (n,)
#: -> radius [rad]. A registry rather than a closure, so that the bridge is compiled (and cached
#: on disk) once for every function: its data carries the key.
_PYTHON_DISTANCES: dict[int, Callable[[NDArray[np.float64]], float]] = {}


def _call_python_distance(key: int, x: NDArray[np.float64]) -> float:
    return float(_PYTHON_DISTANCES[key](x))


@numba.njit(DISTANCE_SIGNATURE, cache=True)
def _python_distance(x, data):
    # Object mode takes the GIL around the one Python call; an exception (Ctrl-C included)
    # propagates out of the compiled search to the driver.
    with numba.objmode(r="float64"):
        r = _call_python_distance(int(data[0]), x)
    return r


__all__ = ["TreeResult", "TreeSettings", "grow_trees"]

#: Search outcomes.
SEARCHING, CONNECTED, FULL, PENDING = 0, 1, 2, 3

#: Exact-radius requests the compiled search may file before it returns to the driver.
_MAX_PENDING = 16


@dataclass(frozen=True, kw_only=True)
class TreeSettings:
    """Settings of the certified ball-tree search.

    Attributes:
        max_nodes: nodes per tree; a full tree stops growing, and the search ends with status
            "max_nodes" when both are full.
        step_fraction: largest step as a fraction of the parent's safe radius, in (0, 1).
        min_radius: a node with a smaller safe radius is not added, [rad].
        goal_bias: probability of growing toward the other tree's root instead of a uniform
            sample.
        local_bias: probability of growing toward a point near a random node of the growing
            tree (within ``local_reach`` of its safe radii) instead of a uniform sample.
        local_reach: how far local targets lie, in safe radii of their node.
        connect_steps: greedy steps of the other tree toward a new node (RRT-Connect's CONNECT).
        extend_steps: greedy steps of the growing tree toward its target (1: RRT's one EXTEND
            step of a ball). Balls a few milliradians wide near a robot's own body (a Fetch's
            tucked arm, a UR5 in a cage) make one step a tiny advance, and a tree of such steps
            fills its pocket instead of leaving it; more steps carry a branch as far as a long
            RRT-Connect edge would, each step inside the ball of the one before. With 50
            instead of 1, at 10 s on the dev subsets side by side: Fetch 41/67 instead of
            25/67, UR5 58/70 instead of 48/70 (cage 10/10 instead of 0/10); the Panda's 63 are
            unchanged.
        exact_below: compiled radius below which the exact oracle is asked, [rad]. Near a
            goal inside a cage the compiled radius reads about half the exact one; asking below
            0.005 rad (not 0.002) solved 7 of 8 cage plans in 40 s, against 5 of 8.
        exact_near: the oracle is asked only within this distance of the node's own root, where
            near-contact starts and goals need it, [rad].
        max_exact: exact queries per search.
        chunk: iterations per compiled call (the budget and Ctrl-C are checked between calls),
            divided by ``extend_steps``.
    """

    max_nodes: int = 200_000
    step_fraction: float = 0.9
    min_radius: float = 1e-3
    goal_bias: float = 0.05
    local_bias: float = 0.3
    local_reach: float = 4.0
    connect_steps: int = 200
    extend_steps: int = 50
    exact_below: float = 5e-3
    exact_near: float = 1.0
    max_exact: int = 10_000
    chunk: int = 2_000

    def __post_init__(self) -> None:
        positive_int(self.max_nodes, "max_nodes", minimum=2)
        if not 0.0 < self.step_fraction < 1.0:
            raise InvalidInputError(
                f"step_fraction must lie in (0, 1), got {self.step_fraction!r}",
                name="step_fraction",
                value=self.step_fraction,
            )
        positive(self.min_radius, "min_radius")
        if not (0.0 <= self.goal_bias and 0.0 <= self.local_bias
                and self.goal_bias + self.local_bias <= 1.0):  # fmt: skip
            raise InvalidInputError(
                f"goal_bias and local_bias must be >= 0 with a sum <= 1, got {self.goal_bias!r} "
                f"and {self.local_bias!r}",
                name="goal_bias",
                value=self.goal_bias,
            )
        positive(self.local_reach, "local_reach")
        positive_int(self.connect_steps, "connect_steps")
        positive_int(self.extend_steps, "extend_steps")
        positive(self.exact_below, "exact_below", allow_zero=True)
        positive(self.exact_near, "exact_near", allow_zero=True)
        positive_int(self.max_exact, "max_exact", minimum=0)
        positive_int(self.chunk, "chunk")


@dataclass(frozen=True)
class TreeResult:
    """What a ball-tree search found.

    Attributes:
        status: "reached" (the trees connected), "timeout", "max_nodes" or "interrupted".
        path: waypoints from start to goal, shape (k, n), [rad]; empty (0, n) unless reached.
        radii: safe radius of each waypoint, shape (k,), [rad].
        nodes: nodes grown in the start and the goal tree.
        fast_queries: compiled distance queries.
        exact_queries: exact oracle queries.
        iterations: search iterations.
        seconds: wall-clock time of the search.
    """

    status: str
    path: NDArray[np.float64]
    radii: NDArray[np.float64]
    nodes: tuple[int, int]
    fast_queries: int
    exact_queries: int
    iterations: int
    seconds: float

    @property
    def success(self) -> bool:
        return self.status == "reached"


# ----------------------------------------------------------------------------- compiled core
#: Nodes per KD-tree leaf, and the heap nodes allotted per tree node.
_LEAF = 16


@numba.njit(cache=True)
def _kd_build(nodes, radii, size, perm, meta, box, rmax):
    """A balanced KD-tree (heap layout, median splits on the widest axis) over nodes[:size].

    meta[h] = [start, end, split axis or -1 for a leaf] over ``perm``; box[h] = the node's
    bounding box of centres; rmax[h] = the largest radius below it.
    """
    n = nodes.shape[1]
    cap_h = meta.shape[0]
    for i in range(size):
        perm[i] = i
    hs = np.empty(128, dtype=np.int64)
    ss = np.empty(128, dtype=np.int64)
    es = np.empty(128, dtype=np.int64)
    top = 0
    hs[0], ss[0], es[0] = 0, 0, size
    top = 1
    while top > 0:
        top -= 1
        h, s0, e0 = hs[top], ss[top], es[top]
        meta[h, 0], meta[h, 1] = s0, e0
        r = 0.0
        for k in range(n):
            box[h, 0, k] = np.inf
            box[h, 1, k] = -np.inf
        for i in range(s0, e0):
            j = perm[i]
            r = max(r, radii[j])
            for k in range(n):
                box[h, 0, k] = min(box[h, 0, k], nodes[j, k])
                box[h, 1, k] = max(box[h, 1, k], nodes[j, k])
        rmax[h] = r
        if e0 - s0 <= _LEAF or 2 * h + 2 >= cap_h:
            meta[h, 2] = -1
            continue
        axis, width = 0, -1.0
        for k in range(n):
            if box[h, 1, k] - box[h, 0, k] > width:
                axis, width = k, box[h, 1, k] - box[h, 0, k]
        idx = perm[s0:e0].copy()
        order = np.argsort(nodes[idx, axis])
        for i in range(e0 - s0):
            perm[s0 + i] = idx[order[i]]
        meta[h, 2] = axis
        mid = (s0 + e0) // 2
        hs[top], ss[top], es[top] = 2 * h + 1, s0, mid
        hs[top + 1], ss[top + 1], es[top + 1] = 2 * h + 2, mid, e0
        top += 2


@numba.njit(cache=True)
def _kd_nearest(nodes, radii, size, built, perm, meta, box, rmax, target):
    """``_nearest`` through the KD-tree over nodes[:built], plus a scan of nodes[built:size].

    A subtree whose box is at distance D from the target holds no node with |t - c| - r below
    D - rmax: such subtrees are skipped, so the result is the exact minimiser.
    """
    n = target.shape[0]
    best, best_i = np.inf, -1
    for i in range(built, size):
        d2 = 0.0
        for k in range(n):
            diff = target[k] - nodes[i, k]
            d2 += diff * diff
        v = np.sqrt(d2) - radii[i]
        if v < best:
            best, best_i = v, i
    if built == 0:
        return best_i
    stack = np.empty(128, dtype=np.int64)
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        h = stack[top]
        d2 = 0.0
        for k in range(n):
            if target[k] < box[h, 0, k]:
                diff = box[h, 0, k] - target[k]
                d2 += diff * diff
            elif target[k] > box[h, 1, k]:
                diff = target[k] - box[h, 1, k]
                d2 += diff * diff
        if np.sqrt(d2) - rmax[h] >= best:
            continue
        axis = meta[h, 2]
        if axis < 0:
            for i in range(meta[h, 0], meta[h, 1]):
                j = perm[i]
                d2 = 0.0
                for k in range(n):
                    diff = target[k] - nodes[j, k]
                    d2 += diff * diff
                v = np.sqrt(d2) - radii[j]
                if v < best:
                    best, best_i = v, j
            continue
        # The child holding the target's side of the split is searched first (pushed last).
        left, right = 2 * h + 1, 2 * h + 2
        split = nodes[perm[meta[right, 0]], axis] if meta[right, 1] > meta[right, 0] else 0.0
        if target[axis] < split:
            stack[top], stack[top + 1] = right, left
        else:
            stack[top], stack[top + 1] = left, right
        top += 2
    return best_i


@numba.njit(cache=True)
def _kd_refresh(t, nodes, radii, sizes, kd_perm, kd_meta, kd_box, kd_rmax, kd_built):
    """Rebuild tree t's KD-tree once its unindexed tail outgrows max(512, built/8)."""
    tail = sizes[t] - kd_built[t]
    if tail > max(512, kd_built[t] // 8):
        _kd_build(nodes[t], radii[t], sizes[t], kd_perm[t], kd_meta[t], kd_box[t], kd_rmax[t])
        kd_built[t] = sizes[t]


#: The packed ``TreeSettings`` the compiled search reads (``grow_trees`` packs them in this
#: order): index constants, which numba folds into the code, so a name costs nothing.
_S_STEP_FRACTION = 0
_S_MIN_RADIUS = 1
_S_GOAL_BIAS = 2
_S_CONNECT_STEPS = 3
_S_EXACT_BELOW = 4
_S_EXACT_NEAR = 5
_S_MAX_EXACT = 6
_S_LOCAL_BIAS = 7
_S_LOCAL_REACH = 8
_S_EXTEND_STEPS = 9
_N_SETTINGS = 10


@numba.njit(cache=True)
def _extend(dist_fn, dist_data, nodes, radii, parents, sizes, t, target, lo, hi, counters,
            settings, buf, pending, pending_meta, n_pending, kd_perm, kd_meta, kd_box,
            kd_rmax, kd_built, j):  # fmt: skip
    """Grow tree t one step toward target from node j (-1: the node whose ball comes closest);
    returns the new node's index or -1.

    A node whose compiled radius is below ``exact_below``, near its root, is filed as a request
    for the exact oracle (while slots and budget remain) instead of being added now.
    """
    n = target.shape[0]
    size = sizes[t]
    if size >= nodes.shape[1]:
        return -2
    if j < 0:
        _kd_refresh(t, nodes, radii, sizes, kd_perm, kd_meta, kd_box, kd_rmax, kd_built)
        j = _kd_nearest(nodes[t], radii[t], size, kd_built[t], kd_perm[t], kd_meta[t],
                        kd_box[t], kd_rmax[t], target)  # fmt: skip
    c = nodes[t, j]
    d2 = 0.0
    for k in range(n):
        diff = target[k] - c[k]
        d2 += diff * diff
    dist = np.sqrt(d2)
    if dist <= 0.0:
        return -1
    s = min(dist, settings[_S_STEP_FRACTION] * radii[t, j])
    for k in range(n):
        buf[k] = min(max(c[k] + s * (target[k] - c[k]) / dist, lo[k]), hi[k])
    r = dist_fn(buf, dist_data)
    counters[0] += 1
    if (
        r < settings[_S_EXACT_BELOW]
        and n_pending[0] < pending.shape[0]
        and counters[1] < settings[_S_MAX_EXACT]
    ):
        d2 = 0.0
        for k in range(n):
            diff = buf[k] - nodes[t, 0, k]
            d2 += diff * diff
        if d2 <= settings[_S_EXACT_NEAR] * settings[_S_EXACT_NEAR]:
            i = n_pending[0]
            for k in range(n):
                pending[i, k] = buf[k]
            pending_meta[i, 0] = t
            pending_meta[i, 1] = j
            n_pending[0] = i + 1
            counters[1] += 1
            return -1
    if not r >= settings[_S_MIN_RADIUS]:
        return -1
    for k in range(n):
        nodes[t, size, k] = buf[k]
    radii[t, size] = r
    parents[t, size] = j
    sizes[t] = size + 1
    return size


_F8 = numba.types.float64[::1]
_SEARCH_SIGNATURE = numba.types.int64(
    numba.types.FunctionType(DISTANCE_SIGNATURE),
    _F8,
    numba.types.float64[:, :, ::1],
    numba.types.float64[:, ::1],
    numba.types.int64[:, ::1],
    numba.types.int64[::1],
    _F8,
    _F8,
    numba.types.uint64[::1],
    _F8,
    _F8,
    numba.types.int64[::1],
    numba.types.int64,
    numba.types.float64[:, ::1],
    numba.types.int64[:, ::1],
    numba.types.int64[::1],
    numba.types.int64[:, ::1],
    numba.types.int64[:, :, ::1],
    numba.types.float64[:, :, :, ::1],
    numba.types.float64[:, ::1],
    numba.types.int64[::1],
)


# A fixed signature with the distance as a function pointer: compiled once, cached on disk, for
# every distance function (typed by dispatcher, each would be compiled into its own copy).
@numba.njit(_SEARCH_SIGNATURE, cache=True)
def _search(dist_fn, dist_data, nodes, radii, parents, sizes, lo, hi, rng, counters, settings,
            link, iterations, pending, pending_meta, n_pending, kd_perm, kd_meta, kd_box,
            kd_rmax, kd_built):  # fmt: skip
    """Run RRT-Connect iterations; returns SEARCHING, CONNECTED (``link`` = node pair), FULL, or
    PENDING when every request slot is filed.

    settings: [step_fraction, min_radius, goal_bias, connect_steps, exact_below, exact_near,
    max_exact, local_bias, local_reach, extend_steps]. counters: [fast queries, exact queries,
    iterations].
    """
    n = lo.shape[0]
    target = np.empty(n)
    buf = np.empty(n)
    state = rng[0]
    for _ in range(iterations):
        counters[2] += 1
        # Mostly balanced: the smaller tree grows three times in four, so a tree stuck near its
        # root gets the attempts while the other still explores.
        state, u = next_uniform(state)
        small = 0 if sizes[0] <= sizes[1] else 1
        t = small if u < 0.75 else 1 - small
        cap = nodes.shape[1]
        if sizes[t] >= cap:  # a full tree stops growing; the other goes on until it is full too
            if sizes[1 - t] >= cap:
                rng[0] = state
                return FULL
            t = 1 - t
        o = 1 - t
        state, u = next_uniform(state)
        if u < settings[_S_GOAL_BIAS]:
            for k in range(n):
                target[k] = nodes[o, 0, k]
        elif u < settings[_S_GOAL_BIAS] + settings[_S_LOCAL_BIAS]:
            # Local: a point a few radii from a random node of the growing tree. In a pocket
            # (an arm under a table) almost every far target pulls into the walls; near ones
            # explore the pocket's free space.
            state, u = next_uniform(state)
            i = min(int(u * sizes[t]), sizes[t] - 1)
            state = uniform_direction(state, buf)
            state, u = next_uniform(state)
            reach = settings[_S_LOCAL_REACH] * radii[t, i] * u
            for k in range(n):
                target[k] = min(max(nodes[t, i, k] + reach * buf[k], lo[k]), hi[k])
        else:
            for k in range(n):
                state, u = next_uniform(state)
                target[k] = lo[k] + u * (hi[k] - lo[k])
        a = -1
        for _step in range(int(settings[_S_EXTEND_STEPS])):
            e = _extend(dist_fn, dist_data, nodes, radii, parents, sizes, t, target, lo, hi,
                        counters, settings, buf, pending, pending_meta, n_pending, kd_perm,
                        kd_meta, kd_box, kd_rmax, kd_built, a)  # fmt: skip
            if e < 0:
                break
            a = e
        if n_pending[0] >= pending.shape[0]:
            rng[0] = state
            return PENDING
        if a >= 0:
            # CONNECT: the other tree runs greedily toward the new node until their balls overlap.
            for k in range(n):
                target[k] = nodes[t, a, k]
            b = -1
            for _step in range(int(settings[_S_CONNECT_STEPS])):
                if b < 0:
                    _kd_refresh(o, nodes, radii, sizes, kd_perm, kd_meta, kd_box, kd_rmax,
                                kd_built)  # fmt: skip
                    b = _kd_nearest(nodes[o], radii[o], sizes[o], kd_built[o], kd_perm[o],
                                    kd_meta[o], kd_box[o], kd_rmax[o], target)  # fmt: skip
                d2 = 0.0
                for k in range(n):
                    diff = target[k] - nodes[o, b, k]
                    d2 += diff * diff
                if np.sqrt(d2) < radii[t, a] + radii[o, b]:
                    link[t] = a
                    link[o] = b
                    rng[0] = state
                    return CONNECTED
                b = _extend(dist_fn, dist_data, nodes, radii, parents, sizes, o, target, lo, hi,
                            counters, settings, buf, pending, pending_meta, n_pending, kd_perm,
                            kd_meta, kd_box, kd_rmax, kd_built, b)  # fmt: skip
                if b < 0:  # blocked, or tree o is full
                    break
    rng[0] = state
    return SEARCHING


# ---------------------------------------------------------------------------------- driver
def grow_trees(
    distance: CompiledDistance | Callable[[NDArray[np.float64]], float],
    start: ArrayLike,
    goal: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    *,
    start_radius: float,
    goal_radius: float,
    settings: TreeSettings | None = None,
    exact: Callable[[NDArray[np.float64]], float] | None = None,
    time_budget: float = 10.0,
    seed: int = 0,
    start_chains: Sequence[tuple[ArrayLike, ArrayLike]] = (),
    goal_chains: Sequence[tuple[ArrayLike, ArrayLike]] = (),
) -> TreeResult:
    """Connect start and goal by two certified ball trees.

    Args:
        distance: lower bound on the C-space distance to collision [rad]: a compiled one, or a
            Python function q (n,) -> float (a domain without a compiled distance, such as
            ``LipschitzDomain`` on a 7-joint arm; each query then costs its Python call).
        start, goal: configurations, shape (n,), inside the closed box [rad].
        lower, upper: the joint box, finite, shape (n,).
        start_radius, goal_radius: certified safe radii of the roots (> 0), e.g. the larger of
            the compiled and the exact distance, [rad].
        settings: search settings.
        exact: the exact oracle, q (n,) -> a lower bound on the C-space distance [rad]; None
            never asks.
        time_budget: wall-clock budget [s]; 0 (a plan whose budget is already spent) searches
            nothing and returns status "timeout".
        seed: seed of the sampler.
        start_chains, goal_chains: (nodes (k, n), radii (k,)) certified chains out of the root
            (``wosmanip.planner.escape``): nodes[0] is the root, each node inside the ball of
            the one before. Each joins its tree as a branch from the root.

    Returns:
        The result; ``status`` "reached" with a certified path, or why not.
    """
    settings = TreeSettings() if settings is None else settings
    lo, hi = as_point(lower, "lower"), as_point(upper, "upper", None)
    n = lo.shape[0]
    q0, q1 = as_point(start, "start", n), as_point(goal, "goal", n)
    if hi.shape != lo.shape or np.any(hi <= lo):
        raise InvalidInputError(
            f"the joint box needs finite lower < upper, got {lo.tolist()} and {hi.tolist()}",
            name="upper",
            value=upper,
        )
    for name, q in (("start", q0), ("goal", q1)):
        if np.any(q < lo) or np.any(q > hi):
            raise InvalidInputError(
                f"{name} = {q.tolist()} lies outside the joint box", name=name, value=q
            )
    r0, r1 = float(start_radius), float(goal_radius)
    for name, r in (("start_radius", r0), ("goal_radius", r1)):
        if not r > 0:
            raise InvalidInputError(
                f"{name} must be > 0 (a certified safe radius), got {r!r}", name=name, value=r
            )
    positive(time_budget, "time_budget", allow_zero=True, allow_inf=True)
    if isinstance(distance, CompiledDistance):
        return _grow(distance, q0, q1, lo, hi, r0, r1, settings, exact, time_budget, seed,
                     start_chains, goal_chains)  # fmt: skip
    if not callable(distance):
        raise InvalidInputError(
            f"distance must be a CompiledDistance or a function q -> float, got {distance!r}",
            name="distance",
            value=distance,
        )
    key = max(_PYTHON_DISTANCES, default=-1) + 1
    _PYTHON_DISTANCES[key] = distance
    try:
        bridge = CompiledDistance(_python_distance, np.array([float(key)]))
        return _grow(bridge, q0, q1, lo, hi, r0, r1, settings, exact, time_budget, seed,
                     start_chains, goal_chains)  # fmt: skip
    finally:
        del _PYTHON_DISTANCES[key]


def _grow(distance, q0, q1, lo, hi, r0, r1, settings, exact, time_budget, seed, start_chains,
          goal_chains) -> TreeResult:  # fmt: skip
    """``grow_trees`` on checked arguments and a compiled distance."""
    n = lo.shape[0]
    cap = settings.max_nodes
    nodes = np.zeros((2, cap, n))
    radii = np.zeros((2, cap))
    parents = np.full((2, cap), -1, dtype=np.int64)
    nodes[0, 0], nodes[1, 0] = q0, q1
    radii[0, 0], radii[1, 0] = r0, r1
    sizes = np.array([1, 1], dtype=np.int64)
    for t, chains in ((0, start_chains), (1, goal_chains)):
        for chain in chains:
            _add_branch(nodes, radii, parents, sizes, t, chain, lo, hi)
    link = np.array([-1, -1], dtype=np.int64)
    counters = np.zeros(3)
    rng = np.array([stream_seed(seed, 0)], dtype=np.uint64)
    packed = np.empty(_N_SETTINGS)
    packed[_S_STEP_FRACTION] = settings.step_fraction
    packed[_S_MIN_RADIUS] = settings.min_radius
    packed[_S_GOAL_BIAS] = settings.goal_bias
    packed[_S_CONNECT_STEPS] = settings.connect_steps
    packed[_S_EXACT_BELOW] = settings.exact_below if exact is not None else -np.inf
    packed[_S_EXACT_NEAR] = settings.exact_near
    packed[_S_MAX_EXACT] = settings.max_exact
    packed[_S_LOCAL_BIAS] = settings.local_bias
    packed[_S_LOCAL_REACH] = settings.local_reach
    packed[_S_EXTEND_STEPS] = settings.extend_steps

    n_heap = 4 * cap // _LEAF + 8
    kd_perm = np.zeros((2, cap), dtype=np.int64)
    kd_meta = np.zeros((2, n_heap, 3), dtype=np.int64)
    kd_box = np.zeros((2, n_heap, 2, n))
    kd_rmax = np.zeros((2, n_heap))
    kd_built = np.zeros(2, dtype=np.int64)
    pending = np.zeros((_MAX_PENDING, n))
    pending_meta = np.zeros((_MAX_PENDING, 2), dtype=np.int64)
    n_pending = np.zeros(1, dtype=np.int64)
    # An iteration extends by up to extend_steps balls: the chunk keeps its number of steps, so
    # the budget is still checked as often.
    iterations = max(1, settings.chunk // settings.extend_steps)
    t0 = time.perf_counter()
    status = "timeout"
    if np.linalg.norm(q1 - q0) < r0 + r1:
        status = "reached"
        link[:] = 0
    elif time_budget <= 0:
        pass  # the budget is spent: status "timeout", nothing searched
    else:
        try:
            while True:
                code = _search(distance.pointer, distance.data, nodes, radii, parents, sizes, lo,
                               hi, rng, counters, packed, link, iterations, pending,
                               pending_meta, n_pending, kd_perm, kd_meta, kd_box, kd_rmax,
                               kd_built)  # fmt: skip
                if code == CONNECTED:
                    status = "reached"
                    break
                if code == FULL:
                    status = "max_nodes"
                    break
                if n_pending[0] and exact is not None:
                    _answer(exact, distance, nodes, radii, parents, sizes, settings.min_radius,
                            pending[: n_pending[0]], pending_meta[: n_pending[0]])  # fmt: skip
                n_pending[0] = 0
                if time.perf_counter() - t0 > time_budget:
                    break
        except KeyboardInterrupt:
            status = "interrupted"
    seconds = time.perf_counter() - t0

    if status == "reached":
        path, path_radii = _trace(nodes, radii, parents, link)
    else:
        path, path_radii = np.zeros((0, n)), np.zeros(0)
    return TreeResult(
        status=status,
        path=path,
        radii=path_radii,
        nodes=(int(sizes[0]), int(sizes[1])),
        fast_queries=int(counters[0]),
        exact_queries=int(counters[1]),
        iterations=int(counters[2]),
        seconds=seconds,
    )


def _add_branch(nodes, radii, parents, sizes, t, chain, lo, hi) -> None:
    """Append a certified chain out of tree t's root as a branch (checked, then copied).

    Each edge must be certified as a path segment is: |q_{k+1} - q_k| < r_k + r_{k+1}.
    """
    n = nodes.shape[2]
    c_nodes = np.atleast_2d(np.asarray(chain[0], dtype=float))
    c_radii = np.asarray(chain[1], dtype=float).reshape(-1)
    ok = (
        c_nodes.shape[1:] == (n,)
        and len(c_nodes) == len(c_radii)
        and np.array_equal(c_nodes[0], nodes[t, 0])
        and np.all(c_radii > 0)
        and np.all(np.linalg.norm(np.diff(c_nodes, axis=0), axis=1) < c_radii[:-1] + c_radii[1:])
        and np.all((c_nodes >= lo) & (c_nodes <= hi))
    )
    if not ok:
        raise InvalidInputError(
            f"a {'start' if t == 0 else 'goal'} chain must start at its root, stay in the box "
            "and have every step certified by the safe balls of its two ends",
            name="chain",
            value=None,
        )
    prev = 0
    for q, r in zip(c_nodes[1:], c_radii[1:], strict=True):
        i = sizes[t]
        if i >= nodes.shape[1]:
            return
        nodes[t, i], radii[t, i], parents[t, i] = q, r, prev
        sizes[t], prev = i + 1, i


def _answer(exact, distance, nodes, radii, parents, sizes, min_radius, pending, meta) -> None:
    """Add each requested node whose radius, raised by the exact oracle, is large enough."""
    for q, (t, parent) in zip(pending, meta, strict=True):
        if sizes[t] >= nodes.shape[1]:
            continue
        r = max(float(distance.fn(q, distance.data)), float(exact(q)))
        if r >= min_radius:
            i = sizes[t]
            nodes[t, i], radii[t, i], parents[t, i] = q, r, parent
            sizes[t] = i + 1


def _trace(nodes, radii, parents, link) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Start root -> link node of tree 0, then link node of tree 1 -> goal root."""
    sides = []
    for t in (0, 1):
        chain, i = [], int(link[t])
        while i >= 0:
            chain.append(i)
            i = int(parents[t, i])
        sides.append(chain)
    order0 = sides[0][::-1]
    path = np.vstack([nodes[0, order0], nodes[1, sides[1]]])
    path_radii = np.concatenate([radii[0, order0], radii[1, sides[1]]])
    return path, path_radii
