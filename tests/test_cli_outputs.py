"""No stale results: what `wosmanip plan` leaves in its folder, whatever happens to the run."""

from __future__ import annotations

import json
import math

import pytest

from wosmanip.cli import main

RR = ["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2", "--walks",
      "2000", "--quiet"]  # fmt: skip


def _strict(text: str):
    def refuse(token):
        raise ValueError(f"non-standard JSON constant {token}")

    return json.loads(text, parse_constant=refuse)


def test_a_failed_run_leaves_no_older_success_behind(tmp_path):
    """A success with a replay, then a run that fails: only the failure's path.json remains."""
    out = tmp_path / "rr"
    assert main([*RR, "--max-steps", "3", "--out", str(out), "--html"]) == 1  # max_steps
    assert (out / "replay.html").exists()
    (out / "verify.json").write_text("{}")  # as `make demo` leaves it
    assert main([*RR, "--max-steps", "2", "--out", str(out)]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["path.json"]
    assert json.loads((out / "path.json").read_text())["status"] == "max_steps"


def test_bad_input_keeps_the_previous_results_and_creates_no_folder(tmp_path, capsys):
    """A start outside the limits: exit 2, the old results stay as they were (nothing in --out
    is removed before a new result replaces it), and a missing --out folder is not created (no
    empty folder left behind)."""
    out = tmp_path / "rr"
    main([*RR, "--max-steps", "2", "--out", str(out)])
    old = (out / "path.json").read_bytes()
    assert main([*RR[:4], "5.0", *RR[5:], "--out", str(out)]) == 2
    assert [p.name for p in out.iterdir()] == ["path.json"]
    assert (out / "path.json").read_bytes() == old
    new = tmp_path / "new" / "sub"
    assert main([*RR[:4], "5.0", *RR[5:], "--out", str(new)]) == 2
    assert not (tmp_path / "new").exists()
    assert "outside its limits" in capsys.readouterr().err


def test_another_robots_results_are_kept_unless_forced(tmp_path, capsys):
    """A folder holding Panda results is refused for the RR arm (exit 2, files untouched);
    --force replaces them."""
    out = tmp_path / "shared"
    out.mkdir()
    (out / "path.json").write_text(json.dumps({"metadata": {"robot": "panda"}}))
    (out / "replay.html").write_text("panda replay")
    assert main([*RR, "--max-steps", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds the results of robot 'panda', not 'rr'" in err and "--force" in err
    assert (out / "replay.html").read_text() == "panda replay"
    assert main([*RR, "--max-steps", "2", "--out", str(out), "--force"]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["path.json"]
    assert json.loads((out / "path.json").read_text())["metadata"]["robot"] == "rr"


def test_files_are_renamed_into_place_only_when_all_are_written(tmp_path, monkeypatch):
    """Ctrl-C while the replay is written: no path.json, no replay.html, no temporary file, no
    lock file, and not the folder the run created."""
    import wosmanip.replay

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(wosmanip.replay, "write_replay", interrupted)
    out = tmp_path / "rr"
    assert main([*RR, "--max-steps", "2", "--out", str(out), "--html"]) == 130
    assert not out.exists()
    out.mkdir()  # a folder that was there stays, empty
    assert main([*RR, "--max-steps", "2", "--out", str(out), "--html"]) == 130
    assert list(out.iterdir()) == []


def test_every_file_a_run_writes_is_strict_json(tmp_path):
    """path.json, verify.json and the JSON inside replay.html parse with a strict parser (no
    NaN or Infinity: the unlimited time budget and max_radius are null)."""
    out = tmp_path / "rr"
    main([*RR, "--max-steps", "3", "--out", str(out), "--html"])
    main(["verify", str(out / "path.json"), "--json", str(out / "verify.json")])
    assert main(["replay", str(out), "--html", str(out / "again.html")]) == 0  # plan's folder
    path = _strict((out / "path.json").read_text())
    assert path["settings"]["walk"]["max_radius"] is None
    assert path["settings"]["planner"]["time_budget"] is None
    _strict((out / "verify.json").read_text())
    for html in ("replay.html", "again.html"):
        page = (out / html).read_text()
        for marker in ('id="wosmanip-commands"', 'id="wosmanip-view"'):
            start = page.index(">", page.index(marker)) + 1
            _strict(page[start : page.index("</script>", start)])
    files = sorted(p.name for p in out.iterdir())
    assert files == ["again.html", "path.json", "replay.html", "verify.json"]


def test_a_plan_result_with_non_finite_numbers_is_written_as_strict_json(tmp_path):
    """NaN and inf anywhere in a result become null; null radii read back as NaN (uncertified)."""
    from tests.helpers import make_result
    from wosmanip.planner import PlanResult

    result = make_result([0.2, 0.3], [0.3, 0.3], 2, {"robot": "rr", "bad": float("nan")},
                         radius=[0.2, float("inf")])  # fmt: skip
    path = result.to_json(tmp_path / "path.json")
    doc = _strict(path.read_text())
    assert doc["metadata"]["bad"] is None and doc["safe_radii"] == [0.2, None]
    back = PlanResult.from_json(path)
    assert math.isnan(back.safe_radii[1]) and not back.certified
    assert [p.name for p in tmp_path.iterdir()] == ["path.json"]  # no temporary file left


@pytest.mark.slow
def test_ctrl_c_on_a_cli_plan_writes_an_interrupted_path_within_a_second(tmp_path):
    """SIGINT during a 10^8-walk estimate: exit 130 within about a second, with a path.json
    whose status is "interrupted"."""
    import signal
    import time

    from tests.helpers import running_cli

    out = tmp_path / "rr"
    proc = running_cli([*RR, "--walks", "1e8", "--out", str(out)], module="wosmanip.cli")
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    stdout, _ = proc.communicate(timeout=30)
    assert time.monotonic() - sent < 2.0
    assert proc.returncode == 130
    assert json.loads((out / "path.json").read_text())["status"] == "interrupted"
    assert stdout.startswith("status     interrupted")
