"""The lighting functions: analytic cases, and the GLSL twin against the NumPy twin."""

from __future__ import annotations

import inspect
import math
import os
import re

import numpy as np
import pytest

from viewer import resources
from viewer.reference import lighting as L
from viewer.reference import pipeline, texture
from viewer.renderer.glsl_twin import numpy_twin


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# -- analytic cases (float64, exact up to rounding) -----------------------------------


def test_head_on_light_gives_kd():
    n = l = v = np.array([0.0, 0.0, 1.0])
    m = L.Material(np.zeros(3), np.array([0.8, 0.3, 0.2]), np.zeros(3), 32.0)
    np.testing.assert_allclose(L.light_contribution(n, l, v, np.ones(3), m, L.SPECULAR_PHONG), [0.8, 0.3, 0.2])


def test_phong_equals_blinn_along_the_mirror_direction():
    rng = np.random.default_rng(1)
    n = unit(rng.normal(size=(500, 3)))
    l = unit(n + rng.normal(scale=0.4, size=(500, 3)))
    keep = L.dot(n, l) > 0.05
    n, l = n[keep], l[keep]
    v = L.reflect_light(n, l)  # the eye exactly on the mirror direction: v = r, h = n
    for s in (1.0, 32.0, 1000.0):
        np.testing.assert_allclose(L.phong_specular(n, l, v, s), 1.0, atol=1e-9)
        np.testing.assert_allclose(L.blinn_specular(n, l, v, s), 1.0, atol=1e-9)


def test_reflection_is_unit_and_symmetric():
    n, l = unit([0.0, 1.0, 0.0]), unit([1.0, 1.0, 0.0])
    r = L.reflect_light(n, l)
    np.testing.assert_allclose(r, unit([-1.0, 1.0, 0.0]), atol=1e-15)


def test_phong_cosine_power():
    n = np.array([0.0, 0.0, 1.0])
    l = unit([1.0, 0.0, 1.0])  # r = (-1, 0, 1)/sqrt2
    v = unit([-1.0, 0.0, 1.0 + 0.0])
    v2 = np.array([0.0, 0.0, 1.0])  # angle 45 deg to r
    assert L.phong_specular(n, l, v, 10.0) == pytest.approx(1.0)
    assert L.phong_specular(n, l, v2, 10.0) == pytest.approx(math.cos(math.pi / 4) ** 10)


def test_blinn_half_vector():
    n, l, v = np.array([0.0, 0.0, 1.0]), unit([1.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0])
    h = L.half_vector(l, v, n)
    assert L.blinn_specular(n, l, v, 8.0) == pytest.approx(float(L.dot(n, h)) ** 8)
    assert float(L.dot(n, h)) == pytest.approx(math.cos(math.pi / 8))


def test_light_behind_surface_gives_nothing():
    n = np.array([0.0, 0.0, 1.0])
    l = unit([0.0, 0.3, -1.0])
    v = unit([0.0, -0.3, -1.0])  # Phong's v.r > 0 here: the guard must hold
    assert L.dot(v, L.reflect_light(n, l)) > 0
    assert L.phong_specular(n, l, v, 4.0) == 0.0 and L.blinn_specular(n, l, v, 4.0) == 0.0
    assert L.lambert(n, l) == 0.0


@pytest.mark.parametrize(
    "d,F,expected",
    [
        (2.0, (1.0, 0.0, 0.0), 1.0),  # none
        (2.0, (0.0, 0.0, 1.0), 0.25),  # physical 1/d^2
        (2.0, (1.0, 0.09, 0.032), 1 / (1 + 0.18 + 0.128)),
        (0.0, (0.0, 0.0, 1.0), 1e12),  # light on the surface: the guard's cap
    ],
)
def test_attenuation_values(d, F, expected):
    assert L.distance_attenuation(d, F) == pytest.approx(expected)


def test_zero_to_the_zero_is_one():
    assert L.specular_power(0.0, 0.0) == 1.0
    assert L.specular_power(-0.5, 0.0) == 1.0
    assert L.specular_power(0.0, 5.0) == 0.0
    assert L.specular_power(1.0 + 1e-7, 1e6) == 1.0  # cosine rounded past 1 is clamped


def test_safe_normalize_fallback():
    fallback = np.array([0.0, 1.0, 0.0])
    np.testing.assert_array_equal(L.safe_normalize(np.zeros(3), fallback), fallback)
    np.testing.assert_allclose(L.safe_normalize(np.array([1e-10, 0, 0]), fallback), [1, 0, 0])


# -- the twins are paired: same names, same arguments, same guards -----------------------

GLSL_FUNCTION = re.compile(r"^(\w+)\s+(\w+)\s*\(([^)]*)\)\s*\{", re.MULTILINE)
GLSL_CONSTANT = re.compile(r"^const float (\w+) = ([0-9.e+-]+);", re.MULTILINE)
GLSL_DEFINE = re.compile(r"^#define (SPECULAR_(?:NONE|PHONG|BLINN)) (\d+)$", re.MULTILINE)
# Each shader file's twin module: the functions of the first in the second, same names.
TWINS = (("lighting.glsl", L), ("frame.glsl", pipeline), ("texture.glsl", texture), ("material.glsl", texture))


def shader_text(name: str) -> str:
    with open(os.path.join(resources.shader_dir(), name)) as fh:
        return fh.read()


def glsl_functions(name: str) -> list[tuple[str, list[str]]]:
    """(function, argument names) for every function defined in the shader file, overloads too."""
    return [
        (m.group(2), [a.split()[-1] for a in m.group(3).split(",") if a.strip()])
        for m in GLSL_FUNCTION.finditer(shader_text(name))
    ]


@pytest.mark.parametrize("shader, module", TWINS, ids=[t[0] for t in TWINS])
def test_every_glsl_function_has_a_numpy_twin_with_the_same_arguments(shader, module):
    """The GLSL's arguments are the first of the twin's (the reference passes what the GLSL
    reads from uniform blocks and defines, such as the lights and the features, after them)."""
    functions = glsl_functions(shader)
    assert len(functions) >= {"lighting.glsl": 10, "frame.glsl": 3, "texture.glsl": 1, "material.glsl": 1}[shader]
    for name, args in functions:
        twin = getattr(module, name, None)
        assert twin is not None, f"{shader}'s {name} has no twin in {module.__name__}"
        params = list(inspect.signature(twin).parameters)[: len(args)]
        assert params == args, f"{name}: GLSL ({', '.join(args)}) vs NumPy ({', '.join(params)})"


def test_guard_constants_are_the_same():
    """Every float constant of lighting.glsl (the guards) has the twin's value, and so do the
    specular model codes."""
    text = shader_text("lighting.glsl")
    constants = GLSL_CONSTANT.findall(text)
    assert len(constants) >= 5
    for name, value in constants:
        assert float(value) == getattr(L, name), name
    codes = GLSL_DEFINE.findall(text)
    assert {name for name, _ in codes} == {"SPECULAR_NONE", "SPECULAR_PHONG", "SPECULAR_BLINN"}
    for name, value in codes:
        assert int(value) == getattr(L, name), name


# -- GLSL vs NumPy on many random vectors ------------------------------------------------


@pytest.fixture
def twin(glsl_twin):
    return glsl_twin


def random_cases(rng, count):
    n = unit(rng.normal(size=(count, 3)))
    l = unit(rng.normal(size=(count, 3)))
    v = unit(rng.normal(size=(count, 3)))
    shininess = np.exp(rng.uniform(0, math.log(512), count))
    d = rng.uniform(0.01, 20, count)
    c = rng.uniform(0, 1, count)
    F = rng.uniform(0, 1, (count, 3))
    model = rng.integers(1, 3, count).astype(float)
    return n, l, v, shininess, d, c, F, model


def test_glsl_and_numpy_twins_agree(twin, gl_ctx, record_worst):
    rng = np.random.default_rng(7)
    cases = random_cases(rng, 4096)
    # Round inputs to float32 first, so both twins see identical inputs.
    cases = tuple(np.asarray(a, np.float32).astype(np.float64) for a in cases)
    gpu = twin.evaluate(*cases)
    ref = numpy_twin(*cases)
    shininess = cases[3]
    for name, value in gpu.items():
        record_worst(f"{name}, absolute", float(np.abs(value - ref[name]).max()))
    # float32: ~1e-6 relative on cosines; pow(c, s) scales the relative error by s.
    for name in ("lambert", "reflect_length", "n_dot_h", "safe_normalize", "distance_attenuation"):
        np.testing.assert_allclose(gpu[name], ref[name], rtol=2e-6, atol=2e-6, err_msg=name)
    for name in ("phong_specular", "blinn_specular", "specular_power"):
        tol = 2e-6 + 1e-6 * shininess * np.abs(ref[name])
        err = np.abs(gpu[name] - ref[name])
        assert (err <= tol).all(), f"{name}: worst {err.max():.3g} at case {err.argmax()}"
    tol = (2e-6 + 1e-6 * shininess)[:, None]
    assert (np.abs(gpu["light_contribution"] - ref["light_contribution"]) <= tol).all()
