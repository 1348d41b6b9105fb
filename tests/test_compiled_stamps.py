"""Every compiled module stamps the compiled sources it imports (``tests/compiled_stamps.py``),
so that numba's caches, keyed by one file each, are rebuilt when a dependency changes."""

from __future__ import annotations

from tests import compiled_stamps as cs


def test_every_compiled_module_carries_its_dependencies_stamp():
    assert cs.stale() == [], "run `make stamps`:\n" + "\n".join(cs.stale())


def test_the_walk_engine_stamps_the_goal_kernels_it_inlines():
    deps = [p.name for p in cs.compiled_dependencies(cs.PACKAGE / "walk" / "_engine.py")]
    assert "_goals.py" in deps and "_random.py" in deps
    assert "_engine.py" in [p.name for p in cs.compiled_dependencies(cs.PACKAGE / "walk" /
                                                                     "_engine2d.py")]  # fmt: skip


def test_a_changed_dependency_makes_the_stamp_stale(tmp_path, monkeypatch):
    pkg = tmp_path / "wosmanip"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "_a.py").write_text('"""A."""\nimport numba\n\n@numba.njit\ndef f(x):\n    return x\n')
    (pkg / "_b.py").write_text('"""B."""\nimport numba\n\nfrom ._a import f\n\n'
                               "@numba.njit\ndef g(x):\n    return f(x)\n")  # fmt: skip
    monkeypatch.setattr(cs, "PACKAGE", pkg)
    assert len(cs.stale()) == 1
    assert cs.main() == 0 and cs.stale() == []
    assert (pkg / "_b.py").read_text().splitlines()[1].startswith(cs.PREFIX)
    (pkg / "_a.py").write_text((pkg / "_a.py").read_text() + "# changed\n")
    assert [s.split(":")[0] for s in cs.stale()] == ["wosmanip/_b.py"]
