"""Smoke test of the planar-study figure scripts (paper Figs. 5-10) in demos/: each runs with
--quick and writes a sane PNG + JSON."""

from __future__ import annotations

import importlib
import json
import math
import sys
from pathlib import Path

import pytest

DEMOS = Path(__file__).resolve().parents[1] / "demos"


def _run(name: str, out: Path) -> dict:
    """Run demos/<name>.py's main with --quick into out; return its JSON."""
    if str(DEMOS) not in sys.path:
        sys.path.insert(0, str(DEMOS))  # the scripts import their helpers as ``_common``
    module = importlib.import_module(name)
    module.main(["--quick", "--seed", "0", "--out", str(out)])
    png, js = out / f"{name}.png", out / f"{name}.json"
    assert png.is_file() and png.stat().st_size > 10_000, f"{png} missing or empty"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads(js.read_text())
    assert data["figure"] == name and data["run_size"] == "quick"
    assert data["runtime_s"] > 0 and "parameters" in data and "paper_claim" in data
    return data


def _finite(x) -> bool:
    return isinstance(x, int | float) and math.isfinite(x)


def test_every_planar_figure_script_exists():
    missing = [name for name in SMOKE if not (DEMOS / f"{name}.py").is_file()]
    assert not missing, f"missing figure scripts: {missing}"


def check_fig05(d: dict) -> None:
    assert d["n_starts"] == len(d["paths"]) >= 2
    for p in d["paths"]:
        assert p["status"] in ("reached", "stalled", "no_gradient", "max_steps", "timeout")
        assert _finite(p["length"]) and p["length"] >= 0 and p["steps"] >= 0
    assert d["n_reached"] >= 1


def check_fig06(d: dict) -> None:
    assert [r["screening"] for r in d["sweep"]] == [10.0, 1.0, 0.1]
    for r in d["sweep"]:
        assert all(_finite(v) and v > 0 for v in r["lengths"])
    assert isinstance(d["claim_holds"], bool)
    assert 15.0 < d["shortest_path_length"] < 16.0  # tangent-arc-tangent around the lower disk


def check_fig07(d: dict) -> None:
    assert [r["k_r"] for r in d["sweep"]] == [0.3, 0.45, 0.6]
    assert _finite(d["dir_var"]["0.3"]) and d["dir_var"]["0.3"] > 0
    for r in d["sweep"]:
        assert 0 <= r["start_contributed_fraction"] <= 1


def check_fig08(d: dict) -> None:
    assert [r["n_walks"] for r in d["sweep"]] == d["parameters"]["n_walks"]
    assert any(_finite(r["dir_var"]) and r["dir_var"] > 0 for r in d["sweep"])
    assert d["dir_var_trend"].split(" over ")[0] in (
        "increasing",
        "decreasing",
        "not monotone",
        "undefined",
    )


def check_fig09(d: dict) -> None:
    threads = d["parameters"]["threads"]
    assert threads[0] == 1
    assert len(d["timings"]) == len(threads) * len(d["parameters"]["n_walks"])
    for row in d["timings"]:
        assert len(row["samples_s"]) == d["parameters"]["repeats"]
        assert all(_finite(s) and s > 0 for s in row["samples_s"])


def check_fig10(d: dict) -> None:
    assert set(d["slopes"]) == {"point_source", "goal_ball"}
    ball3 = d["slopes"]["goal_ball"]["3"]
    assert _finite(ball3["error"]) and _finite(ball3["time"])
    for per_dim in d["slopes"].values():
        for s in per_dim.values():
            assert _finite(s["time"])
    truth = d["results"]["goal_ball"][1]["truth"]
    assert truth["defined"] and _finite(truth["angle_se"])


SMOKE = {
    "fig05_multistart": check_fig05,
    "fig06_screening_sweep": check_fig06,
    "fig07_kr_sweep": check_fig07,
    "fig08_nwalks_sweep": check_fig08,
    "fig09_threads": check_fig09,
    "fig10_dimension_sweep": check_fig10,
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SMOKE))
def test_figure_script_quick_run(name: str, tmp_path: Path) -> None:
    SMOKE[name](_run(name, tmp_path))
