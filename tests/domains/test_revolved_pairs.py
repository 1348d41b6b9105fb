"""The revolved bound of a self pair (``wosmanip.domains.spheres``, module docstring): a world-fixed
ball against a ball whose chain starts with a revolute joint about a world-fixed axis.

Checked on MotionBenchMaker's UR5, whose upper arm passes 15 mm from its round base, so that
the pan joint's speed term used to cap every clearance near 0.03 rad:

- d_rev is the distance from the moving centre to the circle that the root's turn sweeps the
  fixed centre along (a brute-force sweep of 20,000 angles), and K_rev drops exactly the root's
  term from K_st;
- the bound only raises the clearance (never lowers it, to the bit where it is not the larger),
  and raises it where the UR5 was capped;
- every configuration in the raised certified balls is free by exact Coal, including balls
  stepped along the root joint alone, which the new bound does not charge for;
- on the UR5 and on the Fetch (whose torso lifts the shoulder pan along its own axis), a turn
  of that joint leaves d_rev as it is, and no step moves it faster than K_rev;
- the kernel reads a pair row with the fixed group second as it reads it first.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.domains.test_sphere_cover_domain import _ball_points, _exact, _near_contact
from tests.robot.mbm_robots import mbm_robot
from wosmanip.domains import CompiledDistance, batched
from wosmanip.domains.spheres import _PAIR, SphereCoverDomain
from wosmanip.planning import make_domain
from wosmanip.scene import Scene


def _on_balls(name):
    """The robot's domain with every self pair on balls: the UR5's at the cover it planned with
    before its pair tables (1 cm candidates, 881 balls), where its base / upper arm pair, now a
    table, is the revolved bound's case."""
    robot = mbm_robot(name)
    if name == "ur5":
        return SphereCoverDomain(robot, Scene(obstacles=()), max_spheres=1024, cover_spacing=0.01)
    return make_domain(robot, Scene(obstacles=()), "spheres")


@pytest.fixture(scope="module")
def ur5():
    return _on_balls("ur5")


def _without_revolved(dom):
    """The domain's clearance with every revolved block switched off (the bound before it)."""
    data = dom.compiled.data.copy()
    op, npair = int(data[9]), int(data[8])
    for p in range(npair):
        data[op + _PAIR * p + 4] = 0.0
    return batched(CompiledDistance(dom.compiled.fn, data))


def _rotation(u, theta):
    k = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + np.sin(theta) * k + (1.0 - np.cos(theta)) * (k @ k)


def test_the_revolved_distance_is_the_distance_to_the_swept_circle(ur5):
    rng = np.random.default_rng(4)
    revolved = [p for p in range(len(ur5.pairs)) if ur5.revolved_pair(p) is not None]
    assert len(revolved) >= 8  # the base's groups against the arm's
    thetas = np.linspace(-np.pi, np.pi, 20_000, endpoint=False)
    for p in revolved[:: max(1, len(revolved) // 8)]:
        o, u, side, rz, k_rev = ur5.revolved_pair(p)
        ga, gb = (ur5.groups[i] for i in ur5.pairs[p])
        fixed, moving = (ga, gb) if side == 0 else (gb, ga)
        assert fixed.body < 0 <= moving.body
        s = int(rng.integers(len(fixed.radii)))
        c_s = fixed.centres[s]
        c_t = o + rng.normal(size=3) * 0.4
        swept = np.array([o + _rotation(u, t) @ (c_s - o) for t in thetas])
        brute = np.min(np.linalg.norm(swept - c_t, axis=1))
        h = (c_t - o) @ u
        rho = np.linalg.norm(c_t - o - h * u)
        np.testing.assert_allclose(rz[s], [np.linalg.norm(c_s - o - ((c_s - o) @ u) * u),
                                           (c_s - o) @ u], atol=1e-12)  # fmt: skip
        closed = np.hypot(rz[s, 0] - rho, rz[s, 1] - h)
        assert closed <= brute + 1e-12 and brute - closed < 1e-6
        # K_rev is K_st without the root joint's term.
        k_st = ur5.pair_lipschitz(p)
        root = ur5.kinematics.ancestors(moving.body)[0]
        rho_root = moving.rho[:, root]
        k_drop = np.sqrt(np.maximum(k_st**2 - (rho_root[None, :] if side == 0 else rho_root[:, None])
                                    ** 2, 0.0))  # fmt: skip
        np.testing.assert_allclose(k_rev, k_drop, rtol=1e-9, atol=1e-12)


def test_the_bound_only_raises_the_clearance_and_its_balls_are_free(ur5):
    robot = ur5.robot
    rng = np.random.default_rng(17)
    q = np.vstack([rng.uniform(robot.lower, robot.upper, size=(3000, robot.dim)),
                   _near_contact(ur5, rng, 300, width=0.02)])  # fmt: skip
    new, old = ur5.clearance(q), _without_revolved(ur5)(q)
    assert np.all(new >= old)
    raised = (new > old) & (old > 0)
    # The UR5's cap: most free configurations gain, by a factor of about 1.7 at the median.
    assert raised.sum() > 0.5 * np.sum(old > 0)
    assert np.median(new[raised] / old[raised]) > 1.3
    centres, radii = q[raised][:150], new[raised][:150]
    pan = np.zeros(robot.dim)  # the root joint alone: the UR5's shoulder pan, packed first
    pan[int(ur5.kinematics.q_index[0])] = 1.0
    points = [_ball_points(rng, c, r, 2, 2) for c, r in zip(centres, radii, strict=True)]
    points += [c + s * (1 - 1e-9) * r * pan for c, r in zip(centres, radii, strict=True)
               for s in (-1.0, 1.0)]  # fmt: skip
    points = np.vstack(points)
    points = points[np.all((points >= robot.lower) & (points <= robot.upper), axis=1)]
    assert len(points) > 500
    _, exact = _exact(ur5, points)
    assert np.all(exact > 0), f"{np.sum(exact <= 0)} configurations in certified balls collide"


@pytest.mark.parametrize("name", ["ur5", "fetch"])
def test_the_revolved_distance_moves_no_faster_than_k_rev(name):
    """The premise of the bound, at the ball pairs themselves (Pinocchio's ball centres, not the
    kernel): some joint (the UR5's shoulder pan; the Fetch's, which its torso lifts along the
    pan axis) turns without changing d_rev, and a step δ of any joints changes it by at most
    K_rev |δ|."""
    dom = _on_balls(name)
    robot = dom.robot
    rng = np.random.default_rng(23)
    starts = np.cumsum([0] + [len(g.radii) for g in dom.groups])

    def d_rev(centres, p, rev):
        o, u = rev[0], rev[1]
        a, b = dom.pairs[p]
        ca, cb = centres[starts[a] : starts[a + 1]], centres[starts[b] : starts[b + 1]]
        ra, rb = dom.groups[a].radii, dom.groups[b].radii

        def rz(c):
            h = (c - o) @ u
            return np.linalg.norm(c - o - h[:, None] * u, axis=1), h

        (pa, za), (pb, zb) = rz(ca), rz(cb)
        return np.hypot(pa[:, None] - pb[None, :], za[:, None] - zb[None, :]) - ra[:, None] - rb

    revolved = {p: r for p in range(len(dom.pairs)) if (r := dom.revolved_pair(p)) is not None}
    assert len(revolved) >= 8
    worst = 0.0
    for _ in range(30):
        q = rng.uniform(robot.lower, robot.upper)
        step = rng.normal(size=robot.dim)
        step *= 0.02 / np.linalg.norm(step)
        c0, c_step = dom.ball_centres(q), dom.ball_centres(q + step)
        turned = [dom.ball_centres(q + 0.1 * np.eye(robot.dim)[j]) for j in range(robot.dim)]
        for p, rev in revolved.items():
            d0 = d_rev(c0, p, rev)
            assert any(np.allclose(d_rev(c, p, rev), d0, rtol=0, atol=1e-12) for c in turned)
            change = np.abs(d_rev(c_step, p, rev) - d0)
            assert np.all(change <= rev[4] * 0.02 + 1e-12)
            worst = max(worst, float(np.max(change / (rev[4] * 0.02 + 1e-300))))
    assert worst > 0.2  # the constants are not loose by orders of magnitude


def test_a_pair_with_the_fixed_group_second_reads_the_same(ur5):
    """The kernel's other side (the fixed group second in its pair row: no robot here packs it
    so, but a cover may): every revolved pair row swapped, its weight blocks transposed and its
    side flag set, gives the same clearance up to the rounding of the radii's sum."""
    data = ur5.compiled.data.copy()
    op, npair = int(data[9]), int(data[8])
    swapped = 0
    for p in range(npair):
        e = op + _PAIR * p
        rev = int(data[e + 4])
        if rev == 0:
            continue
        ga, gb = (ur5.groups[i] for i in ur5.pairs[p])
        na, nb = len(ga.radii), len(gb.radii)
        assert data[rev + 6] == 0.0  # packed with the fixed group first
        w = int(data[e + 3])
        data[w : w + na * nb] = data[w : w + na * nb].reshape(na, nb).T.reshape(-1)
        wrev = rev + 7 + 2 * na
        data[wrev : wrev + na * nb] = data[wrev : wrev + na * nb].reshape(na, nb).T.reshape(-1)
        data[e], data[e + 1], data[rev + 6] = data[e + 1], data[e], 1.0
        swapped += 1
    assert swapped >= 8
    robot = ur5.robot
    q = np.random.default_rng(31).uniform(robot.lower, robot.upper, size=(3000, robot.dim))
    got = batched(CompiledDistance(ur5.compiled.fn, data))(q)
    np.testing.assert_allclose(got, ur5.clearance(q), rtol=0, atol=1e-9)
    assert np.sum(got > _without_revolved(ur5)(q)) > 500  # the swapped rows still raise it
