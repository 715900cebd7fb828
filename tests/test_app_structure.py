"""The package's shape: no import cycle anywhere in viewer/ (function-level imports
count too: they cycle at run time), the app's entry file stays small, and the App is made
of parts with explicit state, not of mixins sharing it."""

from __future__ import annotations

import ast
import os
import re

import viewer

PACKAGE = os.path.dirname(viewer.__file__)


def _module_name(path: str) -> str:
    rel = os.path.relpath(path, os.path.dirname(PACKAGE))[:-3].replace(os.sep, ".")
    return rel[:-9] if rel.endswith(".__init__") else rel


def import_graph() -> dict[str, set[str]]:
    """module -> the viewer modules it imports (anywhere in the file)."""
    modules = {}
    for folder, _, files in os.walk(PACKAGE):
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                modules[_module_name(path)] = path
            elif name.endswith(
                ".c"
            ):  # a compiled module's sources (viewer/mesh/_mesh_kernels/): imports nothing of ours
                modules[_module_name(folder + ".py")] = None
    graph = {}
    for module, path in modules.items():
        if path is None:
            graph[module] = set()
            continue
        package = module if path.endswith("__init__.py") else module.rpartition(".")[0]
        with open(path, encoding="utf-8") as fh:
            tree = ast.parse(fh.read())
        targets = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = package
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                stem = f"{base}.{node.module}" if node.level and node.module else (node.module or base)
                names = {f"{stem}.{a.name}" for a in node.names}
                submodules = names & set(modules)
                # "from . import x" imports the submodule x, not the package's other modules
                targets.update(submodules if submodules and node.module is None else submodules | {stem})
        graph[module] = {t for t in targets if t in modules and t != module}
    return graph


def find_cycle(graph) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_in_the_package():
    graph = import_graph()
    assert "viewer.app.app" in graph and "viewer.app.ui.panel_opening" in graph["viewer.app.app"]
    assert "viewer.app.ui.panel" in graph["viewer.app.ui.panel_opening"]  # imported inside a function
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))


# The entry file's bound in ruff-formatted lines (the guide's ~450 a file). The App makes and wires
# its parts, draws a frame and runs the loop; what a part holds lives in the part's own module.
APP_FILE_MOST_LINES = 400


def test_the_app_entry_file_stays_small():
    with open(os.path.join(PACKAGE, "app", "app.py"), encoding="utf-8") as fh:
        assert len(fh.readlines()) < APP_FILE_MOST_LINES


MAX_MODULES_PER_FOLDER = 16  # a newcomer finds a module in one look (issue 26)


def test_no_folder_holds_more_than_sixteen_modules():
    crowded = {}
    for folder, dirs, files in os.walk(PACKAGE):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        count = sum(name.endswith(".py") for name in files)
        if count > MAX_MODULES_PER_FOLDER:
            crowded[os.path.relpath(folder, os.path.dirname(PACKAGE))] = count
    assert not crowded, (
        f"{crowded}: more than {MAX_MODULES_PER_FOLDER} modules; give a new module the room "
        "it belongs to (docs/architecture.md, Layout), or a new room"
    )


DIGEST_LITERAL = re.compile(r"""[bru]?(['"])[0-9a-fA-F]{16,}\1""")  # a pasted hash (issue 26: computed from the files)
MACHINE_FIGURE = re.compile(r"this machine", re.IGNORECASE)  # a measurement's figure belongs in docs/


def test_no_digest_literal_or_machine_figure_in_the_package():
    found = []
    for folder, dirs, files in os.walk(PACKAGE):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        for name in sorted(n for n in files if n.endswith(".py")):
            path = os.path.join(folder, name)
            with open(path, encoding="utf-8") as fh:
                for number, line in enumerate(fh, 1):
                    if DIGEST_LITERAL.search(line) or MACHINE_FIGURE.search(line):
                        found.append(f"{os.path.relpath(path, os.path.dirname(PACKAGE))}:{number}: {line.strip()}")
    assert not found, found


def test_every_package_is_installed():
    """pyproject.toml lists its packages by hand: a new folder missing there is missing from a wheel."""
    import tomllib

    with open(os.path.join(os.path.dirname(PACKAGE), "pyproject.toml"), "rb") as fh:
        listed = set(tomllib.load(fh)["tool"]["setuptools"]["packages"])
    packages = {
        _module_name(os.path.join(folder, "__init__.py"))
        for folder, _, files in os.walk(PACKAGE)
        if "__init__.py" in files
    }
    assert packages <= listed, sorted(packages - listed)


def test_the_architecture_page_lists_every_module():
    """docs/architecture.md's Layout names every module of viewer/ by its path, and no module
    that is gone: the page a newcomer reads first matches the tree."""
    import re

    root = os.path.dirname(PACKAGE)
    with open(os.path.join(root, "docs", "architecture.md"), encoding="utf-8") as fh:
        layout = fh.read().partition("## Layout")[2]
    listed = set(re.findall(r"\bviewer/[\w/]+\.py\b", layout))
    modules = {
        os.path.relpath(os.path.join(folder, name), root).replace(os.sep, "/")
        for folder, dirs, files in os.walk(PACKAGE)
        if "__pycache__" not in folder
        for name in files
        if name.endswith(".py") and name != "__init__.py"
    }
    assert modules - listed == set(), sorted(modules - listed)
    assert {p for p in listed if not os.path.exists(os.path.join(root, p))} == set()


def test_scripts_never_import_the_tests():
    """scripts/ stand on the package alone: no module of tests/ imported, tests/ never put on the path."""
    root = os.path.dirname(PACKAGE)
    test_modules = {name[:-3] for name in os.listdir(os.path.join(root, "tests")) if name.endswith(".py")}
    for name in sorted(os.listdir(os.path.join(root, "scripts"))):
        if not name.endswith(".py"):
            continue
        with open(os.path.join(root, "scripts", name), encoding="utf-8") as fh:
            text = fh.read()
        imported = set()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                imported.update(a.name.partition(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module:
                imported.add(node.module.partition(".")[0])
        assert not imported & (test_modules | {"tests"}), (name, imported & test_modules)
        assert '"tests")' not in text and "'tests')" not in text, name


def _app_parts() -> dict[str, tuple[str, str]]:
    """attribute -> (module, class) of each part App.__init__ makes (``self.NAME = Class(...)``
    with Class imported from a viewer.app module)."""
    path = os.path.join(PACKAGE, "app", "app.py")
    with open(path, encoding="utf-8") as fh:
        tree = ast.parse(fh.read())
    imported = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            for alias in node.names:
                imported[alias.asname or alias.name] = f"viewer.app.{node.module}"
    (app,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "App"]
    (init,) = [n for n in app.body if isinstance(n, ast.FunctionDef) and n.name == "__init__"]
    parts = {}
    for node in ast.walk(init):
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Call) and isinstance(node.value.func, ast.Name):
            name = node.value.func.id
            for target in node.targets:
                if isinstance(target, ast.Attribute) and isinstance(target.value, ast.Name) and name in imported:
                    if target.value.id == "self":
                        parts[target.attr] = (imported[name], name)
    return parts


def test_the_app_has_no_mixin_bases():
    """App inherits nothing: its behaviour is its parts' (docs/architecture.md, "The App's parts")."""
    from viewer.app.app import App

    assert App.__bases__ == (object,)
    parts = _app_parts()
    assert {"document", "input", "loader", "editor", "recovery", "screenshots", "playground", "panels"} <= set(parts)


def test_no_part_keeps_state_in_class_attributes():
    """A part's state is its instance's, set in __init__: no class-level data a part (or the App)
    could share by accident (a mutable default, a None that instances later shadow). Constants
    are named in capitals."""
    import importlib
    import inspect

    from viewer.app.app import App

    classes = [App] + [getattr(importlib.import_module(m), c) for m, c in _app_parts().values()]
    for cls in classes:
        for klass in (k for k in cls.__mro__ if k.__module__.startswith("viewer.")):
            for name, value in vars(klass).items():
                if name.startswith("__") or name.isupper():
                    continue
                is_code = inspect.isfunction(value) or isinstance(value, (property, staticmethod, classmethod))
                assert is_code, f"{klass.__name__}.{name} = {value!r}: class-level state (make it the instance's)"


def test_no_part_reaches_another_through_the_app():
    """A part is given what it needs of the others when the App makes it; a part that holds the
    App (Input: the keymap's actions take it; PanelOpening: the panel it makes) uses only the
    App's own properties and verbs, never another part's state through it (``self.app.loader``).
    The panel, the status view-model and the keymap are views of the whole App: they may."""
    import importlib

    parts = _app_parts()
    for module, name in set(parts.values()):
        cls = getattr(importlib.import_module(module), name)
        tree = ast.parse(inspect_source(cls))
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and node.attr in parts
                and isinstance(node.value, ast.Attribute)
                and node.value.attr in ("app", "_app")
            ):
                raise AssertionError(f"{name} reads app.{node.attr}: give it the part when the App makes it")


def inspect_source(cls) -> str:
    import inspect
    import textwrap

    return textwrap.dedent(inspect.getsource(cls))
