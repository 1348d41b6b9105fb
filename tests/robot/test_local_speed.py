"""The configuration-dependent speed bound of ``ExactDistance.clearance`` (module docstring):
K_g(q) + M_g·t bounds every point's speed at distance t from q, so its balls stay clear."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wosmanip.planning import RobotProblem, check_free, robot_in_scene
from wosmanip.robot import ExactDistance, load_robot
from wosmanip.robot.lipschitz import geometry_hull
from wosmanip.robot.model import ROBOTS_DIR
from wosmanip.scene import load_motion_request, load_scene

MBM = ROBOTS_DIR / "mbm" / "panda"


def _point_speed_bounds(robot, q, verts_by_geom):
    """max over each geometry's hull vertices of ‖∂p/∂q‖_F at q (a point's largest speed per
    unit joint speed is at most that)."""
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, robot.configuration(q))
    out = {}
    for g, (k, verts, rho) in verts_by_geom.items():
        jac = pin.getJointJacobian(model, data, k, pin.LOCAL_WORLD_ALIGNED)[:, robot.v_index]
        pts = verts @ np.asarray(data.oMi[k].rotation).T  # about the joint origin, world axes
        lin = jac[None, :3, :] - np.cross(pts[:, :, None], jac[None, 3:, :], axis=1)
        # The hull's inflation rho adds at most rho per revolute column.
        out[g] = float(np.max(np.linalg.norm(lin, axis=(1, 2)))) + rho * np.sqrt(robot.dim)
    return out


def test_the_speed_bound_holds_along_segments_from_q():
    robot = load_robot("panda")
    scene = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    exact = ExactDistance(robot, scene)
    objs = robot.collision_model.geometryObjects
    verts = {g: (int(o.parentJoint), *geometry_hull(o)) for g, o in enumerate(objs)
             if o.parentJoint > 0}  # fmt: skip
    rng = np.random.default_rng(11)
    worst = -np.inf
    for _ in range(12):
        q = rng.uniform(robot.lower, robot.upper)
        state = exact._state(q, speed=True)
        k0, growth = state.speed, exact._geom_growth
        for t in (0.0, 0.05, 0.2, 0.6):
            u = rng.normal(size=robot.dim)
            q1 = q + t * u / np.linalg.norm(u)
            for g, s in _point_speed_bounds(robot, q1, verts).items():
                worst = max(worst, s - (k0[g] + growth[g] * t))
    assert worst <= 1e-9, f"a point moved faster than K_g(q) + M_g t by {worst:.3g} m/rad"


def test_a_pairs_scalar_local_radius_is_the_vectorized_one_bit_for_bit():
    """``_pair_local`` (one pair, scalar arithmetic, in the query loop) and
    ``_local_clearance`` (every pair at once, for the pruning keys) are one formula: any drift
    between them would make the pruning skip a pair that decides the clearance."""
    robot = load_robot("panda")
    scene = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    exact = ExactDistance(robot, scene)
    rng = np.random.default_rng(12)
    checked = 0
    for _ in range(20):
        state = exact._state(rng.uniform(robot.lower, robot.upper), speed=True)
        d = np.concatenate([rng.uniform(-0.01, 0.3, size=exact.n_pairs - 1), [0.0]])
        vectorized = exact._local_clearance(state, d)
        scalar = np.array([exact._pair_local(state, p, float(d[p])) for p in range(exact.n_pairs)])
        assert np.array_equal(scalar, vectorized)
        checked += int(np.sum(np.isfinite(scalar) & (scalar > 0)))
    assert checked > 100


@pytest.mark.parametrize(
    "scene_name, index", [("bookshelf_thin", 1), ("box", 1), ("cage", 3), ("table_under_pick", 1)]
)
def test_balls_of_the_local_bound_stay_clear_near_contact(scene_name, index):
    """At MBM grasp goals (millimetres from contact): points 0.999 r away, in random
    directions and straight toward the closest obstacle, are free (exact Coal)."""
    base = load_robot("panda")
    scene = load_scene(MBM / scene_name / f"scene{index:04d}.yaml")
    request = load_motion_request(MBM / scene_name / f"request{index:04d}.yaml")
    start, goals = request.to_vectors(base.planning_joints, ignore=base.locked)
    robot = robot_in_scene(base, scene)
    exact = check_free(RobotProblem(robot=robot, scene=scene, scene_path=None, start=start,
                                    goals=goals))  # fmt: skip
    rng = np.random.default_rng(5)
    gains = []
    for q in (start, goals[0]):
        r = exact.clearance(q)
        state = exact._state(q)
        old = min(exact._weighted_clearance(state, p) for p in range(exact.n_pairs))
        gains.append(r / old)
        assert r >= old > 0
        dirs = rng.normal(size=(200, robot.dim))
        # The direction that closes the nearest pair fastest, by finite differences.
        grad = np.array([exact.task_distance(q + 1e-6 * e) for e in np.eye(robot.dim)])
        grad = (grad - exact.task_distance(q)) / 1e-6
        dirs = np.vstack([dirs, -grad])
        for u in dirs:
            x = np.clip(q + 0.999 * r * u / np.linalg.norm(u), robot.lower, robot.upper)
            assert exact.task_distance(x) > 0, (scene_name, r)
    assert max(gains) > 1.05, gains  # the local bound is the larger one somewhere
