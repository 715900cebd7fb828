"""What a viewer_snapshot frame may differ by (:class:`Limits`) and the comparison itself
(:func:`compare`); the plugin (viewer/api/snapshot.py) applies them, docs/snapshots.md
states the defaults and why.

Per pixel, e = max over RGB of |L - L_expected| / max(1, |L_expected|)
(viewer/reference/compare.py), over the pixels both frames cover: a pixel is *over* when
e > tolerance; a frame passes when the pixels over and the pixels whose coverage differs
are each at most a share of the frame (silhouettes move by a pixel between drivers), the
99th percentile of e is within its limit, and max e and the RMS of e within theirs where set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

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
SHARES = ("pixels_over", "coverage")  # limits that are shares of the frame's pixels: at most 1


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

    def __post_init__(self):
        for name in limit_names():
            try:
                check_limit(name, getattr(self, name))
            except ValueError as exc:
                raise ValueError(f"{name}: {exc}") from None

    def updated(self, where: str, **values) -> Limits:
        """These limits with ``values`` changed; an unknown name raises naming ``where``."""
        unknown = sorted(set(values) - set(limit_names()))
        if unknown:
            raise TypeError(f"{where}: unknown limit {unknown[0]!r} (choose {', '.join(limit_names())})")
        try:
            return replace(self, **values)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None


def check_limit(name: str, value) -> None:
    """Raise ValueError (the reason) unless ``value`` may be limit ``name``: None, or a number >= 0, a share at most 1."""
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise ValueError(f"must be a number >= 0, got {value!r}")
    if name in SHARES and value > 1:
        raise ValueError(f"a share of the frame's pixels, at most 1, got {value!r}")


def limit_names() -> tuple[str, ...]:
    """The limits' names: keywords of viewer_snapshot and its marker, ``viewer_snapshot_NAME`` in ini."""
    return tuple(f.name for f in fields(Limits))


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
    """``actual`` against ``expected`` (both (H, W, 4) linear with coverage, the same size)
    by ``limits``; ``tolerance``: the default for ``limits.tolerance``; ``exclude``: pixels
    not compared (the reference's silhouettes)."""
    from ..reference.compare import pixel_error
    from ..reference.tolerance import COVERAGE_MISMATCH_LIMIT

    if actual.shape != expected.shape:
        raise ValueError(f"frames of {actual.shape} and {expected.shape} cannot be compared")
    tolerance = limits.tolerance if limits.tolerance is not None else tolerance
    all_finite = bool(np.isfinite(actual).all())  # the whole array at once: ~40x faster than per pixel
    if all_finite and exclude is None and np.array_equal(actual, expected):
        # the frame its baseline holds (the same driver): e = 0 everywhere, in a tenth of the time
        return Comparison(
            0.0, 0.0, 0.0, 0, 0, actual.shape[0] * actual.shape[1], tolerance, np.zeros(actual.shape[:2]), []
        )
    covered_actual, covered_expected = actual[..., 3] > 0.5, expected[..., 3] > 0.5
    mismatch = covered_actual != covered_expected
    compared = covered_actual & covered_expected
    if exclude is not None:
        compared &= ~exclude
    error = pixel_error(actual, expected)
    error[~compared] = 0.0
    failures = []
    if not all_finite:
        finite = np.isfinite(actual[..., :3]).all(-1)
        error[~finite] = np.inf
        if not finite.all():
            failures.append(f"{int((~finite).sum())} non-finite pixels")
    values = error[compared]
    with np.errstate(invalid="ignore"):  # an inf among them: the percentile's interpolation meets inf - inf
        worst = float(values.max()) if values.size else 0.0
        p99 = float(np.percentile(values, 99)) if values.size else 0.0
        rms = float(np.sqrt(np.mean(np.square(values)))) if values.size else 0.0
    over = int(np.count_nonzero(values > tolerance))
    pixels = error.size
    if over > limits.pixels_over * pixels:
        failures.append(f"pixels over > {limits.pixels_over:.2%}")
    if limits.max_error is not None and worst > limits.max_error:
        failures.append(f"max > {limits.max_error:.3g}")
    p99_limit = limits.p99 if limits.p99 is not None else tolerance * P99_FACTOR
    if p99 > p99_limit:
        failures.append(f"p99 > {p99_limit:.3g}")
    if limits.rms is not None and rms > limits.rms:
        failures.append(f"RMS > {limits.rms:.3g}")
    mismatches = int(np.count_nonzero(mismatch))
    coverage_budget = limits.coverage if limits.coverage is not None else COVERAGE_MISMATCH_LIMIT
    if mismatches > coverage_budget * pixels:
        failures.append(f"coverage mismatch > {coverage_budget:.2%}")
    if exclude is not None and (mismatch & ~exclude).any():
        failures.append(f"{int((mismatch & ~exclude).sum())} coverage mismatches off silhouettes")
    error[mismatch] = 1.0
    return Comparison(worst, p99, rms, over, mismatches, pixels, tolerance, error, failures)
