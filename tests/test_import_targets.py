"""Every import of ours (viewer/ and scripts/) names a module that exists, function-level ones too: a module moved to
another room breaks a relative import inside a function only when that function first runs (the
default scene's path once did, in `python -m viewer` alone). Read with ast; nothing is imported.
An import inside ``try: ... except ImportError:`` or its handler (a probe of an older layout, a
baseline checkout's) is allowed."""

from __future__ import annotations

import ast
import functools
import os

import viewer

PACKAGE = os.path.dirname(viewer.__file__)
ROOT = os.path.dirname(PACKAGE)


def _modules() -> dict[str, str]:
    """Dotted name -> path of every module and package of viewer/ (a compiled one: its folder)."""
    found = {}
    for folder, _, files in os.walk(PACKAGE):
        package = os.path.relpath(folder, ROOT).replace(os.sep, ".")
        for name in files:
            if name == "__init__.py":
                found[package] = os.path.join(folder, name)
            elif name.endswith(".py"):
                found[f"{package}.{name[:-3]}"] = os.path.join(folder, name)
            elif name.endswith(".c"):  # viewer/mesh/_mesh_kernels/: the extension's sources
                found[package] = None
    return found


def _importers(modules: dict[str, str]):
    """(name, package for relative imports, path) of every file of viewer/ and scripts/."""
    for module, path in modules.items():
        if path is not None:
            yield module, module if path.endswith("__init__.py") else module.rpartition(".")[0], path
    scripts = os.path.join(ROOT, "scripts")
    for name in sorted(os.listdir(scripts)):
        if name.endswith(".py"):
            yield f"scripts/{name}", "", os.path.join(scripts, name)


@functools.cache
def _parsed(path: str):
    """(the file's ast, its _probes): each file parsed once for both tests (~300 files)."""
    with open(path, encoding="utf-8") as fh:
        tree = ast.parse(fh.read())
    return tree, _probes(tree)


def _probes(tree) -> set[int]:
    """ids of the import nodes inside a try whose handlers catch ImportError, and in those handlers."""
    allowed = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try) and any(
            handler.type is not None and "ImportError" in ast.unparse(handler.type) for handler in node.handlers
        ):
            for statement in node.body + [s for handler in node.handlers for s in handler.body]:
                allowed.update(id(inner) for inner in ast.walk(statement))  # the probe and its fallback
    return allowed


def test_every_import_of_ours_names_a_module_that_exists():
    modules = _modules()
    missing = []
    for module, package, path in _importers(modules):
        tree, probes = _parsed(path)
        for node in ast.walk(tree):
            if id(node) in probes:
                continue
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names if a.name.split(".")[0] == "viewer"]
            elif isinstance(node, ast.ImportFrom):
                base = package
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                stem = f"{base}.{node.module}" if node.level and node.module else (node.module or base)
                if stem.split(".")[0] != "viewer":
                    continue
                # "from X import y": X must exist; y is a name in it or a submodule
                targets = [stem]
                if stem in modules and modules[stem] is not None and modules[stem].endswith("__init__.py"):
                    continue  # a package: its names are checked where they are defined
            else:
                continue
            missing += [f"{module}:{node.lineno} imports {t}" for t in targets if t not in modules]
    assert not missing, missing


def test_the_names_imported_from_our_modules_exist():
    """``from viewer.x import name`` (relative too) finds ``name`` defined in x, or x's submodule."""
    modules = _modules()
    defined: dict[str, set[str]] = {}
    for module, path in modules.items():
        if path is None:
            continue
        tree, _ = _parsed(path)
        names = set()
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                    names.update(n.id for n in ast.walk(target) if isinstance(n, ast.Name))
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                names.update((a.asname or a.name).split(".")[0] for a in node.names)
            elif isinstance(node, (ast.If, ast.Try)):  # names bound under a condition or a fallback
                for inner in ast.walk(node):
                    if isinstance(inner, (ast.Import, ast.ImportFrom)):
                        names.update((a.asname or a.name).split(".")[0] for a in inner.names)
                    elif isinstance(inner, (ast.FunctionDef, ast.ClassDef)):
                        names.add(inner.name)
                    elif isinstance(inner, ast.Name) and isinstance(inner.ctx, ast.Store):
                        names.add(inner.id)
        if any(isinstance(n, ast.FunctionDef) and n.name == "__getattr__" for n in tree.body):
            names.add("*")  # a module that makes names on demand
        defined[module] = names
    missing = []
    for module, package, path in _importers(modules):
        tree, probes = _parsed(path)
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom) or id(node) in probes:
                continue
            base = package
            for _ in range(node.level - 1):
                base = base.rpartition(".")[0]
            stem = f"{base}.{node.module}" if node.level and node.module else (node.module or base)
            if stem not in defined:
                continue  # not ours, or a missing module (the test above)
            for alias in node.names:
                name = alias.name
                if name != "*" and name not in defined[stem] and "*" not in defined[stem]:
                    if f"{stem}.{name}" not in modules:
                        missing.append(f"{module}:{node.lineno} imports {name} from {stem}")
    assert not missing, missing
