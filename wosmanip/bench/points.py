"""``wosmanip bench points``: point-cloud obstacles against the same scenes given as boxes.

Issue 24's targets: 100,000 points load in at most 5 s, and plan at most twice as long as the
same scene given as boxes. Two measurements:

1. **Load.** ``n_points`` points (a random subset, seeded, of the surface samples of the first
   problem's scene every ``spacing``) are written as .npy, binary and ASCII .ply, binary and
   ASCII .pcd; for each file, the time of ``load_scene`` on a one-entry scene YAML (reading and
   checking the points) and then of making it ready to plan: the compiled k-d tree and grid
   (``scene.sdf.cloud_block``, built once per obstacle, shared by the sphere-cover and the
   exact distance) and the exact distance's ``CloudDistance``. Every file must give the same
   points.
2. **Plan.** Each MotionBenchMaker problem (``bench mbm``'s subset and seeds) is planned by WoS
   (``wosmanip plan``'s defaults, the request's budget) on its scene as boxes, then on the same
   scene with every obstacle sampled on its surface every ``spacing`` (``bench.mbm``'s
   ``as_point_cloud_scene``); each path is verified against the scene it was planned in. The
   ratio of the two planning times is reported per problem and as the median. The clouds are
   built before the timed plan, as a loaded scene would be (their time is in part 1). A
   problem whose start or goal is not free (``check_free``) is listed and not counted.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._validate import positive, positive_int
from ..errors import InvalidInputError

__all__ = ["PointsConfig", "format_points_report", "run_points_benchmark", "write_point_files"]

#: Issue 24's targets: load time of 100,000 points [s]; planning time against boxes.
LOAD_BUDGET_S = 5.0
PLAN_RATIO = 2.0


@dataclass(frozen=True, kw_only=True)
class PointsConfig:
    """What to run.

    Attributes:
        n_points: points of the load test.
        spacing: surface sampling of the clouds [m].
        scenes: MotionBenchMaker scene folders of the Panda's subset.
        limit: problems per scene.
        seed: base seed (problem k plans with seed + k, as in ``bench mbm``).
    """

    n_points: int = 100_000
    spacing: float = 0.005
    scenes: tuple[str, ...] = ("box", "bookshelf_small", "table_pick")
    limit: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        positive_int(self.n_points, "n_points")
        positive(self.spacing, "spacing")
        positive_int(self.limit, "limit")


def write_point_files(points: np.ndarray, folder: Path) -> dict[str, Path]:
    """The points as .npy, binary and ASCII .ply and .pcd files in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    n = len(points)
    files = {"npy": folder / "cloud.npy"}
    np.save(files["npy"], points)
    rec = np.zeros(n, dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8")])
    rec["x"], rec["y"], rec["z"] = points.T
    text = "\n".join(f"{x:.17g} {y:.17g} {z:.17g}" for x, y, z in points) + "\n"
    ply = ("ply\nformat {fmt} 1.0\nelement vertex " + str(n) + "\nproperty double x\n"
           "property double y\nproperty double z\nend_header\n")  # fmt: skip
    files["ply_binary"] = folder / "cloud_binary.ply"
    files["ply_binary"].write_bytes(ply.format(fmt="binary_little_endian").encode() + rec.tobytes())
    files["ply_ascii"] = folder / "cloud_ascii.ply"
    files["ply_ascii"].write_text(ply.format(fmt="ascii") + text)
    pcd = ("VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + str(n)
           + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + str(n) + "\nDATA {data}\n")  # fmt: skip
    files["pcd_binary"] = folder / "cloud_binary.pcd"
    files["pcd_binary"].write_bytes(pcd.format(data="binary").encode() + rec.tobytes())
    files["pcd_ascii"] = folder / "cloud_ascii.pcd"
    files["pcd_ascii"].write_text(pcd.format(data="ascii") + text)
    return files


def _load_rows(points: np.ndarray) -> list[dict[str, Any]]:
    from ..robot.cloud_distance import CloudDistance
    from ..scene import Obstacle, load_scene
    from ..scene.sdf import cloud_block

    # Compiled code is read from numba's cache on first use: not part of any row.
    warm = Obstacle("warm", "points", cloud=points[:100])
    CloudDistance(cloud_block(warm), 0.0)
    rows = []
    with tempfile.TemporaryDirectory(prefix="wosmanip-points-") as tmp:
        files = write_point_files(points, Path(tmp))
        for kind, path in files.items():
            yaml = Path(tmp) / f"{kind}.yaml"
            yaml.write_text(f"obstacles:\n  - {{name: cloud, type: points, file: {path.name}}}\n")
            t0 = time.perf_counter()
            scene = load_scene(yaml)
            t1 = time.perf_counter()
            (obstacle,) = scene.obstacles
            block = cloud_block(obstacle)
            t2 = time.perf_counter()
            CloudDistance(block, obstacle.point_radius)
            t3 = time.perf_counter()
            same = bool(np.array_equal(obstacle.points(), points))
            rows.append({"format": kind, "points": len(points), "bytes": path.stat().st_size,
                         "read_s": t1 - t0, "tree_s": t2 - t1, "exact_s": t3 - t2,
                         "total_s": t3 - t0, "same_points": same})  # fmt: skip
    return rows


def run_points_benchmark(config: PointsConfig, progress=None) -> dict[str, Any]:
    """Both measurements (module docstring) as a JSON-ready document."""
    from ..planning import RobotProblem, check_free, robot_in_scene
    from ..scene import load_motion_request, load_scene
    from ..scene.sdf import cloud_block
    from . import mbm

    specs = mbm.discover(mbm.MbmConfig(robot="panda", scenes=config.scenes, limit=config.limit))
    cfg = mbm.MbmConfig(robot="panda", point_cloud=config.spacing)
    first, _ = mbm.as_point_cloud_scene(load_scene(specs[0].scene), cfg)
    dense = np.vstack([o.points() for o in first.obstacles if o.type == "points"])
    rng = np.random.default_rng(config.seed)
    pick = rng.choice(len(dense), size=min(config.n_points, len(dense)), replace=False)
    load = _load_rows(dense[np.sort(pick)])
    plans, invalid = [], []
    for k, spec in enumerate(specs):
        boxes = load_scene(spec.scene)
        request = load_motion_request(spec.request)
        budget = request.allowed_planning_time or 60.0
        seed = config.seed + spec.index
        row: dict[str, Any] = {"scene": spec.scene_name, "problem": spec.index}
        for label, scene in (("boxes", boxes), ("points", None)):
            if scene is None:
                scene, info = mbm.as_point_cloud_scene(boxes, cfg)
                row["n_points"] = info["points"]
                for o in scene.obstacles:  # built before the timed plan, as on loading
                    if o.type == "points":
                        cloud_block(o)
            try:
                robot = robot_in_scene(mbm._request_robot("panda", request.group_name,
                                                          request.start), scene)  # fmt: skip
                problem = RobotProblem.from_request(request, robot, scene, scene_path=spec.scene)
                check_free(problem)
            except InvalidInputError as exc:  # an invalid problem: listed, not counted
                row["invalid_reason"] = str(exc)
                break
            res = mbm._run_wos(problem, budget, seed)
            waypoints = res.pop("waypoints")
            res.update(mbm._verify(robot, scene, waypoints, res, 0.01))
            row[label] = {key: res.get(key) for key in ("status", "seconds", "certified",
                                                        "verified", "length", "method")}  # fmt: skip
        if "invalid_reason" in row:
            invalid.append(row)
        else:
            b, p = row["boxes"]["seconds"], row["points"]["seconds"]
            row["ratio"] = p / b if b > 0 else None
            plans.append(row)
        if progress is not None:
            progress(k + 1, len(specs), f"{spec.scene_name}#{spec.index}")
    ok = [r for r in plans if r["points"]["status"] == "reached" and r["points"]["verified"]
          and r["points"]["certified"]]  # fmt: skip
    ratios = [r["ratio"] for r in plans if r["ratio"] is not None]
    return {
        "config": asdict(config),
        "load": load,
        "plans": plans,
        "invalid": invalid,
        "summary": {
            "max_load_s": max(r["total_s"] for r in load),
            "load_budget_s": LOAD_BUDGET_S,
            "points_certified_verified": len(ok),
            "boxes_certified_verified": sum(
                r["boxes"]["status"] == "reached"
                and bool(r["boxes"]["verified"])
                and bool(r["boxes"]["certified"])
                for r in plans
            ),
            "problems": len(plans),
            "median_boxes_s": float(np.median([r["boxes"]["seconds"] for r in plans])),
            "median_points_s": float(np.median([r["points"]["seconds"] for r in plans])),
            "median_ratio": float(np.median(ratios)) if ratios else None,
            "ratio_target": PLAN_RATIO,
        },
    }


def format_points_report(doc: dict[str, Any]) -> str:
    """The printed tables."""
    lines = [f"{'format':>11s}  {'points':>8s}  {'MB':>6s}  {'read s':>7s}  {'tree s':>7s}  "
             f"{'exact s':>7s}  {'total s':>7s}  same"]  # fmt: skip
    for r in doc["load"]:
        lines.append(f"{r['format']:>11s}  {r['points']:>8,d}  {r['bytes'] / 1e6:6.1f}  "
                     f"{r['read_s']:7.3f}  {r['tree_s']:7.3f}  {r['exact_s']:7.3f}  "
                     f"{r['total_s']:7.3f}  {'yes' if r['same_points'] else 'NO'}")  # fmt: skip
    s = doc["summary"]
    lines.append(f"load: at most {s['max_load_s']:.2f} s (target <= {s['load_budget_s']:g} s)")
    lines.append("")
    lines.append(f"{'scene':>17s}  {'#':>2s}  {'points':>8s}  {'boxes s':>8s}  {'points s':>8s}  "
                 f"{'ratio':>6s}  boxes / points")  # fmt: skip

    def verdict(x):
        if x["status"] != "reached":
            return x["status"]
        return "ok" if x["verified"] and x["certified"] else "not verified"

    for r in doc["plans"]:
        ratio = f"{r['ratio']:6.2f}" if r["ratio"] is not None else "     -"
        lines.append(f"{r['scene']:>17s}  {r['problem']:>2d}  {r['n_points']:>8,d}  "
                     f"{r['boxes']['seconds']:8.2f}  {r['points']['seconds']:8.2f}  {ratio}  "
                     f"{verdict(r['boxes'])} / {verdict(r['points'])}")  # fmt: skip
    ratio = "-" if s["median_ratio"] is None else f"{s['median_ratio']:.2f}"
    lines.append(f"plan: median {s['median_boxes_s']:.2f} s as boxes, {s['median_points_s']:.2f} s "
                 f"as points, median ratio {ratio} (target <= {s['ratio_target']:g}); certified "
                 f"and verified: boxes {s['boxes_certified_verified']}/{s['problems']}, points "
                 f"{s['points_certified_verified']}/{s['problems']}")  # fmt: skip
    invalid = doc.get("invalid") or []
    if invalid:
        lines.append(f"invalid problems (not counted): {len(invalid)}")
        lines += [f"  {r['scene']}#{r['problem']}: {r['invalid_reason']}" for r in invalid]
    return "\n".join(lines)
