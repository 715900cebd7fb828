"""``viewer_snapshot``: screenshot tests for any project that installs this one (a pytest
plugin, registered by the ``pytest11`` entry point, so no conftest is needed).

    def test_look(viewer_snapshot):
        viewer_snapshot("scenes/mine.toml", size=(160, 120))                       # vs its baseline
        viewer_snapshot("scenes/mine.toml", size=(160, 120), against="reference")  # vs float64

A baseline is the frame as rendered, linear float32 RGB and coverage (the contract's
(H, W, 4)), exactly, in a compressed ``.npz`` (:func:`read_baseline` reads it) beside the test: ``__snapshots__/TEST[-N].npz``, N
counting the test's calls from the second on. ``pytest --viewer-update`` writes or refreshes
them; a missing one fails naming that option. ``against="reference"`` compares with the
NumPy float64 reference instead (no baseline), with the tolerance the project states for
its own frames (viewer/reference/tolerance.py) and its silhouette rule.

The comparison (:class:`Limits`, :func:`compare`) is per pixel, e = max over RGB of
|L - L_expected| / max(1, |L_expected|) (viewer/reference/compare.py), over the pixels both
frames cover: a pixel is *over* when e > tolerance (default: the scene's frame tolerance against the
reference, twice it against a baseline);
a frame passes when the pixels over and the pixels whose coverage differs are each at most
a share of the frame (silhouettes move by a pixel between drivers) and the 99th percentile
of e is within its limit; max e and the RMS of e within theirs where the test sets them.

A failure is one line (max, p99, RMS, pixels over, coverage mismatch) naming the page
``--viewer-results DIR`` (default ``.viewer-results``) gets: expected, actual and a
log-scale error heat map (the error view's colours) as PNGs per failure, and ``index.html``
of every failure of the run. Rendering is headless (EGL or the other backends); one
context per session. docs/snapshots.md has a complete example and a CI job.
"""

from __future__ import annotations

import html
import os
import re
from dataclasses import dataclass, replace

import numpy as np
import pytest

SNAPSHOT_FOLDER = "__snapshots__"
DEFAULT_RESULTS = ".viewer-results"
# Shares of the frame's pixels: measured between llvmpipe and softpipe on the shipped scenes
# (docs/snapshots.md); the coverage budget is the project's own (COVERAGE_MISMATCH_LIMIT).
PIXELS_OVER_SHARE = 0.005
# The p99 limit, times the tolerance: between drivers interior pixels agree to float32
# rounding, so all but the silhouettes' pixels are within it. RMS has no default limit: one
# silhouette pixel that shows another surface (e ~ 1) dominates it (at 96x72, one pixel at
# e = 0.78 on llvmpipe vs softpipe gave RMS 0.012; docs/snapshots.md).
P99_FACTOR = 1.0
# Against a baseline the tolerance is twice the scene's frame tolerance: two renderers each
# within it of the float64 reference (as the project's suites show for every driver) differ
# by at most twice it, so a baseline made on one passes on the other by that derivation.
BASELINE_TOLERANCE_FACTOR = 2.0


@dataclass(frozen=True)
class Limits:
    """What a frame may differ by. ``tolerance`` None: the scene's frame tolerance
    (viewer.reference.tolerance.frame_tolerance), against a baseline times
    BASELINE_TOLERANCE_FACTOR; ``p99`` None: the tolerance times P99_FACTOR;
    ``rms`` and ``max_error`` None: reported, not bounded (the share of pixels over bounds the
    outliers); ``pixels_over`` and ``coverage``: shares of the frame's pixels (``coverage``
    None: the project's COVERAGE_MISMATCH_LIMIT)."""

    tolerance: float | None = None
    max_error: float | None = None
    p99: float | None = None
    rms: float | None = None
    pixels_over: float = PIXELS_OVER_SHARE
    coverage: float | None = None


@dataclass
class Comparison:
    max: float
    p99: float
    rms: float
    over: int
    coverage_mismatch: int
    pixels: int
    tolerance: float
    error: np.ndarray  # (H, W) e, 1 where the coverage differs
    failures: list

    @property
    def passed(self) -> bool:
        return not self.failures

    def summary(self) -> str:
        return (
            f"max {self.max:.3g}, p99 {self.p99:.3g}, RMS {self.rms:.3g}, {self.over} pixels over "
            f"{self.tolerance:.3g}, coverage mismatch {self.coverage_mismatch} pixels "
            f"({self.coverage_mismatch / self.pixels:.2%})"
        )


def compare(
    actual: np.ndarray, expected: np.ndarray, limits: Limits, tolerance: float, exclude: np.ndarray | None = None
) -> Comparison:
    """``actual`` against ``expected`` (both (H, W, 4) linear with coverage) by ``limits``;
    ``exclude``: pixels not compared (the reference's silhouettes)."""
    from ..reference.compare import pixel_error
    from ..reference.tolerance import COVERAGE_MISMATCH_LIMIT

    if actual.shape != expected.shape:
        error = np.ones(actual.shape[:2] if actual.ndim == 3 else (1, 1))
        return Comparison(
            1.0,
            1.0,
            1.0,
            error.size,
            0,
            error.size,
            tolerance,
            error,
            [f"size {actual.shape[1]}x{actual.shape[0]} is not the expected {expected.shape[1]}x{expected.shape[0]}"],
        )
    tolerance = limits.tolerance if limits.tolerance is not None else tolerance
    covered_actual, covered_expected = actual[..., 3] > 0.5, expected[..., 3] > 0.5
    mismatch = covered_actual != covered_expected
    compared = covered_actual & covered_expected
    if exclude is not None:
        compared &= ~exclude
    finite = np.isfinite(actual[..., :3]).all(-1)
    error = np.where(compared, pixel_error(actual, expected), 0.0)
    error = np.where(finite, error, np.inf)
    values = error[compared]
    worst = float(values.max()) if values.size else 0.0
    p99 = float(np.percentile(values, 99)) if values.size else 0.0
    rms = float(np.sqrt(np.mean(np.square(values)))) if values.size else 0.0
    over = int((values > tolerance).sum())
    pixels = error.size
    failures = []
    if not finite.all():
        failures.append(f"{int((~finite).sum())} non-finite pixels")
    if over > limits.pixels_over * pixels:
        failures.append(f"pixels over > {limits.pixels_over:.2%}")
    if limits.max_error is not None and worst > limits.max_error:
        failures.append(f"max > {limits.max_error:.3g}")
    p99_limit = limits.p99 if limits.p99 is not None else tolerance * P99_FACTOR
    if p99 > p99_limit:
        failures.append(f"p99 > {p99_limit:.3g}")
    if limits.rms is not None and rms > limits.rms:
        failures.append(f"RMS > {limits.rms:.3g}")
    coverage_budget = limits.coverage if limits.coverage is not None else COVERAGE_MISMATCH_LIMIT
    if mismatch.sum() > coverage_budget * pixels:
        failures.append(f"coverage mismatch > {coverage_budget:.2%}")
    if exclude is not None and (mismatch & ~exclude).any():
        failures.append(f"{int((mismatch & ~exclude).sum())} coverage mismatches off silhouettes")
    return Comparison(
        worst, p99, rms, over, int(mismatch.sum()), pixels, tolerance, np.where(mismatch, 1.0, error), failures
    )


# --- pytest -------------------------------------------------------------------------------


def pytest_addoption(parser):
    group = parser.getgroup("viewer", "viewer_snapshot screenshot tests (phong-viewer)")
    group.addoption(
        "--viewer-update",
        action="store_true",
        default=False,
        help="write or refresh the viewer_snapshot baselines (beside the tests, in __snapshots__/)",
    )
    group.addoption(
        "--viewer-results",
        default=DEFAULT_RESULTS,
        metavar="DIR",
        help=f"where failing snapshots write expected/actual/error PNGs and index.html (default {DEFAULT_RESULTS})",
    )


class _Session:
    """One headless context for the session's snapshots, and what the run wrote."""

    def __init__(self, config):
        self.config = config
        self.renderer = None
        self.written: list[str] = []
        self.failures: list[dict] = []

    def render(self, scene, size, features) -> np.ndarray:
        if self.renderer is None:
            from ..renderer import HeadlessRenderer

            self.renderer = HeadlessRenderer()
        return self.renderer.render(scene, size=size, features=features)

    def results_dir(self) -> str:
        return os.path.abspath(self.config.getoption("--viewer-results"))

    def release(self) -> None:
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None


_SESSION = pytest.StashKey[_Session]()


def pytest_configure(config):
    config.stash[_SESSION] = _Session(config)


def pytest_unconfigure(config):
    session = config.stash.get(_SESSION, None)
    if session is not None:
        session.release()


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    session = config.stash.get(_SESSION, None)
    if session is None:
        return
    if session.written:
        terminalreporter.write_line(f"viewer_snapshot: wrote {len(session.written)} baseline(s):")
        for path in session.written:
            terminalreporter.write_line(f"  {path}")
    if session.failures:
        terminalreporter.write_line(
            f"viewer_snapshot: {len(session.failures)} failing snapshot(s): "
            f"{os.path.join(session.results_dir(), 'index.html')}"
        )


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.\-\[\]]", "_", name)


@pytest.fixture
def viewer_snapshot(request):
    """``viewer_snapshot(x, size=None, against="baseline", limits=None, **render_options)``:
    render ``x`` (anything viewer.render takes) headless and compare it with the test's
    baseline, or with the float64 reference (``against="reference"``). ``render_options``:
    specular, shading, term (as viewer.render); ``limits``: a :class:`Limits`, or its fields
    as keywords (tolerance, max_error, p99, rms, pixels_over, coverage). Returns the frame."""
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

        if against not in ("baseline", "reference"):
            raise ValueError(f"against: must be 'baseline' or 'reference', got {against!r}")
        calls[0] += 1
        label = _safe(request.node.name) + ("" if calls[0] == 1 else f"-{calls[0]}")
        limits = replace(limits or Limits(), **limit_fields)
        scene, features = prepare(x, size, specular, shading, term)
        size = tuple(size) if size is not None else tuple(scene.render.size)
        actual = session.render(scene, size, features)
        tolerance = frame_tolerance(scene)
        if against == "reference":
            from ..reference import render_buffers, silhouette_mask

            expected, buffers = render_buffers(scene, size=size, features=features)
            result = compare(actual, expected, limits, tolerance, exclude=silhouette_mask(buffers))
            what = "the float64 reference"
        else:
            path = os.path.join(os.path.dirname(str(request.path)), SNAPSHOT_FOLDER, label + ".npz")
            if request.config.getoption("--viewer-update"):
                write_baseline(path, actual)
                session.written.append(path)
                return actual
            if not os.path.exists(path):
                pytest.fail(
                    f"viewer_snapshot: no baseline {path}: run pytest --viewer-update to write it", pytrace=False
                )
            expected = read_baseline(path)
            result = compare(actual, expected, limits, tolerance * BASELINE_TOLERANCE_FACTOR)
            what = f"baseline {os.path.relpath(path)}"
        if not result.passed:
            page = _report(session, request.node.nodeid, label, actual, expected, result, what)
            pytest.fail(
                f"viewer_snapshot {label} vs {what}: {result.summary()}; fails {', '.join(result.failures)}; "
                f"see {page}",
                pytrace=False,
            )
        return actual

    return snapshot


BASELINE_FORMAT = "viewer-snapshot-1"


def write_baseline(path: str, image: np.ndarray) -> None:
    """The frame, float32 (H, W, 4), exactly, in a compressed .npz written atomically: its
    bytes stored as 4 planes (every value's first byte, then its second...), which zlib packs
    ~30% smaller than the plain array (the exponents and high bytes repeat; docs/snapshots.md)."""
    from ..io.atomic import atomic_write

    image = np.ascontiguousarray(image, dtype="<f4")
    planes = np.ascontiguousarray(image.view(np.uint8).reshape(-1, 4).T)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    atomic_write(
        path,
        lambda fh: np.savez_compressed(
            fh, format=np.array(BASELINE_FORMAT), shape=np.array(image.shape), planes=planes
        ),
        "a baseline",
    )


def read_baseline(path: str) -> np.ndarray:
    """The float32 (H, W, 4) frame :func:`write_baseline` stored."""
    with np.load(path) as stored:
        if "planes" not in stored or str(stored.get("format", "")) != BASELINE_FORMAT:
            raise ValueError(f"{path}: not a viewer_snapshot baseline ({BASELINE_FORMAT})")
        shape = tuple(int(n) for n in stored["shape"])
        return np.ascontiguousarray(stored["planes"].T).view("<f4").reshape(shape).astype(np.float32)


def _report(session: _Session, nodeid: str, label: str, actual, expected, result: Comparison, what: str) -> str:
    """Write the failure's PNGs and rewrite index.html with every failure so far; its path."""
    from ..app.errorview.comparison import heat_colors
    from ..io.images import encode_png, write_png

    directory = session.results_dir()
    folder = os.path.join(directory, label)
    os.makedirs(folder, exist_ok=True)
    if actual.shape == expected.shape:
        write_png(os.path.join(folder, "expected.png"), expected)
    write_png(os.path.join(folder, "actual.png"), actual)
    heat = heat_colors(result.error)[..., :3]
    data = encode_png(np.ascontiguousarray(heat))
    with open(os.path.join(folder, "error.png"), "wb") as fh:
        fh.write(data)
    session.failures.append(
        {
            "nodeid": nodeid,
            "label": label,
            "what": what,
            "summary": result.summary(),
            "failures": ", ".join(result.failures),
        }
    )
    rows = "\n".join(
        f"<section><h2>{html.escape(f['nodeid'])} ({html.escape(f['label'])})</h2>"
        f"<p>vs {html.escape(f['what'])}: {html.escape(f['summary'])}; fails {html.escape(f['failures'])}</p>"
        + "".join(
            f"<figure><img src='{html.escape(f['label'])}/{name}.png'><figcaption>{name}</figcaption></figure>"
            for name in ("expected", "actual", "error")
        )
        + "</section>"
        for f in session.failures
    )
    page = os.path.join(directory, "index.html")
    with open(page, "w", encoding="utf-8") as fh:
        fh.write(
            "<!doctype html><meta charset='utf-8'><title>viewer_snapshot failures</title>"
            "<style>body{font-family:sans-serif;background:#222;color:#eee}figure{display:inline-block;"
            "margin:4px}img{image-rendering:pixelated;min-width:240px}</style>"
            f"<h1>{len(session.failures)} failing snapshot(s)</h1>"
            "<p>error: e = max over RGB of |L - L_expected| / max(1, |L_expected|), log scale 1e-7 (black) "
            "to 1 (white); coverage mismatches white</p>\n" + rows
        )
    return page
