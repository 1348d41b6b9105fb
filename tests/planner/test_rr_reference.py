"""The paper's RR validation (Table I): reference paths with IK-based and Lipschitz distances.

q_start = (0.785, 0.800), q_goal = (2.042, 0.200), n_walks = 1e5, s_ub = 0.1, eps = 0.02, a point
source at the goal, absorbing joint limits q1 ∈ [-π/2, 3π/2], q2 ∈ [0, π], obstacle at (0, 1.3).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

import wosmanip as wm
from wosmanip.domains import IKPointsDomain, LipschitzDomain
from wosmanip.planner import PlannerSettings, PlanResult, PlanStatus, plan
from wosmanip.robot import load_robot
from wosmanip.robot.model import ROBOTS_DIR
from wosmanip.scene import load_scene

pytestmark = pytest.mark.slow

START = np.array([0.785, 0.800])
GOAL = np.array([2.042, 0.200])
OBSTACLE = np.array([0.0, 1.3, 0.0])


@cache
def _robot():
    return load_robot("rr")


@cache
def reference_path(distance: str, screening: float) -> PlanResult:
    robot = _robot()
    if distance == "ik":
        domain = IKPointsDomain()  # the paper's: approximate, no certificate
    elif distance == "ik-conservative":
        domain = IKPointsDomain(conservative=True)  # less half the spacing: a proven bound
    else:
        domain = LipschitzDomain(robot, load_scene(ROBOTS_DIR / "rr_scene.yaml"))
    return plan(
        domain,
        START,
        wm.PointSource(GOAL),
        walk=wm.WalkSettings(n_walks=100_000, eps=0.02, screening=screening, seed=0),
        planner=PlannerSettings(step_max=0.1),
        box=robot.joint_box(),
    )


def _segment_point_distance(a, b, p):
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    return np.linalg.norm(a + t[..., None] * ab - p, axis=-1)


def _link_clearance(q: np.ndarray) -> float:
    """Exact task-space clearance: the URDF's link segments against the obstacle point [m]."""
    robot = _robot()
    joints = robot.joint_positions(q)  # shoulder, elbow
    tip = robot.frame_positions(q, robot.ee_frame)
    d1 = _segment_point_distance(joints[0], joints[1], OBSTACLE)
    d2 = _segment_point_distance(joints[1], tip, OBSTACLE)
    return float(min(d1, d2))


def _q2_where_it_passes_the_curve(path: PlanResult) -> float:
    """q2 of the path where q1 crosses the collision curve's q1 range near its upper end."""
    w = path.waypoints
    # The curve spans q1 ∈ [0.708, π/2]; the path must pass it above q2 ≈ 1.73 (its upper end).
    inside = (w[:, 0] > 0.9) & (w[:, 0] < 1.5)
    return float(w[inside, 1].min()) if np.any(inside) else float("nan")


CASES = [
    ("ik", 0.0),
    ("ik", 5.0),
    ("ik-conservative", 0.0),
    ("ik-conservative", 5.0),
    ("lipschitz", 0.0),
]


@pytest.mark.parametrize(("distance", "screening"), CASES)
def test_reference_path_reaches_the_goal_inside_safe_balls_certified_by_a_proven_bound(
    distance, screening
):
    """Table I: each configuration of the paper reaches q_goal, inside safe balls all the way;
    only the proven lower bounds certify it (the paper's IK points claim no certificate)."""
    path = reference_path(distance, screening)
    assert path.status == PlanStatus.REACHED, path.reason
    assert np.allclose(path.waypoints[-1], GOAL)
    assert path.balls_cover
    assert path.certified is (distance != "ik")


@pytest.mark.parametrize(("distance", "screening"), CASES)
def test_reference_path_is_collision_free_by_an_independent_exact_check(distance, screening):
    """Waypoints and points every 0.005 rad along each segment clear the obstacle point."""
    path = reference_path(distance, screening)
    worst = np.inf
    for a, b in zip(path.waypoints[:-1], path.waypoints[1:], strict=True):
        k = max(2, int(np.ceil(np.linalg.norm(b - a) / 0.005)) + 1)
        for q in np.linspace(a, b, k):
            worst = min(worst, _link_clearance(q))
    assert worst > 1e-4, f"path comes within {worst:.2e} m of the obstacle"


@pytest.mark.parametrize("distance", ["ik", "ik-conservative"])
def test_harmonic_path_length_matches_the_paper_and_goes_around_the_upper_end(distance):
    """c = 0, IK-based: the paper reports 4.5; the path passes above q2 ≈ 1.7."""
    path = reference_path(distance, 0.0)
    assert 4.2 <= path.length <= 4.9
    assert _q2_where_it_passes_the_curve(path) > 1.7


@pytest.mark.parametrize("distance", ["ik", "ik-conservative"])
def test_screened_path_is_shorter_as_in_the_paper(distance):
    """c = 5, IK-based: the paper reports 3.8, and at least 0.3 shorter than c = 0."""
    screened, harmonic = reference_path(distance, 5.0), reference_path(distance, 0.0)
    assert 3.65 <= screened.length <= 4.05
    assert screened.length <= harmonic.length - 0.3


@pytest.mark.parametrize("screening", [0.0, 5.0])
def test_conservative_ik_path_stays_within_a_few_percent_of_the_papers(screening):
    """Taking off half the point spacing (about 0.005 rad) barely moves the path."""
    cons, paper = reference_path("ik-conservative", screening), reference_path("ik", screening)
    assert abs(cons.length - paper.length) <= 0.05 * paper.length


def test_lipschitz_path_coincides_with_the_ik_path():
    """The conservative Lipschitz distance must give the same harmonic path (within 12%)."""
    lip, ik = reference_path("lipschitz", 0.0), reference_path("ik", 0.0)
    assert _q2_where_it_passes_the_curve(lip) > 1.7
    assert abs(lip.length - ik.length) <= 0.12 * ik.length
