"""Running a probe in another source tree, for the before-and-after scripts in demos/.

The scripts import this module as ``_trees``: running ``python demos/xxx.py`` puts demos/ on
``sys.path``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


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


def tree_parser(description: str, *, repeats_help: str, json_name: str) -> argparse.ArgumentParser:
    """An argument parser with the before-and-after scripts' common options: ``--before``,
    ``--after`` (default: this tree), ``--repeats`` (default 3) and ``--json`` (default
    ``out/<json_name>``). Check the parsed arguments with ``check_trees``."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--before", type=Path, required=True, help="source tree before the change")
    parser.add_argument("--after", type=Path, default=ROOT, help="source tree after (this one)")
    parser.add_argument("--repeats", type=int, default=3, help=repeats_help)
    parser.add_argument("--json", type=Path, default=ROOT / "out" / json_name)
    return parser


def check_trees(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Exit with a usage error unless both trees are wosmanip source trees and repeats >= 1."""
    for tree in (args.before, args.after):
        if not is_source_tree(tree):
            parser.error(f"--before/--after: {tree} is not a wosmanip source tree")
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
