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
