"""The layer contract of ARCHITECTURE.md, enforced: imports run downward only.

An AST walk rather than import-linter: it needs no extra dependency, sees imports
inside functions (the lazy ones a layer violation likes to hide in) and fits on a
screen. Besides import statements it sees the three ways a module reaches another by
name: the package's lazy API (`from driving import load_policy`, resolved through
driving/__init__.py's `_LAZY`), `importlib.import_module` / `__import__` calls, and
entry-point strings ("driving.envs.lane_following:LaneFollowingEnv", what gym's
`register` imports). Layers, bottom first; a module may import its own layer's package
and any layer below, never above; the packages of one layer that are listed as
independent never import each other.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = [
    ("driving.files", "driving.checkpoint", "driving.progress"),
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


PACKAGES = ("driving", "rewards", "autoencoder")
ENTRY_POINT = re.compile(r"((?:driving|rewards|autoencoder)(?:\.\w+)*):\w+(?:\.\w+)*")
"""A string naming `module:attribute` in the project, as gym's register and setuptools take."""
DYNAMIC_IMPORTS = {"import_module", "__import__"}


@functools.cache
def lazy_api() -> dict[str, str]:
    """'package.name' -> the module it resolves to, read from each package __init__'s `_LAZY`
    dict (the names its module `__getattr__` imports on first use)."""
    found = {}
    for package in PACKAGES:
        tree = ast.parse((ROOT / package / "__init__.py").read_text())
        for node in tree.body:
            targets = node.targets if isinstance(node, ast.Assign) else [
                node.target] if isinstance(node, ast.AnnAssign) else []
            if any(isinstance(t, ast.Name) and t.id == "_LAZY" for t in targets):
                found.update({f"{package}.{name}": module
                              for name, module in ast.literal_eval(node.value).items()})
    return found


def dotted(node: ast.expr) -> str | None:
    """`a.b.c` for an attribute chain on a plain name, else None."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = dotted(node.value)
        return f"{base}.{node.attr}" if base else None
    return None


def dynamic_import(node: ast.Call) -> str | None:
    """The module an `importlib.import_module(...)` or `__import__(...)` call names: the whole
    string, the package part of an f-string's constant head, a relative name resolved
    against a constant `package`; None where the name is not written in the call."""
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    if name not in DYNAMIC_IMPORTS or not node.args:
        return None
    first = node.args[0]
    if isinstance(first, ast.JoinedStr):
        head = first.values[0] if first.values else None
        if not (isinstance(head, ast.Constant) and isinstance(head.value, str) and "." in head.value):
            return None
        return head.value.rsplit(".", 1)[0]
    if not (isinstance(first, ast.Constant) and isinstance(first.value, str)):
        return None
    if not first.value.startswith("."):
        return first.value
    package = [k.value for k in node.keywords if k.arg == "package"] + node.args[1:2]
    if name == "import_module" and package and isinstance(package[0], ast.Constant):
        return importlib.util.resolve_name(first.value, package[0].value)
    return None


def imports(path: Path, module: str = "") -> set[str]:
    """The project modules a file imports; relative imports resolved against `module` (the
    file's own dotted name; a package's __init__ counts as the package). Names of a
    package's lazy API count as the module they resolve to."""
    found = set()
    aliases = {}
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
            aliases.update({alias.asname: alias.name for alias in node.names if alias.asname})
        elif isinstance(node, ast.ImportFrom):
            base = node.module
            if node.level:
                parts = package[:len(package) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            if not base:
                continue
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Call) and (named := dynamic_import(node)):
            found.add(named)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            entry = ENTRY_POINT.fullmatch(node.value)
            if entry:
                found.add(entry.group(1))
    # `import driving as d; d.load_policy(...)`: attribute chains, for the lazy API.
    lazy = lazy_api()
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            name = dotted(node)
            if name:
                head, _, rest = name.partition(".")
                name = ".".join(filter(None, (aliases.get(head, head), rest)))
                found.update(key for key in lazy if name == key or name.startswith(key + "."))
    found = {lazy.get(m, m) for m in found}
    return {m for m in found if m.split(".")[0] in PACKAGES}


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


def planted_violations(tmp_path: Path, monkeypatch, files: dict[str, str]) -> list[tuple[str, str]]:
    """violations() over the real tree plus modules written from `files` (dotted name -> source)."""
    planted = []
    for name, text in files.items():
        path = tmp_path / "driving" / f"{'_'.join(name.split('.')[1:])}.py"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        planted.append((name, path))
    real = project_modules
    monkeypatch.setitem(globals(), "project_modules", lambda: [*real(), *planted])
    return violations()


def test_the_contract_catches_an_upward_import(tmp_path, monkeypatch):
    # Three planted modules: an upward import, a relative one, one between independent packages.
    found = planted_violations(tmp_path, monkeypatch, {
        "driving.world.bad": "from driving.training.workspace import Workspace\n",
        "driving.world.rel": "from ..training import workspace\n",
        "driving.envs.bad": "import driving.agents.ddpg\n"})
    assert ("driving.world.bad", "driving.training.workspace") in found
    assert ("driving.world.rel", "driving.training.workspace") in found
    assert ("driving.envs.bad", "driving.agents.ddpg") in found


def test_the_contract_sees_the_lazy_api_importlib_and_entry_point_strings(tmp_path, monkeypatch):
    found = planted_violations(tmp_path, monkeypatch, {
        "driving.world.lazy": "from driving import load_policy\n",
        "driving.world.lazy_attribute": (
            "import driving as duckdrive\n\n\ndef policy(run):\n"
            "    return duckdrive.load_policy(run)\n"),
        "driving.world.dynamic": (
            "import importlib\n\n\ndef training():\n"
            "    return importlib.import_module('driving.training')\n"),
        "driving.world.dynamic_fstring": (
            "from importlib import import_module\n\n\ndef command(name):\n"
            "    return import_module(f'driving.training.{name}')\n"),
        "driving.world.dynamic_relative": (
            "import importlib\n\nimportlib.import_module('..training', package='driving.world')\n"),
        "driving.world.builtin": "__import__('driving.training.factory')\n",
        "driving.world.entry_point": (
            "from gymnasium.envs.registration import register\n\n"
            "register(id='duckdrive_test/Planted-v0', entry_point='driving.training.x:Y')\n"),
        # Allowed: a docstring that mentions an entry point, an entry point outside the
        # project, a dynamic import of a lower layer.
        "driving.world.mentions": (
            '"""Registered as "driving.envs.lane_following:LaneFollowingEnv"."""\n'
            "import importlib\n\nimportlib.import_module('driving.files')\n"
            "ENTRY = 'gymnasium.envs.classic_control:PendulumEnv'\n"),
    })
    assert ("driving.world.lazy", "driving.training.factory") in found
    assert ("driving.world.lazy_attribute", "driving.training.factory") in found
    assert ("driving.world.dynamic", "driving.training") in found
    assert ("driving.world.dynamic_fstring", "driving.training") in found
    assert ("driving.world.dynamic_relative", "driving.training") in found
    assert ("driving.world.builtin", "driving.training.factory") in found
    assert ("driving.world.entry_point", "driving.training.x") in found
    assert [v for v in found if v[0] == "driving.world.mentions"] == []

