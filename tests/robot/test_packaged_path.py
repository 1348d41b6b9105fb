"""Shipped robot and scene files are found from any folder (``packaged_path``)."""

from __future__ import annotations

from pathlib import Path

from wosmanip.robot import ROBOTS_DIR, packaged_path


def test_a_robots_path_names_the_shipped_file_from_another_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for given in ("robots/scenes/table.yaml", "scenes/table.yaml"):
        found = packaged_path(given)
        assert found == ROBOTS_DIR / "scenes" / "table.yaml"
        assert found.is_file()


def test_an_existing_local_file_wins_over_the_shipped_one(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    local = Path("robots/scenes/table.yaml")
    local.parent.mkdir(parents=True)
    local.write_text("obstacles: []\n")
    assert packaged_path(local) == local


def test_a_missing_file_comes_back_as_given_for_the_loader_to_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for given in ("robots/scenes/no_such_scene.yaml", "robots", "/abs/missing.yaml"):
        assert packaged_path(given) == Path(given)
