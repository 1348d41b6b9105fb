"""``wosmanip bench covers``: the cover times' probes, their table and the CLI's bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wosmanip.bench import covers as bench
from wosmanip.cli import main


def test_the_probes_build_once_then_read_back_the_same_cover(tmp_path):
    """The first probe builds (shipped covers hidden) and stores a cover file, the second reads
    it back: the same ball count, and no file new or rewritten."""
    cache = tmp_path / "cache"
    first = bench._probe("rr", 16, "hide", str(cache))
    stamps = {f: f.stat().st_mtime_ns for f in (cache / "covers").glob("*.npz")}
    again = bench._probe("rr", 16, "hide", str(cache))
    # the same files, none rewritten: the second probe read them back
    assert stamps and {f: f.stat().st_mtime_ns for f in (cache / "covers").glob("*.npz")} == stamps
    assert first["balls"] == again["balls"] > 0
    for row in (first, again):
        assert set(row) == {"import_s", "robot_s", "cover_s", "balls"}
        assert all(np.isfinite(row[k]) and row[k] >= 0 for k in ("import_s", "robot_s", "cover_s"))


def test_a_failed_probe_names_the_robot_and_the_ball_count(tmp_path):
    with pytest.raises(RuntimeError, match=r"cover probe for 'no-such-robot' \(16 balls\) failed"):
        bench._probe("no-such-robot", 16, "hide", str(tmp_path))


def test_the_table_flags_each_time_over_its_budget():
    row = {"robot": "ur5", "max_spheres": 128, "balls": 160, "first_build_s": 12.0,
           "cached_load_s": 0.4, "shipped_load_s": 0.4, "robot_load_s": 0.5}  # fmt: skip
    slow = {**row, "robot": "baxter", "first_build_s": 61.0, "cached_load_s": 1.5}
    text = bench.format_cover_report({"rows": [row, slow], "budgets": {}})
    lines = text.splitlines()
    ur5 = next(x for x in lines if x.startswith("ur5"))
    baxter = next(x for x in lines if x.startswith("baxter"))
    assert "over budget" not in ur5
    assert baxter.endswith("over budget: build, load")


def test_the_command_writes_its_json(tmp_path, capsys):
    out = tmp_path / "covers.json"
    assert main(["bench", "covers", "--robot", "rr", "--spheres", "16", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    (row,) = doc["rows"]
    assert row["robot"] == "rr" and row["max_spheres"] == 16 and row["balls"] > 0
    assert doc["budgets"] == {"first_build_s": 60.0, "cached_load_s": 1.0}
    assert "rr" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "needle"),
    [(["--robot", "nosuch"], "unknown robot 'nosuch'"),
     (["--spheres", "0"], "--spheres must be integers >= 1, got 0")],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_2(argv, needle, capsys):
    assert main(["bench", "covers", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err
