"""The compiled mesh-cover loops compute what the numpy code before them computed, bit for bit.

Shipped and cached covers are keyed by their inputs, not by how they were computed: a faster
build must give the same balls, or a named robot's plans would change with the next cache miss.
The numpy reference below is the code the compiled loops replaced (``_MeshCoverer`` at b925f61:
a KD-tree query per candidate for the need matrix, a scipy-sparse greedy set cover per level,
and a dense (sub-triangles x balls) farthest-vertex matrix for every ball count).
"""

from __future__ import annotations

import coal
import numpy as np
import pytest
from scipy.sparse import csr_matrix

from tests.robot.mbm_robots import mbm_robot
from wosmanip.robot import load_robot
from wosmanip.robot.meshes import mesh_triangles
from wosmanip.robot.spheres import _MAX_BALLS, _MeshCoverer


def _reference_need(cov: _MeshCoverer) -> csr_matrix:
    e_max = max(cov.LEVELS)
    sub = cov.sub
    spread = np.linalg.norm(sub - cov.centroids[:, None], axis=2).max(axis=1)
    smax = float(spread.max())
    rows, cols, vals = [], [], []
    for i, (c, d) in enumerate(zip(cov.cand, cov.cdepth, strict=True)):
        idx = np.asarray(cov.tree.query_ball_point(c, d + e_max + smax), dtype=np.intp)
        if not len(idx):
            continue
        need = np.sqrt(np.max(np.sum((sub[idx] - c) ** 2, axis=2), axis=1)) - d
        keep = need <= e_max
        rows.append(np.full(int(keep.sum()), i))
        cols.append(idx[keep])
        vals.append(need[keep])
    shape = (len(cov.cand), len(sub))
    if not rows:
        return csr_matrix(shape, dtype=np.float32)
    return csr_matrix((np.concatenate(vals).astype(np.float32),
                       (np.concatenate(rows), np.concatenate(cols))), shape=shape)  # fmt: skip


def _reference_order(need: csr_matrix, e: float, cdepth, n_sub: int) -> list[int]:
    mask = need.copy()
    mask.data = (mask.data <= e).astype(np.float32)
    mask.eliminate_zeros()
    rows, cols = mask.tocsr(), mask.tocsc()
    uncovered = np.ones(n_sub, dtype=bool)
    gains = np.asarray(rows.sum(axis=1)).ravel()
    chosen: list[int] = []
    while len(gains) and gains.max() > 0 and len(chosen) < _MAX_BALLS:
        best = np.flatnonzero(gains == gains.max())
        i = int(best[np.argmax(cdepth[best])])
        row = rows.indices[rows.indptr[i] : rows.indptr[i + 1]]
        new = row[uncovered[row]]
        uncovered[new] = False
        chosen.append(i)
        gains -= np.asarray(cols[:, new].sum(axis=1)).ravel().astype(gains.dtype)
    if not chosen and len(cdepth):
        chosen = [int(np.argmax(cdepth))]
    return chosen


def _reference_balls(cov: _MeshCoverer, orders: dict, n: int):
    best = None
    for e in cov.LEVELS:
        seq = orders[e][:n]
        if not seq:
            continue
        cen, dep = cov.cand[seq], cov.cdepth[seq]
        _, radii, used = cov._assign(cen, dep)  # the dense matrix of every ball
        excess = radii - dep
        score = (float(excess[used].max()), float(excess[used].mean()))
        if best is None or score < best[0]:
            best = (score, cen[used], radii[used], excess[used])
    return best[1:]


def _box_mesh(half):
    """The 12 triangles of a box: symmetric, so equal distances (ties) are common."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1), (2, 3, 7),
             (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]  # fmt: skip
    return corners[np.array(faces)]


def _meshes():
    """A few meshes of different kinds: Panda's hand (subdivided), a Robotiq knuckle (many small
    triangles), Fetch's gripper finger (12 triangles), a box."""
    panda = load_robot("panda").collision_model.geometryObjects
    out = [
        ("panda/" + g.name, mesh_triangles(g.geometry))
        for g in panda
        if isinstance(g.geometry, coal.BVHModelBase) and g.name.startswith("panda_hand")
    ]
    for name, geom in (("ur5", "robotiq_85_left_knuckle_link_0"),
                       ("fetch", "l_gripper_finger_link_0")):  # fmt: skip
        try:
            objs = mbm_robot(name).collision_model.geometryObjects
        except pytest.skip.Exception:
            continue
        g = next(o for o in objs if o.name == geom)
        out.append((f"{name}/{geom}", mesh_triangles(g.geometry)))
    out.append(("box", _box_mesh(np.array([0.04, 0.03, 0.02]))))
    return out


@pytest.fixture(scope="module")
def meshes():
    return _meshes()


def test_compiled_need_matrix_and_orders_equal_the_numpy_reference(meshes):
    """The need matrix (pattern and float32 values) and every level's greedy order."""
    assert len(meshes) >= 2
    for name, tris in meshes:
        cov = _MeshCoverer(tris, 0.01)
        ref = _reference_need(cov)
        ref.sort_indices()
        indptr, indices, data = cov.need
        np.testing.assert_array_equal(indptr, ref.indptr, err_msg=name)
        np.testing.assert_array_equal(indices, ref.indices, err_msg=name)
        assert data.dtype == np.float32 and data.tobytes() == ref.data.tobytes(), name
        for e in cov.LEVELS:
            assert cov._order(e) == _reference_order(ref, e, cov.cdepth, len(cov.sub)), (name, e)


def test_incremental_balls_equal_the_dense_assignment_bit_for_bit(meshes):
    """balls(n) for every count the refinement visits, and the final polished cover."""
    for name, tris in meshes:
        cov = _MeshCoverer(tris, 0.01)
        orders = {e: cov._order(e) for e in cov.LEVELS}
        n = cov.min_count
        while n is not None and n <= 12:
            got = cov.balls(n)
            want = _reference_balls(cov, orders, n)
            for g, w in zip(got, want, strict=True):
                assert g.shape == w.shape and g.tobytes() == w.tobytes(), (name, n)
            n = cov.next_count(n)
        # Counts asked out of order (a smaller one after larger ones) start the level over.
        again = _MeshCoverer(tris, 0.01)
        for n in (7, 3, 5):
            for g, w in zip(again.balls(n), _reference_balls(cov, orders, n), strict=True):
                assert g.tobytes() == w.tobytes(), (name, n)


def test_ties_go_to_the_first_ball_as_argmin_gives_them():
    """A sub-triangle equally far (less depth) from two balls belongs to the first, as the dense
    argmin has it: two centres mirrored about the box's middle plane, at equal depth, tie on
    every sub-triangle symmetric about that plane."""
    cov = _MeshCoverer(_box_mesh(np.array([0.04, 0.03, 0.02])), 0.01)
    c = np.array([0.01, 0.002, 0.001])
    cov.cand = np.array([c, c * [-1, 1, 1], [0.0, 0.0, 0.0]])
    cov.cdepth = np.array([0.01, 0.01, 0.02])
    cov._prefix, cov._columns = {}, {}
    far = cov._far(cov.cand[:2])
    assert np.sum(far[:, 0] == far[:, 1]) >= 4  # the ties this test is about
    for seq in ([0, 1], [1, 0], [0, 1, 2], [2, 1, 0]):
        want = cov._assign(cov.cand[seq], cov.cdepth[seq])
        got = cov._assign_prefix(0.01, seq)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)


def test_levels_are_compared_in_float32_as_numpy_compared_them():
    """numpy compared the float32 need matrix with each level (a Python float) in float32, so a
    need stored as float32(0.002) > 0.002 is held at level 0.002; the kernel must agree."""
    cov = _MeshCoverer(_box_mesh(np.array([0.04, 0.03, 0.02])), 0.01)
    indptr, indices, data = cov.need
    data = data.copy()
    data[::3] = np.float32(0.002)  # just above 0.002 in float64
    assert float(np.float32(0.002)) > 0.002
    cov.need, cov._need_columns, cov._orders = (indptr, indices, data), None, {}
    ref = csr_matrix((data, indices, indptr), shape=(len(cov.cand), len(cov.sub)))
    assert cov._order(0.002) == _reference_order(ref, 0.002, cov.cdepth, len(cov.sub))
    assert len(cov._order(0.002)) > 1
