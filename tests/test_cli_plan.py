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


RR = ["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2", "--walks",
      "2000", "--max-steps", "2", "--quiet"]  # fmt: skip
#: A start and goal 4.3 rad apart, both clear of the obstacle.
FAR = ["--start", "0.785", "0.8", "--goal", "4.5", "2.9"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--start", "nan", "0.8", "--goal", "2.042", "0.2"], "argument --start: 'nan' is NaN"),
        (["--start", "0.785", "0.8", "--goal", "inf", "0.2"], "'inf' is infinite"),
        ([*RR[3:], "--step-fraction", "1.5"], "--step-fraction must lie in (0, 1), got 1.5"),
        ([*RR[3:], "--threads", "0"], "--threads must be an integer >= 1, got 0"),
        ([*RR[3:], "--set", "stall_window=0"], "--set stall_window must be an integer >= 1"),
        ([*RR[3:], "--set", "step_fraction=0.3"], "step_fraction has its own flag, use --step"),
        (
            [*RR[3:], "--goal-radius", "-1"],
            "--goal-radius -1 is the radius of a goal ball; goal model 'source' "
            "(--goal-model source) has none: add --goal-model ball",
        ),
        (
            [*RR[3:], "--goal-model", "ball", "--goal-radius", "-1"],
            "--goal-radius must be a finite number > 0 [rad], got -1.0",
        ),
        (
            [*FAR, "--goal-model", "ball", "--goal-radius", "1.6"],
            "--goal-radius 1.6 rad is wider than the joint box (its narrowest joint range is 3.142",
        ),
    ],
)
def test_errors_name_the_flag_and_nan_as_nan(argv, message, tmp_path, capsys):
    """The user typed --step-fraction, not step_fraction; NaN is named NaN."""
    out = tmp_path / "out"
    code = main(["plan", "--robot", "rr", "--walks", "100", "--quiet", "--out", str(out), *argv])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err
    assert message in err
    assert not out.exists()


def test_threads_above_the_cores_are_capped_with_a_warning(tmp_path, capsys):
    """--threads 512 on this machine: a warning naming the cores, and the plan runs."""
    code = main([*RR, "--threads", "512", "--out", str(tmp_path / "t")])
    err = capsys.readouterr().err
    assert code == 1  # max_steps
    assert "wosmanip: warning: --threads 512 is more than the" in err
    data = json.loads((tmp_path / "t" / "path.json").read_text())
    assert data["settings"]["walk"]["n_threads"] < 512


def test_the_progress_bar_shows_the_time_budget(tmp_path, capsys):
    """The bar says which budget the run is under."""
    argv = [a for a in RR if a != "--quiet"]
    main([*argv, "--time-budget", "30", "--out", str(tmp_path / "p")])
    assert "budget 30 s" in capsys.readouterr().err


def test_replay_of_a_colliding_path_is_refused_unless_forced(tmp_path, capsys):
    """A path through the collision curve: refused in one line (exit 2, no file); with --force
    a warning on stderr, and the legend says FAILED."""
    from tests.test_verify import _path_json

    path = _path_json(tmp_path, [[1.0, 0.2], [1.2, 0.2], [1.2, 1.2]])
    assert main(["replay", str(path), "--html", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"wosmanip: error: refusing to replay {path}: verify finds it IN "
                          "COLLISION on segments [1]") and "--force" in err  # fmt: skip
    assert "\n" not in err and not (tmp_path / "r.html").exists()
    assert main(["replay", str(path), "--html", str(tmp_path / "r.html"), "--force"]) == 0
    err = capsys.readouterr().err
    assert f"warning: replay {path} although verify finds it IN COLLISION" in err
    assert "is IN COLLISION" in err
    page = (tmp_path / "r.html").read_text()
    assert "verification FAILED: in collision on segments [1]" in page
    # --no-verify reads the stored certificate only: these radii do not cover the path
    argv = ["replay", str(path), "--html", str(tmp_path / "n.html"), "--no-verify"]
    assert main(argv) == 2
    assert "the stored safe radii do not cover every segment" in capsys.readouterr().err
    assert main([*argv, "--force"]) == 0
    assert "not verified" in (tmp_path / "n.html").read_text()


def test_replay_refuses_an_uncertified_path_unless_forced(tmp_path, capsys):
    """Issue 21 item 4: a path of the approximate distance, or of one waypoint, is refused."""
    from tests.test_verify import _path_json

    path = _path_json(tmp_path, [[0.2, 0.3], [0.3, 0.3]])
    doc = json.loads(path.read_text())
    doc["metadata"].update(distance="ik", lower_bound=False)
    path.write_text(json.dumps(doc))
    for extra in ([], ["--no-verify"]):
        assert main(["replay", str(path), *extra]) == 2
        err = capsys.readouterr().err.strip()
        assert "refusing to replay" in err and "not certified: approximate distance 'ik'" in err
        assert main(["replay", str(path), *extra, "--force"]) == 0
        assert "warning: replay" in capsys.readouterr().err
    doc["waypoints"], doc["safe_radii"] = doc["waypoints"][:1], doc["safe_radii"][:1]
    doc["metadata"].update(distance="ik-conservative", lower_bound=True)
    path.write_text(json.dumps(doc))
    assert main(["replay", str(path)]) == 2
    assert "0 segments" in capsys.readouterr().err


def test_the_package_docstring_maps_every_public_name():
    """`help(wosmanip)` is the map of the API: every name of __all__ appears in it."""
    import wosmanip

    missing = [n for n in wosmanip.__all__ if f"``{n}``" not in wosmanip.__doc__]
    assert not missing, missing
