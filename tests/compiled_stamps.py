"""Stamps that keep numba's on-disk caches honest.

numba caches a compiled function under a key made from its own source file only (its contents,
or its time stamp in older releases). A compiled function that inlines or calls compiled code of
another file keeps its cached machine code when only that other file changes: after an edit of
``walk/_goals.py`` the walk engine (``walk/_engine.py``) still ran the old goal kernels, and after
an edit of ``scene/sdf.py`` the sphere-cover distance would still run the old obstacle distances.

So each compiled module that imports from another compiled module of the package carries one
stamp line, right after its docstring, with a hash of each such source. Changing a dependency
changes the stamp, hence the file, hence numba's key; the stamps chain (``_engine2d`` stamps
``_engine``, which stamps ``_goals``). ``make stamps`` (``python -m tests.compiled_stamps``)
rewrites them, and ``tests/test_compiled_stamps.py`` fails while one is stale.
"""

from __future__ import annotations

import ast
import hashlib
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "wosmanip"
PREFIX = "# numba-stamp:"


def _compiled(path: Path) -> bool:
    text = path.read_text()
    return "import numba" in text and "njit" in text


def compiled_dependencies(path: Path) -> list[Path]:
    """The package's compiled modules that ``path`` imports (relative imports), sorted."""
    tree = ast.parse(path.read_text())
    found: set[Path] = set()
    for node in ast.walk(tree):
        if not (isinstance(node, ast.ImportFrom) and node.level > 0):
            continue
        base = path.parent
        for _ in range(node.level - 1):
            base = base.parent
        target = base.joinpath(*node.module.split(".")) if node.module else base
        candidates = [target.with_suffix(".py")] + [target / f"{a.name}.py" for a in node.names]
        for c in candidates:
            if c.is_file() and c != path and _compiled(c):
                found.add(c)
    return sorted(found)


def stamp_line(path: Path) -> str | None:
    """The stamp ``path`` must carry (None: it imports no compiled module)."""
    deps = compiled_dependencies(path) if _compiled(path) else []
    if not deps:
        return None
    parts = [
        f"{d.relative_to(PACKAGE).as_posix()}={hashlib.sha256(d.read_bytes()).hexdigest()[:12]}"
        for d in deps
    ]
    return f"{PREFIX} {' '.join(parts)}"


def current_stamp(path: Path) -> str | None:
    for line in path.read_text().splitlines():
        if line.startswith(PREFIX):
            return line
    return None


def _docstring_end(lines: list[str]) -> int:
    """Index of the line after the module docstring (0 without one)."""
    tree = ast.parse("\n".join(lines))
    if (
        tree.body
        and isinstance(tree.body[0], ast.Expr)
        and isinstance(getattr(tree.body[0], "value", None), ast.Constant)
    ):
        return tree.body[0].end_lineno
    return 0


def write_stamp(path: Path) -> bool:
    """Rewrite ``path``'s stamp line; whether the file changed."""
    want = stamp_line(path)
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith(PREFIX)]
    if want is not None:
        lines.insert(_docstring_end(lines), want)
    text = "\n".join(lines) + "\n"
    if text == path.read_text():
        return False
    path.write_text(text)
    return True


def stale() -> list[str]:
    """'path: has X, needs Y' for every module whose stamp is not what it must be."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        want, have = stamp_line(path), current_stamp(path)
        if want != have:
            out.append(f"{path.relative_to(PACKAGE.parent)}: has {have!r}, needs {want!r}")
    return out


def main() -> int:
    # Until nothing changes: a rewritten stamp changes the hash its dependents stamp.
    for _ in range(20):
        changed = [p for p in sorted(PACKAGE.rglob("*.py")) if write_stamp(p)]
        for p in changed:
            print(f"stamped {p.relative_to(PACKAGE.parent)}")
        if not changed:
            return 0
    print("the stamps did not settle (an import cycle?)", file=sys.stderr)
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
