"""Running a probe in another source tree, for the before-and-after scripts in demos/.

The scripts import this module as ``_trees``: running ``python demos/xxx.py`` puts demos/ on
``sys.path``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def run_probe(tree: Path, code: str, *args: str) -> str:
    """Run ``python -c code args…`` inside ``tree`` and return the last line it printed.

    Raises:
        SystemExit: the probe failed (with the end of its stderr).
    """
    # Run inside the tree: `python -c` puts the working folder first on sys.path, before
    # PYTHONPATH and before an editable install of another tree.
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=tree,
        check=False,
    )
    if out.returncode != 0:
        raise SystemExit(f"probe failed in {tree}: {out.stderr.strip()[-2000:]}")
    return out.stdout.strip().splitlines()[-1]


def is_source_tree(tree: Path) -> bool:
    """Whether ``tree`` holds a wosmanip source tree."""
    return (tree / "wosmanip" / "__init__.py").is_file()
