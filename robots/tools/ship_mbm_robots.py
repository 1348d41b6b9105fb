"""Copy the MotionBenchMaker robot models into robots/ with their collision meshes only.

    python robots/tools/ship_mbm_robots.py /path/to/extracted/archives robots

``/path/to/extracted/archives`` holds ``panda/``, ``ur5/``, ``fetch/`` and ``baxter/`` as the
archives of ``../shared/robots/`` unpack (``tar xJf <robot>-robot.tar.xz``). Each robot goes to
``robots/<name>/`` (``panda`` as ``panda-mbm``) with its URDF, its SRDF unchanged and the mesh
files its URDF's ``<collision>`` elements name. A ``<visual>`` whose mesh is not one of those is
replaced by the link's collision geometry (same origins, the visual's material kept), so that
the package stays small and replays still draw every link; collision elements, joints and
limits are copied as they are. Run again, it gives the same files.
"""

from __future__ import annotations

import copy
import shutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROBOTS = {"panda": "panda-mbm", "ur5": "ur5", "fetch": "fetch", "baxter": "baxter"}


def _mesh_path(filename: str) -> str:
    return filename.removeprefix("package://")


def ship(src: Path, dst: Path, name: str) -> list[Path]:
    urdf = src / f"{src.name}.urdf"
    tree = ET.parse(urdf)
    root = tree.getroot()
    keep: set[str] = set()
    for col in root.iter("collision"):
        for mesh in col.iter("mesh"):
            keep.add(_mesh_path(mesh.get("filename", "")))
    replaced = 0
    for link in root.iter("link"):
        visuals = link.findall("visual")
        drawn = [m for v in visuals for m in v.iter("mesh")]
        if not drawn or all(_mesh_path(m.get("filename", "")) in keep for m in drawn):
            continue
        material = next((v.find("material") for v in visuals if v.find("material") is not None),
                        None)  # fmt: skip
        for v in visuals:
            link.remove(v)
        for k, col in enumerate(link.findall("collision")):
            vis = ET.Element("visual")
            for child in col:
                vis.append(copy.deepcopy(child))
            if material is not None:
                vis.append(copy.deepcopy(material))
            link.insert(k, vis)
        replaced += 1
    out = dst / name
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    ET.indent(tree)
    tree.write(out / urdf.name, encoding="unicode", xml_declaration=True)
    shutil.copy2(src / f"{src.name}.srdf", out / f"{src.name}.srdf")
    files = [out / urdf.name, out / f"{src.name}.srdf"]
    for rel in sorted(keep):
        target = out / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src / rel, target)
        files.append(target)
        mtl = (src / rel).with_suffix(".mtl")
        if mtl.is_file():
            shutil.copy2(mtl, target.with_suffix(".mtl"))
            files.append(target.with_suffix(".mtl"))
    print(f"{name}: {len(keep)} collision meshes, {replaced} links drawn with them")
    return files


def main(argv: list[str]) -> int:
    src, dst = Path(argv[1]), Path(argv[2])
    for folder, name in ROBOTS.items():
        ship(src / folder, dst, name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
