"""The ``wosmanip`` command line: ``bench engine``, exit codes and error messages."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from wosmanip.bench import engine as bench
from wosmanip.cli import main

ROW_KEYS = {
    "implementation": str,
    "threads": int,
    "n_walks": int,
    "seconds": float,
    "walks_per_s": float,
    "steps_per_s": float,
}


def _assert_one_line_error(err: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("wosmanip: error: ")
    assert "Traceback" not in err


def test_bench_engine_quick_writes_json(tmp_path, capsys):
    path = tmp_path / "new" / "dir" / "engine.json"
    assert main(["bench", "engine", "--quick", "--json", str(path)]) == 0
    doc = json.loads(path.read_text())
    rows = doc["rows"]
    assert rows
    for row in rows:
        for key, kind in ROW_KEYS.items():
            assert isinstance(row[key], kind), (key, row)
        assert row["implementation"] in {"engine", "numpy"}
        assert row["seconds"] > 0 and row["walks_per_s"] > 0 and row["steps_per_s"] > 0
    assert {r["implementation"] for r in rows} == {"engine", "numpy"}
    assert {r["n_walks"] for r in rows} == set(bench.QUICK_WALKS)
    assert 1 in {r["threads"] for r in rows if r["implementation"] == "engine"}
    assert doc["machine"]["cpu_count"] >= 1
    assert {t["name"] for t in doc["targets"]} == {"speedup_vs_numpy", "walks_per_s"}
    out = capsys.readouterr().out
    assert "targets:" in out and "walks/s" in out
    # The RR-path row: the grid search and the scan must make the same path, bit for bit.
    rr = doc["rr_path"]
    assert rr["n_walks"] == 2_000 and rr["same_path"] is True
    assert [r["search"] for r in rr["rows"]] == ["grid", "scan"]
    assert all(r["status"] == "reached" and r["seconds"] > 0 for r in rr["rows"])
    assert rr["rows"][0]["length"] == rr["rows"][1]["length"]
    assert "RR IK path" in out


def test_bench_engine_can_skip_the_rr_path(tmp_path):
    path = tmp_path / "engine.json"
    assert main(["bench", "engine", "--walks", "300", "--no-rr-path", "--quiet",
                 "--json", str(path)]) == 0  # fmt: skip
    assert json.loads(path.read_text())["rr_path"] is None


def test_bench_engine_walks_option(tmp_path, capsys):
    path = tmp_path / "engine.json"
    args = [
        "bench",
        "engine",
        "--walks",
        "300",
        "1e3",
        "--no-rr-path",
        "--quiet",
        "--json",
        str(path),
    ]
    assert main(args) == 0
    doc = json.loads(path.read_text())
    assert {r["n_walks"] for r in doc["rows"]} == {300, 1000}
    assert capsys.readouterr().err == ""  # --quiet: no progress bar


def test_numpy_case_over_the_limit_is_skipped(tmp_path, capsys):
    path = tmp_path / "engine.json"
    args = ["bench", "engine", "--walks", "200", "20000", "--quick", "--quiet"]
    assert main([*args, "--numpy-limit", "1e-6", "--json", str(path)]) == 0
    doc = json.loads(path.read_text())
    assert [r["n_walks"] for r in doc["rows"] if r["implementation"] == "numpy"] == [200]
    assert [s["n_walks"] for s in doc["skipped"]] == [20000]
    assert "skipped" in capsys.readouterr().out


def test_unwritable_json_path_is_a_one_line_error(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main(["bench", "engine", "--quick", "--json", str(blocker / "engine.json")]) == 2
    _assert_one_line_error(capsys.readouterr().err)
    assert main(["bench", "engine", "--quick", "--json", str(tmp_path)]) == 2  # a directory
    _assert_one_line_error(capsys.readouterr().err)


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["frobnicate"],
        ["bench"],
        ["bench", "engine", "--walks", "0"],
        ["bench", "engine", "--walks", "lots"],
        ["bench", "engine", "--no-such-option"],
        ["bench", "engine", "--quick", "--seed", "-1"],
    ],
)
def test_bad_input_is_a_one_line_error(argv, capsys):
    assert main(argv) == 2
    _assert_one_line_error(capsys.readouterr().err)


def test_failed_run_returns_1(monkeypatch, capsys):
    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(bench, "run_benchmark", broken)
    assert main(["bench", "engine", "--quick", "--quiet"]) == 1
    assert "boom" in capsys.readouterr().err


def test_help_lists_subcommands(capsys):
    assert main(["--help"]) == 0
    assert "bench" in capsys.readouterr().out
    assert main(["bench", "--help"]) == 0
    assert "engine" in capsys.readouterr().out
    assert main(["bench", "engine", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--json" in out and "--quick" in out and "--walks" in out


def test_python_dash_m_entry_point():
    proc = subprocess.run(
        [sys.executable, "-m", "wosmanip", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "bench" in proc.stdout


def test_replay_bad_input_is_one_line_with_exit_2(tmp_path, capsys):
    """Missing or corrupt path.json, a path for another robot, an unwritable output: exit 2."""
    from wosmanip.cli import main as cli_main

    bad = tmp_path / "bad.json"
    bad.write_text("{broken")
    other = tmp_path / "other.json"
    other.write_text(
        json.dumps(
            {
                "status": "reached",
                "reason": "",
                "waypoints": [[0.0] * 3, [0.1] * 3],
                "safe_radii": [0.1, 0.1],
                "gradients": [[0.0] * 3],
                "gradient_se": [[0.0] * 3],
                "direction_se": [0.0],
                "start": [0.0] * 3,
                "goal": [[0.1] * 3],
                "goal_index": 0,
                "timings": {},
                "n_walks": 0,
                "n_distance_queries": 0,
                "settings": {},
                "metadata": {"robot": "rr"},
            }
        )
    )
    blocker = tmp_path / "file"
    blocker.write_text("")
    cases = [
        ["replay", str(tmp_path / "missing.json")],
        ["replay", str(bad)],
        ["replay", str(other)],
        ["replay", str(other), "--html", str(blocker / "replay.html")],
    ]
    for argv in cases:
        assert cli_main(argv) == 2, argv
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == len(cases)
    assert all(line.startswith("wosmanip: error:") for line in lines)
    assert "3" in lines[2] and "rr" in lines[2]


@pytest.mark.parametrize(
    ("error", "code"),
    [("InvalidInputError", 2), ("WosmanipError", 1), ("ValueError", 1)],
)
def test_only_input_errors_exit_2(monkeypatch, capsys, error, code):
    """Bad input is exit 2 in one line; a failure that is not the input's (a WosmanipError) is
    exit 1 in one line; anything else is a bug: exit 1 with its traceback."""
    import wosmanip.errors as errors
    import wosmanip.robot

    exc = getattr(errors, error, None) or ValueError

    def fail(*args, **kwargs):
        raise exc("boom")

    monkeypatch.setattr(wosmanip.robot, "load_robot", fail)
    assert main(["robots", "panda"]) == code
    err = capsys.readouterr().err
    assert "boom" in err
    assert ("Traceback" in err) is (error == "ValueError")


def test_the_console_script_runs_main_and_freezes_the_heap_for_its_exit(monkeypatch):
    """``wosmanip`` (the console script and ``python -m wosmanip``) is ``console_main``: main's
    exit code, with the heap frozen so the exiting interpreter skips its last collections."""
    import gc
    from pathlib import Path

    import wosmanip.cli as cli

    pyproject = (Path(__file__).resolve().parents[1] / "pyproject.toml").read_text()
    assert 'wosmanip = "wosmanip.cli:console_main"' in pyproject
    monkeypatch.setattr(cli, "main", lambda argv=None: 7)
    gc.unfreeze()
    try:
        assert cli.console_main() == 7
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
