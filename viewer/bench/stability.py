"""float32 error of the GLSL lighting functions against the float64 reference, measured on the GPU.

    python -m viewer bench --study stability [--quick] [--out DIR]   # DIR/stability.png

Prints two tables and writes one plot (needs matplotlib: the `bench` extra):
  - vs shininess: worst |S_gpu - S_ref| of Phong and Blinn over their lobes (angles up to
    4/sqrt(s) from the mirror direction), for the shipped lobe (from 1 - cos = |a - b|^2/2) and
    for pow(dot, s) on the same inputs (specular_power(c, s) with c = the float32 cosine);
  - vs grazing angle: worst absolute and relative error of the Lambert term n.l, with n.l =
    sin(angle) for angles from 1e-8 to 1 rad, and (both signs) the largest value the GPU gives
    where float64 says the light is behind.
All inputs are float32-rounded first, so both renderers see the same numbers.
"""

from __future__ import annotations

import datetime
import os
import tempfile

import numpy as np

from ..context import create_headless_context
from ..reference import lighting as L
from ..renderer.glsl_twin import GlslTwin, numpy_twin
from .plots import pyplot, save_figure

COUNT = 4096


def unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def f32(*arrays):
    return tuple(np.asarray(a, np.float32).astype(np.float64) for a in arrays)


def lobe_cases(rng, shininess):
    n = unit(rng.normal(size=(COUNT, 3)))
    l = unit(n + rng.normal(scale=0.5, size=(COUNT, 3)))
    r = 2.0 * np.sum(n * l, -1)[:, None] * n - l
    angle = rng.uniform(0.0, 4.0 / np.sqrt(max(shininess, 1.0)), COUNT)
    t = unit(np.cross(r, rng.normal(size=(COUNT, 3))))
    v = np.cos(angle)[:, None] * r + np.sin(angle)[:, None] * t
    ones = np.ones(COUNT)
    return f32(n, l, v, ones * shininess, ones, ones, np.tile([1.0, 0.0, 0.0], (COUNT, 1)), ones)


def shininess_sweep(twin, rng):
    rows = []
    for shininess in (1, 8, 64, 512, 4096, 1e4, 1e5, 1e6, 1e7):
        n, l, v, s, d, c, F, model = lobe_cases(rng, shininess)
        # the cosines pow(dot, s) would take, rounded as the GPU holds them
        r = 2.0 * np.sum(n * l, -1)[:, None] * n - l
        cosine = np.asarray(np.sum(v * r, -1), np.float32).astype(np.float64)
        cases = (n, l, v, s, d, cosine, F, model)
        gpu = twin.evaluate(*cases)
        front = np.sum(n * l, -1) > 0  # S = 0 behind in both; pow alone knows no n.l
        rows.append(
            (
                shininess,
                np.abs(gpu["phong_specular"] - L.phong_specular(n, l, v, s)).max(),
                np.abs(gpu["blinn_specular"] - L.blinn_specular(n, l, v, s)).max(),
                np.abs(gpu["specular_power"] - L.phong_specular(n, l, v, s))[front].max(),
            )
        )
    return rows


def grazing_sweep(twin, rng):
    rows = []
    for angle in 10.0 ** np.arange(-8.0, 0.5, 0.5):
        n = unit(rng.normal(size=(COUNT, 3)))
        t = unit(np.cross(n, rng.normal(size=(COUNT, 3))))
        sign = np.where(np.arange(COUNT) % 2 == 0, 1.0, -1.0)[:, None]
        l = np.cos(angle) * t + sign * np.sin(angle) * n
        ones = np.ones(COUNT)
        cases = f32(n, l, n, ones * 8.0, ones, ones, np.tile([1.0, 0.0, 0.0], (COUNT, 1)), ones)
        gpu, ref = twin.evaluate(*cases), numpy_twin(*cases)
        lit = ref["lambert"] > 0
        error = np.abs(gpu["lambert"] - ref["lambert"])
        behind = ~lit
        rows.append(
            (
                angle,
                error[lit].max(),
                (error[lit] / ref["lambert"][lit]).max(),
                gpu["lambert"][behind].max(),
                gpu["phong_specular"][behind].max(),
            )
        )
    return rows


def plot(shininess_rows, grazing_rows, out):
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    s = [r[0] for r in shininess_rows]
    a.loglog(s, [r[3] for r in shininess_rows], "o--", label="pow(dot, s) (before)")
    a.loglog(s, [r[1] for r in shininess_rows], "o-", label="Phong lobe from 1 - cos")
    a.loglog(s, [r[2] for r in shininess_rows], "s-", label="Blinn lobe from 1 - cos")
    a.loglog(s, [6e-8 * x for x in s], ":", color="grey", label="6e-8 s")
    a.loglog(s, [6e-8 * np.sqrt(x) for x in s], "-.", color="grey", label="6e-8 sqrt(s)")
    a.set_xlabel("shininess s")
    a.set_ylabel("worst |S_float32 - S_float64| over the lobe")
    a.set_title("specular vs shininess")
    a.legend(fontsize=8)
    g = [r[0] for r in grazing_rows]
    b.loglog(g, [r[1] for r in grazing_rows], "o-", label="absolute error of n.l")
    b.loglog(g, [r[2] for r in grazing_rows], "s-", label="relative error of n.l")
    b.set_xlabel("grazing angle (rad): n.l = sin(angle)")
    b.set_title("Lambert term vs grazing angle")
    b.legend(fontsize=8)
    fig.suptitle(f"float32 (llvmpipe) vs float64, 4096 cases per point, {datetime.date.today()}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, out, dpi=90)


def run(quick: bool, out_dir: str) -> int:
    """The two tables (printed) and ``out_dir``/stability.png. Already quick (~2 s): ``quick``
    changes nothing."""
    ctx = create_headless_context()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            twin = GlslTwin(ctx, tmp)
            rng = np.random.default_rng(2024)
            shininess_rows = shininess_sweep(twin, rng)
            grazing_rows = grazing_sweep(twin, rng)
            twin.release()
        print(f"GL_RENDERER: {ctx.info['GL_RENDERER']}")
    finally:
        ctx.release()
    print("\nshininess | Phong lobe | Blinn lobe | pow(dot, s)   (worst |S_gpu - S_ref| over the lobe)")
    for s, phong, blinn, power in shininess_rows:
        print(f"{s:9g} | {phong:10.2g} | {blinn:10.2g} | {power:10.2g}")
    print("\ngrazing angle | abs error n.l | rel error n.l | largest GPU value behind: lambert, Phong S")
    for angle, absolute, relative, lam, pho in grazing_rows:
        print(f"{angle:13.1e} | {absolute:13.2g} | {relative:13.2g} | {lam:.2g}, {pho:.2g}")
    out = os.path.join(out_dir, "stability.png")
    plot(shininess_rows, grazing_rows, out)
    print(f"\nwrote {out}")
    return 0
