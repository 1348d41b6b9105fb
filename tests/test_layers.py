"""Imports run one way: the package's layers and the absence of import cycles, read from the
source (module-level and function-local imports alike; type-checking imports aside)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import wosmanip

PACKAGE = Path(wosmanip.__file__).resolve().parent

# A module of a layer on the left never imports one of the packages on the right ("*": none at
# all but the errors and the argument checks). Every top-level module and package has a row, so a
# new one must be placed (``test_every_module_has_a_row``).
_ABOVE_PLANNING = {"planning", "goal_set", "prepared", "verify", "cli", "replay", "bench"}
FORBIDDEN = {
    "errors": {"*"},
    "_validate": {"*"},
    "green": {"*"},
    "box": {"*"},
    "plot": {"*"},
    "trajectory": {"*"},
    "baselines": {"*"},
    "pose": {"*"},
    "goals": {
        "walk",
        "domains",
        "robot",
        "scene",
        "planner",
        "plan_metadata",
        "pose",
        *_ABOVE_PLANNING,
    },
    "walk": {"robot", "scene", "planner", "plan_metadata", *_ABOVE_PLANNING},
    "scene": {"domains", "walk", "robot", "planner", "plan_metadata", *_ABOVE_PLANNING},
    "robot": {"domains", "walk", "planner", "plan_metadata", *_ABOVE_PLANNING},
    "domains": {"planner", "plan_metadata", *_ABOVE_PLANNING},
    "planner": {"robot", "scene", "plan_metadata", *_ABOVE_PLANNING},
    "plan_metadata": {"domains", "walk", "planner", *_ABOVE_PLANNING},
    # The goal-set loop wraps a strategy: planning calls it, never the other way.
    "goal_set": {"domains", "walk", "scene", "plan_metadata", *(_ABOVE_PLANNING - {"goal_set"})},
    "planning": {"cli", "replay", "bench", "verify", "prepared"},
    "prepared": {"cli", "replay", "bench", "verify"},
    "verify": {"cli", "replay", "bench", "prepared"},
    # A held object's lift off its support is a motion and its certificate (``verify``).
    "lift": {"cli", "replay", "bench", "prepared"},
    "replay": {"cli", "bench", "planning", "goal_set", "prepared", "verify"},
    "bench": {"cli"},
    "cli": set(),
    "__main__": set(),
    "": set(),  # the package root loads the public names by importlib, on first access
}
ALLOWED_FOR_ALL = {"errors", "_validate"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(["wosmanip", *parts])


def _imports(path: Path, *, top_level_only: bool) -> set[str]:
    """The wosmanip modules ``path`` imports (absolute names)."""
    tree = ast.parse(path.read_text())
    me = _module_name(path).split(".")
    package = me if path.name == "__init__.py" else me[:-1]
    # Imports for type checking only never run.
    typing_only = {
        id(sub)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for sub in ast.walk(node)
    }
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    nodes = [n for n in nodes if id(n) not in typing_only]
    out = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("wosmanip"):
                out.add(mod)
                out |= {f"{mod}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("wosmanip")}
    modules = {_module_name(p) for p in PACKAGE.rglob("*.py")}
    return {m for m in out if m in modules}


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_a_layer_above_it(path):
    """robot and scene feed the domains, the engine never sees a robot, the planner never a
    scene: a back-arrow would drag heavy libraries (or a cycle) into a lower layer."""
    layer = _layer(path)
    banned = FORBIDDEN.get(layer)
    if not banned:
        return
    for mod in _imports(path, top_level_only=False):
        target = mod.split(".")[1] if mod.count(".") else ""
        if target in ALLOWED_FOR_ALL or target == layer:
            continue
        assert "*" not in banned and target not in banned, f"{path.name} imports {mod}"


def _layer(path: Path) -> str:
    name = _module_name(path)
    return name.split(".")[1] if name != "wosmanip" else ""


def test_every_module_has_a_row():
    """A module or package outside ``FORBIDDEN`` would escape the layer check."""
    missing = sorted({_layer(p) for p in MODULES} - FORBIDDEN.keys())
    assert not missing, f"no layer row for {missing}"


@pytest.mark.parametrize("late", [False, True], ids=["module-level", "late-included"])
def test_imports_have_no_cycle(late):
    """No two modules need each other, at import time or through a function-local import (a
    late import only hides a cycle: it breaks on import order, or ties the two for good)."""
    graph = {_module_name(p): _imports(p, top_level_only=not late) for p in MODULES}
    state: dict[str, int] = {}

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            # A package's __init__ importing its own submodules is not a cycle of concern.
            if nxt.startswith(node + "."):
                continue
            if state.get(nxt) == 1:
                raise AssertionError(" -> ".join([*stack, node, nxt]))
            if nxt not in state:
                visit(nxt, [*stack, node])
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [])
