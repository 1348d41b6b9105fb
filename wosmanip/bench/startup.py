"""Start-up times: ``import wosmanip``, a plan command up to its first walk, and the whole
``wosmanip plan`` command minus its planning (issue 25's start-up: the CLI's wall time less the
plan's own ``total_s``).

Both run in fresh interpreters (``subprocess``), so nothing this process has imported or cached
in memory helps them; the disk caches (numba's compiled code, the sphere covers) are warm after
the first run, which is the case a user sees on a warm machine.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["startup_times"]

_IMPORT = """
import time
t = time.perf_counter()
import wosmanip
print(time.perf_counter() - t)
"""

# What `wosmanip plan --robot R --scene S --request Q` does before its first walk: load the
# robot, scene and request, check start and goal exactly, build the sphere-cover domain, and
# run one gradient estimate. Timed from the launch of the interpreter. A start that the cover
# reads in contact (Fetch's folded arm, free by 45 mm to Coal) is left by an escape chain, never
# by a walk: the estimate then runs from the goal toward the start instead.
_FIRST_WALK = """
import sys, time
launched = float(sys.argv[1])
from wosmanip.cli import main  # the CLI's own imports
from wosmanip.planning import RobotProblem, check_free, make_domain, robot_in_scene
from wosmanip.goals import GoalBall
from wosmanip.robot import load_robot
from wosmanip.scene import load_motion_request, load_scene
from wosmanip.walk import WalkSettings, estimate
from wosmanip.robot.model import has_srdf
request = load_motion_request(sys.argv[4])
group = request.group_name if request.group_name and has_srdf(sys.argv[2]) else None
robot = load_robot(sys.argv[2], group=group, start_state=request.start)
scene = load_scene(sys.argv[3])
robot = robot_in_scene(robot, scene)
problem = RobotProblem.from_request(request, robot, scene)
check_free(problem)
domain = make_domain(robot, scene, "spheres")
walk = WalkSettings(n_walks=32, eps=2e-3, screening=10.0, importance=True)
x0, target = problem.start, problem.goals[0]
if not domain.clearance(x0[None])[0] > 0:
    x0, target = target, x0
estimate(domain, x0, GoalBall(target, 0.1), walk, box=robot.joint_box(reflecting=True))
print(time.time() - launched)
"""


def _run(code: str, *args: str) -> float:
    out = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, check=False
    )
    if out.returncode != 0:
        raise RuntimeError(f"start-up probe failed: {out.stderr.strip().splitlines()[-1:]}")
    return float(out.stdout.strip().splitlines()[-1])


def _cli_overhead(robot: str, scene: str | Path, request: str | Path) -> float:
    """Wall seconds of ``python -m wosmanip plan ... --quiet`` (the console script's code path)
    less the plan's own ``timings["total_s"]`` from its path.json."""
    with tempfile.TemporaryDirectory(prefix="wosmanip-bench-startup-") as out:
        cmd = [sys.executable, "-m", "wosmanip", "plan", "--robot", robot, "--scene", str(scene),
               "--request", str(request), "--out", out, "--quiet"]  # fmt: skip
        t = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t
        path = Path(out) / "path.json"
        if done.returncode not in (0, 1) or not path.is_file():
            tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
            raise RuntimeError(f"start-up probe failed: the plan command: {tail}")
        return wall - float(json.loads(path.read_text())["timings"]["total_s"])


def startup_times(robot: str, scene: str | Path, request: str | Path) -> dict[str, Any]:
    """Seconds to ``import wosmanip``, from launch to the first walk of a plan, and of the plan
    command minus its planning (``cli_overhead_s``), each the best of two runs after a warm-up
    run (which fills the disk caches)."""
    _run(_FIRST_WALK, str(time.time()), robot, str(scene), str(request))  # warm the caches
    imports = [_run(_IMPORT) for _ in range(2)]
    walks = [_run(_FIRST_WALK, str(time.time()), robot, str(scene), str(request)) for _ in range(2)]
    overhead = [_cli_overhead(robot, scene, request) for _ in range(2)]
    return json.loads(
        json.dumps(
            {
                "import_s": min(imports),
                "first_walk_s": min(walks),
                "cli_overhead_s": min(overhead),
                "robot": robot,
            }
        )
    )
