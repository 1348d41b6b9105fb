"""The wosmanip scene format: every obstacle type, its errors, Coal distances and bounding boxes.

Also the example scenes of robots/scenes and the Panda request whose straight line hits the table.
"""

from __future__ import annotations

import dataclasses

import coal
import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.robot import ROBOTS_DIR, load_robot, task_distances
from wosmanip.scene import OBSTACLE_TYPES, Obstacle, Scene, load_motion_request, load_scene

SCENES = ROBOTS_DIR / "scenes"
S = float(np.sqrt(0.5))

# Unit cube [-0.5, 0.5]^3: 8 vertices, 12 outward triangles (indices from 0).
CUBE_V = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
CUBE_F = np.array(
    [
        [0, 1, 3],
        [0, 3, 2],
        [4, 6, 7],
        [4, 7, 5],
        [0, 4, 5],
        [0, 5, 1],
        [2, 3, 7],
        [2, 7, 6],
        [0, 2, 6],
        [0, 6, 4],
        [1, 5, 7],
        [1, 7, 3],
    ]
)


def _write(tmp_path, text, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _write_obj(path, vertices=CUBE_V, faces=CUBE_F):
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def _write_stl(path, vertices=CUBE_V, faces=CUBE_F):
    out = ["solid cube"]
    for f in faces:
        a, b, c = vertices[f]
        n = np.cross(b - a, c - a)
        n = n / np.linalg.norm(n)
        out += [f"  facet normal {n[0]:.17g} {n[1]:.17g} {n[2]:.17g}", "    outer loop"]
        out += [f"      vertex {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" for p in (a, b, c)]
        out += ["    endloop", "  endfacet"]
    out.append("endsolid cube")
    path.write_text("\n".join(out) + "\n")
    return path


def _dist(obstacle, point, radius=0.0):
    """Signed Coal distance between an obstacle and a ball (a point for radius 0) [m]."""
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    return coal.distance(
        obstacle.geometry(),
        obstacle.transform(),
        coal.Sphere(radius),
        coal.Transform3s(np.eye(3), np.asarray(point, dtype=float)),
        req,
        coal.DistanceResult(),
    )


# ------------------------------------------------------------------------------ every type parses
def test_every_obstacle_type_reads_with_its_sizes_and_pose(tmp_path):
    """One entry per type: the sizes and pose reach the Obstacle as written (or normalized)."""
    _write_obj(tmp_path / "cube.obj")
    path = _write(
        tmp_path,
        f"""
name: all_types
description: one of each
obstacles:
  - {{name: ball, type: sphere, radius: 0.1, position: [1, 2, 3]}}
  - {{name: crate, type: box, size: [0.2, 0.4, 0.6], position: [0, 0, 0]}}
  - {{name: crate2, type: box, half_extents: [0.1, 0.2, 0.3], position: [0, 1, 0]}}
  - {{name: rod, type: capsule, radius: 0.05, length: 0.3, position: [0, 2, 0]}}
  - {{name: can, type: cylinder, radius: 0.04, length: 0.12, position: [0, 3, 0]}}
  - {{name: funnel, type: cone, radius: 0.1, length: 0.2, position: [0, 4, 0],
     orientation: [0, {S}, 0, {S}]}}
  - {{name: floor, type: halfspace, normal: [0, 0, 2], offset: 1, position: [0, 0, -1]}}
  - {{name: wall, type: halfspace, normal: [1, 0, 0], position: [2, 0, 0]}}
  - {{name: cube, type: mesh, file: cube.obj, scale: [1, 2, 3], position: [5, 0, 0]}}
  - {{name: hull, type: mesh, file: cube.obj, convex: true, position: [6, 0, 0]}}
  - {{name: cloud, type: points, points: [[0, 0, 0], [0, 0, 1]], point_radius: 0.01}}
""",
    )
    scene = load_scene(path)
    assert scene.name == "all_types" and scene.source == path
    o = {x.name: x for x in scene.obstacles}
    assert {x.type for x in scene.obstacles} == set(OBSTACLE_TYPES)
    assert (o["ball"].radius, o["ball"].position) == (0.1, (1.0, 2.0, 3.0))
    assert o["crate"].half_extents == pytest.approx((0.1, 0.2, 0.3))
    assert o["crate2"].half_extents == (0.1, 0.2, 0.3)
    assert (o["rod"].radius, o["rod"].length) == (0.05, 0.3)
    assert (o["can"].radius, o["can"].length) == (0.04, 0.12)
    assert (o["funnel"].radius, o["funnel"].length) == (0.1, 0.2)
    assert o["funnel"].orientation == pytest.approx((0.0, S, 0.0, S))
    # The normal and offset are divided by |n| = 2: the same set z <= 0.5 in the obstacle frame.
    assert o["floor"].normal == (0.0, 0.0, 1.0) and o["floor"].offset == 0.5
    assert (o["wall"].normal, o["wall"].offset) == ((1.0, 0.0, 0.0), 0.0)  # offset defaults to 0
    assert o["cube"].file == str(tmp_path / "cube.obj")
    assert (o["cube"].scale, o["cube"].convex) == ((1.0, 2.0, 3.0), False)
    assert (o["hull"].scale, o["hull"].convex) == ((1.0, 1.0, 1.0), True)
    assert o["cloud"].point_radius == 0.01 and o["cloud"].position == (0.0, 0.0, 0.0)
    np.testing.assert_array_equal(o["cloud"].points(), [[0, 0, 0], [0, 0, 1]])
    # Types that do not use a size field leave it None: spheres.py and replay.py read them.
    assert o["ball"].half_extents is None and o["floor"].radius is None and o["cube"].length is None
    geoms = [type(g).__name__ for g, _ in scene.geometries()]
    assert geoms == [
        "Sphere",
        "Box",
        "Box",
        "Capsule",
        "Cylinder",
        "Cone",
        "Halfspace",
        "Halfspace",
        "BVHModelOBBRSS",
        "ConvexBase",  # qhull's hull (buildConvexHull), not the mesh-faced "Convex"
        "BVHModelOBBRSS",  # a point cloud: Coal's point-cloud BVH (no distance: CloudDistance)
    ]


def test_obstacles_built_in_code_match_file_entries(tmp_path):
    """Direct construction fills the same defaults and runs the same checks as a file entry."""
    mesh = _write_obj(tmp_path / "cube.obj")
    m = Obstacle("m", "mesh", file=str(mesh))
    assert (m.scale, m.convex, m.file) == ((1.0, 1.0, 1.0), False, str(mesh))
    h = Obstacle("h", "halfspace", normal=(0, 3, 0))
    assert (h.normal, h.offset) == ((0.0, 1.0, 0.0), 0.0)
    c = Obstacle("c", "cone", radius=0.1, length=0.2)
    assert dataclasses.replace(c, position=(1, 0, 0)).position == (1.0, 0.0, 0.0)
    assert hash(m) == hash(Obstacle("m", "mesh", file=str(mesh)))  # frozen and hashable
    with pytest.raises(InvalidInputError, match="missing"):
        Obstacle("c", "cone", radius=0.1)
    with pytest.raises(InvalidInputError, match="not allowed"):
        Obstacle("h", "halfspace", normal=(0, 0, 1), radius=1.0)
    with pytest.raises(InvalidInputError, match="missing"):
        Obstacle("m", "mesh", scale=(1, 1, 1))
    with pytest.raises(InvalidInputError, match="not all zero"):
        Obstacle("h", "halfspace", normal=(0, 0, 0))


def test_mesh_file_is_relative_to_the_yaml_file(tmp_path, monkeypatch):
    """A relative mesh path must not depend on the working directory."""
    (tmp_path / "meshes").mkdir()
    _write_stl(tmp_path / "meshes" / "cube.stl")
    path = _write(
        tmp_path,
        "obstacles:\n  - {name: c, type: mesh, file: meshes/cube.stl, position: [0, 0, 0]}\n",
    )
    monkeypatch.chdir(tmp_path / "meshes")
    assert load_scene(path).obstacles[0].file == str(tmp_path / "meshes" / "cube.stl")


@pytest.mark.parametrize(
    ("q", "ok"),
    [
        ([0, 0, 0.7071, 0.7071], True),  # rounded: normalized
        ([0, 0, 0.71, 0.71], True),  # norm 1.004
        ([0, 0, 1, 1], False),  # norm 1.41: not a unit quaternion
        ([0.1, 0.2, 0.3, 0.2], False),  # looks like Euler angles
    ],
)
def test_quaternions_are_normalized_only_when_close_to_unit(tmp_path, q, ok):
    path = _write(
        tmp_path,
        "obstacles:\n  - {name: a, type: box, size: [1, 1, 1], "
        f"position: [0, 0, 0], orientation: {q}}}\n",
    )
    if ok:
        got = load_scene(path).obstacles[0].orientation
        assert np.linalg.norm(got) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(got, np.array(q) / np.linalg.norm(q))
        return
    with pytest.raises(InvalidInputError) as err:
        load_scene(path)
    msg = str(err.value)
    assert str(path) in msg and "obstacles[0] ('a')" in msg and "unit quaternion" in msg
    assert err.value.name == "orientation"


# ------------------------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        (
            "obstacles:\n  - {name: b, type: torus, radius: 1, position: [0, 0, 0]}\n",
            "type",
            ["obstacles[0] ('b')", "'torus'", "cone", "halfspace", "mesh", "sphere"],
        ),
        ("obstacles:\n  - {name: b, type: 3, position: [0, 0, 0]}\n", "type", ["valid types"]),
        (
            "obstacles:\n  - {name: h, type: halfspace, position: [0, 0, 0]}\n",
            "normal",
            ["('h')", "missing required field 'normal'"],
        ),
        (
            "obstacles:\n  - {name: h, type: halfspace, normal: up, position: [0, 0, 0]}\n",
            "normal",
            ["('h')", "3 finite numbers"],
        ),
        (
            "obstacles:\n  - {name: h, type: halfspace, normal: [0, 0, 0], position: [0, 0, 0]}\n",
            "normal",
            ["('h')", "not all zero"],
        ),
        (
            "obstacles:\n  - {name: h, type: halfspace, normal: [0, 0, 1], offset: x, position: [0, 0, 0]}"
            "\n",
            "offset",
            ["('h')", "finite number"],
        ),
        (
            "obstacles:\n  - {name: h, type: halfspace, normal: [0, 0, 1], radius: 1, position: [0, 0, 0]}"
            "\n",
            "radius",
            ["('h')", "unknown field", "normal", "offset"],
        ),
        (
            "obstacles:\n  - {name: k, type: cone, radius: -0.1, length: 1, position: [0, 0, 0]}\n",
            "radius",
            ["('k')", "> 0"],
        ),
        (
            "obstacles:\n  - {name: k, type: cone, radius: 0.1, position: [0, 0, 0]}\n",
            "length",
            ["('k')", "missing required field 'length'"],
        ),
        (
            "obstacles:\n  - {name: m, type: mesh, position: [0, 0, 0]}\n",
            "file",
            ["('m')", "missing required field 'file'"],
        ),
        (
            "obstacles:\n  - {name: m, type: mesh, file: nothere.stl, position: [0, 0, 0]}\n",
            "file",
            ["('m')", "nothere.stl", "cannot read mesh file"],
        ),
        (
            "obstacles:\n  - {name: m, type: mesh, file: junk.stl, position: [0, 0, 0]}\n",
            "file",
            ["('m')", "junk.stl", "cannot load mesh file"],
        ),
        (
            "obstacles:\n  - {name: m, type: mesh, file: [a], position: [0, 0, 0]}\n",
            "file",
            ["('m')", "path of a mesh file"],
        ),
        (
            "obstacles:\n  - {name: m, type: mesh, file: cube.obj, scale: [1, -1, 1], position: [0, 0, 0]}"
            "\n",
            "scale",
            ["('m')", "> 0"],
        ),
        (
            "obstacles:\n  - {name: m, type: mesh, file: cube.obj, convex: yes please,"
            " position: [0, 0, 0]}\n",
            "convex",
            ["('m')", "true or false"],
        ),
        (
            "obstacles:\n  - {name: m, type: mesh, file: cube.obj, size: [1, 1, 1],"
            " position: [0, 0, 0]}\n",
            "size",
            ["('m')", "unknown field", "scale"],
        ),
        (
            "obstacles:\n  - {name: s, type: sphere, radius: 0.1, position: [0, 0, 0],"
            " orientation: [0, 0, 2, 0]}\n",
            "orientation",
            ["('s')", "unit quaternion", "norm 2"],
        ),
        (
            "obstacles:\n  - {name: s, type: sphere, radius: 0.1, position: [0, 0, 0],"
            " orientation: [0, 0, 0, 0]}\n",
            "orientation",
            ["('s')", "nonzero quaternion"],
        ),
        (
            "obstacles:\n  - {name: s, type: sphere, radius: 0.1, position: [0, 0, x]}\n",
            "position",
            ["('s')", "3 finite"],
        ),
        (
            "obstacles:\n  - {name: 7, type: sphere, radius: 0.1, position: [0, 0, 0]}\n",
            "name",
            ["obstacles[0]", "nonempty string"],
        ),
        ("obstacles:\n  - [sphere]\n", "obstacles", ["obstacles[0] must be a mapping"]),
        ("obstacles: {a: 1}\n", "obstacles", ["must be a list"]),
        ("description: [1]\nobstacles: []\n", "description", ["must be a string"]),
        ("- a\n- b\n", "obstacles", ["must be a mapping"]),
    ],
)
def test_errors_name_the_file_entry_and_field(tmp_path, body, field, words):
    """Each malformed entry must point at the file, the entry (index and name) and the field."""
    _write_obj(tmp_path / "cube.obj")
    (tmp_path / "junk.stl").write_text("this is not a mesh")
    path = _write(tmp_path, body)
    with pytest.raises(InvalidInputError) as err:
        load_scene(path)
    msg = str(err.value)
    assert str(path) in msg
    assert err.value.name == field
    for word in words:
        assert word in msg, f"{word!r} not in {msg!r}"


def test_unreadable_and_invalid_yaml_files_name_the_file(tmp_path):
    with pytest.raises(InvalidInputError, match=r"cannot read scene file .*nothere\.yaml"):
        load_scene(tmp_path / "nothere.yaml")
    path = _write(tmp_path, "obstacles:\n  - {name: a, type: halfspace\n  normal: [1\n")
    with pytest.raises(InvalidInputError, match=r"scene\.yaml: invalid YAML at line \d+"):
        load_scene(path)
    (tmp_path / "binary.yaml").write_bytes(b"\xff\xfe\x00obstacles")
    with pytest.raises(InvalidInputError, match=r"binary\.yaml"):
        load_scene(tmp_path / "binary.yaml")


# ---------------------------------------------------------------------------- Coal distances
@pytest.mark.parametrize(
    ("point", "radius", "expected"),
    [
        ((0.3, 0.0, 2.0), 0.0, 1.5),  # above the plane z = 0.5
        ((0.0, -4.0, 0.6), 0.0, 0.1),
        ((0.0, 0.0, 0.5), 0.0, 0.0),  # on the plane
        ((1.0, 1.0, 0.0), 0.0, -0.5),  # inside: signed
        ((0.0, 0.0, 0.8), 0.1, 0.2),  # a ball: distance to its surface
    ],
)
def test_halfspace_distance_is_the_signed_distance_to_its_plane(point, radius, expected):
    """n·x <= d is inside: Coal's convention, for a floor z <= 0.5."""
    floor = Obstacle("floor", "halfspace", normal=(0, 0, 1), offset=0.5)
    assert _dist(floor, point, radius) == pytest.approx(expected, abs=1e-9)


def test_halfspace_pose_moves_and_turns_the_plane():
    """Rotated 90° about y the local +z normal points along world +x; the position shifts it."""
    wall = Obstacle(
        "wall",
        "halfspace",
        normal=(0, 0, 1),
        offset=0.25,
        position=(1, 0, 0),
        orientation=(0, S, 0, S),
    )
    # Inside: world x <= 1.25.
    assert _dist(wall, (2.0, 3.0, -1.0)) == pytest.approx(0.75, abs=1e-9)
    assert _dist(wall, (1.0, 0.0, 0.0)) == pytest.approx(-0.25, abs=1e-9)
    box = wall.aabb()
    assert box[1, 0] == pytest.approx(1.25) and np.all(np.isinf(np.delete(box.ravel(), 3)))
    assert not wall.bounded
    with pytest.raises(InvalidInputError, match="unbounded"):
        wall.vertices()


def test_tilted_halfspace_has_an_infinite_box():
    tilted = Obstacle("t", "halfspace", normal=(1, 0, 1))
    assert np.all(np.isinf(tilted.aabb()))
    assert _dist(tilted, (1.0, 0.0, 1.0)) == pytest.approx(np.sqrt(2.0), abs=1e-9)


def test_cone_follows_coal_and_moveit_convention():
    """Base disk at z = -length/2, apex at z = +length/2, centred on its bounding box."""
    cone = Obstacle("k", "cone", radius=0.1, length=0.4, position=(0, 0, 1))
    assert _dist(cone, (0.0, 0.0, 1.5)) == pytest.approx(0.3, abs=1e-6)  # above the apex
    assert _dist(cone, (0.0, 0.0, 0.5)) == pytest.approx(0.3, abs=1e-6)  # below the base
    assert _dist(cone, (0.3, 0.0, 0.8)) == pytest.approx(0.2, abs=1e-6)  # beside the base rim
    np.testing.assert_allclose(cone.aabb(), [[-0.1, -0.1, 0.8], [0.1, 0.1, 1.2]], atol=1e-15)


@pytest.mark.parametrize("writer", [_write_obj, _write_stl], ids=["obj", "stl"])
def test_mesh_cube_measures_like_a_box_of_the_same_size(tmp_path, writer):
    """A unit-cube mesh, scaled and posed, gives the box's distance to points outside it."""
    mesh = writer(tmp_path / f"cube.{writer.__name__[-3:]}")
    pose = {"position": (0.4, -0.2, 0.3), "orientation": (0.0, 0.0, np.sin(0.3), np.cos(0.3))}
    m = Obstacle("m", "mesh", file=str(mesh), scale=(0.2, 0.4, 0.1), **pose)
    b = Obstacle("b", "box", half_extents=(0.1, 0.2, 0.05), **pose)
    hull = Obstacle("h", "mesh", file=str(mesh), scale=(0.2, 0.4, 0.1), convex=True, **pose)
    rng = np.random.default_rng(0)
    points = np.array(pose["position"]) + rng.uniform(-1.0, 1.0, (40, 3))
    outside = [p for p in points if _dist(b, p) > 1e-3]
    assert len(outside) > 30
    for p in outside:
        assert _dist(m, p) == pytest.approx(_dist(b, p), abs=1e-6)
        assert _dist(hull, p) == pytest.approx(_dist(b, p), abs=1e-6)
    # Inside: the convex hull is a solid like the box; the triangle soup measures to its surface.
    centre = pose["position"]
    assert _dist(b, centre, 0.01) == pytest.approx(-0.06, abs=1e-6)
    assert _dist(hull, centre, 0.01) == pytest.approx(-0.06, abs=1e-6)
    assert _dist(m, centre, 0.01) == pytest.approx(0.04, abs=1e-6)


def test_mesh_bounding_box_contains_its_vertices_and_is_tight(tmp_path):
    """aabb() of a mesh is the box of its posed vertices: conservative and exact."""
    verts = np.random.default_rng(1).normal(size=(30, 3))
    faces = np.array([[0, i, i + 1] for i in range(1, 29)])
    mesh = _write_obj(tmp_path / "blob.obj", verts, faces)
    q = np.array([0.1, -0.4, 0.3, 0.8])
    q /= np.linalg.norm(q)
    o = Obstacle(
        "blob", "mesh", file=str(mesh), scale=(2, 1, 0.5), position=(1, 2, 3), orientation=tuple(q)
    )
    local = o.vertices()
    assert local.shape == (30, 3) and o.triangles().shape == (28, 3)
    np.testing.assert_allclose(
        np.sort(local, axis=0), np.sort(verts * [2, 1, 0.5], axis=0), atol=1e-12
    )
    world = local @ o.rotation.T + np.asarray(o.position)
    lo, hi = o.aabb()
    assert np.all(world >= lo - 1e-12) and np.all(world <= hi + 1e-12)
    np.testing.assert_allclose([world.min(axis=0), world.max(axis=0)], [lo, hi], atol=1e-12)
    # Coal's own box of the placed geometry agrees.
    g = o.geometry()
    g.computeLocalAABB()
    co = coal.CollisionObject(g, o.transform())
    co.computeAABB()
    assert np.all(np.asarray(co.getAABB().min_) <= lo + 1e-9)
    assert np.all(np.asarray(co.getAABB().max_) >= hi - 1e-9)
    with pytest.raises(InvalidInputError, match="not a mesh"):
        Obstacle("s", "sphere", radius=1).triangles()


@pytest.mark.parametrize("kind", ["sphere", "box", "capsule", "cylinder", "cone"])
def test_primitive_boxes_and_vertices_contain_the_shape(kind):
    """aabb() holds every surface point Coal reports; the hull of vertices() holds the shape."""
    q = np.array([0.3, 0.5, -0.2, 0.7])
    q /= np.linalg.norm(q)
    size = {
        "sphere": {"radius": 0.2},
        "box": {"half_extents": (0.1, 0.2, 0.3)},
        "capsule": {"radius": 0.1, "length": 0.4},
        "cylinder": {"radius": 0.1, "length": 0.4},
        "cone": {"radius": 0.1, "length": 0.4},
    }[kind]
    o = Obstacle("o", kind, position=(0.5, -1, 2), orientation=tuple(q), **size)
    lo, hi = o.aabb()
    req = coal.DistanceRequest()
    surface = []
    for d in np.random.default_rng(2).normal(size=(200, 3)):
        res = coal.DistanceResult()
        far = np.asarray(o.position) + 5.0 * d / np.linalg.norm(d)
        coal.distance(
            o.geometry(),
            o.transform(),
            coal.Sphere(0.0),
            coal.Transform3s(np.eye(3), far),
            req,
            res,
        )
        surface.append(res.getNearestPoint1())
    surface = np.array(surface)
    assert np.all(surface >= lo - 1e-6) and np.all(surface <= hi + 1e-6)
    # Tight: the surface reaches (nearly) every face of the box.
    assert np.all(surface.min(axis=0) <= lo + 0.05) and np.all(surface.max(axis=0) >= hi - 0.05)
    local = (surface - np.asarray(o.position)) @ o.rotation
    v = o.vertices()
    assert np.all(local >= v.min(axis=0) - 1e-6) and np.all(local <= v.max(axis=0) + 1e-6)


# ----------------------------------------------------------------------------- example scenes
@pytest.mark.parametrize("name", ["table", "shelf", "clutter"])
def test_example_scenes_are_realistic_and_in_front_of_the_robot(name):
    """Objects in front of the Panda (+x), near the table height, 2-120 cm in size."""
    scene = load_scene(SCENES / f"{name}.yaml")
    assert len(scene) >= 1 and scene.source is not None
    for o in scene.obstacles:
        lo, hi = o.aabb()
        assert 0.29 < lo[0] and hi[0] < 1.0, o.name
        assert -0.05 <= lo[2] and hi[2] < 1.0, o.name
        assert np.all(hi - lo >= 0.019) and np.all(hi - lo <= 1.21), o.name


def test_clutter_objects_stand_on_the_table():
    scene = load_scene(SCENES / "clutter.yaml")
    top = next(o for o in scene.obstacles if o.name == "table_top").aabb()[1, 2]
    items = [o for o in scene.obstacles if o.name != "table_top"]
    assert {o.type for o in items} == {"box", "cylinder"} and len(items) >= 5
    for o in items:
        lo, hi = o.aabb()
        assert lo[2] == pytest.approx(top, abs=1e-6), o.name
        assert 0.05 <= max(hi - lo) <= 0.3 + 1e-9, o.name
    boxes = [o.aabb() for o in items]
    for i in range(len(boxes)):
        for j in range(i):
            apart = np.any((boxes[i][0] >= boxes[j][1]) | (boxes[j][0] >= boxes[i][1]))
            assert apart, (items[i].name, items[j].name)


def test_moveit_table_is_the_same_table():
    ours = load_scene(SCENES / "table.yaml").obstacles[0]
    theirs = load_scene(SCENES / "table_moveit.yaml").obstacles[0]
    assert theirs.name == "table_top/0" and theirs.type == ours.type
    np.testing.assert_allclose(theirs.half_extents, ours.half_extents, atol=1e-15)
    np.testing.assert_allclose(theirs.position, ours.position, atol=1e-15)
    np.testing.assert_allclose(theirs.orientation, ours.orientation, atol=1e-15)


def test_example_request_endpoints_are_free_and_its_straight_line_hits_the_table():
    """The Panda request of robots/scenes: free start and goal, a colliding straight line."""
    robot = load_robot("panda")
    scene = load_scene(SCENES / "table.yaml")
    request = load_motion_request(SCENES / "panda_request.yaml")
    assert (request.group_name, request.planner_id) == ("panda_arm", "RRTConnect")
    start, goals = request.to_vectors(robot.planning_joints, ignore=robot.locked)
    assert goals.shape == (1, 7)
    assert robot.within_limits(start) and robot.within_limits(goals[0])
    t = np.linspace(0.0, 1.0, 201)[:, None]
    d = task_distances(robot, scene, start + t * (goals[0] - start))
    # Margins, not the exact values: they move a little with the finger opening of the model
    # (0.101 and 0.080 m with the fingers at 0.04 m, 0.113 and 0.090 m closed).
    assert d[0] > 0.05 and d[-1] > 0.05
    assert d.min() < -0.05  # the hand goes about 8 cm into the table top
    inside = t[d < 0, 0]
    assert inside.min() < 0.3 and inside.max() > 0.8
    assert np.all(d[(t[:, 0] > 0.3) & (t[:, 0] < 0.8)] < 0)  # one colliding stretch
    assert Scene(scene.obstacles, name="copy").obstacles == scene.obstacles


def test_panda_distance_to_a_floor_halfspace_is_its_lowest_point_height():
    """Coal's BVH/box-halfspace distance, through task_distance: the height of the lowest vertex."""
    robot = load_robot("panda")
    floor = Scene((Obstacle("floor", "halfspace", normal=(0, 0, 1), position=(0, 0, -0.05)),))
    q = np.array([0.3, 0.8, -0.2, -1.6, 0.1, 2.2, 0.7])
    gdata = robot.geometry_data(q)
    lowest = np.inf
    for i, go in enumerate(robot.collision_model.geometryObjects):
        g = go.geometry
        if isinstance(g, coal.Box):
            local = _CORNERS_UNIT * np.asarray(g.halfSide)
        else:
            local = np.asarray(g.vertices())
        om = gdata.oMg[i]
        lowest = min(lowest, float((local @ om.rotation.T + om.translation)[:, 2].min()))
    assert task_distances(robot, floor, q[None])[0] == pytest.approx(lowest + 0.05, abs=1e-6)


_CORNERS_UNIT = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])


def test_convex_mesh_is_the_hull_of_its_vertices():
    """``convex: true`` measures the convex hull of the vertices: a dented sphere's geometry has
    exactly the hull's vertices (the dent's are dropped) and its signed distances."""
    from scipy.spatial import ConvexHull

    rings, per_ring = 12, 24
    theta = np.pi * np.arange(1, rings) / rings
    phi = 2 * np.pi * np.arange(per_ring) / per_ring
    ring_pts = [
        (np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)) for t in theta for p in phi
    ]
    vertices = np.array([(0.0, 0.0, 1.0), *ring_pts, (0.0, 0.0, -1.0)])
    triangles = ConvexHull(vertices).simplices
    cap = vertices[:, 2] > 0.8
    vertices[cap, 2] *= 0.2  # push the cap in: the mesh is concave there
    hull = ConvexHull(vertices)
    assert len(hull.vertices) < len(vertices)  # the dent's vertices are inside the hull
    mesh = Obstacle("dented", "mesh", mesh_vertices=vertices.tolist(),
                    mesh_triangles=triangles.tolist(), convex=True)  # fmt: skip
    ((geometry, _),) = Scene((mesh,)).geometries()
    points = np.array(geometry.points(), dtype=float).reshape(-1, 3)
    assert len(points) == len(hull.vertices)
    assert {tuple(p) for p in np.round(points, 12)} == {
        tuple(p) for p in np.round(vertices[hull.vertices], 12)
    }
    # The hull's top face is the highest ring left in place: a small ball on the axis just under
    # it, in the dent, reads a penetration (it is outside the mesh but inside the hull).
    top = max(z for z in vertices[:, 2] if z <= 0.8)
    ball = coal.Sphere(0.01)
    for z, expect in ((top - 0.1, -0.11), (top + 0.2, 0.19)):
        res = coal.DistanceResult()
        d = coal.distance(geometry, coal.Transform3s(), ball,
                          coal.Transform3s(np.eye(3), np.array([0.0, 0.0, z])),
                          coal.DistanceRequest(), res)  # fmt: skip
        assert d == pytest.approx(expect, abs=1e-6)
