"""Pair tables: the self pairs that one or two revolute joints move, as certified lookups.

The lookup is checked against sets whose torus distance is known in closed form; a UR5 table,
built here from Coal, against Coal at seeded angles and at points within its value; the
cache's spot check against tables shifted and scaled up; and a UR5 domain that measures its
near pairs by tables against the same domain on balls.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.robot.mbm_robots import mbm_robot, mbm_scene
from wosmanip.domains.pair_tables import (
    PairTable,
    _PairDistance,
    never_problem,
    pair_table,
    table_joints,
    table_problem,
)
from wosmanip.domains.spheres import SphereCoverDomain
from wosmanip.robot.kinematics import pack_kinematics
from wosmanip.scene import Scene

TWO_PI = 2.0 * np.pi


def _torus_distance(theta, centre, radius):
    """Distance on the torus [0, 2π)^m from θ (k, m) to the closed ball (centre, radius)."""
    d = np.abs(theta - centre) % TWO_PI
    d = np.minimum(d, TWO_PI - d)
    return np.maximum(np.linalg.norm(d, axis=1) - radius, 0.0)


@pytest.mark.parametrize("m, size", [(1, 4096), (2, 256)])
def test_the_lookup_is_a_lower_bound_within_a_cell_diagonal_of_the_distance(m, size):
    """A table of the exact torus distance to a ball (centred near the seam, so that the
    lookup must wrap around 2π, and off the diagonal, so that swapped joints would show)
    reads at most that distance everywhere, angles outside [0, 2π) included, and at most a
    cell diagonal below it: the corner logic is tight."""
    centre, radius = np.array([0.2, 4.0])[:m], 0.5
    nodes = np.stack(np.meshgrid(*[np.arange(size) * TWO_PI / size] * m, indexing="ij"), -1)
    values = _torus_distance(nodes.reshape(-1, m), centre, radius).reshape((size,) * m)
    table = PairTable(geometries=(0, 1), columns=tuple(range(m)), rho=np.ones(m), size=size,
                      values=values, evaluations=0)  # fmt: skip
    rng = np.random.default_rng(5)
    theta = rng.uniform(-3 * np.pi, 3 * np.pi, size=(20_000, m))
    got = table.clearance(theta)
    exact = _torus_distance(theta, centre, radius)
    assert np.all(got <= exact + 1e-12), np.max(got - exact)
    assert np.all(got >= exact - table.step * np.sqrt(m)), np.min(got - exact)
    inside = exact == 0.0
    assert inside.sum() > 50 and np.all(got[inside] <= 0.0)


@pytest.fixture(scope="module")
def ur5_forearm_wrist():
    """The UR5's forearm / wrist 2 pair (14 mm apart over most of the box) and its table,
    built here from Coal (a few seconds)."""
    robot = mbm_robot("ur5")
    kin = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
    names = [g.name for g in robot.collision_model.geometryObjects]
    a, b = names.index("forearm_link_0"), names.index("wrist_2_link_0")
    objs = robot.collision_model.geometryObjects
    bodies = [kin.attach(int(objs[i].parentJoint), objs[i].placement)[0] for i in (a, b)]
    joints = table_joints(kin, *bodies)
    assert joints is not None and len(joints) == 2
    return robot, pair_table(robot, kin, a, b, joints)


def test_a_ur5_table_keeps_the_meshes_apart_within_its_value(ur5_forearm_wrist):
    """Where Coal finds the meshes in contact the table reads <= 0; within its value of a
    positive angle they are apart at every seeded point; and it is worth having: its median
    is above half a radian, where a Lipschitz ball of this pair (14 mm / 0.2 m/rad) is 0.07."""
    robot, table = ur5_forearm_wrist
    rng = np.random.default_rng(11)
    theta = rng.uniform(0.0, TWO_PI, size=(300, 2))
    values = table.clearance(theta)
    contacts, checked = _check_against_coal(robot, table, theta, values, rng)
    assert contacts >= 5 and checked >= 600
    assert np.median(values) > 0.5


def _check_against_coal(robot, table, theta, values, rng):
    """Assert that at each angle θ in contact (the meshes nearer than the table's margin, by
    Coal) the table's value is <= 0, and that at three seeded points within the value of each
    positive one they are apart; (angles in contact, points checked)."""
    distance = _PairDistance(robot, *table.geometries)
    q = np.zeros(robot.dim)
    cols = list(table.columns)
    contacts = checked = 0
    for t, v in zip(theta, values, strict=True):
        q[cols] = t
        distance.place(q)
        if not distance.apart(table.margin):
            contacts += 1
            assert v <= 0.0
        for _ in range(3 if v > 0 else 0):
            u = rng.normal(size=2)
            q[cols] = t + u / np.linalg.norm(u) * v * rng.random() ** 0.5
            distance.place(q)
            assert distance.apart(table.margin), f"contact {v} rad or nearer to {t}"
            checked += 1
    return contacts, checked


def _edge_of_contact(robot, table, seed, n=200):
    """Angles in contact (the meshes nearer than the table's margin, by Coal) a hair from free
    ones: bisections between seeded angles in contact and free ones."""
    distance = _PairDistance(robot, *table.geometries)
    q = np.zeros(robot.dim)
    cols = list(table.columns)

    def touching(t):
        q[cols] = t
        distance.place(q)
        return not distance.apart(table.margin)

    rng = np.random.default_rng(seed)
    theta = rng.uniform(0.0, TWO_PI, size=(5000, 2))
    hit = np.array([touching(t) for t in theta])
    inside, outside = theta[hit][:n], theta[~hit][:n]
    assert len(inside) == n
    edge = []
    for a, b in zip(inside, outside, strict=True):
        for _ in range(16):  # a in contact, b free
            mid = 0.5 * (a + b)
            a, b = (mid, b) if touching(mid) else (a, mid)
        edge.append(a)
    return np.array(edge)


def test_a_ur5_table_reads_contact_on_the_edge_of_contact(ur5_forearm_wrist):
    """Where a certificate that is too bold would show: angles in contact a hair from free
    ones all read <= 0."""
    robot, table = ur5_forearm_wrist
    values = table.clearance(_edge_of_contact(robot, table, 17))
    assert np.all(values <= 0.0), values.max()


def test_the_spot_check_rejects_a_table_shifted_or_scaled_up(ur5_forearm_wrist):
    """A cached table read back must pass ``table_problem``: its own values do, the same
    values plus 0.05 rad (contact read positive) or times 3 (points inside the value touch)
    do not."""
    robot, table = ur5_forearm_wrist
    assert table_problem(robot, table) is None
    for values in (table.values + 0.05, table.values * 3.0):
        wrong = PairTable(geometries=table.geometries, columns=table.columns, rho=table.rho,
                          size=table.size, values=values, evaluations=0)  # fmt: skip
        assert table_problem(robot, wrong) is not None


def test_a_ur5_domain_on_tables_drops_their_ball_pairs_and_reads_more_configurations_free():
    """With ``pair_tables`` the UR5's six pairs that one or two joints move leave the balls
    (two of them never touch and need no table); the same cover then reads more of the
    configurations Coal finds free with a positive clearance, and never one in contact."""
    robot, scene = mbm_robot("ur5"), mbm_scene("ur5")
    balls = SphereCoverDomain(robot, scene)
    tables = SphereCoverDomain(robot, scene, pair_tables=True)
    assert len(tables.table_pairs) == 6 and len(tables.pair_tables) == 4
    assert len(tables.pairs) < len(balls.pairs)
    rng = np.random.default_rng(3)
    q = rng.uniform(robot.lower, robot.upper, size=(400, robot.dim))
    exact = balls.exact_task_distance(q)  # every pair, tables' included (``_ball_pairs``: not)
    with_tables = tables.clearance(q)
    on_balls = balls.clearance(q)
    free = exact > 0
    assert not np.any(~free & (with_tables > 0))
    assert np.mean(with_tables[free] > 0) > np.mean(on_balls[free] > 0) + 0.3


def test_a_held_objects_pairs_stay_on_balls():
    """An object held on the UR5's wrist 3 link pairs with wrist 2 across one joint, but a table
    for it would be built inside a plan's budget: its pairs stay on balls, and the robot's own
    tables are those it has without the object."""
    from wosmanip.robot.attached import AttachedObject
    from wosmanip.scene import Obstacle

    robot = mbm_robot("ur5")
    box = Obstacle(name="box", type="box", half_extents=(0.02, 0.02, 0.05), position=(0, 0, 0.2))
    held = robot.attach(AttachedObject(name="box", link="wrist_3_link", shapes=(box,)))
    objs = held.collision_model.geometryObjects
    first = len(objs) - 1  # the box: the held geometry follows the robot's own
    bare = SphereCoverDomain(robot, Scene(()), pair_tables=True)
    domain = SphereCoverDomain(held, Scene(()), pair_tables=True)
    assert any(first in p for p in domain.geometry_pairs)
    assert not any(first in p for p in domain.table_pairs)
    assert domain.table_pairs == bare.table_pairs
    assert [t.geometries for t in domain.pair_tables] == [t.geometries for t in bare.pair_tables]


def test_a_table_with_a_margin_keeps_the_meshes_that_far_apart(ur5_forearm_wrist):
    """With a 5 mm margin (a domain's required clearance) contact means "nearer than 5 mm":
    within the table's value of a positive angle the meshes stay more than 5 mm apart, angles
    a hair nearer read <= 0, and it reads no more than the contact table anywhere."""
    robot, contact = ur5_forearm_wrist
    kin = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
    a, b = contact.geometries
    objs = robot.collision_model.geometryObjects
    bodies = [kin.attach(int(objs[i].parentJoint), objs[i].placement)[0] for i in (a, b)]
    table = pair_table(robot, kin, a, b, table_joints(kin, *bodies), margin=0.005)
    assert table.margin == 0.005
    rng = np.random.default_rng(19)
    theta = rng.uniform(0.0, TWO_PI, size=(300, 2))
    values = table.clearance(theta)
    assert np.all(values <= contact.clearance(theta) + 1e-12)
    near, checked = _check_against_coal(robot, table, theta, values, rng)
    assert near >= 5 and checked >= 600
    # Angles a hair nearer than 5 mm read <= 0: a table certified for contact alone reads them
    # positive (they are up to 5 mm / ρ from contact).
    edge = table.clearance(_edge_of_contact(robot, table, 23))
    assert np.all(edge <= 0.0), edge.max()


def test_the_never_check_passes_pairs_that_never_touch_and_rejects_one_that_does():
    """A pair cached as "never in contact" has no table, so nothing measures it: on load it is
    checked at seeded angles. The UR5's wrist 1 and wrist 2 against its FT sensor (built as
    never touching) pass; its forearm / wrist 2 and base / upper arm pairs, which touch at a
    few per cent of their angles, are caught."""
    robot = mbm_robot("ur5")
    domain = SphereCoverDomain(robot, Scene(()), pair_tables=True)
    names = [g.name for g in robot.collision_model.geometryObjects]
    columns = {t.geometries: t.columns for t in domain.pair_tables}
    never = [p for p in domain.table_pairs if p not in columns]
    assert sorted(names[b] for _, b in never) == ["fts_robotside_0", "fts_robotside_0"]
    kin = domain.kinematics
    objs = robot.collision_model.geometryObjects
    for a, b in never:
        bodies = [kin.attach(int(objs[i].parentJoint), objs[i].placement)[0] for i in (a, b)]
        joints = table_joints(kin, *bodies)
        assert never_problem(robot, a, b, [int(kin.q_index[j]) for j in joints]) is None
    for first, second in (("forearm_link_0", "wrist_2_link_0"),
                          ("base_link_0", "upper_arm_link_0")):  # fmt: skip
        pair = (names.index(first), names.index(second))
        problem = never_problem(robot, *pair, columns[pair])
        assert problem is not None and "the meshes touch at angles" in problem


def test_a_table_split_between_processes_is_the_table_built_in_one(monkeypatch):
    """The quadtree's first cells spread over forked processes give the same table, bit for
    bit, with the same count of Coal calls, as one process (the UR5's forearm / wrist 2 pair,
    at 2**7 finest cells a side to keep it short)."""
    import wosmanip.domains.pair_tables as pt

    robot = mbm_robot("ur5")
    kin = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
    names = [g.name for g in robot.collision_model.geometryObjects]
    a, b = names.index("forearm_link_0"), names.index("wrist_2_link_0")
    objs = robot.collision_model.geometryObjects
    joints = table_joints(kin, *[kin.attach(int(objs[i].parentJoint), objs[i].placement)[0]
                                 for i in (a, b)])  # fmt: skip
    monkeypatch.setattr(pt, "_workers", lambda: 1)
    one = pair_table(robot, kin, a, b, joints, levels=7, coarse=3, stored=7)
    here = []  # the cells this process measures itself: none, when the split forks

    def counted(job, cells):
        here.append(len(cells))
        return real(job, cells)

    real = pt._quadtree
    monkeypatch.setattr(pt, "_quadtree", counted)
    monkeypatch.setattr(pt, "_workers", lambda: 2)
    monkeypatch.setattr(pt, "PARALLEL_MIN_CELLS", 1)
    split = pair_table(robot, kin, a, b, joints, levels=7, coarse=3, stored=7)
    assert here == []
    assert one is not None and split is not None
    assert np.array_equal(one.values, split.values) and one.values.max() > 0
    assert split.evaluations == one.evaluations


def _table_in_a_worker(_):
    import wosmanip.domains.pair_tables as pt

    robot = mbm_robot("ur5")
    kin = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
    pt.PARALLEL_MIN_CELLS = 1  # the forked copy's, not this process's
    return pt.pair_table(robot, kin, 3, 5, (3, 4), levels=6, coarse=3, stored=6).evaluations


def test_a_table_builds_in_a_daemonic_pool_worker():
    """A multiprocessing.Pool worker may not fork children: its table is built in its own
    process, the same as here."""
    import multiprocessing as mp

    robot = mbm_robot("ur5")
    kin = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
    here = pair_table(robot, kin, 3, 5, (3, 4), levels=6, coarse=3, stored=6).evaluations
    with mp.get_context("fork").Pool(1) as pool:
        assert pool.map(_table_in_a_worker, [0]) == [here]
