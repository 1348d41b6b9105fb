"""The walk backend is a setting (``WalkSettings.backend``, ``wosmanip plan --backend``), and every
backend gives the same bits (issue 23: nothing could choose one)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import wosmanip as wm
from wosmanip.cli import main
from wosmanip.errors import InvalidInputError
from wosmanip.walk.walker import Walker

DOM = wm.BallDomain(np.zeros(3), 1.0)
GOAL = wm.GoalBall(np.array([0.5, 0.0, 0.0]), 0.1)


def test_the_setting_chooses_the_backend_and_the_bits_do_not_change():
    x = np.array([-0.3, 0.1, 0.0])
    runs = {}
    for name in ("compiled", "lockstep"):
        settings = wm.WalkSettings(n_walks=2_000, eps=1e-3, seed=3, importance=True,
                                   backend=name)  # fmt: skip
        walker = Walker(DOM, GOAL, settings)
        assert walker.backend.name == name
        runs[name] = walker.estimate(x)
    a, b = runs["compiled"], runs["lockstep"]
    assert a.value == b.value and np.array_equal(a.gradient, b.gradient)
    assert (
        Walker(DOM, GOAL, wm.WalkSettings()).backend.name == "compiled"
    )  # None: first that applies
    # An explicit argument still wins over the setting.
    assert (
        Walker(DOM, GOAL, wm.WalkSettings(backend="compiled"), backend="lockstep").backend.name
        == "lockstep"
    )


def test_an_unknown_backend_is_one_clear_error():
    with pytest.raises(
        InvalidInputError,
        match=r"unknown walk backend 'gpu'; expected one of \['compiled', 'lockstep'\]",
    ):
        Walker(DOM, GOAL, wm.WalkSettings(backend="gpu"))
    with pytest.raises(InvalidInputError, match="backend must be a backend name or None"):
        wm.WalkSettings(backend=3)


def test_the_cli_plans_the_same_path_on_either_backend(tmp_path):
    rr = ["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2",
          "--screening", "5", "--walks", "4000", "--max-steps", "8", "--quiet"]  # fmt: skip
    docs = {}
    for name in ("compiled", "lockstep"):
        main([*rr, "--backend", name, "--out", str(tmp_path / name)])
        docs[name] = json.loads((tmp_path / name / "path.json").read_text())
        assert docs[name]["settings"]["walk"]["backend"] == name
    assert len(docs["compiled"]["waypoints"]) > 3
    assert docs["compiled"]["waypoints"] == docs["lockstep"]["waypoints"]
