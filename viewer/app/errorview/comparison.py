"""The "error vs reference" view: the NumPy reference for the current view, rendered in a
background thread strip by strip (so it shows progress and can be cancelled), compared
with the GPU frame per pixel. GL-free.

A tile is the same camera with the projection cropped to a rectangle of pixels, so
every pixel centre, and so every sample, is the one of the full frame.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from ...features import DEFAULT_SPECIALISE, Features
from ...reference import silhouette_mask
from ...reference.compare import pixel_error
from ...reference.pipeline import render_frame
from ...reference.tolerance import ABSOLUTE_TOLERANCE
from ...scene import Camera, Scene

# The heat map's log scale: errors at or below the first value are black, at or above
# the second white. float32 shading agrees with float64 to ~1e-6; silhouettes differ by O(1).
HEAT_RANGE = (1e-7, 1.0)
# (position on the log scale, RGB): black - purple - red - orange - yellow - white.
_HEAT_STOPS = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [0.25, 0.33, 0.05, 0.50],
        [0.5, 0.85, 0.15, 0.25],
        [0.7, 0.98, 0.50, 0.05],
        [0.85, 1.0, 0.85, 0.15],
        [1.0, 1.0, 1.0, 1.0],
    ]
)


class _TileCamera:
    """``camera`` seen through the pixel rectangle (x0, y0, w, h) of a (W, H) frame, y0 counted
    from the bottom. The crop maps the full frame's NDC to the tile's:
    x' = (W / w) x + (W - 2 x0 - w) / w, and the same in y.
    """

    def __init__(self, camera: Camera, size: tuple[int, int], x0: int, y0: int, w: int, h: int):
        self.camera, self.size = camera, size
        self.crop = np.eye(4)
        width, height = size
        self.crop[0, 0], self.crop[0, 3] = width / w, (width - 2 * x0 - w) / w
        self.crop[1, 1], self.crop[1, 3] = height / h, (height - 2 * y0 - h) / h

    def view_matrix(self) -> np.ndarray:
        return self.camera.view_matrix()

    def projection_matrix(self, aspect: float) -> np.ndarray:
        width, height = self.size
        return self.crop @ self.camera.projection_matrix(width / height)


def render_reference(
    scene: Scene,
    camera: Camera,
    size: tuple[int, int],
    columns,
    strips: int = 16,
    progress=None,
    cancelled=None,
    specialise: str = DEFAULT_SPECIALISE,
) -> tuple[np.ndarray, dict] | None:
    """The float64 reference of the view (H, W, 4) and its depth planes, in bands of rows.

    ``columns``: a :class:`Features`, or [(features, first column, columns), ...] for a view
    whose parts use different variants (the split view). ``progress(fraction)`` is called
    after each band; ``cancelled()`` returning True stops the work (the result is None).
    Every pixel centre, so every sample, is the full frame's: the result is the same as
    one ``reference.render`` of the whole view. ``specialise``: each part shaded with its own
    variant ("object") or the scene's ("scene"), as the GPU view drew it (viewer/renderer/variants.py).
    """
    width, height = size
    if isinstance(columns, Features):
        columns = [(columns, 0, width)]
    strips = max(1, min(strips, height))
    bounds = np.linspace(0, height, strips + 1).round().astype(int)
    image = np.zeros((height, width, 4), dtype=np.float64)
    planes = {
        "depth": np.full((height, width), np.inf),
        "object": np.full((height, width), -1, dtype=np.int32),
        "front": np.zeros((height, width), dtype=bool),
    }
    tiles = [
        (features, x0, w, bounds[k], bounds[k + 1])
        for k in range(strips)
        for features, x0, w in columns
        if w > 0 and bounds[k + 1] > bounds[k]
    ]
    for n, (features, x0, w, top, bottom) in enumerate(tiles):  # top, bottom: image rows, 0 = top
        if cancelled is not None and cancelled():
            return None
        rows = bottom - top
        buffers: dict = {}
        tile = _TileCamera(camera, size, x0, height - bottom, w, rows)
        image[top:bottom, x0 : x0 + w] = render_frame(scene, w, rows, features, tile, np.float64, buffers, specialise)
        for name in planes:
            planes[name][top:bottom, x0 : x0 + w] = buffers[name]
        if progress is not None:
            progress((n + 1) / len(tiles))
    return image.astype(np.float32), planes


@dataclass
class ErrorStats:
    """Per-pixel error e = max over RGB of |L_gpu - L_ref| / max(1, |L_ref|) (viewer.reference.compare).

    The status bar shows the figures off silhouettes, where the two renderers must agree to
    float32 rounding, and counts the silhouette pixels that differ: there coverage is decided
    by each rasteriser's own edge rule and an O(1) difference is expected (the frame tests'
    rule, viewer/reference/tolerance.py)."""

    error: np.ndarray  # (H, W)
    max_error: float
    rms_error: float  # over pixels either renderer covers
    max_off_silhouette: float  # pixels away from edges, where the two must agree closely
    worst_pixel: tuple[int, int]
    covered: int
    rms_off_silhouette: float = 0.0  # over covered pixels away from edges
    edge_pixels_over: int = 0  # silhouette pixels whose error exceeds ABSOLUTE_TOLERANCE

    @property
    def summary(self) -> str:
        """``max M RMS R`` off silhouettes: the status bar's figures."""
        return f"max {self.max_off_silhouette:.2g} RMS {self.rms_off_silhouette:.2g}"

    @property
    def edge_note(self) -> str:
        """How many silhouette pixels differ ("" for none): the status bar's line ends with it."""
        return f"{self.edge_pixels_over} edge px differ" if self.edge_pixels_over else ""


def error_stats(gpu: np.ndarray, ref: np.ndarray, planes: dict) -> ErrorStats:
    error = pixel_error(gpu, ref)
    covered = (gpu[..., 3] > 0) | (ref[..., 3] > 0)
    edges = silhouette_mask(planes)
    interior = covered & ~edges
    worst = np.unravel_index(int(np.argmax(error)), error.shape)
    rms = float(np.sqrt(np.mean(error[covered] ** 2))) if covered.any() else 0.0
    rms_interior = float(np.sqrt(np.mean(error[interior] ** 2))) if interior.any() else 0.0
    return ErrorStats(
        error,
        float(error.max()),
        rms,
        float(error[interior].max()) if interior.any() else 0.0,
        (int(worst[0]), int(worst[1])),
        int(covered.sum()),
        rms_interior,
        int((edges & (error > ABSOLUTE_TOLERANCE)).sum()),
    )


def heat_colors(error: np.ndarray, limits=HEAT_RANGE) -> np.ndarray:
    """(H, W, 4) uint8 sRGB colours of ``error`` on a log scale over ``limits``."""
    low, high = np.log10(limits[0]), np.log10(limits[1])
    with np.errstate(divide="ignore"):
        position = np.clip((np.log10(np.maximum(error, 1e-300)) - low) / (high - low), 0.0, 1.0)
    rgb = np.stack([np.interp(position, _HEAT_STOPS[:, 0], _HEAT_STOPS[:, c]) for c in (1, 2, 3)], axis=-1)
    out = np.empty(error.shape + (4,), dtype=np.uint8)
    out[..., :3] = np.round(rgb * 255.0)
    out[..., 3] = 255
    return out


def heat_legend(width: int = 256, limits=HEAT_RANGE) -> np.ndarray:
    """A (1, width, 4) strip of the colour scale, low to high."""
    errors = np.logspace(np.log10(limits[0]), np.log10(limits[1]), width)
    return heat_colors(errors[None, :], limits)


class ErrorJob:
    """Renders the reference in a daemon thread and compares it with ``gpu_image``.

    ``progress`` (0..1) and ``result`` (ErrorStats, or an ``error`` message) are read by
    the frame loop; :meth:`cancel` stops the thread at the next strip.
    """

    def __init__(
        self,
        scene: Scene,
        camera: Camera,
        columns,
        gpu_image: np.ndarray,
        signature=None,
        strips: int = 16,
        on_done=None,
        specialise: str = DEFAULT_SPECIALISE,
    ):
        self.scene = scene.copy()  # the UI may edit the live scene meanwhile
        self.specialise = specialise  # the GPU view's mode: each object's variant, or the scene's
        self.camera = camera
        self.columns = columns  # Features, or [(features, first column, columns)]
        self.gpu_image = gpu_image
        self.signature = signature
        self.strips = strips
        self.on_done = on_done  # called from the thread when the job ends (wakes the loop)
        self.progress = 0.0
        self.result: ErrorStats | None = None
        self.reference: np.ndarray | None = None
        self.planes: dict | None = None  # the reference's depth planes (silhouettes)
        self.error: str | None = None
        self._cancel = threading.Event()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, name="error-vs-reference", daemon=True)

    def start(self) -> ErrorJob:
        self._thread.start()
        return self

    @property
    def done(self) -> bool:
        return self._done.is_set()

    def cancel(self) -> None:
        self._cancel.set()

    def wait(self, timeout: float | None = None) -> bool:
        return self._done.wait(timeout)

    def _run(self) -> None:
        try:
            height, width = self.gpu_image.shape[:2]
            size = getattr(self.camera, "size", (width, height))  # a ViewCamera names its size
            if tuple(size) != (width, height):
                raise ValueError(f"the GPU image is {width}x{height}, its camera's {size[0]}x{size[1]}")
            out = render_reference(
                self.scene,
                self.camera,
                (width, height),
                self.columns,
                self.strips,
                progress=self._set_progress,
                cancelled=self._cancel.is_set,
                specialise=self.specialise,
            )
            if out is not None:
                self.reference, self.planes = out
                self.result = error_stats(self.gpu_image, out[0], out[1])
        except Exception as exc:  # the UI shows it; the viewer goes on
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self._done.set()
            if self.on_done is not None:
                self.on_done(self)

    def _set_progress(self, fraction: float) -> None:
        self.progress = fraction
