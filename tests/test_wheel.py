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


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 900):
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{cmd} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, dict[str, str], Path]:
    tmp = tmp_path_factory.mktemp("wheel")
    dist = tmp / "dist"
    # No build isolation: the dev extras install the build backend, so no index is needed.
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
          "-w", str(dist), str(ROOT)], tmp, dict(os.environ), timeout=600)  # fmt: skip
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
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
          "--no-index", "-q", str(wheel)], tmp, dict(os.environ))  # fmt: skip
    work = tmp / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env |= {"WOSMANIP_CACHE_DIR": str(tmp / "cache"), "NUMBA_CACHE_DIR": str(tmp / "numba")}
    return env_dir, env, work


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
