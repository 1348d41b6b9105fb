"""`wosmanip plan` for the RR arm: files, summary and exit codes."""

from __future__ import annotations

import json

import pytest

from wosmanip.cli import main


def test_plan_writes_path_json_with_the_documented_fields(tmp_path, capsys):
    """The CLI is the user's first contact: path.json must hold what the issue promises."""
    out = tmp_path / "rr"
    code = main(
        [
            "plan",
            "--robot",
            "rr",
            "--start",
            "0.785",
            "0.8",
            "--goal",
            "2.042",
            "0.2",
            "--screening",
            "5",
            "--walks",
            "3000",
            "--seed",
            "0",
            "--distance",
            "ik",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    data = json.loads((out / "path.json").read_text())
    assert code == (0 if data["status"] == "reached" else 1)
    for key in ("status", "length", "waypoints", "safe_radii", "settings"):
        assert key in data
    assert data["settings"]["walk"]["screening"] == 5.0
    assert data["metadata"]["robot"] == "rr" and data["metadata"]["distance"] == "ik"
    assert len(data["waypoints"][0]) == 2
    printed = capsys.readouterr().out
    assert "status" in printed and str(out / "path.json") in printed


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--start", "0.785", "--goal", "2.042", "0.2"], "start has 1 joint values"),
        (["--start", "5.0", "0.8", "--goal", "2.042", "0.2"], "is outside its limits"),
        (["--start", "0.707584", "1.726424", "--goal", "2.042", "0.2"], "in collision"),
        (["--start", "0.785", "0.8"], "--start and --goal are required"),
    ],
)
def test_bad_plan_input_exits_2_with_one_line(argv, message, tmp_path, capsys):
    """Bad input: exit code 2 and a single line that says what is wrong, no traceback."""
    code = main(
        ["plan", "--robot", "rr", "--walks", "100", "--out", str(tmp_path), "--quiet", *argv]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert message in err and "\n" not in err and "Traceback" not in err


def test_unknown_robot_lists_the_available_ones(tmp_path, capsys):
    """An unknown robot name is answered with the valid names."""
    code = main(
        ["plan", "--robot", "nope", "--start", "0", "0", "--goal", "1", "1", "--out", str(tmp_path)]
    )
    assert code == 2
    assert "panda" in capsys.readouterr().err
