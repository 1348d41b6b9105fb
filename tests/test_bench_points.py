"""`wosmanip bench points`: the files it writes read back as the same points, and its flags."""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip.bench.points import PointsConfig, _load_rows, format_points_report
from wosmanip.cli import main
from wosmanip.errors import InvalidInputError


def test_every_written_format_loads_the_same_points():
    pts = np.random.default_rng(4).normal(size=(1500, 3))
    rows = _load_rows(pts)
    assert [r["format"] for r in rows] == ["npy", "ply_binary", "ply_ascii", "pcd_binary",
                                           "pcd_ascii"]  # fmt: skip
    assert all(r["same_points"] and r["points"] == 1500 for r in rows)
    assert all(r["total_s"] >= r["read_s"] >= 0 for r in rows)
    doc = {"load": rows, "plans": [], "summary": {"max_load_s": 0.1, "load_budget_s": 5.0,
           "median_boxes_s": 1.0, "median_points_s": 1.5, "median_ratio": 1.5,
           "ratio_target": 2.0, "boxes_certified_verified": 0, "points_certified_verified": 0,
           "problems": 0}}  # fmt: skip
    assert "pcd_ascii" in format_points_report(doc)


@pytest.mark.parametrize(("field", "value"), [("n_points", 0), ("spacing", -0.01), ("limit", 0)])
def test_bad_config_is_refused(field, value):
    with pytest.raises(InvalidInputError, match=field):
        PointsConfig(**{field: value})


def test_bad_flag_is_one_line(capsys):
    assert main(["bench", "points", "--spacing", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "spacing" in err
