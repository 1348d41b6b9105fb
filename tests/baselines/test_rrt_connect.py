"""The OMPL RRT-Connect baseline and the dense path re-check, on analytic toy problems.

The collision models are analytic signed distances in joint space (positive = free), so every
property can be checked exactly: which points are free, how deep a path cuts into an obstacle,
and which points OMPL queried. Tests that plan need OMPL (``pip install ompl``); the input checks
and the dense re-check do not.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from wosmanip.baselines import (
    BaselineStatus,
    DenseCheck,
    edge_min_clearance,
    ompl_version,
    rrt_connect,
)
from wosmanip.errors import InvalidInputError

needs_ompl = pytest.mark.skipif(
    ompl_version() is None, reason="OMPL's Python bindings are not installed (pip install ompl)"
)

RES = 0.05
LO2, HI2 = np.array([-1.0, -1.0]), np.array([1.0, 1.0])


def _box_sd(q, lo, hi):
    """Signed distance of points q (..., 2) to the axis-aligned box [lo, hi]."""
    q = np.asarray(q, dtype=float)
    d = np.maximum(lo - q, q - hi)
    outside = np.linalg.norm(np.maximum(d, 0.0), axis=-1)
    inside = np.minimum(np.max(d, axis=-1), 0.0)
    return outside + inside


def gap_wall(q):
    """Wall |x| <= 0.1 across the square with a gap |y| < 0.2: exact signed distance."""
    upper = _box_sd(q, np.array([-0.1, 0.2]), np.array([0.1, 5.0]))
    lower = _box_sd(q, np.array([-0.1, -5.0]), np.array([0.1, -0.2]))
    return np.minimum(upper, lower)


def thin_wall(q):
    """A full wall 0.01 <= x <= 0.03, thinner (0.02) than the 0.05 check resolution."""
    return np.abs(np.asarray(q, dtype=float)[..., 0] - 0.02) - 0.01


def full_wall(q):
    """A full wall |x| <= 0.1 (thicker than the resolution): no path from x < 0 to x > 0."""
    return np.abs(np.asarray(q, dtype=float)[..., 0]) - 0.1


def valid_from(sd):
    """is_valid from a signed distance; returns np.bool_ on purpose (see the bool test)."""
    return lambda q: sd(q) > 0


def _assert_waypoints_valid(result, sd):
    assert result.waypoints.shape[0] >= 2
    assert np.all(sd(result.waypoints) > 0), "a returned waypoint is in collision"


# --- 2-D: a wall with a gap -------------------------------------------------------------------


@needs_ompl
def test_gap_wall_path_reaches_goal_exactly_and_every_waypoint_and_dense_point_is_free():
    """The basic contract: a path from start to exactly the goal, and collision-free where checked.

    Dense re-check at the planner's own 0.05 rad resolution (different points than OMPL's) finds
    no collision on this seed; the corner-clipping test below covers what finer checks find.
    """
    start, goal = np.array([-0.6, 0.5]), np.array([0.6, -0.5])
    r = rrt_connect(valid_from(gap_wall), LO2, HI2, start, goal, time_budget=2.0, seed=0)
    assert r.status == BaselineStatus.REACHED, r.reason
    assert r.success
    assert np.array_equal(r.waypoints[0], start) and np.array_equal(r.waypoints[-1], goal)
    _assert_waypoints_valid(r, gap_wall)
    check = edge_min_clearance(r.waypoints, gap_wall, RES, batched=True)
    assert check.min_clearance > 0
    seg = np.linalg.norm(np.diff(r.waypoints, axis=0), axis=1)
    assert r.length == pytest.approx(seg.sum())
    assert r.length >= np.linalg.norm(goal - start)
    # The path must go through the gap: some edge crosses x = 0 with |y| < 0.2.
    a, b = r.waypoints[:-1], r.waypoints[1:]
    cross = np.flatnonzero(np.sign(a[:, 0]) != np.sign(b[:, 0]))
    t = -a[cross, 0] / (b[cross, 0] - a[cross, 0])
    y = a[cross, 1] + t * (b[cross, 1] - a[cross, 1])
    assert np.all(np.abs(y) < 0.2)
    assert np.array_equal(r.raw_waypoints, r.waypoints)  # simplify=False: the raw path


@needs_ompl
def test_discrete_checks_bound_corner_cutting_by_half_the_resolution():
    """Discrete checking at h can cut a corner between two checked points, but not deeper than h/2.

    For a 1-Lipschitz signed distance, two free points h apart bound the clearance between them
    below by -h/2. Over 20 seeds, the fine re-check (1 mm) never finds a deeper cut; at least one
    seed does cut into the wall (this documents that RRT-Connect's paths are not certified), and
    the Lipschitz certificate of the re-check refuses that path.
    """
    start, goal = np.array([-0.6, 0.5]), np.array([0.6, -0.5])
    deepest = np.inf
    refused = 0
    for seed in range(20):
        r = rrt_connect(valid_from(gap_wall), LO2, HI2, start, goal, time_budget=2.0, seed=seed)
        assert r.success, (seed, r.reason)
        _assert_waypoints_valid(r, gap_wall)
        fine = edge_min_clearance(r.waypoints, gap_wall, 0.001, batched=True)
        assert fine.min_clearance >= -RES / 2, (seed, fine)
        if fine.min_clearance < 0:
            cert = edge_min_clearance(r.waypoints, gap_wall, RES, batched=True, lipschitz=1.0)
            assert cert.certified is False
            refused += 1
        deepest = min(deepest, fine.min_clearance)
    assert deepest < 0, "expected at least one of 20 seeds to clip a wall corner"
    assert refused >= 1


@needs_ompl
def test_thin_wall_is_jumped_by_discrete_checks_and_caught_by_the_dense_recheck():
    """A wall thinner than edge_resolution does not stop RRT-Connect; only a finer re-check sees it.

    The free space is two disconnected halves, so any "reached" path passes through the wall.
    OMPL checks points at most 0.05 apart and a 0.02 wall fits between two of them.
    """
    start, goal = np.array([-0.5, 0.0]), np.array([0.5, 0.0])
    # Discrete checks along the straight line at exactly 0.05 spacing all land outside the wall.
    line = start + np.linspace(0, 1, 21)[:, None] * (goal - start)
    assert np.all(thin_wall(line) > 0)
    r = rrt_connect(valid_from(thin_wall), LO2, HI2, start, goal, time_budget=2.0, seed=0)
    assert r.status == BaselineStatus.REACHED, r.reason
    _assert_waypoints_valid(r, thin_wall)  # every point OMPL saw was free...
    fine = edge_min_clearance(r.waypoints, thin_wall, 0.005, batched=True)
    assert fine.min_clearance < 0  # ...yet the path runs through the wall
    assert 0.01 <= fine.q_min[0] <= 0.03
    # At the planner's resolution the re-check may miss it too, but its certificate does not.
    coarse = edge_min_clearance(r.waypoints, thin_wall, RES, batched=True, lipschitz=1.0)
    assert coarse.certified is False
    assert coarse.min_clearance <= RES / 2


# --- 7-D: spheres in joint space --------------------------------------------------------------

N7 = 7
LO7, HI7 = -np.pi * np.ones(N7), np.pi * np.ones(N7)
CENTERS = np.array(
    [
        np.zeros(N7),
        np.r_[1.5, -1.5, np.zeros(5)],
        np.r_[-1.5, 1.5, np.zeros(5)],
        np.r_[0.0, 0.0, 1.6, -1.6, 0.0, 0.0, 0.0],
        np.r_[1.8, 1.8, 1.8, 0.0, 0.0, 0.0, 0.0],
    ]
)
RADII = np.array([2.0, 0.8, 0.8, 0.8, 0.9])
START7, GOAL7 = -1.5 * np.ones(N7), 1.5 * np.ones(N7)


def spheres(q):
    """Signed distance to the union of balls in joint space, for q (n,) or (m, n)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    return (np.linalg.norm(q[:, None, :] - CENTERS[None], axis=2) - RADII).min(axis=1)


def spheres_valid(q):
    return bool(spheres(q)[0] > 0)


@needs_ompl
def test_7d_spheres_reaches_within_budget_around_the_central_ball():
    """A 7-joint problem whose straight line runs through a ball: solved well within 5 s."""
    assert spheres(np.zeros(N7))[0] < 0  # the straight line start -> goal is blocked
    t0 = time.perf_counter()
    r = rrt_connect(spheres_valid, LO7, HI7, START7, GOAL7, time_budget=5.0, seed=1)
    elapsed = time.perf_counter() - t0
    assert r.status == BaselineStatus.REACHED, r.reason
    assert elapsed < 5.0 and r.planning_time <= elapsed
    assert r.waypoints.shape[1] == N7
    assert np.array_equal(r.waypoints[0], START7) and np.array_equal(r.waypoints[-1], GOAL7)
    assert np.all(r.waypoints >= LO7) and np.all(r.waypoints <= HI7)
    _assert_waypoints_valid(r, spheres)
    assert edge_min_clearance(r.waypoints, spheres, RES, batched=True).min_clearance > 0
    assert r.length > np.linalg.norm(GOAL7 - START7)


@needs_ompl
def test_ompl_checks_points_at_most_edge_resolution_apart_along_every_returned_edge():
    """The resolution OMPL actually uses is 0.05 rad absolute, not a fraction of the box diagonal.

    Records every configuration OMPL asks about and, along each edge of the path, measures the
    spacing of the queried points on it. In this box OMPL's default (1 % of the 16.6 rad
    diagonal, 0.166 rad) or a fraction mistaken for an absolute (0.05 × 16.6) would both fail.
    """
    seen = []

    def recording(q):
        seen.append(np.array(q))
        return spheres_valid(q)

    r = rrt_connect(recording, LO7, HI7, START7, GOAL7, time_budget=5.0, seed=1)
    assert r.success, r.reason
    fraction = r.settings["validity_resolution_fraction"]
    assert fraction * r.settings["max_extent"] == pytest.approx(RES)
    pts = np.array(seen)
    n_long = 0
    for a, b in zip(r.waypoints[:-1], r.waypoints[1:], strict=True):
        d = b - a
        length = float(np.linalg.norm(d))
        t = (pts - a) @ d / length**2
        off = np.linalg.norm(pts - (a + t[:, None] * d), axis=1)
        on = np.unique(np.round(t[(off < 1e-9) & (t > -1e-12) & (t < 1 + 1e-12)], 12))
        ts = np.unique(np.r_[0.0, on, 1.0])
        gaps = np.diff(ts) * length
        assert gaps.max() <= RES + 1e-9, (length, gaps.max())
        assert ts.size - 1 >= np.ceil(length / RES - 1e-9)
        if length > 0.5:
            n_long += 1
            assert gaps.min() > 0.9 * RES * length / (length + RES)  # not much finer either
    assert n_long >= 1


# --- time budget, counts, seeding ------------------------------------------------------------


@needs_ompl
def test_unreachable_goal_times_out_within_budget_plus_slack():
    """Start and goal on either side of a full wall: the status is timeout, on time, no path."""
    budget = 0.5
    t0 = time.perf_counter()
    r = rrt_connect(
        valid_from(full_wall), LO2, HI2, [-0.5, 0.0], [0.5, 0.0], time_budget=budget, seed=0
    )
    elapsed = time.perf_counter() - t0
    assert r.status == BaselineStatus.TIMEOUT, r.reason
    assert not r.success
    assert budget * 0.9 <= elapsed <= budget + 0.25
    assert r.waypoints.shape == (0, 2) and r.raw_waypoints.shape == (0, 2)
    assert np.isnan(r.length)
    assert r.n_validity_checks > 1000  # it kept sampling until the budget ran out
    assert r.to_dict()["length"] is None


@needs_ompl
def test_validity_check_count_equals_calls_made_and_bounds_the_motion_checks():
    """n_validity_checks is exactly the number of is_valid calls; each motion check makes >= 1.

    With simplification, the simplifier's share is counted within the total and separately.
    """
    for simplify in (False, True):
        calls = [0]

        def counting(q, calls=calls):
            calls[0] += 1
            return gap_wall(q) > 0

        r = rrt_connect(
            counting, LO2, HI2, [-0.6, 0.5], [0.6, -0.5], time_budget=2.0, seed=3, simplify=simplify
        )
        assert r.success, r.reason
        assert r.n_validity_checks == calls[0] > 0
        assert 0 < r.n_motion_checks <= r.n_validity_checks
        if simplify:
            assert 0 < r.n_validity_checks_simplify < r.n_validity_checks
        else:
            assert r.n_validity_checks_simplify == 0


@needs_ompl
def test_simplified_path_is_no_longer_than_raw_and_keeps_its_endpoints():
    """simplify=True reports both lengths; shortcutting never lengthens the path."""
    start, goal = np.array([-0.6, 0.5]), np.array([0.6, -0.5])
    r = rrt_connect(
        valid_from(gap_wall), LO2, HI2, start, goal, time_budget=2.0, seed=0, simplify=True
    )
    assert r.success, r.reason
    assert r.length <= r.raw_length + 1e-12
    raw_seg = np.linalg.norm(np.diff(r.raw_waypoints, axis=0), axis=1)
    assert r.raw_length == pytest.approx(raw_seg.sum())
    assert np.array_equal(r.waypoints[0], start) and np.array_equal(r.waypoints[-1], goal)
    _assert_waypoints_valid(r, gap_wall)
    assert r.settings["simplify"] is True and r.simplify_time > 0


@needs_ompl
def test_same_seed_gives_the_same_path_even_after_another_seed_in_the_same_process():
    """Reseeding OMPL's global generator each call makes results reproducible call to call."""
    args = (valid_from(gap_wall), LO2, HI2, [-0.6, 0.5], [0.6, -0.5])
    a = rrt_connect(*args, time_budget=2.0, seed=7)
    other = rrt_connect(*args, time_budget=2.0, seed=8)
    b = rrt_connect(*args, time_budget=2.0, seed=7)
    assert np.array_equal(a.waypoints, b.waypoints)
    assert a.n_validity_checks == b.n_validity_checks
    assert not np.array_equal(a.waypoints, other.waypoints)


@needs_ompl
def test_numpy_bool_from_is_valid_is_accepted():
    """nanobind accepts only a Python bool from the checker; the wrapper converts np.bool_."""
    r = rrt_connect(lambda q: np.bool_(True), LO2, HI2, [-0.5, 0.0], [0.5, 0.0], seed=0)
    assert r.success, r.reason


@needs_ompl
def test_exception_in_is_valid_stops_planning_and_is_raised_again():
    """An error in the collision check must surface, not turn into a silent 'invalid'."""

    class Boom(RuntimeError):
        pass

    calls = [0]

    def failing(q):
        calls[0] += 1
        if calls[0] > 50:
            raise Boom("collision model failed")
        return full_wall(q) > 0

    t0 = time.perf_counter()
    with pytest.raises(Boom, match="collision model failed"):
        rrt_connect(failing, LO2, HI2, [-0.5, 0.0], [0.5, 0.0], time_budget=5.0, seed=0)
    assert time.perf_counter() - t0 < 1.0  # stopped at once, not at the end of the budget
    assert calls[0] <= 60


def test_start_equal_to_goal_is_a_zero_length_path():
    """No detour through a random sample: the trivial problem has the trivial answer."""
    r = rrt_connect(valid_from(gap_wall), LO2, HI2, [0.5, 0.5], [0.5, 0.5])
    assert r.success and r.length == 0.0
    assert r.waypoints.shape == (2, 2)


# --- bad inputs -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"lower": [-1.0, -1.0, -1.0]}, "upper"),
        ({"upper": [1.0, -1.0]}, "upper"),
        ({"start": [0.5, 0.5, 0.0]}, "start"),
        ({"goal": [0.5]}, "goal"),
        ({"start": [-1.5, 0.5]}, "start"),
        ({"goal": [0.5, 1.2]}, "goal"),
        ({"start": [np.nan, 0.5]}, "start"),
        ({"start": [0.0, 0.5]}, "start"),  # inside the wall: not valid
        ({"goal": [0.05, -0.5]}, "goal"),  # inside the wall: not valid
        ({"time_budget": 0.0}, "time_budget"),
        ({"time_budget": np.inf}, "time_budget"),
        ({"edge_resolution": -0.05}, "edge_resolution"),
        ({"edge_resolution": 5.0}, "edge_resolution"),  # beyond the box diagonal
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"simplify": "yes"}, "simplify"),
        ({"is_valid": "not a function"}, "is_valid"),
        ({"max_extension": 0.0}, "max_extension"),
    ],
)
def test_bad_inputs_raise_invalid_input_error_naming_the_value(kwargs, name):
    """Every wrong argument is refused before planning, with the parameter named."""
    call = {
        "is_valid": valid_from(gap_wall),
        "lower": LO2,
        "upper": HI2,
        "start": [-0.5, 0.5],
        "goal": [0.5, -0.5],
        "time_budget": 1.0,
    }
    call.update(kwargs)
    is_valid = call.pop("is_valid")
    lower, upper, start, goal = (call.pop(k) for k in ("lower", "upper", "start", "goal"))
    with pytest.raises(InvalidInputError) as info:
        rrt_connect(is_valid, lower, upper, start, goal, **call)
    assert info.value.name == name
    assert name in str(info.value)


# --- the dense re-check itself ----------------------------------------------------------------


def test_dense_recheck_spacing_and_minimum_are_exact_on_a_straight_edge():
    """One edge of length 1 at resolution 0.05: 21 points, the minimum found where it is."""
    calls = []

    def clearance(q):
        calls.append(np.array(q))
        return abs(q[0] - 0.3) + 0.1

    check = edge_min_clearance([[0.0, 0.0], [1.0, 0.0]], clearance, 0.05)
    assert isinstance(check, DenseCheck)
    assert check.n_points == len(calls) == 21
    assert np.diff(np.array(calls)[:, 0]).max() <= 0.05 + 1e-12
    assert check.min_clearance == pytest.approx(0.1)
    assert check.q_min == pytest.approx([0.3, 0.0])
    # Two edges, the shared waypoint checked once; the minimum on the second edge.
    check2 = edge_min_clearance(
        [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0]], lambda q: np.linalg.norm(q - [0.5, 1.0]), 0.1
    )
    assert check2.n_points == 21 and check2.edge_index == 1
    assert check2.min_clearance == pytest.approx(0.0, abs=1e-12)


def test_dense_recheck_certificate_accepts_a_clear_path_and_refuses_a_grazing_one():
    """c(p) + c(p') > L·h certifies the stretch between checked points; grazing paths fail it."""
    far = edge_min_clearance(
        [[-0.5, 0.5], [-0.5, -0.5]], gap_wall, 0.05, batched=True, lipschitz=1.0
    )
    assert far.certified is True and far.min_clearance == pytest.approx(0.4)
    uncertified = edge_min_clearance([[-0.5, 0.5], [-0.5, -0.5]], gap_wall, 0.05)
    assert uncertified.certified is None


def test_dense_recheck_rejects_an_empty_path():
    """A failed plan has no waypoints; re-checking it is a caller error, not a clearance of inf."""
    with pytest.raises(InvalidInputError) as info:
        edge_min_clearance(np.empty((0, 2)), gap_wall, 0.05)
    assert info.value.name == "path"
    with pytest.raises(InvalidInputError) as info:
        edge_min_clearance([[0.0, 0.0], [1.0, 0.0]], gap_wall, 0.0)
    assert info.value.name == "resolution"
