"""Property-based: the GLSL lighting functions (on the GPU, 4096 cases per draw) against their
float64 NumPy twins, on random and adversarial inputs that hypothesis chooses per example
(a family of hard inputs, a shininess, a seed; viewer/renderer/glsl_twin.py builds the batch).

Both twins get the same float32-rounded inputs, so what is measured is float32 arithmetic and
the guards; every output must be finite, and within the bound stated next to each check.
The worst errors seen (relative to max(1, |reference|)) are printed in the run's summary
(tests/conftest.py's worst_errors).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from viewer.reference import lighting as L
from viewer.renderer.glsl_twin import FAMILIES, adversarial_batch, numpy_twin

BATCH = 4096
SHININESS = st.one_of(
    st.sampled_from([0.0, 0.25, 0.5, 1.0, 8.0, 128.0, 1e4, 1e6, 1e7]), st.floats(0.0, 1e7, allow_nan=False)
)


@pytest.fixture
def twin(glsl_twin):
    return glsl_twin


def norm(x):
    return np.linalg.norm(x, axis=-1)


def record(worst, name, error, ref, family, shininess):
    """Keep the worst error / max(1, |ref|) per function in ``worst``, and where it was."""
    scaled = error / np.maximum(1.0, np.abs(ref))
    i = int(np.argmax(scaled))
    if name not in worst or scaled[i] > worst[name][0]:
        worst[name] = (float(scaled[i]), f"{family}, shininess {float(np.atleast_1d(shininess)[i]):g}")


def check(worst, name, gpu, ref, allowed, family, shininess, mask=None):
    assert np.isfinite(gpu).all(), f"{name}: non-finite GPU values ({family})"
    error = np.abs(gpu - ref)
    if error.ndim > 1:
        error, ref = error.max(axis=-1), np.abs(ref).max(axis=-1)
    if mask is not None:
        error, ref, allowed = error[mask], ref[mask], np.broadcast_to(allowed, mask.shape)[mask]
        shininess = np.broadcast_to(shininess, mask.shape)[mask]
    if not error.size:
        return
    record(worst, name, error, ref, family, shininess)
    bad = error > allowed
    assert not bad.any(), (
        f"{name} ({family}): {bad.sum()} cases over the bound; worst "
        f"{error[bad].max():.3g} vs {np.broadcast_to(allowed, bad.shape)[bad].min():.3g}"
    )


# Few examples, each a 4096-case batch in one draw; no shrinking (a seed does not shrink usefully,
# and a failure's family, shininess and seed are reported as drawn).
@settings(
    max_examples=24,
    deadline=None,
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(family=st.sampled_from(FAMILIES), shininess=SHININESS, seed=st.integers(0, 2**32 - 1))
def test_glsl_twin_matches_float64_on_hard_inputs(twin, worst_errors, family, shininess, seed):
    cases = adversarial_batch(family, np.random.default_rng(seed), BATCH, shininess)
    n, l, v, s, d, c, F, model = cases
    gpu, ref = twin.evaluate(*cases), numpy_twin(*cases)
    # Vectors of any length go to lambert and safe_normalize; reflect_light and what is built on
    # it are only ever given unit vectors (for |n|^2 |l| > ~1e19, length(r) overflows float32).
    general = ("lambert", "safe_normalize", "distance_attenuation", "specular_power")
    for name, value in gpu.items():
        if family != "non_unit" or name in general:
            assert np.isfinite(value).all(), f"{name}: non-finite GPU values ({family}, s = {shininess})"
            assert np.isfinite(ref[name]).all(), f"{name}: non-finite reference values"

    # Dot products and normalisation: a few float32 roundings, relative to the lengths involved.
    check(worst_errors, "lambert", gpu["lambert"], ref["lambert"], 3e-7 * norm(n) * norm(l) + 1e-30, family, s)
    check(
        worst_errors,
        "safe_normalize",
        gpu["safe_normalize"],
        ref["safe_normalize"],
        np.where(L.dot(n, n) > L.MIN_LENGTH_SQUARED, 4e-7, 0.0),
        family,
        s,
    )
    # F_att: 1/(F0 + F1 d + F2 d^2), capped at 1e12 (continuous in d): relative roundoff only.
    check(
        worst_errors,
        "distance_attenuation",
        gpu["distance_attenuation"] / ref["distance_attenuation"],
        1.0,
        6e-7,
        family,
        s,
    )
    # pow(c, s) = exp2(s log2 c): the exponent's rounding, plus log2's absolute error near c = 1
    # (up to ~1e-7 on llvmpipe) times s: relative error up to ~s x 1e-7, 1 at s = 10^7. The reason the
    # specular functions take the lobe from 1 - cos instead.
    exponent = np.abs(s * np.log(np.clip(c, 1e-30, 1.0)))
    check(
        worst_errors,
        "specular_power",
        gpu["specular_power"],
        ref["specular_power"],
        np.expm1(1e-6 + 3e-7 * exponent + 2e-7 * s) * ref["specular_power"] + 1e-30,
        family,
        s,
    )

    if family == "non_unit":
        return  # the lighting functions below are only ever given unit vectors
    # The lobe from 1 - cos = |a - b|^2/2: its error comes from the angle's (~1e-7 rad, times
    # kappa = 1/|l + v| for Blinn's h), through a slope of at most sqrt(shininess / e).
    # Where |n.l| < 1e-6 its float32 sign, and with it S (0 for n.l <= 0), is rounding noise.
    decided = np.abs(L.dot(n, l)) > 1e-6
    kappa = 1.0 / np.maximum(norm(l + v), 1e-30)
    # For 0 < s < 1, c^s has an infinite slope at c = 0: a cosine off by ~3e-7 moves S by up to
    # (3e-7)^s there (0.023 at s = 0.25), at the rim of the lobe.
    lobe_bound = 2e-6 + 3e-7 * np.sqrt(s) + np.where((s > 0.0) & (s < 1.0), 3e-7**s, 0.0)
    check(worst_errors, "specular_lobe", gpu["specular_lobe"], ref["specular_lobe"], lobe_bound, family, s)
    check(worst_errors, "phong_specular", gpu["phong_specular"], ref["phong_specular"], lobe_bound, family, s, decided)
    check(
        worst_errors,
        "blinn_specular",
        gpu["blinn_specular"],
        ref["blinn_specular"],
        lobe_bound * kappa,
        family,
        s,
        decided,
    )
    check(
        worst_errors,
        "light_contribution",
        gpu["light_contribution"],
        ref["light_contribution"],
        3e-7 + 0.9 * lobe_bound * np.where(model == L.SPECULAR_BLINN, kappa, 1.0),
        family,
        s,
        decided,
    )
    for name in ("phong_specular", "blinn_specular"):
        assert ((gpu[name] >= 0.0) & (gpu[name] <= 1.0)).all(), name
    # No leak: where n.l < 0 (clearly, or by the GPU's own rounding) there is no specular at all.
    behind = L.dot(n, l) < -1e-6
    assert (gpu["phong_specular"][behind] == 0.0).all() and (gpu["blinn_specular"][behind] == 0.0).all()
    if family == "behind":
        assert (L.dot(v, L.reflect_light(n, l)) > 0.5).mean() > 0.9  # where an unguarded Phong leaks


def test_high_shininess_lobe_is_shininess_independent(twin):
    """At the highlight's own scale (angles ~1/sqrt(s)), the float32 lobe's error grows like
    sqrt(shininess), not like shininess x 6e-8 as pow(dot(n, h), s) would: 6e-5 at 10^6."""
    rng = np.random.default_rng(3)
    for shininess in (1e2, 1e4, 1e6):
        cases = adversarial_batch("peak", rng, BATCH, shininess)
        gpu, ref = twin.evaluate(*cases), numpy_twin(*cases)
        assert ref["phong_specular"].max() > 0.9  # the peak is sampled
        error = np.abs(gpu["phong_specular"] - ref["phong_specular"]).max()
        assert error <= 2e-6 + 1e-7 * math.sqrt(shininess), (shininess, error)
        if shininess == 1e6:
            assert error < 1e-3  # pow(c, s) from the float32 cosine: ~6e-8 s = 0.06 or more
