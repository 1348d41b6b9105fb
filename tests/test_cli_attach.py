"""``wosmanip plan --attach OBJECT``: plan holding a scene object, then verify and replay it."""

from __future__ import annotations

import json

import pytest

from wosmanip.cli import main
from wosmanip.robot import ROBOTS_DIR
from wosmanip.scene import load_motion_request

SCENE = ROBOTS_DIR / "mbm" / "panda" / "table_pick" / "scene0003.yaml"
REQUEST = load_motion_request(SCENE.parent / "request0003.yaml")
GRASP = [str(REQUEST.goals[0][f"panda_joint{i}"]) for i in range(1, 8)]
HOME = [str(REQUEST.start[f"panda_joint{i}"]) for i in range(1, 8)]


def _plan(tmp_path, *extra):
    return main(["plan", "--robot", "panda", "--scene", str(SCENE), "--start", *GRASP, "--goal",
                 *HOME, "--out", str(tmp_path / "out"), "--quiet", *extra])  # fmt: skip


def test_a_retreat_holding_the_can_is_certified_verified_and_replayed(tmp_path, capsys):
    assert _plan(tmp_path, "--attach", "Can1") == 0
    printed = capsys.readouterr().out
    assert "holding    Can1 on panda_hand" in printed and "panda_leftfinger" in printed
    doc = json.loads((tmp_path / "out" / "path.json").read_text())
    (held,) = doc["metadata"]["attached"]
    assert held["from_scene"] == ["Can1/0"] and held["link"] == "panda_hand"
    assert doc["status"] == "reached" and doc["metadata"]["lower_bound"]
    assert main(["verify", str(tmp_path / "out")]) == 0
    assert "passed" in capsys.readouterr().out
    assert main(["replay", str(tmp_path / "out"), "--no-verify"]) == 0


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--attach", "Mug"], "scene 'scene0003' has no object 'Mug'; its objects are ['Can1'"),
        (["--attach", "Can1", "--attach-link", "hand"], "link 'hand' is not a link of robot"),
        (["--attach", "Can1", "--touch-links", "finger"], "touch_links ['finger'] name no link"),
        (["--touch-links", "panda_hand"], "--attach-link and --touch-links go with --attach"),
    ],
)
def test_bad_attach_input_exits_2_with_one_line(extra, message, tmp_path, capsys):
    assert _plan(tmp_path, *extra) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_a_moveit_request_whose_start_state_holds_a_box_plans_with_it(tmp_path, capsys):
    """A box beside the fingers (at 12 cm, between them, it would hit the can at the grasp)."""
    import yaml

    doc = yaml.safe_load((SCENE.parent / "request0003.yaml").read_text())
    doc["start_state"]["attached_collision_objects"] = [{
        "link_name": "panda_hand", "touch_links": ["panda_leftfinger", "panda_rightfinger"],
        "object": {"id": "tray", "header": {"frame_id": "panda_hand"},
                   "primitives": [{"type": 1, "dimensions": [0.04, 0.04, 0.02]}],
                   "primitive_poses": [{"position": [0.06, 0, 0.06], "orientation": [0, 0, 0, 1]}]},
    }]  # fmt: skip
    request = tmp_path / "request.yaml"
    request.write_text(yaml.safe_dump(doc))
    out = tmp_path / "out"
    code = main(["plan", "--robot", "panda", "--scene", str(SCENE), "--request", str(request),
                 "--out", str(out), "--quiet"])  # fmt: skip
    printed = capsys.readouterr().out
    assert code == 0 and "holding    tray on panda_hand" in printed
    held = json.loads((out / "path.json").read_text())["metadata"]["attached"]
    assert [h["name"] for h in held] == ["tray"] and held[0]["from_scene"] == []
    assert main(["verify", str(out)]) == 0
    doc["start_state"]["attached_collision_objects"][0]["link_name"] = "panda_palm"
    request.write_text(yaml.safe_dump(doc))
    assert main(["plan", "--robot", "panda", "--scene", str(SCENE), "--request", str(request),
                 "--out", str(tmp_path / "bad"), "--quiet"]) == 2  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert "attached object 'tray': link 'panda_palm' is not a link of robot" in err
    assert len(err.splitlines()) == 1
