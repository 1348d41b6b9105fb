"""The guided planner on the shared MotionBenchMaker problems, two source trees side by side.

One worker process per tree (each imports its own wosmanip once); the problems go to the two
workers in turn, the order swapped from one problem to the next, so that a slow spell of a
shared machine falls on both trees alike. Each worker runs ``wosmanip.bench.mbm.run_problem``
with the WoS planner only: validity by exact Coal, the plan with the robot's defaults and the
problem's seed, and ``wosmanip verify`` of the path (a success counts only when the path is
certified and verified).

    python demos/mbm_before_after.py --before /tmp/wos-before [--limit 10] [--json out/x.json]
        [--scenes box cage] [--point-cloud 0.005] [--robot fetch] [--time-budget 10]

``--robot NAME`` plans the MotionBenchMaker subset shipped for that robot (``wosmanip bench mbm
--robot``); ``--time-budget`` replaces each request's own budget [s].

``--point-cloud SPACING`` plans the scenes with every obstacle sampled on its surface
(``wosmanip bench mbm --point-cloud``); the clouds are packed before the timed plan, in the
validity check, as there.

Each worker first plans the first problem once, uncounted (a fresh tree compiles its kernels
there). Prints per-tree medians, p95, solved/verified counts and the median ratio of the plan
times (before / after, per problem), and writes every row as JSON.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from _trees import check_trees, tree_parser

#: The worker: reads "scene_folder index" lines, answers one JSON row per line.
_WORKER = r"""
import json, sys, warnings
from pathlib import Path
from wosmanip.bench.mbm import MbmConfig, discover, run_problem
warnings.simplefilter("ignore")
folder, limit, robot = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[4]
cloud = None if sys.argv[3] == "none" else float(sys.argv[3])
budget = None if sys.argv[5] == "none" else float(sys.argv[5])
config = MbmConfig(folder=folder, robot=robot, planners=("wos",), limit=limit,
                   point_cloud=cloud, time_budget=budget)
specs = {(s.scene_name, s.index): s for s in discover(config)}
print("ready", flush=True)
for line in sys.stdin:
    name, index = line.split()
    out = run_problem(specs[(name, int(index))], config)
    rows = out.pop("rows")
    row = rows[0] if rows else {}
    keep = ("status", "method", "seconds", "length", "certified", "verified", "min_clearance",
            "timings", "distance_queries")
    print(json.dumps({**out, **{k: row.get(k) for k in keep}}, default=str), flush=True)
"""


def _worker(
    tree: Path, folder: Path, limit: int, cloud: float | None, robot: str, budget: float | None
) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    spacing = "none" if cloud is None else repr(cloud)
    seconds = "none" if budget is None else repr(budget)
    proc = subprocess.Popen(
        [sys.executable, "-c", _WORKER, str(folder), str(limit), spacing, robot, seconds],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tree,
    )
    if proc.stdout.readline().strip() != "ready":
        raise SystemExit(f"the worker in {tree} did not start")
    return proc


def _ask(proc: subprocess.Popen, name: str, index: int) -> dict:
    proc.stdin.write(f"{name} {index}\n")
    proc.stdin.flush()
    line = proc.stdout.readline()
    if not line:
        raise SystemExit("a worker died")
    return json.loads(line)


def _summary(rows: list[dict]) -> dict:
    valid = [r for r in rows if r["valid"]]
    ok = [r for r in valid if r["status"] == "reached" and r["certified"] and r["verified"]]
    secs = np.array([r["seconds"] for r in valid])
    return {
        "valid": len(valid),
        "solved_certified_verified": len(ok),
        "median_s": float(np.median(secs)),
        "p95_s": float(np.percentile(secs, 95)),
        "median_length": float(np.median([r["length"] for r in ok])) if ok else None,
        "worst_min_clearance_m": min(r["min_clearance"] for r in ok) if ok else None,
    }


def main() -> None:
    parser = tree_parser(__doc__.splitlines()[0], repeats_help="unused", json_name="mbm_ba.json")
    parser.add_argument("--limit", type=int, default=10, help="problems per scene")
    parser.add_argument("--scenes", nargs="+", default=None, help="scene folders (default all)")
    parser.add_argument("--point-cloud", type=float, default=None, metavar="SPACING",
                        help="sample every obstacle on its surface this far apart [m]")  # fmt: skip
    parser.add_argument("--robot", default="panda",
                        help="the robot whose shipped subset is planned (default panda)")  # fmt: skip
    parser.add_argument("--time-budget", type=float, default=None, metavar="S",
                        help="per plan [s] (default: each request's own)")  # fmt: skip
    args = parser.parse_args()
    check_trees(parser, args)
    if args.point_cloud is not None and not args.point_cloud > 0:
        parser.error(f"--point-cloud must be a spacing > 0 [m], got {args.point_cloud}")
    if args.time_budget is not None and not args.time_budget > 0:
        parser.error(f"--time-budget must be a number of seconds > 0, got {args.time_budget}")
    folder = (args.after / "robots" / "mbm" / args.robot).resolve()
    if not folder.is_dir():
        parser.error(f"--robot: no MotionBenchMaker subset {folder} for {args.robot!r}")
    names = sorted(p.name for p in folder.iterdir() if p.is_dir())
    if args.scenes is not None:
        unknown = sorted(set(args.scenes) - set(names))
        if unknown:
            parser.error(f"--scenes: no scene folders {unknown} in {folder}; there are {names}")
        names = [n for n in names if n in args.scenes]
    problems = [(n, k) for n in names for k in range(1, args.limit + 1)
                if (folder / n / f"scene{k:04d}.yaml").is_file()]  # fmt: skip
    workers = {t: _worker(getattr(args, t), folder, args.limit, args.point_cloud, args.robot,
                          args.time_budget) for t in ("before", "after")}  # fmt: skip
    # The first problem once in each tree, not counted: a fresh tree compiles its kernels
    # (numba's cache) and reads its covers in its first plan, up to half a minute.
    for proc in workers.values():
        _ask(proc, *problems[0])
    rows: dict[str, list[dict]] = {"before": [], "after": []}
    for i, (name, index) in enumerate(problems):
        for t in ("before", "after") if i % 2 == 0 else ("after", "before"):
            rows[t].append(_ask(workers[t], name, index))
        b, a = rows["before"][-1], rows["after"][-1]
        if b["valid"]:
            print(f"{name:18s} {index:3d}  before {b['status']:8s} {b['seconds']:7.2f} s  "
                  f"after {a['status']:8s} {a['seconds']:7.2f} s", flush=True)  # fmt: skip
    for proc in workers.values():
        proc.stdin.close()
        proc.wait()
    summary = {t: _summary(r) for t, r in rows.items()}
    ratio = [b["seconds"] / a["seconds"] for b, a in zip(rows["before"], rows["after"],
             strict=True) if b["valid"]]  # fmt: skip
    summary["median_ratio_before_over_after"] = float(np.median(ratio))
    print()
    print(f"{'tree':8s} {'valid':>5s} {'solved':>6s} {'median s':>9s} {'p95 s':>7s} "
          f"{'median L':>9s} {'worst clearance':>16s}")  # fmt: skip
    for t in ("before", "after"):
        s = summary[t]
        print(f"{t:8s} {s['valid']:5d} {s['solved_certified_verified']:6d} {s['median_s']:9.3f} "
              f"{s['p95_s']:7.2f} {s['median_length'] or float('nan'):9.3f} "
              f"{(s['worst_min_clearance_m'] or float('nan')) * 1e3:13.2f} mm")  # fmt: skip
    print(f"median per-problem ratio of plan times (before / after): "
          f"{summary['median_ratio_before_over_after']:.2f}")  # fmt: skip
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"summary": summary, "rows": rows}, indent=1, default=str))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
