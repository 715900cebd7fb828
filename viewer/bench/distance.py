"""Lighting error against eye distance: far and telephoto cameras (docs/stability.md).

    python -m viewer bench --study distance [--quick] [--out DIR]   # DIR/distance.csv, DIR/distance.png

The scene (:func:`telephoto_scene`): a unit sphere, Phong or Blinn with shininess 200, one point
light with F_att = 1/d^2, the camera at distance D on the z axis with fov_y sized so the sphere
fills the frame, near = D - 2, far = D + 2, 256 x 256. For each D, specular model and shading
mode, the GPU frame against the float64 reference: the relative error
|L_gpu - L_ref| / max(1, |L_ref|) (the suite's frame metric) over covered pixels off silhouettes,
as median, p99 and max, with the lighting computed in shading coordinates centred on the object
(``origin = object``, the renderer's default) and in plain view space (``origin = eye``, as
before: every position is then about D from the origin and float32 keeps D x 6e-8 of it).
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from .. import reference
from ..errors import ViewerError
from ..io.scene_load import scene_from_dict
from ..reference.compare import pixel_error
from ..scene import Scene
from .plots import pyplot, save_figure
from .results import write_text

DISTANCES = (10.0, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10)
QUICK_DISTANCES = (10.0, 1e3, 1e5, 1e7)
ORIGINS = ("eye", "object")
COLUMNS = ("distance", "origin", "specular", "shading", "pixels", "median", "p99", "max")
# The fov_y margin around the sphere's silhouette (the sphere spans 1/FILL of the frame's height).
FILL = 1.1


def telephoto_scene(
    distance: float,
    specular: str = "phong",
    shading: str = "fragment",
    size=(256, 256),
    center=(0.0, 0.0, 0.0),
    light=(2.0, 2.0, 3.0),
    intensity: float = 16.0,
    directional: bool = False,
) -> Scene:
    """A unit sphere at ``center`` seen from ``distance`` along +z, filling the frame.

    ``light``: a point light's position relative to the sphere's centre (F_att = 1/d^2, L_s =
    ``intensity``), or with ``directional`` the way a directional light travels (L_s = 1).
    near = D - 2 and far = D + 2 hug the sphere."""
    half_angle = math.degrees(math.asin(1.0 / distance)) * FILL
    c = np.asarray(center, dtype=float)
    if directional:
        lights = [{"type": "directional", "direction": list(map(float, light))}]
    else:
        lights = [
            {
                "type": "point",
                "position": list(map(float, c + light)),
                "color": [1.0, 1.0, 1.0],
                "intensity": intensity,
                "attenuation": "physical",
            }
        ]
    return scene_from_dict(
        {
            "render": {"size": list(size), "specular": specular, "shading": shading},
            "camera": {
                "eye": list(map(float, c + (0.0, 0.0, distance))),
                "target": list(map(float, c)),
                "fov_y": 2.0 * half_angle,
                "near": distance - 2.0,
                "far": distance + 2.0,
            },
            "ambient": {"color": 0.02},
            "lights": lights,
            "objects": [
                {
                    "mesh": "builtin:sphere",
                    "translate": list(map(float, c)),
                    "material": {"ka": 1.0, "kd": [0.8, 0.5, 0.3], "ks": 0.6, "shininess": 200.0},
                }
            ],
        }
    )


def relative_errors(gpu: np.ndarray, ref: np.ndarray, buffers: dict) -> np.ndarray:
    """The frame metric (viewer.reference.compare.pixel_error) on pixels both cover off silhouettes."""
    interior = (gpu[..., 3] > 0.5) & (ref[..., 3] > 0.5) & ~reference.silhouette_mask(buffers)
    return pixel_error(gpu, ref)[interior]


def measure(headless, distances, size) -> list[dict]:
    """One row per (distance, origin, specular model, shading mode)."""
    renderer = headless.renderer
    rows = []
    for distance in distances:
        for specular in ("phong", "blinn"):
            for shading in ("fragment", "vertex"):
                scene = telephoto_scene(distance, specular, shading, size)
                ref, buffers = reference.render_buffers(scene)
                for origin in ORIGINS:
                    with renderer.using(shading_origin=origin):
                        errors = relative_errors(headless.render(scene), ref, buffers)
                    rows.append(
                        {
                            "distance": distance,
                            "origin": origin,
                            "specular": specular,
                            "shading": shading,
                            "pixels": int(errors.size),
                            "median": float(np.median(errors)),
                            "p99": float(np.quantile(errors, 0.99)),
                            "max": float(errors.max()),
                        }
                    )
    return rows


def write_table(path: str, rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, buffer.getvalue())


def write_plot(path: str, rows: list[dict]) -> None:
    """Max error against D, log-log, per origin, model and shading mode."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    colours = {"eye": "tab:red", "object": "tab:blue"}
    styles = {
        ("phong", "fragment"): "-o",
        ("blinn", "fragment"): "--s",
        ("phong", "vertex"): ":^",
        ("blinn", "vertex"): "-.D",
    }
    for origin in ORIGINS:
        for (specular, shading), style in styles.items():
            series = [r for r in rows if (r["origin"], r["specular"], r["shading"]) == (origin, specular, shading)]
            ax.plot(
                [r["distance"] for r in series],
                [max(r["max"], 1e-9) for r in series],
                style,
                color=colours[origin],
                markersize=4,
                linewidth=1.2,
                label=f"{'view space' if origin == 'eye' else 'object-centred'}, {specular}, {shading}",
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(top=1e3)  # room for the legend above the curves
    ax.set_xlabel("eye distance D")
    ax.set_ylabel("max relative error, covered interior (floor 1e-9)")
    ax.set_title("GPU vs float64 reference: unit sphere, shininess 200, 1/d^2 light")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def run(quick: bool, out_dir: str) -> int:
    import os

    from ..renderer import HeadlessRenderer

    distances, size = (QUICK_DISTANCES, (128, 128)) if quick else (DISTANCES, (256, 256))
    with HeadlessRenderer() as headless:
        rows = measure(headless, distances, size)
    table = os.path.join(out_dir, "distance.csv")
    write_table(table, rows)
    print(f"GPU vs float64 reference, {size[0]}x{size[1]}: relative error on covered interior pixels")
    print(f"{'D':>8} {'origin':>7} {'specular':>8} {'shading':>8} {'median':>9} {'p99':>9} {'max':>9}")
    for r in rows:
        print(
            f"{r['distance']:8.0e} {r['origin']:>7} {r['specular']:>8} {r['shading']:>8} "
            f"{r['median']:9.2e} {r['p99']:9.2e} {r['max']:9.2e}"
        )
    print(f"wrote {table}")
    plot = os.path.join(out_dir, "distance.png")
    try:
        write_plot(plot, rows)
    except ViewerError as exc:  # no matplotlib: the table stands on its own
        print(f"no plot: {exc}")
        return 0
    print(f"wrote {plot}")
    return 0
