"""`wosmanip bench mbm` and the 7-DoF defaults of `wosmanip plan` on real MotionBenchMaker files."""

from __future__ import annotations

import json
import shutil

import pytest

from wosmanip.bench.mbm import MbmConfig, discover, run_mbm_benchmark, run_problem
from wosmanip.cli import main
from wosmanip.errors import InvalidInputError
from wosmanip.robot import ROBOTS_DIR

MBM = ROBOTS_DIR / "mbm" / "panda"


def _folder(tmp_path, pairs):
    """A benchmark folder holding copies of the given (scene folder, number) problems."""
    for scene, k in pairs:
        dst = tmp_path / "mbm" / scene
        dst.mkdir(parents=True, exist_ok=True)
        for kind in ("scene", "request"):
            shutil.copy(MBM / scene / f"{kind}{k:04d}.yaml", dst)
    return tmp_path / "mbm"


def test_discover_pairs_every_scene_with_its_request(tmp_path):
    specs = discover(MbmConfig(folder=MBM))
    assert len(specs) == 70 and len({s.scene_name for s in specs}) == 7
    assert len(discover(MbmConfig(folder=MBM, scenes=("box",), limit=3))) == 3
    folder = _folder(tmp_path, [("box", 1)])
    (folder / "box" / "request0001.yaml").unlink()
    with pytest.raises(InvalidInputError, match="no request file"):
        discover(MbmConfig(folder=folder))
    with pytest.raises(InvalidInputError, match="does not exist"):
        discover(MbmConfig(folder=tmp_path / "nope"))


def test_invalid_problems_are_listed_not_counted():
    """cage 0001's goal collides with these meshes: reported with the exact pair, no rows."""
    spec = next(s for s in discover(MbmConfig(folder=MBM, scenes=("cage",))) if s.index == 1)
    out = run_problem(spec, MbmConfig(folder=MBM, planners=("wos",)))
    assert out["valid"] is False and out["rows"] == []
    assert "in collision" in out["invalid_reason"] and "Cube1" in out["invalid_reason"]


@pytest.mark.slow
def test_bench_rows_are_verified_and_identical_on_a_dask_cluster(tmp_path):
    """Each WoS path is verified; a local Dask cluster started here gives the same rows."""
    distributed = pytest.importorskip("distributed")
    folder = _folder(tmp_path, [("table_pick", 1), ("bookshelf_small", 3)])
    config = MbmConfig(folder=folder, planners=("wos",), time_budget=60.0)
    serial = run_mbm_benchmark(config)
    rows = [row for p in serial["problems"] for row in p["rows"]]
    assert len(rows) == 2 and all(r["status"] == "reached" and r["verified"] for r in rows)
    assert serial["summary"][-1]["verified"] == 2
    # the cost table: each phase's median, and the setup outside the planner, add up to about
    # the median row time
    phases = serial["summary"][-1]["median_phase_s"]
    assert set(phases) == {"escape_s", "tree_s", "guide_shortcut_s", "ascent_s", "walks_s",
                           "shortcut_s", "setup_s"}  # fmt: skip
    assert all(v is not None and v >= 0 for v in phases.values())
    assert phases["walks_s"] <= phases["ascent_s"]
    times = sorted(r["seconds"] for r in rows)
    parts = sum(v for k, v in phases.items() if k != "walks_s")
    assert times[0] * 0.5 <= parts <= times[-1] * 1.5
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True) as cluster:
        remote = run_mbm_benchmark(config, cluster=cluster.scheduler_address)

    def key(doc):
        return [
            (p["scene"], p["problem"], r["status"], r["method"], round(r["length"], 9))
            for p in doc["problems"]
            for r in p["rows"]
        ]

    assert key(remote) == key(serial)


@pytest.mark.slow
def test_plan_uses_7dof_defaults_and_the_request_budget(tmp_path, capsys):
    """No tuning flag: guided ascent, the request's allowed_planning_time as the budget, a path
    that `wosmanip verify` passes; --time-budget replaces the request's."""
    scene, request = MBM / "table_pick" / "scene0001.yaml", MBM / "table_pick" / "request0001.yaml"
    out = tmp_path / "plan"
    code = main(["plan", "--robot", "panda", "--scene", str(scene), "--request", str(request),
                 "--out", str(out), "--quiet"])  # fmt: skip
    assert code == 0, capsys.readouterr()
    doc = json.loads((out / "path.json").read_text())
    assert doc["settings"]["planner"]["strategy"] == "guided"
    assert doc["settings"]["planner"]["time_budget"] == 60.0  # the request's
    assert doc["settings"]["walk"]["n_walks"] == 64 and doc["method"] in ("guided_ascent", "tree")
    assert doc["certified"] is True
    assert main(["verify", str(out / "path.json")]) == 0
    code = main(["plan", "--robot", "panda", "--scene", str(scene), "--request", str(request),
                 "--out", str(out), "--quiet", "--time-budget", "45", "--set", "lookahead=0.3",
                 "--no-simplify"])  # fmt: skip
    doc = json.loads((out / "path.json").read_text())
    assert doc["settings"]["planner"]["time_budget"] == 45.0
    assert doc["settings"]["planner"]["lookahead"] == 0.3
    assert doc["settings"]["planner"]["simplify"] is False


@pytest.mark.parametrize(
    ("flag", "words"),
    [
        ("lookahed=0.3", ["lookahed=0.3", "KEY one of", "lookahead"]),
        ("lookahead=far", ["lookahead takes a float", "'far'"]),
        ("tree.max_nodes=1", ["max_nodes must be an integer >= 2"]),
    ],
)
def test_plan_set_refuses_unknown_or_bad_settings(tmp_path, capsys, flag, words):
    scene, request = MBM / "box" / "scene0001.yaml", MBM / "box" / "request0001.yaml"
    code = main(["plan", "--robot", "panda", "--scene", str(scene), "--request", str(request),
                 "--out", str(tmp_path), "--quiet", "--set", flag])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    for word in words:
        assert word in err, err
