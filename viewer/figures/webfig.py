"""``python -m viewer export SCENE -o figure.html``: an interactive figure as one HTML file.

The page draws the scene with WebGL2 and the desktop's own GLSL: shaders/ through the
project's preprocessor (:class:`~viewer.renderer.glsl.ShaderSource`, the scene's feature
defines), emitted as GLSL ES 3.00 (:func:`to_glsl_es`). The mesh, the texels and the code
are inlined (base64 typed arrays, no network). The page packs the same std140 blocks as
viewer/renderer/uniforms.py, in float64 (JavaScript numbers) rounded once to float32,
draws L_e into an RGBA32F target upside down (row 0 on top, as ``render`` reads it back)
and presents it through present.frag: the same tone map and sRGB curve as PNGs.
"""

from __future__ import annotations

import base64
import json
import os
import re

import numpy as np

from .. import resources
from ..app.camera import MIN_POLAR_ANGLE, ORBIT_RADIANS_PER_PIXEL, ZOOM_PER_STEP
from ..errors import ViewerError
from ..features import SPECULAR_CODES, derive_features
from ..renderer.glsl import ShaderSource
from ..renderer.programs import FRAME_BINDING, MAP_UNITS, OBJECT_BINDING, program_sources
from ..renderer.uniforms import DIRECTIONAL_LIGHT, POINT_LIGHT, frame_dtype, object_dtype
from ..tonemap import TONEMAP_CODES

# A page holding more than this many triangles is refused: base64 makes ~40 bytes a face of
# HTML, and a browser's WebGL draws a 2M-face mesh at a few frames a second on the CPU.
MAX_FIGURE_FACES = 2_000_000
_PAGE_DIR = os.path.dirname(os.path.abspath(__file__))
_VERSION_LINE = re.compile(r"^\s*#\s*version\b.*$", re.M)
_IF_NAMES = re.compile(r"^\s*#\s*(?:el)?if\b(.*)$", re.M)
_NAME = re.compile(r"\b[A-Za-z_]\w*\b")
_DEFINED = re.compile(r"^\s*#\s*define\s+(\w+)", re.M)
# The page turns the eye by Rodrigues' formula times this sign; the viewer's orbit
# (viewer.transforms.rotate_eye, right-handed) turns it by +1 times the angle.
ORBIT_ROTATION_SIGN = 1.0
ES_HEADER = "#version 300 es\nprecision highp float;\nprecision highp int;\nprecision highp sampler2D;"


def to_glsl_es(text: str) -> str:
    """A preprocessed GLSL 3.30 stage as GLSL ES 3.00: ``#version 300 es`` with highp
    defaults. Desktop GLSL reads a name no ``#define`` gives as 0 inside ``#if``; ES 3.00
    refuses it, so each such name gets ``#define NAME 0`` (the value desktop GL uses)."""
    defined = set(_DEFINED.findall(text))
    undefined = []
    for expression in _IF_NAMES.findall(text):
        for name in _NAME.findall(expression.split("//")[0]):
            if name != "defined" and name not in defined and name not in undefined:
                undefined.append(name)
    body, count = _VERSION_LINE.subn("", text, count=1)
    if count != 1:
        raise ViewerError("export: the shader has no #version line")
    zeros = "".join(f"#ifndef {name}\n#define {name} 0\n#endif\n" for name in undefined)
    return f"{ES_HEADER}\n{zeros}{body}"


def _b64(array: np.ndarray, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


def _program_pair(features, name="mesh") -> dict:
    vert, frag = program_sources(features, name)
    return {"vert": to_glsl_es(vert.text), "frag": to_glsl_es(frag.text)}


def _present_pair() -> dict:
    d = resources.shader_dir()
    vert = ShaderSource(os.path.join(d, "fullscreen.vert"), {}, [d])
    frag = ShaderSource(os.path.join(d, "present.frag"), {}, [d])
    return {"vert": to_glsl_es(vert.text), "frag": to_glsl_es(frag.text)}


def _layout(point_lights: int, directional_lights: int) -> dict:
    """Byte offsets of the Frame and Object blocks' members (viewer/renderer/uniforms.py's dtypes)."""
    frame, obj = frame_dtype(point_lights, directional_lights), object_dtype(point_lights)
    layout = {name: frame.fields[name][1] for name in frame.names}
    layout.update({name: obj.fields[name][1] for name in obj.names if name != "shading"})
    shading = obj.fields["shading"]
    layout["eye"] = shading[1] + shading[0].fields["eye"][1]
    layout["point_positions"] = shading[1] + (shading[0].fields["point_positions"][1] if point_lights else 0)
    layout.update(
        frame_size=frame.itemsize,
        object_size=obj.itemsize,
        point_stride=POINT_LIGHT.itemsize,
        directional_stride=DIRECTIONAL_LIGHT.itemsize,
    )
    layout.setdefault("point_lights", 0)
    layout.setdefault("directional_lights", 0)
    return layout


def term_choices(scene) -> list[str]:
    """The term views the page offers (`render --term`'s names): all, the three terms, each light."""
    return ["all", "ambient", "diffuse", "specular"] + [f"light:{k + 1}" for k in range(len(scene.active_lights))]


def figure_data(scene, size) -> dict:
    """Everything the page needs, as JSON-ready values: the programs (per specular model and
    term view), the camera, the lights, and per drawn part its mesh and material."""
    drawables = scene.drawables()
    faces = sum(mesh.face_count for _, mesh, _ in drawables)
    if faces > MAX_FIGURE_FACES:
        raise ViewerError(
            f"export: the scene has {faces:,} triangles; a web figure holds at most "
            f"{MAX_FIGURE_FACES:,} (decimate the mesh first)"
        )
    base = derive_features(scene)
    models = ["phong", "blinn"] if base.specular != "none" else [base.specular]
    programs = {}
    for model in models:
        for term in term_choices(scene):
            features = derive_features(scene, specular=model, term=None if term == "all" else term)
            programs[f"{model}/{term}"] = _program_pair(features)
    meshes, parts = {}, []
    for index, mesh, material in drawables:
        obj = scene.objects[index]
        key = str(id(mesh))
        if key not in meshes:
            center = np.asarray(mesh.center, dtype=float)
            entry = {
                "positions": _b64(np.asarray(mesh.positions, dtype=float) - center, "<f4"),
                "normals": _b64(mesh.normals, "<f4"),
                "indices": _b64(mesh.indices, "<u4"),
                "center": [float(x) for x in center],
                "closed": bool(mesh.closed),
            }
            if base.material_inputs:
                count = mesh.vertex_count
                uvs = mesh.uvs if mesh.uvs is not None else np.zeros((count, 2))
                colors = mesh.colors if mesh.colors is not None else np.ones((count, 3))
                entry["material"] = _b64(np.hstack([uvs, colors]), "<f4")
            meshes[key] = entry
        maps = []
        for name in base.maps:
            texture = material.maps().get(name)
            texels = np.ones((1, 1, 4)) if texture is None else texture.texels
            maps.append({"width": int(texels.shape[1]), "height": int(texels.shape[0]), "texels": _b64(texels, "<f4")})
        parts.append(
            {
                "mesh": key,
                "object": index,
                "name": f"{index + 1}: {getattr(mesh, 'name', '') or 'object'}",
                "translate": list(obj.translate),
                "rotate": list(obj.rotate),
                "scale": list(obj.scale),
                "ka": list(material.ka),
                "kd": list(material.kd),
                "ks": list(material.ks),
                "shininess": float(material.shininess),
                "maps": maps,
            }
        )
    camera = scene.camera
    lights = []
    for light in scene.active_lights:
        entry = {"type": light.type, "color": [float(c) for c in light.color], "intensity": float(light.intensity)}
        if light.type == "point":
            entry["position"] = [float(x) for x in light.position]
            entry["attenuation"] = [float(x) for x in light.attenuation.polynomial()]
        else:
            entry["direction"] = [float(x) for x in light.direction]
        lights.append(entry)
    return {
        "size": [int(size[0]), int(size[1])],
        "background": [float(x) for x in scene.render.background],
        "camera": {
            "eye": list(camera.eye),
            "target": list(camera.target),
            "up": list(camera.up),
            "fov_y": camera.fov_y,
            "near": camera.near,
            "far": camera.far,
        },
        "orbit": {
            "radians_per_pixel": ORBIT_RADIANS_PER_PIXEL,
            "yaw_sign": ORBIT_ROTATION_SIGN,
            "zoom_per_step": ZOOM_PER_STEP,
            "min_polar": MIN_POLAR_ANGLE,
        },
        "ambient": [float(x) for x in scene.ambient],
        "eye_attenuation": [float(x) for x in scene.eye_attenuation.polynomial()],
        "specular": base.specular,
        "specular_codes": SPECULAR_CODES,
        "gouraud": base.shading == "vertex",
        "tonemap": TONEMAP_CODES["clamp"],
        "layout": _layout(
            len([l for l in scene.active_lights if l.type == "point"]),
            len([l for l in scene.active_lights if l.type != "point"]),
        ),
        "bindings": {"frame": FRAME_BINDING, "object": OBJECT_BINDING},
        "maps": list(base.maps),
        "map_units": list(MAP_UNITS[: len(base.maps)]),
        "terms": term_choices(scene),
        "programs": programs,
        "present": _present_pair(),
        "lights": lights,
        "meshes": meshes,
        "parts": parts,
        "faces": faces,
    }


def figure_html(scene, size, title: str = "figure") -> str:
    """The page: figure.html with figure.js and the data inlined."""
    with open(os.path.join(_PAGE_DIR, "webfig.html"), encoding="utf-8") as fh:
        page = fh.read()
    with open(os.path.join(_PAGE_DIR, "webfig.js"), encoding="utf-8") as fh:
        script = fh.read()
    data = json.dumps(figure_data(scene, size), separators=(",", ":")).replace("</", "<\\/")
    title = title.replace("&", "&amp;").replace("<", "&lt;")
    return page.replace("{{TITLE}}", title).replace("{{SCRIPT}}", script).replace("{{DATA}}", data)


def run(args) -> int:
    """The ``export`` command: one-line error and exit 2 on bad input, nothing written."""
    from ..inputs import as_scene
    from ..io.atomic import atomic_write_text

    if not args.output.lower().endswith((".html", ".htm")):
        raise ViewerError(f"{args.output}: export writes an .html file")
    scene = as_scene(args.scene, args.size)
    size = tuple(args.size or scene.render.size)
    html = figure_html(scene, size, os.path.basename(str(args.scene)))
    atomic_write_text(args.output, html, "a web figure")
    return 0
