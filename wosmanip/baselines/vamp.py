"""VAMP (``vamp-planner``) as an optional baseline: its RRT-Connect on a wosmanip scene.

VAMP (Thomason, Kingston and Kavraki, Apache-2.0) plans with SIMD collision checks of a
spherized robot against sphere, cuboid and capsule primitives. It is not a dependency: build it
into the venv with ``make vamp`` (``../shared/tools/install-vamp.sh``, offline, about 15-30 min
on 2 cores). Where ``vamp`` cannot be imported, ``vamp_missing()`` says why in one line.

The conversion of a scene into VAMP's primitives (``vamp_primitives``) is a pure function that
needs no VAMP: a box becomes a cuboid with its pose (VAMP takes Euler XYZ angles, R = Rz Ry Rx),
a sphere a sphere, a capsule a capsule, and a cylinder a capsule of the same radius and axis
(VAMP has no cylinder; the capsule contains it) or, with ``cylinder_as="cuboid"``, its bounding
cuboid. VAMP's own MotionBenchMaker conversion (``vamp.problem_dict_to_vamp``) does the same:
capsules, and bounding cuboids in the "box" scene, whose goal grasps a can from above (a
capsule's cap would cover the grasp). Cones, halfspaces and meshes have no VAMP primitive: they
are refused, naming the obstacle.

``vamp_rrtc`` runs VAMP's RRT-Connect and its simplifier with the settings of
``vamp.configure_robot_and_planner_with_kwargs(robot, "rrtc")`` (VAMP's defaults, nothing
tuned) and its default Halton sampler. The Python API takes no seed; ``skip`` draws of the
sampler (VAMP's ``skip_rng_iterations``) stand for one, so that each problem's run is fixed by
its seed. VAMP plans with its own robot model (for the Panda: MotionBenchMaker's Panda, 59
spheres, and its own joint box), not the one wosmanip verifies on.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError

__all__ = [
    "CUBOID_CYLINDER_SCENES",
    "VAMP_MODEL_NOTE",
    "VAMP_ROBOTS",
    "euler_xyz",
    "mbm_cylinder_as",
    "vamp_environment",
    "vamp_missing",
    "vamp_model_note",
    "vamp_primitives",
    "vamp_rrtc",
]

#: wosmanip robot name -> VAMP robot module name. VAMP's models are MotionBenchMaker's robots
#: (its "panda" is MBM's Panda, which ``panda-mbm`` ships and ``panda`` approximates).
VAMP_ROBOTS = {"panda": "panda", "panda-mbm": "panda", "ur5": "ur5", "fetch": "fetch",
               "baxter": "baxter"}  # fmt: skip

#: MotionBenchMaker scenes whose cylinders VAMP's own conversion (``vamp.problem_dict_to_vamp``)
#: makes bounding cuboids: the box scene's goal grasps a can from above.
CUBOID_CYLINDER_SCENES = ("box",)

#: What differs between VAMP's collision model and the one every path is verified on.
VAMP_MODEL_NOTE = (
    "VAMP plans with its own robot model (MotionBenchMaker's Panda as 59 spheres, VAMP's joint "
    "box) and cylinders as capsules (bounding cuboids in the box scene, as VAMP's own MBM "
    "conversion); its paths are verified like every other row, on example-robot-data's Panda "
    "(load_robot('panda'), exact Coal meshes) against the scene's exact obstacles"
)


def vamp_model_note(robot: str) -> str:
    """What differs between VAMP's collision model of ``robot`` and the one its paths are
    verified on (``VAMP_MODEL_NOTE`` for the Panda)."""
    if robot == "panda":
        return VAMP_MODEL_NOTE
    module = VAMP_ROBOTS.get(robot, robot)
    return (
        f"VAMP plans with its own spherized model of {module!r} (VAMP's joint box) and "
        "cylinders as capsules (bounding cuboids in the box scene, as VAMP's own MBM "
        f"conversion); its paths are verified like every other row, on load_robot({robot!r}) "
        "(exact Coal meshes, self collision included) against the scene's exact obstacles"
    )


@functools.cache
def vamp_missing() -> str | None:
    """None when ``import vamp`` works, else one line saying why and how to build it."""
    try:
        import vamp  # noqa: F401
    except Exception as exc:  # any failure to import (a broken build too): no VAMP row
        first = (str(exc).splitlines() or [type(exc).__name__])[0]
        return (
            f"vamp is not importable ({type(exc).__name__}: {first}); build it into the venv "
            "with `make vamp`"
        )
    return None


def mbm_cylinder_as(scene_name: str) -> str:
    """How VAMP's MBM conversion takes the cylinders of a scene folder: "cuboid" or "capsule"."""
    return "cuboid" if scene_name in CUBOID_CYLINDER_SCENES else "capsule"


def euler_xyz(rotation: NDArray[np.float64]) -> tuple[float, float, float]:
    """Angles (a, b, c) with rotation = Rz(c) Ry(b) Rx(a): VAMP's "Euler XYZ" convention.

    At gimbal lock (|b| = pi/2) c is 0 and a carries the remaining rotation.
    """
    r = np.asarray(rotation, dtype=float)
    sb = float(np.clip(-r[2, 0], -1.0, 1.0))
    b = math.asin(sb)
    if math.hypot(r[0, 0], r[1, 0]) > 1e-9:
        a = math.atan2(r[2, 1], r[2, 2])
        c = math.atan2(r[1, 0], r[0, 0])
    else:  # cos b = 0: R = Ry(b) Rx(a) with c = 0
        a = math.atan2(-r[1, 2], r[1, 1])
        c = 0.0
    return (a, b, c)


def vamp_primitives(scene, *, cylinder_as: str = "capsule") -> list[dict[str, Any]]:
    """The scene's obstacles as VAMP primitives, in scene order (no VAMP needed).

    Each entry is a dictionary with ``name``, ``kind`` ("sphere", "cuboid" or "capsule"),
    ``center`` (3,) [m] and, by kind, ``radius`` (sphere); ``euler_xyz`` (3,) [rad] and
    ``half_extents`` (3,) [m] (cuboid); ``euler_xyz``, ``radius`` and ``length`` (the axis along
    the local z, centred: capsule). ``source`` is the obstacle's own type.

    Args:
        scene: a ``wosmanip.scene.Scene``.
        cylinder_as: "capsule" (VAMP's default for cylinders) or "cuboid" (the bounding box).

    Raises:
        InvalidInputError: an obstacle VAMP cannot represent (cone, halfspace, mesh), or a bad
            ``cylinder_as``.
    """
    if cylinder_as not in ("capsule", "cuboid"):
        raise InvalidInputError(
            f"cylinder_as must be 'capsule' or 'cuboid', got {cylinder_as!r}",
            name="cylinder_as",
            value=cylinder_as,
        )
    out = []
    for ob in scene.obstacles:
        center = [float(x) for x in ob.position]
        base = {"name": ob.name, "source": ob.type, "center": center}
        if ob.type == "sphere":
            out.append({**base, "kind": "sphere", "radius": float(ob.radius)})
            continue
        if ob.type not in ("box", "capsule", "cylinder"):
            raise InvalidInputError(
                f"obstacle {ob.name!r} of type {ob.type!r} has no VAMP primitive (VAMP takes "
                "spheres, boxes, capsules and cylinders)",
                name="type",
                value=ob.type,
            )
        angles = list(euler_xyz(ob.rotation))
        if ob.type == "box":
            half = [float(x) for x in ob.half_extents]
            out.append({**base, "kind": "cuboid", "euler_xyz": angles, "half_extents": half})
        elif ob.type == "cylinder" and cylinder_as == "cuboid":
            r, h = float(ob.radius), 0.5 * float(ob.length)
            out.append({**base, "kind": "cuboid", "euler_xyz": angles, "half_extents": [r, r, h]})
        else:
            out.append({**base, "kind": "capsule", "euler_xyz": angles,
                        "radius": float(ob.radius), "length": float(ob.length)})  # fmt: skip
    return out


def vamp_environment(primitives: Sequence[dict[str, Any]]) -> Any:
    """A ``vamp.Environment`` holding the primitives of ``vamp_primitives``."""
    import vamp

    env = vamp.Environment()
    for p in primitives:
        if p["kind"] == "sphere":
            shape = vamp.Sphere(p["center"], p["radius"])
            shape.name = p["name"]
            env.add_sphere(shape)
        elif p["kind"] == "cuboid":
            shape = vamp.Cuboid(p["center"], p["euler_xyz"], p["half_extents"])
            shape.name = p["name"]
            env.add_cuboid(shape)
        else:
            shape = vamp.Cylinder(p["center"], p["euler_xyz"], p["radius"], p["length"])
            shape.name = p["name"]
            env.add_capsule(shape)
    return env


def _length(w: NDArray[np.float64]) -> float:
    return float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1))) if len(w) > 1 else 0.0


def vamp_rrtc(
    robot_name: str,
    joint_names: Sequence[str],
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    primitives: Sequence[dict[str, Any]],
    *,
    skip: int = 0,
) -> dict[str, Any]:
    """VAMP's RRT-Connect and simplifier (its default settings) from start to goal.

    Args:
        robot_name: a key of ``VAMP_ROBOTS``.
        joint_names: our planning joints, in the order of ``start`` and ``goal``; VAMP's
            configurations are mapped to and from its own joint order by name.
        start, goal: (n,) [rad].
        primitives: ``vamp_primitives(scene)``.
        skip: draws of the Halton sampler skipped before planning (the seed).

    Returns:
        A dictionary: ``status`` ("reached", "failed" or "refused"), ``reason``, ``waypoints``
        ((K+1, n) float64 in our joint order, first and last rows our exact start and goal; None
        without a path), ``length`` and ``raw_length`` (simplified and RRT-Connect path, sum of
        Euclidean edge lengths [rad]), ``seconds`` (wall time around the planning and
        simplification calls), ``vamp_seconds`` (VAMP's own reported nanoseconds of both, in
        s), ``vamp_planning_s``, ``vamp_simplify_s``, ``iterations``, ``vamp_invalid_ends``
        (which of "start" and "goal" VAMP's own check finds in collision; VAMP plans anyway).

    Raises:
        ImportError: vamp is not importable.
    """
    import vamp

    empty = {"waypoints": None, "length": None, "raw_length": None, "seconds": 0.0,
             "vamp_seconds": None, "vamp_planning_s": None, "vamp_simplify_s": None,
             "iterations": None, "vamp_invalid_ends": []}  # fmt: skip
    if robot_name not in VAMP_ROBOTS:
        return {**empty, "status": "refused",
                "reason": f"VAMP has no model of robot {robot_name!r} here "
                          f"(known: {sorted(VAMP_ROBOTS)})"}  # fmt: skip
    module_name = VAMP_ROBOTS[robot_name]
    module, plan, plan_settings, simp_settings = vamp.configure_robot_and_planner_with_kwargs(
        module_name, "rrtc"
    )
    theirs = [str(j) for j in module.joint_names()]
    missing = [j for j in theirs if j not in joint_names]
    if missing or len(theirs) != len(joint_names):
        return {**empty, "status": "refused",
                "reason": f"VAMP's {module_name} joints {theirs} do not match the planning "
                          f"joints {list(joint_names)}"}  # fmt: skip
    to_vamp = np.array([list(joint_names).index(j) for j in theirs])  # ours[to_vamp] = theirs
    to_ours = np.argsort(to_vamp)
    a = np.asarray(start, dtype=float)[to_vamp]
    b = np.asarray(goal, dtype=float)[to_vamp]
    env = vamp_environment(primitives)
    bad = [w for w, q in (("start", a), ("goal", b)) if not module.validate(q.tolist(), env)]
    sampler = module.halton()
    sampler.reset()
    sampler.skip(int(skip))
    t0 = time.perf_counter()
    result = plan(a.tolist(), b.tolist(), env, plan_settings, sampler)
    simple = module.simplify(result.path, env, simp_settings, sampler) if result.solved else None
    seconds = time.perf_counter() - t0
    planning_s = result.nanoseconds * 1e-9
    row = {**empty, "seconds": seconds, "vamp_planning_s": planning_s,
           "iterations": int(result.iterations), "vamp_invalid_ends": bad}  # fmt: skip
    if not result.solved:
        why = f" (VAMP's model: {' and '.join(bad)} in collision)" if bad else ""
        return {**row, "status": "failed", "vamp_seconds": planning_s,
                "reason": f"VAMP's RRT-Connect found no path in {result.iterations} "
                          f"iterations{why}"}  # fmt: skip
    raw = np.asarray(result.path.numpy(), dtype=float)[:, to_ours]
    path = np.asarray(simple.path.numpy(), dtype=float)[:, to_ours]
    # VAMP works in float32: its path ends are our start and goal rounded to float32 (~1e-7 rad).
    # They are put back exactly, so that a start or goal on a joint limit stays on it.
    ends = max(float(np.max(np.abs(path[0] - start))), float(np.max(np.abs(path[-1] - goal))))
    if ends > 1e-5:
        return {**row, "status": "failed", "vamp_seconds": planning_s,
                "reason": f"VAMP's path does not join start and goal (off by {ends:.3g} rad)"}  # fmt: skip
    path[0], path[-1] = start, goal
    raw[0], raw[-1] = start, goal
    simplify_s = simple.nanoseconds * 1e-9
    return {
        **row,
        "status": "reached",
        "reason": f"path of {len(path) - 1} edges after {result.iterations} iterations",
        "waypoints": path,
        "length": _length(path),
        "raw_length": _length(raw),
        "vamp_seconds": planning_s + simplify_s,
        "vamp_simplify_s": simplify_s,
    }
