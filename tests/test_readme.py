"""The README's Quick start runs as written, without a warning (issue 23: its estimate used to warn
that its standard error was unreliable)."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

from wosmanip.errors import WosmanipWarning

README = Path(__file__).resolve().parents[1] / "README.md"


def _quick_start_blocks() -> list[str]:
    text = README.read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_the_quick_start_runs_without_a_warning(tmp_path, monkeypatch):
    blocks = _quick_start_blocks()
    assert len(blocks) >= 2
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out").mkdir()
    scope: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error", WosmanipWarning)
        for block in blocks:
            exec(compile(block, str(README), "exec"), scope)
    est, result = scope["est"], scope["result"]
    assert str(result.status) == "reached" and result.certified
    assert (tmp_path / "out" / "path.json").is_file()
    # The 7-D estimate (the last one) and the planar one are meaningful: value above its error.
    assert est.value > 3 * est.value_se
