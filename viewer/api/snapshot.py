"""``viewer_snapshot``: screenshot tests for any project that installs this one (a pytest
plugin, registered by the ``pytest11`` entry point, so no conftest is needed).

    def test_look(viewer_snapshot):
        viewer_snapshot("scenes/mine.toml", size=(160, 120))                       # vs its baseline
        viewer_snapshot("scenes/mine.toml", size=(160, 120), against="reference")  # vs float64

A baseline is the frame as rendered, linear float32 RGB and coverage (the contract's
(H, W, 4)), exactly, in a compressed ``.npz`` (:func:`read_baseline` reads it) beside the
test: ``__snapshots__/MODULE/TEST[-N].npz`` (MODULE the test file's name, TEST the test's,
``Class.test`` in a class; N counting its calls from the second on). ``pytest
--viewer-update`` writes the new and changed ones and removes the unused ones; a missing one
fails naming that option. ``against="reference"`` compares with the NumPy float64 reference
instead (no baseline), with the tolerance the project states for its own frames
(viewer/reference/tolerance.py) and its silhouette rule.

The comparison and its limits: viewer/api/snapshot_compare.py. A limit is set, later ones
winning, by ``viewer_snapshot_NAME`` in pytest's ini, ``@pytest.mark.viewer_snapshot(NAME=)``
on a test (class, module), ``limits=Limits(...)`` (replacing those) and ``NAME=`` on the call.

A failure is one line (max, p99, RMS, pixels over, coverage mismatch) naming the page
``--viewer-results DIR`` (default ``.viewer-results``) gets at the end of the run: expected,
actual and a log-scale error heat map (the error view's colours) as PNGs per failure, and
``index.html`` linking every failure of the run. Rendering is headless (EGL or the other
backends; ``--viewer-driver``), one context per process. What the tests record travels in
their reports (``user_properties``), so the summary and the page are whole under pytest-xdist.
docs/snapshots.md has a complete example and a CI job.
"""

from __future__ import annotations

import os
import re
import shutil

import numpy as np
import pytest

from .snapshot_compare import BASELINE_TOLERANCE_FACTOR, Limits, check_limit, compare, limit_names
from .snapshot_files import (
    LEGEND,
    PICTURE_FILES,
    PICTURES,
    is_index,
    read_baseline,
    write_baseline,
    write_index,
    write_pictures,
)

__all__ = ["Limits", "compare", "read_baseline", "write_baseline"]

SNAPSHOT_FOLDER = "__snapshots__"
DEFAULT_RESULTS = ".viewer-results"
AGAINST = ("baseline", "reference")
INI_PREFIX = "viewer_snapshot_"  # + a limit's name
MARKER = "viewer_snapshot"
PROPERTY = "viewer_snapshot"  # the user_properties entry each call leaves in its test's report


def pytest_addoption(parser):
    from ..context import DRIVER_ENV, DRIVERS

    group = parser.getgroup("viewer", "viewer_snapshot screenshot tests (phong-viewer)")
    group.addoption(
        "--viewer-update",
        action="store_true",
        default=False,
        help="write the new and changed viewer_snapshot baselines (beside the tests, in __snapshots__/) "
        "and remove the unused ones",
    )
    group.addoption(
        "--viewer-results",
        default=DEFAULT_RESULTS,
        metavar="DIR",
        help=f"where failing snapshots write expected/actual/error PNGs and index.html (default {DEFAULT_RESULTS})",
    )
    group.addoption(
        "--viewer-driver",
        choices=DRIVERS,
        default=None,
        help=f"the OpenGL driver the snapshots render on (default ${DRIVER_ENV}, else auto)",
    )
    for name in limit_names():
        parser.addini(INI_PREFIX + name, f"viewer_snapshot's default {name} (docs/snapshots.md)")


def _ini_limits(config) -> Limits:
    """The limits the ini sets (``viewer_snapshot_NAME = NUMBER``); a bad value stops the run naming it."""
    values = {}
    for name in limit_names():
        key = INI_PREFIX + name
        raw = str(config.getini(key)).strip()
        if not raw:
            continue
        try:
            values[name] = float(raw)
            check_limit(name, values[name])
        except ValueError as exc:
            reason = exc if name in values else "not a number"
            raise pytest.UsageError(f"{config.inipath}: {key} = {raw!r}: {reason}") from None
    return Limits(**values)


class _Session:
    """The process's headless context, and what the run's tests recorded (from their reports,
    so that pytest-xdist's controller has every worker's)."""

    def __init__(self, config):
        self.config = config
        self.limits = _ini_limits(config)
        self.renderer = None
        self.used: set[str] = set()  # baselines read or written
        self.written: list[str] = []
        self.unchanged = 0
        self.failures: list[dict] = []
        self.renderers: set[str] = set()
        self.modules: dict[str, list[int]] = {}  # test file -> [tests selected, tests passed]
        self.module_of: dict[str, str] = {}  # test id -> its file
        self.partial: set[str] = set()  # test files not run whole
        self.unused: list[str] = []
        self.removed = False

    def render(self, scene, size, features) -> np.ndarray:
        if self.renderer is None:
            from ..renderer import HeadlessRenderer

            self.renderer = HeadlessRenderer(driver=self.config.getoption("--viewer-driver"))
        return self.renderer.render(scene, size=size, features=features)

    def results_dir(self) -> str:
        return os.path.abspath(self.config.getoption("--viewer-results"))

    def record(self, entry: dict) -> None:
        self.renderers.add(entry["renderer"])
        if entry.get("baseline"):
            self.used.add(entry["baseline"])
        if entry.get("update") == "unchanged":
            self.unchanged += 1
        elif entry.get("update"):
            self.written.append(entry["baseline"])
        if entry.get("failure"):
            self.failures.append(entry["failure"])

    def release(self) -> None:
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None

    # -- hooks (this object is registered as a plugin: one per config) --

    def pytest_sessionstart(self):
        """The last run's page and pictures go (only files this plugin writes): the page shows this run's."""
        directory = self.results_dir()
        if hasattr(self.config, "workerinput") or not os.path.isdir(directory):
            return
        if is_index(os.path.join(directory, "index.html")):
            os.remove(os.path.join(directory, "index.html"))
            if os.path.isfile(os.path.join(directory, LEGEND)):
                os.remove(os.path.join(directory, LEGEND))
        for name in os.listdir(directory):
            folder = os.path.join(directory, name)
            if os.path.isdir(folder) and 0 < len(os.listdir(folder)) and set(os.listdir(folder)) <= PICTURE_FILES:
                shutil.rmtree(folder)

    @pytest.hookimpl(trylast=True)
    def pytest_collection_modifyitems(self, items):
        for arg in self.config.args:  # `pytest FILE::TEST` collects only the tests named
            if "::" in arg:
                self.partial.add(os.path.abspath(arg.split("::", 1)[0]))
        for item in items:
            self.module_of[item.nodeid] = str(item.path)
            self.modules.setdefault(str(item.path), [0, 0])[0] += 1

    def pytest_deselected(self, items):
        self.partial.update(str(item.path) for item in items)

    def pytest_runtest_logreport(self, report):
        if report.when != "call":
            return
        for key, entry in report.user_properties:
            if key == PROPERTY:
                self.record(entry)
        module = self.modules.get(self.module_of.get(report.nodeid))
        if report.passed and module is not None:
            module[1] += 1

    def pytest_sessionfinish(self, session):
        """The page of every failure; the baselines no test used, in test files that ran whole and passed."""
        if hasattr(self.config, "workerinput"):  # a pytest-xdist worker: its controller reports
            return
        if self.failures:
            write_index(os.path.join(self.results_dir(), "index.html"), self.failures)
        if self.config.pluginmanager.has_plugin("dsession"):  # pytest-xdist's controller: no process saw all
            return
        for module, (selected, passed) in self.modules.items():
            folder = _baseline_folder(module)
            if module in self.partial or passed < selected or not os.path.isdir(folder):
                continue
            paths = (os.path.join(folder, name) for name in sorted(os.listdir(folder)) if name.endswith(".npz"))
            self.unused += [path for path in paths if path not in self.used]
        if self.unused and self.config.getoption("--viewer-update"):
            for path in self.unused:
                os.remove(path)
            self.removed = True

    def pytest_terminal_summary(self, terminalreporter):
        write = terminalreporter.write_line
        if self.written or self.unchanged:
            write(f"viewer_snapshot: wrote {len(self.written)} baseline(s), {self.unchanged} unchanged:")
            for path in self.written:
                write(f"  {path}")
        if self.unused:
            if self.removed:
                write(f"viewer_snapshot: removed {len(self.unused)} unused baseline(s):")
            else:
                write(
                    f"viewer_snapshot: {len(self.unused)} unused baseline(s) (no test uses them; "
                    "pytest --viewer-update removes them):"
                )
            for path in self.unused:
                write(f"  {path}")
        if self.failures:
            write(
                f"viewer_snapshot: {len(self.failures)} failing snapshot(s): "
                f"{os.path.join(self.results_dir(), 'index.html')}"
            )
        if self.renderers:
            write(f"viewer_snapshot: rendered on {', '.join(sorted(self.renderers))}")

    def pytest_unconfigure(self):
        self.release()


_SESSION = pytest.StashKey[_Session]()


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        f"{MARKER}({', '.join(f'{n}=' for n in limit_names())}): the test's viewer_snapshot limits (docs/snapshots.md)",
    )
    config.stash[_SESSION] = _Session(config)
    config.pluginmanager.register(config.stash[_SESSION], "viewer_snapshot_session")


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.\-\[\]]", "_", name)


def _label(node) -> str:
    """The test's name in its file: ``test`` or ``Class.test``, parameters included."""
    return _safe(node.nodeid.split("::", 1)[1].replace("::", "."))


def _baseline_folder(module: str) -> str:
    return os.path.join(os.path.dirname(module), SNAPSHOT_FOLDER, os.path.splitext(os.path.basename(module))[0])


def _limits(request, session: _Session, limits: Limits | None, limit_fields: dict) -> Limits:
    """The ini's limits, then the closest marker's, replaced by ``limits``, then the call's keywords."""
    result = session.limits
    marker = request.node.get_closest_marker(MARKER)
    if marker is not None:
        if marker.args:
            raise TypeError(f"@pytest.mark.{MARKER}: takes limits by name ({', '.join(limit_names())})")
        result = result.updated(f"@pytest.mark.{MARKER}", **marker.kwargs)
    if limits is not None:
        if not isinstance(limits, Limits):
            raise TypeError(f"limits: must be a viewer.api.snapshot.Limits, got {type(limits).__name__}")
        result = limits
    return result.updated("viewer_snapshot", **limit_fields)


@pytest.fixture
def viewer_snapshot(request):
    """``viewer_snapshot(x, size=None, against="baseline", limits=None, **render_options)``:
    render ``x`` (anything viewer.render takes) headless and compare it with the test's
    baseline, or with the float64 reference (``against="reference"``). ``render_options``:
    specular, shading, term (as viewer.render); ``limits``: a :class:`Limits` (replacing the
    ini's and the marker's), or its fields as keywords (tolerance, max_error, p99, rms,
    pixels_over, coverage) over those. Returns the frame."""
    session = request.config.stash[_SESSION]
    calls = [0]

    def snapshot(
        x,
        size=None,
        against: str = "baseline",
        limits: Limits | None = None,
        specular=None,
        shading=None,
        term=None,
        **limit_fields,
    ):
        from ..reference.tolerance import frame_tolerance
        from .one_shot import prepare

        if against not in AGAINST:
            raise ValueError(f"against: must be {' or '.join(map(repr, AGAINST))}, got {against!r}")
        calls[0] += 1
        label = _label(request.node) + ("" if calls[0] == 1 else f"-{calls[0]}")
        limits = _limits(request, session, limits, limit_fields)
        scene, features = prepare(x, size, specular, shading, term)
        size = tuple(size) if size is not None else tuple(scene.render.size)
        actual = session.render(scene, size, features)
        entry = {"renderer": session.renderer.ctx.info["GL_RENDERER"]}
        request.node.user_properties.append((PROPERTY, entry))
        tolerance = frame_tolerance(scene)
        if against == "reference":
            from ..reference import render_buffers, silhouette_mask

            expected, buffers = render_buffers(scene, size=size, features=features)
            result = compare(actual, expected, limits, tolerance, exclude=silhouette_mask(buffers))
            what = "the float64 reference"
        else:
            path = os.path.join(_baseline_folder(str(request.path)), label + ".npz")
            entry["baseline"] = path
            update = request.config.getoption("--viewer-update")
            try:
                stored = read_baseline(path) if os.path.exists(path) else None
            except (OSError, ValueError) as exc:
                if not update:
                    pytest.fail(
                        f"viewer_snapshot {label}: {exc}: run pytest --viewer-update to rewrite it", pytrace=False
                    )
                stored = exc
            if update:
                if (
                    isinstance(stored, np.ndarray)
                    and stored.shape == actual.shape
                    and stored.tobytes() == actual.tobytes()
                ):
                    entry["update"] = "unchanged"
                else:
                    write_baseline(path, actual)
                    entry["update"] = "new" if stored is None else "changed"
                return actual
            if stored is None:
                pytest.fail(
                    f"viewer_snapshot: no baseline {path}: run pytest --viewer-update to write it", pytrace=False
                )
            expected = stored
            what = f"baseline {os.path.relpath(path)}"
            if expected.shape != actual.shape:
                line = (
                    f"viewer_snapshot {label}: the frame is {actual.shape[1]}x{actual.shape[0]}, {what} is "
                    f"{expected.shape[1]}x{expected.shape[0]}: run pytest --viewer-update to rewrite it"
                )
                _fail(session, entry, request.node.nodeid, label, line, actual, expected, None)
            result = compare(actual, expected, limits, tolerance * BASELINE_TOLERANCE_FACTOR)
        if not result.passed:
            line = f"viewer_snapshot {label} vs {what}: {result.summary()}; fails {', '.join(result.failures)}"
            _fail(session, entry, request.node.nodeid, label, line, actual, expected, result.error)
        return actual

    return snapshot


def _fail(session: _Session, entry: dict, nodeid: str, label: str, line: str, actual, expected, error) -> None:
    """Write the failure's pictures, leave it in the test's report for the page, and fail naming the page."""
    module = os.path.splitext(nodeid.split("::", 1)[0])[0].replace("/", ".")
    folder = os.path.join(session.results_dir(), _safe(f"{module}.{label}"))
    write_pictures(folder, actual, expected, error)
    pictures = PICTURES if error is not None else PICTURES[:2]
    entry["failure"] = {"nodeid": nodeid, "folder": folder, "line": line, "pictures": list(pictures)}
    pytest.fail(f"{line}; see {os.path.join(session.results_dir(), 'index.html')}", pytrace=False)
