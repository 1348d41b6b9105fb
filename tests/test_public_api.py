"""The public API: curated exports resolve, and the engine stays free of robot libraries."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

MODULES = [
    "wosmanip",
    "wosmanip.walk",
    "wosmanip.domains",
    "wosmanip.planner",
    "wosmanip.robot",
    "wosmanip.scene",
    "wosmanip.baselines",
    "wosmanip.trajectory",
]


@pytest.mark.parametrize("name", MODULES)
def test_every_name_in_all_resolves(name):
    """A stale __all__ entry is an import error waiting for a user."""
    module = importlib.import_module(name)
    for attr in module.__all__:
        assert getattr(module, attr) is not None, f"{name}.{attr}"


def test_engine_and_planner_import_no_robot_or_viewer_library():
    """Imports flow one way: the walk engine and planner never load Pinocchio, Coal or meshcat."""
    code = (
        "import sys, wosmanip, wosmanip.walk, wosmanip.planner, wosmanip.domains; "
        "print(sorted(m for m in ('pinocchio', 'coal', 'meshcat') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
