"""The layer contract of ARCHITECTURE.md, enforced: imports run downward only.

An AST walk rather than import-linter: it needs no extra dependency, sees imports
inside functions (the lazy ones a layer violation likes to hide in) and fits on a
screen. Layers, bottom first; a module may import its own layer's package and any
layer below, never above; the packages of one layer that are listed as
independent never import each other.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = [
    ("driving.files", "driving.checkpoint"),
    ("rewards", "autoencoder.model", "autoencoder.data"),
    ("driving.world",),
    ("driving.sim",),
    ("driving.envs", "driving.agents", "driving.experts"),
    ("driving.training", "autoencoder.pretrain"),
    ("driving.analysis", "driving.commands", "driving.cli", "driving.__main__"),
]
INDEPENDENT = [("driving.envs", "driving.agents"), ("driving.experts", "driving.agents"),
               ("rewards", "autoencoder.model"), ("rewards", "autoencoder.data")]
EXCEPTIONS: set[tuple[str, str]] = set()
"""(importer, imported) pairs allowed for now; each redesign move deletes one. Empty: none left."""


def unit(module: str) -> tuple[int, str] | None:
    """(layer index, the layer entry the module belongs to), or None outside the contract."""
    for index, entries in enumerate(LAYERS):
        for entry in entries:
            if module == entry or module.startswith(entry + "."):
                return index, entry
    return None


def project_modules():
    for package in ("driving", "rewards", "autoencoder"):
        for path in sorted((ROOT / package).rglob("*.py")):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            yield name.removesuffix(".__init__"), path


def imports(path: Path, module: str = "") -> set[str]:
    """The project modules a file imports; relative imports resolved against `module` (the
    file's own dotted name; a package's __init__ counts as the package)."""
    found = set()
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module
            if node.level:
                parts = package[:len(package) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            if not base:
                continue
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return {m for m in found if m.split(".")[0] in ("driving", "rewards", "autoencoder")}


def violations() -> list[tuple[str, str]]:
    bad = []
    for name, path in project_modules():
        mine = unit(name)
        if mine is None:
            continue
        for imported in imports(path, name):
            theirs = unit(imported)
            if theirs is None or theirs[1] == mine[1]:
                continue
            pair = {mine[1], theirs[1]}
            if theirs[0] > mine[0] or any(pair == set(p) for p in INDEPENDENT):
                bad.append((name, imported))
    return sorted(set(bad))


def test_every_module_belongs_to_a_layer():
    outside = [name for name, _ in project_modules()
               if unit(name) is None and name not in ("driving", "autoencoder")]
    assert outside == []


def test_imports_run_downward_only():
    assert [v for v in violations() if v not in EXCEPTIONS] == []


def test_no_exception_is_left_over():
    assert EXCEPTIONS == set(), "the layer contract holds with no exceptions"


def test_the_contract_catches_an_upward_import(tmp_path, monkeypatch):
    # Three planted modules: an upward import, a relative one, one between independent packages.
    fake = tmp_path / "driving"
    files = {"driving.world.bad": "from driving.training.workspace import Workspace\n",
             "driving.world.rel": "from ..training import workspace\n",
             "driving.envs.bad": "import driving.agents.ddpg\n"}
    planted = []
    for name, text in files.items():
        path = fake / f"{name.split('.')[1]}_{name.split('.')[2]}.py"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        planted.append((name, path))
    real = project_modules
    monkeypatch.setitem(globals(), "project_modules", lambda: [*real(), *planted])
    found = violations()
    assert ("driving.world.bad", "driving.training.workspace") in found
    assert ("driving.world.rel", "driving.training.workspace") in found
    assert ("driving.envs.bad", "driving.agents.ddpg") in found
