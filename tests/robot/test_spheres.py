"""Packed forward kinematics, axis-distance bounds and conservative sphere covers of robot links."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.robot import load_robot
from wosmanip.robot.kinematics import axis_distance_bounds, forward_kinematics, pack_kinematics
from wosmanip.robot.meshes import mesh_triangles
from wosmanip.robot.spheres import cover_geometry, robot_sphere_cover


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name) for name in ("panda", "xarm7", "rr")}


def _pin_placements(model, q_full, ids):
    data = model.createData()
    pin.forwardKinematics(model, data, q_full)
    return (np.array([data.oMi[j].rotation for j in ids]),
            np.array([data.oMi[j].translation for j in ids]))  # fmt: skip


# ------------------------------------------------------------------------------------------ FK
@pytest.mark.parametrize("name", ["panda", "xarm7", "rr"])
def test_packed_fk_matches_pinocchio_on_random_configurations(robots, name):
    """The compiled distance trusts this FK for every ball centre: it must equal Pinocchio's."""
    robot = robots[name]
    packed = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
    rng = np.random.default_rng(11)
    for q in rng.uniform(-2 * np.pi, 2 * np.pi, size=(200, robot.dim)):
        rot, trans = forward_kinematics(packed, q)
        ref_r, ref_t = _pin_placements(robot.model, robot.configuration(q), packed.joint_ids)
        np.testing.assert_allclose(rot, ref_r, rtol=0, atol=1e-12)
        np.testing.assert_allclose(trans, ref_t, rtol=0, atol=1e-12)


def _mixed_model():
    """A tree with every supported joint type and a locked joint between planning joints."""
    model = pin.Model()
    rng = np.random.default_rng(3)

    def placement():
        axis = rng.normal(size=3)
        rot = pin.AngleAxis(rng.uniform(-np.pi, np.pi), axis / np.linalg.norm(axis)).matrix()
        return pin.SE3(rot, rng.normal(scale=0.3, size=3))

    unit = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    j1 = model.addJoint(0, pin.JointModelRZ(), placement(), "rz")
    j2 = model.addJoint(j1, pin.JointModelRevoluteUnaligned(unit), placement(), "ru")
    j3 = model.addJoint(j2, pin.JointModelPX(), placement(), "locked_px")
    j4 = model.addJoint(j3, pin.JointModelPrismaticUnaligned(unit), placement(), "pu")
    j5 = model.addJoint(j4, pin.JointModelRUBY(), placement(), "ruby")
    model.addJoint(j2, pin.JointModelRX(), placement(), "branch_rx")
    model.addJoint(j5, pin.JointModelRevoluteUnboundedUnaligned(), placement(), "rubu")
    return model


def test_packed_fk_handles_unaligned_prismatic_continuous_and_locked_joints():
    """Other arms bring other joint types; locked joints must fold in at their locked value."""
    model = _mixed_model()
    planning = ["rz", "ru", "pu", "ruby", "branch_rx", "rubu"]
    ids = [model.getJointId(n) for n in planning]
    rng = np.random.default_rng(5)
    q_locked = pin.neutral(model)
    q_locked[model.idx_qs[model.getJointId("locked_px")]] = 0.37
    packed = pack_kinematics(model, planning, q_locked)
    for q in rng.uniform(-np.pi, np.pi, size=(100, len(planning))):
        full = q_locked.copy()
        for value, jid in zip(q, ids, strict=True):
            iq = model.idx_qs[jid]
            if model.nqs[jid] == 2:  # continuous: (cos, sin) in Pinocchio, the angle here
                full[iq : iq + 2] = np.cos(value), np.sin(value)
            else:
                full[iq] = value
        rot, trans = forward_kinematics(packed, q)
        ref_r, ref_t = _pin_placements(model, full, packed.joint_ids)
        np.testing.assert_allclose(rot, ref_r, rtol=0, atol=1e-12)
        np.testing.assert_allclose(trans, ref_t, rtol=0, atol=1e-12)


def test_packing_rejects_a_planning_joint_it_cannot_move():
    """A spherical planning joint has no one-angle FK: silently mis-packing it would be unsafe."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(InvalidInputError, match="ball"):
        pack_kinematics(model, ["ball"], pin.neutral(model))


# ------------------------------------------------------------------------ axis-distance bounds
@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_axis_distance_bounds_hold_over_all_configurations(robots, name):
    """ρ_j must bound the point's distance to joint j's axis everywhere, or K_s is unsafe."""
    robot = robots[name]
    packed = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
    rng = np.random.default_rng(2)
    worst = 0.0
    for body in range(packed.n_joints):
        point = rng.normal(scale=0.1, size=3)
        rho = axis_distance_bounds(packed, body, point)
        anc = packed.ancestors(body)
        assert np.all(rho[[j for j in range(packed.n_joints) if j not in anc]] == 0)
        seen = np.zeros(packed.n_joints)
        for q in rng.uniform(-np.pi, np.pi, size=(1500, robot.dim)):
            rot, trans = forward_kinematics(packed, q)
            p = rot[body] @ point + trans[body]
            for j in anc:
                a, d = rot[j] @ packed.axes[j], p - trans[j]
                seen[j] = max(seen[j], float(np.linalg.norm(d - (d @ a) * a)))
        assert np.all(seen[anc] <= rho[anc]), (body, seen[anc], rho[anc])
        worst = max(worst, float(np.max(seen[anc] / rho[anc])))
    print(f"\n{name}: largest sampled distance / bound = {worst:.3f}")
    assert worst > 0.9  # the bound is meant to be tight, not merely safe


# ------------------------------------------------------------------------------- sphere covers
def _coal_point_distances(geometry, points):
    """Coal's signed distance from points (radius-0 spheres) to a geometry in its own frame."""
    point = coal.Sphere(0.0)
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    res = coal.DistanceResult()
    out = np.empty(len(points))
    for k, p in enumerate(points):
        res.clear()
        out[k] = coal.distance(point, coal.Transform3s(np.eye(3), p), geometry,
                               coal.Transform3s(), req, res)  # fmt: skip
    return out


def _cover_lower_bound(centres, radii, points):
    return np.min(np.linalg.norm(points[:, None] - centres[None], axis=2) - radii[None], axis=1)


def _check_cover(geometry, centres, radii, points):
    exact = _coal_point_distances(geometry, points)
    lower = _cover_lower_bound(centres, radii, points)
    outside = exact > 0
    # Never farther than the geometry; inside (contact) the cover must see contact too.
    assert np.all(lower[outside] <= exact[outside] + 1e-9), np.max(lower[outside] - exact[outside])
    assert np.all(lower[~outside] <= 1e-12)
    return exact, lower


@pytest.mark.parametrize("geometry", [
    coal.Sphere(0.07),
    coal.Box(0.3, 0.08, 0.02),
    coal.Capsule(0.04, 0.5),
    coal.Cylinder(0.05, 0.3),
    coal.Cylinder(0.0, 1.0),
], ids=["sphere", "box", "capsule", "cylinder", "segment"])  # fmt: skip
@pytest.mark.parametrize("n", [1, 3, 8])
def test_primitive_covers_hold_the_solid(geometry, n):
    """A ball cover that misses part of a link would let that part touch an obstacle unseen."""
    centres, radii, excess = cover_geometry(geometry, max_spheres=n)
    assert len(radii) <= n and np.all(excess >= -1e-12)
    rng = np.random.default_rng(n)
    geometry.computeLocalAABB()
    lo, hi = np.asarray(geometry.aabb_local.min_), np.asarray(geometry.aabb_local.max_)
    axis = np.column_stack([np.zeros(200), np.zeros(200), rng.uniform(lo[2], hi[2], 200)])
    points = np.vstack([rng.uniform(lo - 0.05, hi + 0.05, size=(3000, 3)), axis])
    exact, _ = _check_cover(geometry, centres, radii, points)
    assert np.any(exact <= 0) and np.any(exact > 0)  # both sides were probed


def _surface_probes(tris, rng, n):
    """Points on and near a triangle mesh: on the surface, and pushed out or in by up to 3 cm."""
    k = rng.integers(len(tris), size=n)
    u = rng.random((n, 2))
    flip = u.sum(axis=1) > 1
    u[flip] = 1 - u[flip]
    t = tris[k]
    on = t[:, 0] + u[:, :1] * (t[:, 1] - t[:, 0]) + u[:, 1:] * (t[:, 2] - t[:, 0])
    step = rng.normal(size=(n, 3))
    step *= rng.uniform(0.0, 0.03, size=(n, 1)) / np.linalg.norm(step, axis=1, keepdims=True)
    return np.vstack([on[: n // 4], on[n // 4 :] + step[n // 4 :], tris.reshape(-1, 3)[:200]])


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_mesh_covers_are_never_farther_than_the_mesh(robots, name):
    """The fast distance is a lower bound only if every link's cover holds its mesh surface."""
    robot = robots[name]
    objs = robot.collision_model.geometryObjects
    moving = [i for i, g in enumerate(objs) if g.parentJoint != 0]
    covers = robot_sphere_cover(robot, max_spheres=64, geometries=moving)
    rng = np.random.default_rng(8)
    counted = 0
    for cov in covers:
        gobj = objs[cov.geometry_index]
        if not isinstance(gobj.geometry, coal.BVHModelBase):
            continue
        rot, trans = np.asarray(gobj.placement.rotation), np.asarray(gobj.placement.translation)
        # The cover lives in the joint frame; probe in the geometry frame Coal measures in.
        centres = (cov.centres - trans) @ rot
        points = _surface_probes(mesh_triangles(gobj.geometry), rng, 1200)
        _check_cover(gobj.geometry, centres, cov.radii, points)
        counted += 1
    assert counted >= 7
    excess = np.concatenate([c.excess for c in covers])
    print(
        f"\n{name}: {sum(len(c) for c in covers)} balls on {len(covers)} moving geometries, "
        f"mean excess {1e3 * excess.mean():.1f} mm, largest {1e3 * excess.max():.1f} mm"
    )


def test_the_sphere_budget_is_respected_and_buys_tightness(robots):
    """max_spheres is the speed/tightness knob: more balls must not reach farther out."""
    robot = robots["panda"]
    moving = [i for i, g in enumerate(robot.collision_model.geometryObjects) if g.parentJoint]
    few = robot_sphere_cover(robot, max_spheres=24, geometries=moving)
    many = robot_sphere_cover(robot, max_spheres=96, geometries=moving)
    n_few, n_many = sum(len(c) for c in few), sum(len(c) for c in many)
    assert n_few <= 24 < n_many <= 96
    assert max(c.excess.max() for c in many) < max(c.excess.max() for c in few)


def test_cover_arguments_are_checked(robots):
    """Bad budgets or indices must fail loudly, naming the argument."""
    with pytest.raises(InvalidInputError, match="max_spheres"):
        robot_sphere_cover(robots["rr"], max_spheres=0)
    with pytest.raises(InvalidInputError, match="out of range"):
        robot_sphere_cover(robots["rr"], geometries=[7])
