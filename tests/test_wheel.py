"""The package works installed from its wheel, outside the checkout.

The wheel is built from this tree and installed with ``--no-deps`` into a fresh virtual
environment; the dependencies come from the test's own environment as plain path entries (no
``.pth`` of it is processed, so its editable install of the checkout is not seen). The installed
``wosmanip`` then plans for the RR arm and for the Panda in a shipped MotionBenchMaker scene,
from a folder outside the checkout, and ``wosmanip verify`` passes on the Panda path.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

ROOT = Path(__file__).resolve().parents[1]


def _listed_packages() -> set[str]:
    doc = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return set(doc["tool"]["setuptools"]["packages"])


def test_every_subpackage_is_listed_for_the_wheel():
    # The packages are listed in pyproject.toml (robots/ is mapped in); a new subpackage that
    # is not listed would be missing from the wheel.
    on_disk = {
        ".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "wosmanip").rglob("__init__.py")
    }
    assert on_disk | {"wosmanip.robots"} == _listed_packages()


#: The MotionBenchMaker robots shipped under robots/ (robots/MBM_ROBOTS.md).
MBM_ROBOTS = ("panda-mbm", "ur5", "fetch", "baxter")


def test_package_data_holds_every_shipped_robot_file():
    # every file of the MBM robots, their licences and problems matches a package-data pattern
    doc = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = doc["tool"]["setuptools"]["package-data"]["wosmanip.robots"]
    robots = ROOT / "robots"
    listed = {p for pattern in patterns for p in robots.glob(pattern) if p.is_file()}
    shipped = {p for name in (*MBM_ROBOTS, "mbm") for p in (robots / name).rglob("*")
               if p.is_file()}  # fmt: skip
    shipped |= {robots / "MBM_ROBOTS.md", *robots.glob("LICENSE-*.txt")}
    assert len(list(robots.glob("LICENSE-*.txt"))) == 2
    assert sorted(map(str, shipped - listed)) == []
    assert not any("tools" in p.relative_to(robots).parts for p in listed)
    # the models stay small: collision meshes stand in for visual ones
    assert sum(p.stat().st_size for p in listed) < 30e6


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 900):
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{cmd} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, dict[str, str], Path]:
    tmp = tmp_path_factory.mktemp("wheel")
    dist = tmp / "dist"
    # pip builds in the source tree, and setuptools reuses what a checkout's build/ holds: a
    # stale build/lib let the wheel carry package data that the globs no longer ship. Build
    # from a copy without it (nor the checkout's other outputs).
    source = tmp / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        "build", "dist", ".git", ".venv", "out", "*.egg-info", "__pycache__"))  # fmt: skip
    # No build isolation: the dev extras install the build backend, so no index is needed.
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
          "-w", str(dist), str(source)], tmp, dict(os.environ), timeout=600)  # fmt: skip
    (wheel,) = dist.glob("wosmanip-*.whl")
    env_dir = tmp / "env"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    site = Path(
        subprocess.check_output(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            text=True,
        ).strip()
    )
    # every folder of this interpreter's path except those that hold a wosmanip (the checkout)
    deps = [p for p in sys.path if p and Path(p).is_dir() and not (Path(p) / "wosmanip").exists()]
    (site / "test_dependencies.pth").write_text("\n".join(deps) + "\n")
    # without PYTHONPATH: a checkout on it (a worktree run) makes pip skip the install as
    # "already satisfied"
    plain = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
          "--no-index", "-q", str(wheel)], tmp, plain)  # fmt: skip
    work = tmp / "work"
    work.mkdir()
    _copy_numba_cache(ROOT / "wosmanip", site / "wosmanip")
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "NUMBA_CACHE_DIR")}  # fmt: skip
    env |= {"WOSMANIP_CACHE_DIR": str(tmp / "cache")}
    return env_dir, env, work


def _copy_numba_cache(checkout: Path, installed: Path) -> None:
    """Copy the checkout's numba cache next to the installed sources.

    numba keys a cached function by a hash of its source file's content, so the installed
    copy of an unchanged file reads the checkout's compiled code, and one it does not find is
    compiled there as before. Without it the first installed command compiled the walk
    engine again: `wosmanip robots` took 134 s of a suite of 12 min with a cold cache.
    """
    for cached in checkout.rglob("__pycache__/*.nb[ic]"):
        target = installed / cached.relative_to(checkout)
        if target.parent.parent.is_dir():
            target.parent.mkdir(exist_ok=True)
            shutil.copy2(cached, target)


@pytest.mark.slow
def test_the_installed_package_is_the_wheel_not_the_checkout(installed):
    env_dir, env, work = installed
    out = _run([str(env_dir / "bin" / "python"), "-c",
                "import wosmanip, wosmanip.robot as r; print(wosmanip.__file__); "
                "print(r.ROBOTS_DIR)"], work, env).stdout.split()  # fmt: skip
    assert Path(out[0]).resolve().is_relative_to(env_dir.resolve())
    robots = Path(out[1])
    assert robots.resolve().is_relative_to(env_dir.resolve())
    for name in ("rr.urdf", "rr_scene.yaml", "scenes/table.yaml", "mbm/panda/box/scene0001.yaml"):
        assert (robots / name).is_file(), name
    assert len(list(robots.glob("mbm/panda/*/*.yaml"))) == 140
    for name in ("ur5", "fetch", "baxter"):
        assert len(list(robots.glob(f"mbm/{name}/*/*.yaml"))) > 0, name


@pytest.mark.slow
def test_the_mbm_robots_load_from_the_wheel(installed):
    # URDF, SRDF and package:// meshes resolve inside the installed package; the groups of
    # the requests come from the shipped SRDFs
    env_dir, env, work = installed
    code = (
        "import wosmanip.robot as r\n"
        f"for name in {MBM_ROBOTS!r}:\n"
        "    rb = r.load_robot(name, visual=True)\n"
        "    assert rb.self_collision_source == 'srdf', rb.self_collision()\n"
        "    assert rb.urdf_path.resolve().is_relative_to(r.ROBOTS_DIR.resolve())\n"
        "    print(name, rb.dim, len(rb.collision_model.geometryObjects),\n"
        "          len(rb.collision_model.collisionPairs))\n"
    )
    out = _run([str(env_dir / "bin" / "python"), "-c", code], work, env).stdout.split("\n")
    dims = {line.split()[0]: int(line.split()[1]) for line in out if line.strip()}
    assert dims == {"panda-mbm": 7, "ur5": 6, "fetch": 8, "baxter": 14}
    wosmanip = str(env_dir / "bin" / "wosmanip")
    listing = _run([wosmanip, "robots"], work, env).stdout
    assert all(f"{name}: " in listing for name in MBM_ROBOTS)


@pytest.mark.slow
def test_the_ur5_reads_its_pair_tables_from_the_wheel(installed):
    # the shipped tables are package data: the installed UR5 builds none (about 50 s) and
    # writes none to its empty user cache
    env_dir, env, work = installed
    code = (
        "import wosmanip.domains.pair_tables as t\n"
        "from wosmanip.planning import make_domain\n"
        "from wosmanip.robot import load_robot\n"
        "from wosmanip.scene import Scene\n"
        "def refuse(*a, **k):\n"
        "    raise SystemExit('a shipped pair table was rebuilt')\n"
        "t.pair_table = refuse\n"
        "print(len(make_domain(load_robot('ur5'), Scene(()), 'spheres').pair_tables))\n"
    )
    out = _run([str(env_dir / "bin" / "python"), "-c", code], work, env).stdout.split()
    assert out[-1] == "4"
    assert not (Path(env["WOSMANIP_CACHE_DIR"]) / "pair-table-v1").exists()


@pytest.mark.slow
def test_rr_plans_from_the_wheel(installed):
    env_dir, env, work = installed
    cmd = [str(env_dir / "bin" / "wosmanip"), "plan", "--robot", "rr", "--start", "0.785", "0.8",
           "--goal", "2.042", "0.2", "--screening", "5", "--walks", "4000", "--seed", "0",
           "--out", "out/rr"]  # fmt: skip
    _run(cmd, work, env)
    doc = json.loads((work / "out" / "rr" / "path.json").read_text())
    assert doc["status"] == "reached"
    # the default RR scene is the one shipped in the wheel
    assert Path(doc["metadata"]["scene"]).resolve().is_relative_to(env_dir.resolve())


@pytest.mark.slow
def test_panda_plans_in_a_shipped_scene_and_verifies(installed):
    env_dir, env, work = installed
    wosmanip = str(env_dir / "bin" / "wosmanip")
    box = "robots/mbm/panda/box"
    _run([wosmanip, "plan", "--robot", "panda", "--scene", f"{box}/scene0001.yaml",
          "--request", f"{box}/request0001.yaml", "--out", "out/panda"], work, env)  # fmt: skip
    doc = json.loads((work / "out" / "panda" / "path.json").read_text())
    assert doc["status"] == "reached"
    assert Path(doc["metadata"]["scene"]).resolve().is_relative_to(env_dir.resolve())
    # exit 0: every check passed (certified, in the limits, clear of the shipped scene)
    _run([wosmanip, "verify", "out/panda"], work, env)
