"""Point-cloud obstacles: the files they read, their bad input, and their exact distance.

The distance of a ``points`` obstacle (the union of balls of radius point_radius around its
points) is checked against a brute-force minimum over every point, and against the box whose
surface the points were sampled on.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from wosmanip.errors import InvalidInputError
from wosmanip.scene import Obstacle, Scene, load_scene
from wosmanip.scene.cloud_tree import LEAF, cloud_bounds, pack_cloud, packed_cloud_distances
from wosmanip.scene.sampling import scene_as_points, surface_points
from wosmanip.scene.sdf import obstacle_rows, obstacle_signed_distance, pack_obstacles

RNG_SEED = 24


def _cloud(n=500, seed=RNG_SEED):
    return np.random.default_rng(seed).normal(size=(n, 3)) * [0.3, 0.2, 0.1] + [0.5, 0, 0.3]


# ------------------------------------------------------------------------------------ files
def _write_ply_ascii(path, pts, extra_face=True):
    lines = ["ply", "format ascii 1.0", "comment made by the test", f"element vertex {len(pts)}",
             "property float x", "property float y", "property float z", "property uchar red"]  # fmt: skip
    if extra_face:
        lines += ["element face 1", "property list uchar int vertex_indices"]
    lines.append("end_header")
    lines += [f"{x:.17g} {y:.17g} {z:.17g} 7" for x, y, z in pts]
    if extra_face:
        lines.append("3 0 1 2")
    path.write_text("\n".join(lines) + "\n")


def _write_ply_binary(path, pts):
    # A fixed-size element before the vertices (skipped by its size), double coordinates and
    # a normal after them.
    header = ("ply\nformat binary_little_endian 1.0\nelement camera 1\nproperty float fx\n"
              f"element vertex {len(pts)}\nproperty double x\nproperty double y\n"
              "property double z\nproperty float nx\nend_header\n")  # fmt: skip
    rec = np.zeros(len(pts), dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("nx", "<f4")])
    rec["x"], rec["y"], rec["z"] = pts.T
    path.write_bytes(header.encode() + np.float32(1.5).tobytes() + rec.tobytes())


def _write_pcd(path, pts, binary):
    header = ["# .PCD v0.7", "VERSION 0.7", "FIELDS x y z rgb", "SIZE 8 8 8 4", "TYPE F F F U",
              "COUNT 1 1 1 1", f"WIDTH {len(pts)}", "HEIGHT 1", "VIEWPOINT 0 0 0 1 0 0 0",
              f"POINTS {len(pts)}", f"DATA {'binary' if binary else 'ascii'}"]  # fmt: skip
    if binary:
        rec = np.zeros(len(pts), dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("c", "<u4")])
        rec["x"], rec["y"], rec["z"] = pts.T
        path.write_bytes(("\n".join(header) + "\n").encode() + rec.tobytes())
    else:
        rows = [f"{x:.17g} {y:.17g} {z:.17g} 4294967295" for x, y, z in pts]
        path.write_text("\n".join(header + rows) + "\n")


def test_npy_ply_pcd_and_inline_give_the_same_points(tmp_path):
    pts = _cloud(50)
    np.save(tmp_path / "c.npy", pts)
    _write_ply_ascii(tmp_path / "a.ply", pts)
    _write_ply_binary(tmp_path / "b.ply", pts)
    _write_pcd(tmp_path / "a.pcd", pts, binary=False)
    _write_pcd(tmp_path / "b.pcd", pts, binary=True)
    inline = ", ".join(f"[{x:.17g}, {y:.17g}, {z:.17g}]" for x, y, z in pts)
    entries = [f"  - {{name: {n}, type: points, file: {n}, point_radius: 0.005}}"
               for n in ("c.npy", "a.ply", "b.ply", "a.pcd", "b.pcd")]  # fmt: skip
    entries.append(f"  - {{name: inline, type: points, points: [{inline}], point_radius: 0.005}}")
    (tmp_path / "s.yaml").write_text("obstacles:\n" + "\n".join(entries) + "\n")
    scene = load_scene(tmp_path / "s.yaml")  # relative files: from the YAML file's folder
    assert len(scene) == 6
    for o in scene.obstacles:
        assert o.type == "points" and o.point_radius == 0.005
        np.testing.assert_array_equal(o.points(), pts)  # ASCII numbers are read as written


def test_the_pose_moves_the_points():
    pts = _cloud(20)
    s = np.sqrt(0.5)
    o = Obstacle("c", "points", cloud=pts, position=(1, 2, 3), orientation=(0, 0, s, s))
    expected = pts @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]).T + [1, 2, 3]
    np.testing.assert_allclose(o.points(), expected, atol=1e-15)
    lo, hi = o.aabb()
    np.testing.assert_allclose(lo, expected.min(axis=0))
    np.testing.assert_allclose(hi, expected.max(axis=0))
    assert o.point_radius == 0.0  # the points themselves by default
    assert o == Obstacle("c", "points", cloud=pts.copy(), position=(1, 2, 3),
                         orientation=(0, 0, s, s))  # fmt: skip
    assert hash(o) == hash(Obstacle("c", "points", cloud=pts.copy(), position=(1, 2, 3),
                                    orientation=(0, 0, s, s)))  # fmt: skip


@pytest.mark.parametrize(
    ("entry", "words"),
    [
        ("points: []", "is empty"),
        ("points: [[0, 0, .nan]]", "NaN or inf"),
        ("points: [[0, 0, 0], [1, .inf, 0]]", "point 1"),
        ("points: [[0, 0]]", "shape (N, 3)"),
        ("points: [[0, 0, 0]], point_radius: -0.1", "'point_radius' must be a finite number >= 0"),
        ("points: [[0, 0, 0]], point_radius: .inf", "'point_radius' must be a finite number >= 0"),
        ("points: [[0, 0, 0]], point_radius: .nan", "'point_radius' must be a finite number >= 0"),
        ("file: missing.npy", "missing.npy"),
        ("file: cloud.txt", "not a point file"),
        ("file: nan.npy", "NaN or inf"),
        ("file: flat.npy", "shape (N, 3)"),
        ("file: empty.npy", "is empty"),
        ("file: bad.ply", "not a valid .ply"),
        ("file: zip.pcd", "binary_compressed"),
        ("file: c.npy, points: [[0, 0, 0]]", "not both"),
        ("point_radius: 0.1", "missing required field 'file' or 'points'"),
    ],
)
def test_bad_clouds_are_one_clear_line(tmp_path, entry, words):
    np.save(tmp_path / "c.npy", _cloud(5))
    np.save(tmp_path / "nan.npy", np.array([[0.0, np.nan, 0.0]]))
    np.save(tmp_path / "flat.npy", np.zeros(6))
    np.save(tmp_path / "empty.npy", np.zeros((0, 3)))
    (tmp_path / "cloud.txt").write_text("0 0 0\n")
    (tmp_path / "bad.ply").write_text("ply\nformat ascii 1.0\nelement face 0\nend_header\n")
    (tmp_path / "zip.pcd").write_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                                      "POINTS 1\nDATA binary_compressed\n")  # fmt: skip
    (tmp_path / "s.yaml").write_text(f"obstacles:\n  - {{name: pc, type: points, {entry}}}\n")
    with pytest.raises(InvalidInputError) as err:
        load_scene(tmp_path / "s.yaml")
    message = str(err.value)
    assert words in message and "\n" not in message
    assert "s.yaml" in message and "'pc'" in message


# --------------------------------------------------------------------------------- distance
@pytest.mark.parametrize("n", [1, 2, LEAF, LEAF + 1, 1000, 20_000])
def test_tree_distance_is_the_brute_force_minimum(n):
    """Exact (the same float as a scan of every point) near the cloud, far from it, on a
    point and with a cut-off; duplicated and collinear points included."""
    rng = np.random.default_rng(n)
    pts = _cloud(n, seed=n)
    if n >= 1000:
        pts[: n // 10] = pts[n // 10 : 2 * (n // 10)]  # duplicates
        pts[-50:] = np.outer(np.linspace(0, 1, 50), [1.0, 0.5, 0.0])  # collinear
    block = pack_cloud(pts)
    near = pts[rng.integers(0, n, 300)] + rng.normal(size=(300, 3)) * 0.01
    far = rng.normal(size=(300, 3)) * 3.0
    on = pts[rng.integers(0, n, 20)]
    q = np.vstack([near, far, on])
    brute = np.sqrt(np.min(((q[:, None, :] - pts[None, :, :]) ** 2).sum(axis=2), axis=1)) \
        if n <= 1000 else cKDTree(pts).query(q)[0]  # fmt: skip
    got = packed_cloud_distances(block, q)
    np.testing.assert_allclose(got, brute, rtol=0, atol=1e-15)
    assert np.all(got[-20:] == 0.0)
    cut = packed_cloud_distances(block, q, cap=0.05)
    below = brute < 0.05 - 1e-12
    np.testing.assert_array_equal(cut[below], got[below])
    assert np.all(np.isinf(cut[brute > 0.05 + 1e-12]))


@pytest.mark.parametrize("spacing", [0.005, 0.02])
def test_the_culling_grid_brackets_the_distance_within_two_half_diagonals(spacing):
    """The grid's bounds hold the exact distance everywhere (in the grid and past its margin)
    and, in the grid, are within √3 steps h of it: each node is exact, and a query is at most
    √3/2 h from its node, on either side."""
    box = Obstacle("b", "box", position=(0.4, -0.1, 0.5), orientation=(0.2, -0.1, 0.3, 0.93),
                   half_extents=(0.3, 0.2, 0.02))  # fmt: skip
    pts = surface_points(box, spacing)
    block = pack_cloud(pts)
    g = 8 + 6 * int(block[2]) + 3 * len(pts)  # the grid's header (module layout)
    h = block[g + 3]
    rng = np.random.default_rng(RNG_SEED)
    near = pts[rng.integers(0, len(pts), 2000)] + rng.normal(size=(2000, 3)) * 0.03
    wide = rng.uniform(-0.4, 1.2, size=(3000, 3))
    q = np.vstack([near, wide, rng.normal(size=(200, 3)) * 4.0])
    exact = cKDTree(pts).query(q)[0]
    lo, hi = np.array([cloud_bounds(block, 0, *x) for x in q]).T
    assert np.all(lo <= exact) and np.all(exact <= hi)
    lo_grid, hi_grid = block[g : g + 3], block[g : g + 3] + (block[g + 4 : g + 7] - 1) * h
    inside = np.all((q >= lo_grid) & (q <= hi_grid), axis=1)
    assert inside.sum() > 2000 and (~inside).sum() > 100
    assert np.max((exact - lo)[inside]) <= np.sqrt(3) * h + 1e-9
    assert np.max((hi - exact)[inside]) <= np.sqrt(3) * h * 1.001 + 1e-9
    assert np.max((exact - lo)[inside]) > 0.2 * h  # the check is not empty: the nodes are h apart


def test_packed_cloud_rows_are_the_distance_to_the_union_of_balls():
    """sd = min_p |x - p| - point_radius, never above it (equal to rounding), for queries near
    and far; the rows of a scene without clouds are ``obstacle_rows``' and have no blocks."""
    rng = np.random.default_rng(3)
    pts, r = _cloud(3000), 0.004
    box = Obstacle("box", "box", position=(0, 0, -0.2), half_extents=(0.1, 0.2, 0.05))
    scene = Scene((box, Obstacle("pc", "points", cloud=pts, point_radius=r)))
    rows, blocks = pack_obstacles(scene)
    q = np.vstack([pts[rng.integers(0, 3000, 400)] + rng.normal(size=(400, 3)) * 0.003,
                   rng.normal(size=(400, 3))])  # fmt: skip
    sd = obstacle_signed_distance(rows, q, blocks)
    brute = cKDTree(pts).query(q)[0] - r
    assert np.all(sd[:, 1] <= brute + 1e-15)
    np.testing.assert_allclose(sd[:, 1], brute, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(
        sd[:, 0], obstacle_signed_distance(obstacle_rows(scene)[:1], q)[:, 0]
    )
    with pytest.raises(InvalidInputError, match="blocks"):
        obstacle_signed_distance(rows, q)
    # The bounding-box row of a cloud is a lower bound of its exact distance.
    assert np.all(obstacle_signed_distance(obstacle_rows(scene), q)[:, 1] <= sd[:, 1] + 1e-15)
    plain = Scene((box,))
    rows0, blocks0 = pack_obstacles(plain)
    np.testing.assert_array_equal(rows0, obstacle_rows(plain))
    assert blocks0.shape == (0,)


@pytest.mark.parametrize("spacing", [0.005, 0.02])
def test_cloud_of_a_box_is_within_the_sampling_gap_of_the_box(spacing):
    """Sampled on a box's surface, the cloud's distance from a point outside the box is at
    least the box's and at most the box's plus the gap (spacing / √2 on a face grid)."""
    s = np.sqrt(0.5)
    box = Obstacle("box", "box", position=(0.4, -0.1, 0.3), half_extents=(0.2, 0.05, 0.1),
                   orientation=(0.0, 0.0, np.sin(0.2), np.cos(0.2)))  # fmt: skip
    pts = surface_points(box, spacing)
    scene = Scene((box, Obstacle("pc", "points", cloud=pts)))
    rows, blocks = pack_obstacles(scene)
    rng = np.random.default_rng(7)
    q = rng.normal(size=(4000, 3)) * 0.3 + [0.4, -0.1, 0.3]
    sd = obstacle_signed_distance(rows, q, blocks)
    outside = sd[:, 0] > 0
    assert outside.sum() > 2000
    d_box, d_cloud = sd[outside, 0], sd[outside, 1]
    assert np.all(d_cloud >= d_box - 1e-12)
    assert np.all(d_cloud <= d_box + spacing * s + 1e-12)
    assert np.max(d_cloud - d_box) > 0.3 * spacing * s  # the bound is not vacuous
    del s


def test_scene_as_points_keeps_named_obstacles_apart():
    box = Obstacle("a", "box", position=(0, 0, 0), half_extents=(0.1, 0.1, 0.1))
    can = Obstacle("can", "cylinder", position=(1, 0, 0), radius=0.03, length=0.1)
    ball = Obstacle("ball", "sphere", position=(2, 0, 0), radius=0.05)
    floor = Obstacle("floor", "halfspace", normal=(0, 0, 1), position=(0, 0, -1))
    scene = Scene((box, can, ball, floor), allowed_collisions=frozenset({("can", "hand")}))
    pc = scene_as_points(scene, 0.01, point_radius=0.002)
    names = {o.name: o for o in pc.obstacles}
    assert set(names) == {"floor", "can", "cloud"} and names["floor"].type == "halfspace"
    assert names["can"].type == "points" and names["cloud"].point_radius == 0.002
    # Every sample lies on its shape's surface.
    rows = obstacle_rows(Scene((box, can, ball)))
    d = obstacle_signed_distance(rows, names["cloud"].points())
    assert np.all(np.min(np.abs(d), axis=1) < 1e-12)
    with pytest.raises(InvalidInputError, match="spacing"):
        surface_points(box, 0.0)
