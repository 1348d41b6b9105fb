"""Sphere-cover build and load times: what a new robot costs on its first plan, and after.

A robot's sphere cover (``wosmanip.robot.spheres``) is built from its collision meshes once,
stored in the user cache (``wosmanip.robot.cover_cache``) and read back by every later process.
Each measurement runs in a fresh interpreter (``subprocess``) with its own empty user cache, and
times ``SphereCoverDomain(robot, empty scene, max_spheres=n)`` at the robot's own candidate spacing
and with its pair tables when it has them (``wosmanip.robot.model.cover_settings``: the UR5's;
``wosmanip.domains.pair_tables``, stored and shipped the same way) only (robot loading and
imports are reported apart):

- **first build**: the package's shipped covers hidden, as for a robot of the user's own;
- **cached load**: the same again, reading what the first build stored;
- **shipped load**: a fresh user cache with the shipped covers in sight (the named robots).

Issue 22's budgets on the 2-core machine are 60 s for a first build and 1 s for a cached load.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from typing import Any

__all__ = ["BUILD_BUDGET_S", "LOAD_BUDGET_S", "cover_times", "format_cover_report"]

#: Issue 22's budgets on the 2-core machine [s].
BUILD_BUDGET_S = 60.0
LOAD_BUDGET_S = 1.0

# argv: robot name, ball count, "hide" or "ship". Prints one JSON line.
_PROBE = """
import json, sys, time
t = time.perf_counter()
from wosmanip.domains.spheres import SphereCoverDomain
from wosmanip.robot import cover_cache, load_robot
from wosmanip.robot.model import cover_settings
from wosmanip.scene import Scene
if sys.argv[3] == "hide":
    cover_cache._shipped_dir = lambda: None
imported = time.perf_counter()
robot = load_robot(sys.argv[1])
loaded = time.perf_counter()
settings = cover_settings(robot)
dom = SphereCoverDomain(robot, Scene(obstacles=()), max_spheres=int(sys.argv[2]),
                        cover_spacing=settings.spacing, pair_tables=settings.pair_tables)
done = time.perf_counter()
print(json.dumps({"import_s": imported - t, "robot_s": loaded - imported,
                  "cover_s": done - loaded, "balls": int(dom.n_spheres)}))
"""


def _probe(robot: str, spheres: int, mode: str, cache: str) -> dict[str, Any]:
    env = {**os.environ, "WOSMANIP_CACHE_DIR": cache}
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, robot, str(spheres), mode],
        capture_output=True, text=True, check=False, env=env,
    )  # fmt: skip
    if out.returncode != 0:
        tail = (out.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise RuntimeError(f"cover probe for {robot!r} ({spheres} balls) failed: {tail}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def cover_times(robots: list[str], spheres: list[int]) -> dict[str, Any]:
    """First-build, cached-load and shipped-load seconds of each robot's cover at each ball
    count (module docstring), one fresh interpreter each.

    Args:
        robots: robot names or URDF paths, as ``load_robot`` takes them.
        spheres: ``max_spheres`` values (balls on the moving geometry).

    Returns:
        ``{"rows": [{"robot", "max_spheres", "balls", "first_build_s", "cached_load_s",
        "shipped_load_s", "robot_load_s"}, ...], "budgets": {...}}``.
    """
    rows = []
    for robot in robots:
        for n in spheres:
            with tempfile.TemporaryDirectory(prefix="wosmanip-bench-covers-") as cache:
                first = _probe(robot, n, "hide", cache)
                again = _probe(robot, n, "hide", cache)
            with tempfile.TemporaryDirectory(prefix="wosmanip-bench-covers-") as cache:
                shipped = _probe(robot, n, "ship", cache)
            rows.append({
                "robot": robot, "max_spheres": n, "balls": first["balls"],
                "first_build_s": first["cover_s"], "cached_load_s": again["cover_s"],
                "shipped_load_s": shipped["cover_s"], "robot_load_s": again["robot_s"],
            })  # fmt: skip
    return {"rows": rows, "budgets": {"first_build_s": BUILD_BUDGET_S,
                                      "cached_load_s": LOAD_BUDGET_S}}  # fmt: skip


def format_cover_report(doc: dict[str, Any]) -> str:
    """A plain-text table of ``cover_times``' result, each time against its budget."""
    head = (f"{'robot':<12} {'max':>5} {'balls':>6} {'first build s':>14} "
            f"{'cached load s':>14} {'shipped load s':>15} {'robot load s':>13}")  # fmt: skip
    lines = [head, "-" * len(head)]
    for r in doc["rows"]:
        over = [what for what, key, budget in (
            ("build", "first_build_s", BUILD_BUDGET_S), ("load", "cached_load_s", LOAD_BUDGET_S))
            if r[key] > budget]  # fmt: skip
        lines.append(
            f"{r['robot']:<12} {r['max_spheres']:>5} {r['balls']:>6} {r['first_build_s']:>14.2f} "
            f"{r['cached_load_s']:>14.3f} {r['shipped_load_s']:>15.3f} {r['robot_load_s']:>13.2f}"
            + (f"  over budget: {', '.join(over)}" if over else "")
        )
    lines.append(f"budgets: first build <= {BUILD_BUDGET_S:.0f} s, cached load <= "
                 f"{LOAD_BUDGET_S:.0f} s (issue 22, the 2-core machine)")  # fmt: skip
    return "\n".join(lines)
