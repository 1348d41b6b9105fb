"""The guided planner and its parts: certified ball trees, certified chains and shortcuts, and
guided ascent, each checked against the exact distance of an analytic domain."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from wosmanip.domains import Box, PlanarEnvironment, batched, distance_function
from wosmanip.domains.base import CompiledDistance
from wosmanip.errors import InvalidInputError
from wosmanip.goals import GoalBall
from wosmanip.planner import PlanMethod, PlannerSettings, PlanStatus, TreeSettings, grow_trees
from wosmanip.planner.certify import RadiusFunction, certified_chain, shortcut
from wosmanip.planner.guided import plan_guided
from wosmanip.walk import WalkSettings

ENV = PlanarEnvironment(k_r=0.3, dim=3)  # obstacles touch at the origin: the x axis is blocked
BOX = Box([-10.0, -10.0, -1.0], [10.0, 10.0, 1.0])
START, GOAL = np.array([-8.0, 0.0, 0.0]), np.array([8.0, 0.0, 0.0])


@distance_function
def _under_read(x, data):
    """The planar distance minus data[3]: a lower bound that reads <= 0 near contact."""
    x0, x1 = x[0], x[1]
    outer = data[0] - np.sqrt(x0 * x0 + x1 * x1)
    du = x1 - data[1]
    dl = x1 + data[2]
    upper = np.sqrt(x0 * x0 + du * du) - data[1]
    lower = np.sqrt(x0 * x0 + dl * dl) - data[2]
    return min(outer, upper, lower) - data[3]


class _UnderReading:
    """A compiled distance that under-reads by ``slack`` and an exact one (the true distance)."""

    def __init__(self, slack: float) -> None:
        self.compiled = CompiledDistance(_under_read, np.append(ENV.params, slack))
        self.dim = 3
        self.n_exact = 0

    def clearance(self, points):
        return batched(self.compiled)(np.atleast_2d(points))

    def exact(self, q) -> float:
        self.n_exact += 1
        return float(ENV.clearance(np.asarray(q)[None])[0])


def _assert_certified_free(path, radii, *, dense: int = 50):
    """Every segment is covered by its end balls, every radius is a true lower bound, and a
    dense sampling of the path is free by the analytic distance."""
    true = ENV.clearance(path)
    assert np.all(radii <= true + 1e-12), "a radius exceeds the true distance"
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    assert np.all(seg < radii[:-1] + radii[1:]), "a segment is not covered by its two balls"
    t = np.linspace(0, 1, dense)[:, None]
    for a, b in itertools.pairwise(path):
        assert np.all(ENV.clearance(a + t * (b - a)) > 0)
    assert np.all(BOX.contains(path))


def test_ball_trees_connect_around_the_obstacle_with_certified_balls():
    """The straight line is blocked; the trees' path goes around it, every edge in safe balls."""
    r0, r1 = (float(ENV.clearance(q[None])[0]) for q in (START, GOAL))
    res = grow_trees(ENV.compiled, START, GOAL, BOX.lower, BOX.upper, start_radius=r0,
                     goal_radius=r1, time_budget=20.0, seed=0)  # fmt: skip
    assert res.status == "reached", res
    np.testing.assert_array_equal(res.path[0], START)
    np.testing.assert_array_equal(res.path[-1], GOAL)
    _assert_certified_free(res.path, res.radii)
    assert np.min(ENV.clearance(np.linspace(START, GOAL, 101))) <= 0  # the direct line collides


def test_ball_trees_are_reproducible_for_a_seed():
    """The same seed gives the same path; another seed explores differently."""
    r0, r1 = (float(ENV.clearance(q[None])[0]) for q in (START, GOAL))

    def run(seed):
        return grow_trees(ENV.compiled, START, GOAL, BOX.lower, BOX.upper, start_radius=r0,
                          goal_radius=r1, time_budget=20.0, seed=seed)  # fmt: skip

    a, b, c = run(3), run(3), run(4)
    np.testing.assert_array_equal(a.path, b.path)
    assert a.nodes == b.nodes and (len(a.path) != len(c.path) or not np.array_equal(a.path, c.path))


def test_near_contact_goal_needs_the_exact_oracle():
    """A goal 0.03 from an obstacle, where the compiled distance under-reads by 0.2: no node
    within the goal's ball reads positive, so the goal tree cannot grow without exact radii,
    and connects with them."""
    goal = np.array([0.0, 6.03, 0.0])
    dom = _UnderReading(0.2)
    assert dom.clearance(goal[None])[0] < 0 < dom.exact(goal)
    r0 = float(dom.clearance(START[None])[0])
    settings = TreeSettings(exact_below=0.2, exact_near=2.0, max_nodes=5_000, min_radius=1e-3)
    blind = grow_trees(dom.compiled, START, goal, BOX.lower, BOX.upper, start_radius=r0,
                       goal_radius=dom.exact(goal), settings=settings, time_budget=3.0)  # fmt: skip
    assert blind.status != "reached" and blind.nodes[1] == 1  # no goal-tree node was added
    seeing = grow_trees(dom.compiled, START, goal, BOX.lower, BOX.upper, start_radius=r0,
                        goal_radius=dom.exact(goal), settings=settings, exact=dom.exact,
                        time_budget=20.0)  # fmt: skip
    assert seeing.status == "reached" and seeing.exact_queries > 0
    _assert_certified_free(seeing.path, seeing.radii)


def test_ball_tree_budget_ends_an_impossible_search():
    """A goal enclosed by obstacles ends by the time budget, not a hang, with the status."""
    walled = np.array([0.0, 3.0, 0.0])  # the centre of the upper obstacle: inside it
    with pytest.raises(InvalidInputError, match="goal_radius"):
        grow_trees(ENV.compiled, START, walled, BOX.lower, BOX.upper, start_radius=1.0,
                   goal_radius=float(ENV.clearance(walled[None])[0]))  # fmt: skip
    # A free goal in a pocket too narrow for min_radius: unreachable for the tree.
    pocket = np.array([0.3, 0.0, 0.0])  # in the cusp where the disks touch: clearance 0.015
    assert 0 < ENV.clearance(pocket[None])[0] < 0.02
    res = grow_trees(ENV.compiled, START, pocket, BOX.lower, BOX.upper, start_radius=1.0,
                     goal_radius=float(ENV.clearance(pocket[None])[0]),
                     settings=TreeSettings(min_radius=0.05), time_budget=1.0)  # fmt: skip
    assert res.status == "timeout" and res.seconds < 5.0 and len(res.path) == 0


@distance_function
def _constant(x, data):
    """A safe radius of data[0] everywhere (an empty space)."""
    return data[0]


def test_extend_steps_carry_one_extend_that_many_balls():
    """With the other root as the only target and one CONNECT step, a tree gains at most one
    ball per iteration; extend_steps = 20 crosses 16 rad of 0.45 rad steps in two iterations,
    where one step needs at least (16 - 1) / (2 · 0.45) of them (the trees meet once two balls
    of radius 0.5 overlap). Both paths are certified chains."""
    space = CompiledDistance(_constant, np.array([0.5]))
    settings = dict(goal_bias=1.0, local_bias=0.0, connect_steps=1)
    runs = {}
    for k in (1, 20):
        runs[k] = grow_trees(space, START, GOAL, BOX.lower, BOX.upper, start_radius=0.5,
                             goal_radius=0.5, settings=TreeSettings(**settings, extend_steps=k),
                             time_budget=20.0, seed=0)  # fmt: skip
        res = runs[k]
        assert res.status == "reached", res
        seg = np.linalg.norm(np.diff(res.path, axis=0), axis=1)
        assert np.all(seg < res.radii[:-1] + res.radii[1:])
        assert np.all(seg <= 0.9 * 0.5 + 1e-12)  # every edge a step inside its ball
    assert runs[20].iterations <= 2 < (16 - 1) / 0.9 <= runs[1].iterations
    with pytest.raises(InvalidInputError, match="extend_steps"):
        TreeSettings(extend_steps=0)


def test_kd_tree_finds_the_ball_nearest_to_a_target_like_a_scan():
    """The KD-tree query returns the exact minimiser of |t - c| - r, with an unindexed tail."""
    from wosmanip.planner import ball_tree as bt

    rng = np.random.default_rng(0)
    size, built, n = 3000, 2500, 7
    nodes = rng.uniform(-1, 1, size=(size, n))
    radii = rng.uniform(0.0, 0.3, size=size)
    n_heap = 4 * size // bt._LEAF + 8
    perm = np.zeros(size, dtype=np.int64)
    meta = np.zeros((n_heap, 3), dtype=np.int64)
    box, rmax = np.zeros((n_heap, 2, n)), np.zeros(n_heap)
    bt._kd_build(nodes, radii, built, perm, meta, box, rmax)
    for target in rng.uniform(-1.5, 1.5, size=(200, n)):
        got = bt._kd_nearest(nodes, radii, size, built, perm, meta, box, rmax, target)
        want = int(np.argmin(np.linalg.norm(nodes - target, axis=1) - radii))
        assert got == want


def test_a_chain_that_leaves_its_ball_is_refused():
    """Each step of a seeded branch must be certified by the balls of its two ends: a proof,
    not a hint. A step longer than its own ball but within the two is kept."""
    r0 = float(ENV.clearance(START[None])[0])
    bad = (np.array([START, START + np.array([r0 + 0.1 + 1e-9, 0, 0])]), np.array([r0, 0.1]))
    with pytest.raises(InvalidInputError, match="certified by the safe balls of its two ends"):
        grow_trees(ENV.compiled, START, GOAL, BOX.lower, BOX.upper, start_radius=r0,
                   goal_radius=1.0, start_chains=[bad])  # fmt: skip
    x = START + np.array([1.5 * r0, 0, 0])
    good = (np.array([START, x]), np.array([r0, float(ENV.clearance(x[None])[0])]))
    assert good[1][1] > 0.5 * r0
    tree = grow_trees(ENV.compiled, START, GOAL, BOX.lower, BOX.upper, start_radius=r0,
                      goal_radius=1.0, start_chains=[good], settings=TreeSettings(max_nodes=50),
                      time_budget=1.0)  # fmt: skip
    assert tree.nodes[0] >= 2


def test_chain_points_stay_in_the_box_the_ends_span_despite_rounding():
    """A segment ending on a joint limit: a + t·(b - a) rounds one ulp past the limit for some
    t, which put a waypoint outside the closed box (an MBM path lost its certificate so)."""
    rng = np.random.default_rng(3)
    lo, hi = -3.0718, -0.0698  # the Panda's joint 4
    radius = RadiusFunction(lambda pts: np.full(len(pts), 1e-3))
    for _ in range(200):
        a = np.array([rng.uniform(lo, hi), rng.uniform(-1, 1)])
        b = np.array([hi, rng.uniform(-1, 1)])
        pts, _ = certified_chain(radius, a, b, max_points=20_000)
        assert np.array_equal(pts[0], a) and np.array_equal(pts[-1], b)
        assert np.all(pts[:, 0] <= hi) and np.all(pts[:, 0] >= min(a[0], b[0]))


def test_certified_chain_covers_free_segments_and_refuses_blocked_ones():
    radius = RadiusFunction(ENV.clearance)
    a, b = np.array([-8.0, 2.0, 0.0]), np.array([-2.0, 7.0, 0.0])
    chain = certified_chain(radius, a, b)
    assert chain is not None
    _assert_certified_free(*chain)
    assert certified_chain(radius, START, GOAL) is None  # through the touching point


def test_shortcut_keeps_the_certificate_ends_and_clearance():
    """Shortcutting shortens, keeps both ends, stays certified and never comes closer to the
    obstacles than the piece it replaced."""
    r0, r1 = (float(ENV.clearance(q[None])[0]) for q in (START, GOAL))
    res = grow_trees(ENV.compiled, START, GOAL, BOX.lower, BOX.upper, start_radius=r0,
                     goal_radius=r1, time_budget=20.0, seed=1)  # fmt: skip
    radius = RadiusFunction(ENV.clearance)
    w, r = shortcut(radius, res.path, res.radii, attempts=300, time_budget=10.0)
    length = lambda p: float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())  # noqa: E731
    assert length(w) < length(res.path)
    np.testing.assert_array_equal(w[[0, -1]], res.path[[0, -1]])
    _assert_certified_free(w, r)
    assert np.min(r) >= np.min(res.radii) - 1e-12


def test_guided_ascent_reaches_a_hidden_goal_with_a_certified_path():
    """The potential of the goal is blind behind the touching disks; guided ascent reaches it,
    most of the way by WoS gradient steps, and the path is certified and free."""
    walk = WalkSettings(n_walks=256, eps=1e-2, screening=1.0, importance=True, seed=0)
    planner = PlannerSettings(strategy="guided", time_budget=60.0, step_max=1.0,
                              step_fraction=0.9, lookahead=3.0)  # fmt: skip
    res = plan_guided(ENV, START, GoalBall(GOAL, 0.5), box=BOX, walk=walk, planner=planner)
    assert res.status == PlanStatus.REACHED, res.reason
    assert res.method in (PlanMethod.GUIDED_ASCENT, PlanMethod.ASCENT, PlanMethod.TREE)
    assert res.certified
    np.testing.assert_array_equal(res.waypoints[-1], GOAL)
    _assert_certified_free(res.waypoints, res.safe_radii)
    stats = res.metadata["stats"]
    assert stats["wos_fraction"] > 0.5 and res.n_walks > 0
    assert stats["raw_length"] >= res.length - 1e-9


def test_guided_ascent_to_a_near_contact_goal_follows_exact_balls():
    """A goal closer to the obstacle than the compiled distance can see is reached through
    exact radii (escape chains and tree requests), and the path is still certified."""
    goal = np.array([0.0, 6.03, 0.0])
    dom = _UnderReading(0.2)

    class Exact:  # the ExactDistance interface the planner uses, without witnesses
        def clearance(self, q):
            return dom.exact(q)

    walk = WalkSettings(n_walks=128, eps=1e-2, screening=1.0, importance=True, seed=0)
    planner = PlannerSettings(strategy="guided", time_budget=60.0, step_max=1.0,
                              tree=TreeSettings(exact_below=0.2, exact_near=2.0),
                              escape_steps=0)  # fmt: skip
    res = plan_guided(dom, START, GoalBall(goal, 0.01), box=BOX, walk=walk, planner=planner,
                      exact=Exact())  # fmt: skip
    assert res.status == PlanStatus.REACHED, res.reason
    np.testing.assert_array_equal(res.waypoints[-1], goal)
    _assert_certified_free(res.waypoints, res.safe_radii)
    assert res.metadata["exact_queries"] > 0


def test_guided_planner_refuses_a_goal_set_and_an_unbounded_box():
    walk = WalkSettings(n_walks=64, importance=True)
    planner = PlannerSettings(strategy="guided")
    with pytest.raises(InvalidInputError, match="one goal configuration"):
        plan_guided(ENV, START, GoalBall([GOAL, -GOAL], 0.5), box=BOX, walk=walk,
                    planner=planner)  # fmt: skip
    with pytest.raises(InvalidInputError, match="finite joint limits"):
        plan_guided(ENV, START, GoalBall(GOAL, 0.5), box=Box([-10, -10, -np.inf],
                    [10, 10, np.inf]), walk=walk, planner=planner)  # fmt: skip


def test_an_escape_chain_closing_in_on_contact_stops_before_its_steps_lose_their_certificate(
    monkeypatch,
):
    """A chain heading straight for a wall shrinks its radii about 5× a step: within a few
    ulps of the wall the rounding of q + step exceeds the two balls (a step rounded up to one
    ulp u, against radii 0.9 u and ~0). Every kept step must still be certified
    (|q' - q| < r + r'), as the ball tree checks on its branches (Fetch table_pick #8 was
    refused for such a chain)."""
    import wosmanip.planner.escape as esc

    class Wall:  # exact clearance 0.9 (1 - x), never 0: a wall at x = 1 [rad]
        def clearance(self, q):
            return float(0.9 * (1.0 - q[0]) + 1e-30)

    monkeypatch.setattr(esc, "escape_direction", lambda *a, **k: (np.array([1.0, 0.0]), 1.0))
    q0 = np.array([0.5, 0.3])
    chain = esc.escape_chain(Wall(), lambda pts: np.zeros(len(pts)), q0, np.zeros(2),
                             np.full(2, 2.0), radius0=0.5, open_radius=10.0, max_steps=200,
                             guide=lambda q: np.array([1.0, 0.0]))  # fmt: skip
    steps = np.linalg.norm(np.diff(chain.nodes, axis=0), axis=1)
    assert np.all(steps < chain.radii[:-1] + chain.radii[1:])
    assert chain.reason == "the step is below the rounding of q"
    assert 10 < len(chain.nodes) < 200


def test_an_escape_chain_from_a_nearly_open_root_stops_when_its_ball_stops_growing(monkeypatch):
    """``patience``: a chain from a root at least half ``open_radius`` (0.1) wide stops after
    that many steps in which its largest radius did not grow by 1 %, and only then; a chain
    from a root deeper in contact runs on. Along x the exact clearance is flat at ``level``
    up to x = ``edge`` and grows beyond it; each step is 0.9 radii along x."""
    import wosmanip.planner.escape as esc

    monkeypatch.setattr(esc, "escape_direction", lambda *a, **k: (np.array([1.0, 0.0]), 1.0))

    def chain(level, edge, patience):
        class Plateau:
            def clearance(self, q):
                return float(level + max(q[0] - edge, 0.0))

        return esc.escape_chain(Plateau(), lambda pts: np.zeros(len(pts)), np.array([0.0, 0.3]),
                                np.full(2, -2.0), np.full(2, 50.0), radius0=level,
                                open_radius=0.1, max_steps=200, patience=patience,
                                guide=lambda q: np.array([1.0, 0.0]))  # fmt: skip

    flat = chain(0.06, 100.0, 20)  # nearly open, and never wider
    assert flat.reason == "no progress in 20 steps" and len(flat.nodes) == 21
    assert chain(0.06, 100.0, 0).reason == "200 steps"
    assert chain(0.02, 100.0, 20).reason == "200 steps"  # deep: crawls on
    crossed = chain(0.06, 0.5, 20)  # a plateau of about 10 steps, then wider
    assert crossed.reason == "open" and crossed.radii[-1] >= 0.1
    assert chain(0.06, 0.5, 5).reason == "no progress in 5 steps"


def test_an_escape_chain_that_turns_into_contact_stops_at_a_tenth_of_its_widest_ball(monkeypatch):
    """``dive``: along x the exact clearance widens away from a wall at x = -0.01 and closes
    on another at x = 1; the chain stops before its first node narrower than ``dive`` times
    its widest ball so far ("closing in on contact"), and without ``dive`` runs on toward
    the wall until rounding stops it."""
    import wosmanip.planner.escape as esc

    monkeypatch.setattr(esc, "escape_direction", lambda *a, **k: (np.array([1.0, 0.0]), 1.0))

    class Corridor:
        def clearance(self, q):
            return float(0.9 * min(q[0] + 0.01, 1.0 - q[0]) + 1e-30)

    def chain(dive):
        return esc.escape_chain(Corridor(), lambda pts: np.zeros(len(pts)), np.array([0.0, 0.3]),
                                np.full(2, -2.0), np.full(2, 2.0), radius0=0.009,
                                open_radius=10.0, max_steps=400, dive=dive,
                                guide=lambda q: np.array([1.0, 0.0]))  # fmt: skip

    cut, full = chain(0.1), chain(0.0)
    assert cut.reason == "closing in on contact"
    widest = np.maximum.accumulate(cut.radii)
    assert np.all(cut.radii >= 0.1 * widest) and widest[-1] > 0.3
    # The next step would have been narrower than a tenth: the same chain, one node on.
    np.testing.assert_array_equal(full.nodes[: len(cut.nodes)], cut.nodes)
    assert full.radii[len(cut.nodes)] < 0.1 * widest[-1]
    assert full.reason == "the step is below the rounding of q" and len(full.nodes) > len(cut.nodes)


def test_a_guide_search_whose_trees_fill_up_starts_again_while_the_budget_lasts(monkeypatch):
    """``tree_restart``: a search that ends with full trees (``max_nodes``) and budget left
    starts again from the same roots with another seed, as one that timed out does; before,
    a Fetch cage plan ended after 25 s of a 60 s budget. The first search here is made to
    come back full; the second connects, and the plan says it restarted once. Without a
    finite budget a full search still ends the plan."""
    import dataclasses

    import wosmanip.planner.guided as guided

    real, seeds = guided.grow_trees, []

    def first_one_full(*args, **kwargs):
        seeds.append(kwargs["seed"])
        res = real(*args, **kwargs)
        if len(seeds) > 1:
            return res
        return dataclasses.replace(res, status="max_nodes", path=np.empty((0, 3)),
                                   radii=np.empty(0))  # fmt: skip

    monkeypatch.setattr(guided, "grow_trees", first_one_full)
    walk = WalkSettings(n_walks=64, eps=1e-2, screening=1.0, importance=True, seed=0)
    planner = PlannerSettings(strategy="guided", time_budget=60.0, step_max=1.0, ascent=False)
    res = plan_guided(ENV, START, GoalBall(GOAL, 0.5), box=BOX, walk=walk, planner=planner)
    assert res.status == PlanStatus.REACHED and res.certified
    assert len(seeds) == 2 and seeds[0] != seeds[1]
    assert res.metadata["stats"]["tree_restarts"] == 1
    # Without a finite budget nothing else would end a search that always fills up: it ends
    # the plan, as before.
    seeds.clear()
    endless = dataclasses.replace(planner, time_budget=float("inf"))
    res = plan_guided(ENV, START, GoalBall(GOAL, 0.5), box=BOX, walk=walk, planner=endless)
    assert res.status == PlanStatus.MAX_STEPS and len(seeds) == 1


@pytest.mark.parametrize("value", [-0.1, 1.0, float("nan")])
def test_an_escape_dive_outside_zero_to_one_is_refused_in_one_line(value):
    from wosmanip.planner import PlannerSettings

    with pytest.raises(InvalidInputError) as err:
        PlannerSettings(escape_dive=value)
    assert "escape_dive must lie in [0, 1)" in str(err.value) and "\n" not in str(err.value)
