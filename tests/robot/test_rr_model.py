"""The RR arm's URDF, the robot loader and the FK Lipschitz constant (also on the 7-DoF arms)."""

from __future__ import annotations

import coal
import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.robot import (
    ROBOTS_DIR,
    available_robots,
    fk_lipschitz_constant,
    joint_lipschitz_radii,
    load_robot,
    sampled_jacobian_norm,
    task_distances,
)
from wosmanip.scene import Obstacle, Scene


@pytest.fixture(scope="module")
def rr():
    return load_robot("rr")


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def xarm7():
    return load_robot("xarm7")


def test_rr_urdf_loads_with_two_planning_joints_and_a_tip_frame(rr):
    """The named robot must resolve to the repository's URDF and expose the paper's two joints."""
    assert rr.urdf_path == ROBOTS_DIR / "rr.urdf"
    assert rr.planning_joints == ("joint1", "joint2")
    assert rr.model.nq == 2 and rr.dim == 2
    assert rr.ee_frame == "tip" and rr.model.existFrame("tip")


@pytest.mark.parametrize(
    "q", [(0.0, 0.0), (0.3, 0.5), (np.pi / 2, 0.0), (2.042, 0.2), (-1.2, 2.9), (4.5, 1.7)]
)
def test_tip_forward_kinematics_matches_closed_form(rr, q):
    """Every distance downstream assumes unit links turning about z: the URDF must encode that."""
    q1, q2 = q
    expected = [np.cos(q1) + np.cos(q1 + q2), np.sin(q1) + np.sin(q1 + q2), 0.0]
    np.testing.assert_allclose(rr.frame_positions(np.array(q), "tip"), expected, atol=1e-12)
    elbow = rr.joint_positions(np.array(q))[1]
    np.testing.assert_allclose(elbow, [np.cos(q1), np.sin(q1), 0.0], atol=1e-12)


def test_batched_frame_positions_equal_single_calls(rr):
    """Batched FK is what the tests and demos use; it must not mix up rows."""
    qs = np.random.default_rng(0).uniform(rr.lower, rr.upper, size=(7, 2))
    batch = rr.frame_positions(qs, "tip")
    np.testing.assert_allclose(batch, [rr.frame_positions(q, "tip") for q in qs], atol=0)


def test_rr_joint_limits_are_as_specified(rr):
    """The joint box is the absorbing boundary of the walk: q1 ∈ [-π/2, 3π/2], q2 ∈ [0, π]."""
    np.testing.assert_allclose(rr.lower, [-np.pi / 2, 0.0], atol=1e-15)
    np.testing.assert_allclose(rr.upper, [3 * np.pi / 2, np.pi], atol=1e-14)
    box = rr.joint_box()
    np.testing.assert_array_equal(box.lower, rr.lower)
    assert not box.reflecting.any()


def test_rr_collision_links_are_unit_segments(rr):
    """Zero-radius unit cylinders make Coal's distance the exact point-to-segment distance."""
    geoms = rr.collision_model.geometryObjects
    assert len(geoms) == 2
    for g in geoms:
        assert isinstance(g.geometry, coal.Cylinder)
        assert g.geometry.radius == 0.0 and g.geometry.halfLength == pytest.approx(0.5)
    assert rr.visual_model is None
    assert load_robot("rr", visual=True).visual_model.ngeoms == 3


def test_rr_lipschitz_constant_is_sqrt5(rr):
    """The paper's K = sqrt(2² + 1²) for unit links; a larger K shrinks every safe ball."""
    np.testing.assert_allclose(joint_lipschitz_radii(rr), [2.0, 1.0], atol=1e-12)
    assert fk_lipschitz_constant(rr) == pytest.approx(np.sqrt(5.0), abs=1e-12)


def test_rr_sampled_jacobian_never_exceeds_k(rr):
    """K must bound every point Jacobian, else d_τ/K can overestimate the C-space distance."""
    k = fk_lipschitz_constant(rr)
    sigma = sampled_jacobian_norm(rr, n_configurations=400, seed=1)
    print(f"RR: max sampled sigma = {sigma:.6f}, K = {k:.6f}, ratio = {sigma / k:.6f}")
    assert sigma <= k * (1 + 1e-12)
    assert sigma >= 0.99 * k  # at q2 = 0 the tip's Jacobian norm is √5: K is tight for RR


def test_load_robot_unknown_name_lists_available():
    """A typo must say which names exist rather than fail somewhere in Pinocchio."""
    with pytest.raises(InvalidInputError) as err:
        load_robot("nope")
    for name in available_robots():
        assert name in str(err.value)
    assert err.value.name == "name_or_path"


def test_load_robot_missing_urdf_file_names_it(tmp_path):
    """A wrong path must be reported as such."""
    with pytest.raises(InvalidInputError, match=r"missing\.urdf"):
        load_robot(tmp_path / "missing.urdf")


def test_load_robot_from_path_equals_named_rr(rr):
    """Any URDF path works, so new arms need no registry entry to be tried."""
    other = load_robot(ROBOTS_DIR / "rr.urdf")
    assert other.planning_joints == rr.planning_joints
    np.testing.assert_array_equal(other.upper, rr.upper)


def test_panda_loads_with_seven_planning_joints_and_locked_fingers(panda):
    """Panda's fingers stay in the model (their boxes collide) but are not planned over."""
    assert panda.planning_joints == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.model.nq == 9
    fingers = {}
    for name in ("panda_finger_joint1", "panda_finger_joint2"):
        jid = panda.model.getJointId(name)
        iq = panda.model.idx_qs[jid]
        fingers[name] = (
            panda.model.joints[jid].shortname(),
            float(panda.model.lowerPositionLimit[iq]),
            float(panda.model.upperPositionLimit[iq]),
        )
        assert panda.q_neutral[iq] == panda.locked[name] == 0.04  # open, the default
    print(f"Panda fingers (type, lower [m], upper [m]): {fingers}")
    assert all(lim[1:] == (0.0, 0.04) for lim in fingers.values())
    assert panda.collision_model.ngeoms == 17
    assert np.all(panda.lower < panda.upper) and panda.lower.shape == (7,)


def test_panda_neutral_is_within_limits(panda):
    """Pinocchio's neutral q4 = 0 lies outside Panda's limits; the locked values must not."""
    q = panda.q_neutral
    assert np.all(q >= panda.model.lowerPositionLimit) and np.all(
        q <= panda.model.upperPositionLimit
    )


def test_configuration_fills_locked_joints(panda):
    """Planning vectors (n,) and batches (m, n) expand to full q with the locked values."""
    q = np.linspace(-0.5, 0.5, 7)
    full = panda.configuration(q)
    assert full.shape == (9,)
    np.testing.assert_array_equal(full[panda.q_index], q)
    np.testing.assert_array_equal(full[7:], [0.04, 0.04])
    assert panda.configuration(np.tile(q, (4, 1))).shape == (4, 9)
    with pytest.raises(InvalidInputError, match="shape"):
        panda.configuration(np.zeros(9))


def test_unlocking_panda_fingers_plans_nine_joints_and_srdf_prunes_pairs():
    """locked={} and srdf=True are the hooks the 7-DoF issue builds on."""
    full = load_robot("panda", locked={}, srdf=True)
    assert full.dim == 9
    n_all = full.collision_model.ngeoms * (full.collision_model.ngeoms - 1) // 2
    assert 0 < len(full.collision_model.collisionPairs) < n_all
    with pytest.raises(InvalidInputError, match="no_such_joint"):
        load_robot("panda", locked={"no_such_joint": 0.0})


def test_xarm7_loads_with_seven_planning_joints(xarm7):
    """xArm7 is the second 7-DoF target: all seven revolute joints, mesh collision geometry."""
    assert xarm7.planning_joints == tuple(f"joint{i}" for i in range(1, 8))
    assert xarm7.model.nq == 7 and xarm7.collision_model.ngeoms == 8
    print(
        f"xArm7 limits [rad]: lower {xarm7.lower.round(4).tolist()}, "
        f"upper {xarm7.upper.round(4).tolist()}"
    )


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_seven_dof_sampled_jacobian_never_exceeds_k(name, request):
    """The generic K (joint placements + hull radii) must also bound 7-DoF mesh arms."""
    robot = request.getfixturevalue(name)
    k = fk_lipschitz_constant(robot)
    sigma = sampled_jacobian_norm(robot, n_configurations=100, seed=2)
    print(f"{name}: max sampled sigma = {sigma:.4f}, K = {k:.4f}, ratio = {sigma / k:.3f}")
    assert 0 < sigma <= k


def test_panda_task_distance_changes_no_faster_than_k(panda):
    """Lipschitz property of d_τ itself (Coal on meshes): |Δd_τ| ≤ K |Δq| on random pairs."""
    rng = np.random.default_rng(3)
    scene = Scene((Obstacle("ball", "sphere", position=(0.4, 0.1, 0.5), radius=0.05),))
    k = fk_lipschitz_constant(panda)
    q = rng.uniform(panda.lower, panda.upper, size=(150, 7))
    dq = rng.normal(size=(150, 7)) * 0.05
    d0, d1 = task_distances(panda, scene, q), task_distances(panda, scene, q + dq)
    # 1e-5: Coal's GJK tolerance on meshes (1e-6) on each side, with room.
    assert np.all(np.abs(d1 - d0) <= k * np.linalg.norm(dq, axis=1) + 1e-5)
