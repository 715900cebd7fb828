"""The reference rasteriser: the GL pipeline in float64 NumPy, stage by stage.

    VertexStage     model-view and projection; shading coordinates; Gouraud lighting per vertex
    clip_near       triangles cut by the near plane (clip space, z >= -w)
    Rasterizer      viewport, pixel centres (x + 0.5, y + 0.5), edge functions,
                    perspective-correct barycentrics, a LESS depth test
    FragmentStage   varyings interpolated, two-sided normal, per-fragment lighting

Each stage is an object holding its state; the maths of lighting lives in
:mod:`viewer.reference.lighting`, the twin of ``shaders/lighting.glsl``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..features import DEFAULT_SPECIALISE, SPECULAR_CODES, TERM_CODES, Features, drawable_features
from ..scene import Scene
from ..transforms import normal_matrix
from . import lighting as L
from .texture import surface_material

# Candidate (triangle, pixel) pairs tested per batch: bounds memory (~100 bytes a pair).
PAIRS_PER_BATCH = 1 << 21
FACING_FALLBACK = np.array([0.0, 0.0, 1.0])  # towards the eye in view space
WHITE_TEXEL = np.ones((1, 1, 4))  # a part without a map the scene compiles in: factor x 1


@dataclass
class LightSet:
    """The scene's enabled lights and the eye in shading coordinates (view axes, origin at
    ``origin`` in view space; shaders/frame.glsl), as the shader's Frame block and an object's
    ShadingFrame hold them. ``from_scene`` without an origin gives plain view space (eye at 0)."""

    point_positions: np.ndarray  # (P, 3)
    point_radiance: np.ndarray  # (P, 3)
    point_attenuation: np.ndarray  # (P, 3) F0, F1, F2
    directional_l: np.ndarray  # (D, 3) unit vectors towards the light
    directional_radiance: np.ndarray
    ambient: np.ndarray  # (3,)
    eye_attenuation: np.ndarray  # (3,)
    eye: np.ndarray  # (3,)

    @classmethod
    def from_scene(cls, scene: Scene, view: np.ndarray, dtype, origin=None) -> LightSet:
        point = [x for x in scene.active_lights if x.type == "point"]
        directional = [x for x in scene.active_lights if x.type == "directional"]

        def arr(rows, width=3):
            return np.array(rows, dtype=np.float64).reshape(-1, width)

        dirs = arr([x.direction for x in directional])
        # A zero direction (the loader refuses it; code may build one) gives l = 0: no light.
        lengths = np.maximum(np.linalg.norm(dirs, axis=1, keepdims=True), 1e-300)
        dirs = -(dirs @ view[:3, :3].T) / lengths if len(dirs) else dirs
        positions = arr([(view @ np.append(x.position, 1.0))[:3] for x in point])
        return cls(
            *(
                a.astype(dtype)
                for a in (
                    positions,
                    arr([x.radiance for x in point]),
                    arr([x.attenuation.polynomial() for x in point]),
                    dirs,
                    arr([x.radiance for x in directional]),
                    np.asarray(scene.ambient, float),
                    np.asarray(scene.eye_attenuation.polynomial(), float),
                    np.zeros(3),
                )
            )
        ).relative_to(origin, dtype)

    def relative_to(self, origin, dtype) -> LightSet:
        """The same lights with the origin moved to ``origin`` (in this set's coordinates):
        positions and the eye shifted in float64, then rounded to ``dtype``."""
        shift = np.zeros(3) if origin is None else np.asarray(origin, np.float64)
        return LightSet(
            *(
                (self.point_positions.astype(np.float64) - shift).astype(dtype),
                self.point_radiance.astype(dtype),
                self.point_attenuation.astype(dtype),
                self.directional_l.astype(dtype),
                self.directional_radiance.astype(dtype),
                self.ambient.astype(dtype),
                self.eye_attenuation.astype(dtype),
                (self.eye.astype(np.float64) - shift).astype(dtype),
            )
        )


def shade_surface(p, n, material: L.Material, lights: LightSet, features: Features):
    """L_e = F_eye(|e - p|) (k_a L_a + sum_i F_att(d_i) L_s,i (k_d max(n.l_i, 0) + S_i)), p, n, the
    eye e and the lights in the coordinates of ``lights`` (shading coordinates).

    Twin of ``shade_surface(p, n, material, lights)`` in shaders/frame.glsl (there ``lights`` is
    the object's ShadingFrame, the rest of it and the features the uniform blocks and defines);
    computes only the features' effects.
    """
    if features.precision == "half":
        p = L.to_half(p)
    to_eye = lights.eye - p
    v = L.safe_normalize(to_eye, n)
    specular_model = SPECULAR_CODES[features.specular]
    outgoing = np.zeros_like(p)  # L_o, then L_e
    if features.ambient and features.term in ("all", "ambient"):
        outgoing = outgoing + material.ka * lights.ambient  # ambient
    point, directional = _lights_drawn(features)
    for i in point:  # diffuse + specular
        outgoing = outgoing + L.shade_point_light(
            p,
            n,
            v,
            lights.point_positions[i],
            lights.point_radiance[i],
            lights.point_attenuation[i],
            material,
            specular_model,
            features.light_attenuation,
        )
    for i in directional:
        outgoing = outgoing + L.shade_directional_light(
            n, v, lights.directional_l[i], lights.directional_radiance[i], material, specular_model
        )
    if features.eye_attenuation:  # eye attenuation
        outgoing = outgoing * L.distance_attenuation(np.sqrt(L.dot(to_eye, to_eye)), lights.eye_attenuation)[..., None]
    return outgoing


def _lights_drawn(features: Features) -> tuple[range, range]:
    """The point and directional lights the loops run over (frame.glsl's FIRST_/END_ macros):
    all, none (ambient term view) or the one light of a light term view."""
    if features.term == "ambient":
        return range(0), range(0)
    if features.term == "light":
        p, d = features.term_point_light, features.term_directional_light
        return range(max(p, 0), p + 1), range(max(d, 0), d + 1)
    return range(features.point_lights), range(features.directional_lights)


def object_material(obj, dtype, material=None) -> L.Material:
    """The lighting's Material of ``material`` (default: the object's own), in ``dtype``."""
    m = obj.material if material is None else material
    return L.Material(
        np.asarray(m.ka, dtype),
        np.asarray(m.kd, dtype),
        np.asarray(m.ks, dtype),
        dtype(m.shininess) if isinstance(dtype, type) else np.asarray(m.shininess, dtype),
    )


def material_maps(material, features: Features) -> dict:
    """The texels the shader samples for ``material``: each map the features compile in, white
    where this material has none."""
    own = material.maps()
    return {name: own[name].texels if name in own else WHITE_TEXEL for name in features.maps}


class VertexStage:
    """Per-vertex work of one part (an object, or one material of it): varyings in its shading
    coordinates (view axes, origin at the mesh's centre, as the GPU lights it), clip positions,
    Gouraud radiance.

    ``lights``: the frame's lights in view space, float64 (:meth:`LightSet.from_scene`);
    ``self.lights`` holds them in this object's shading coordinates."""

    def __init__(self, obj, view, projection, features: Features, lights: LightSet, dtype, mesh=None, material=None):
        mesh = obj.geometry if mesh is None else mesh
        material = obj.material if material is None else material
        model_view = view @ obj.model_matrix()
        self.mirrored = bool(np.linalg.det(model_view[:3, :3]) < 0.0)
        self.indices = mesh.indices
        self.origin = model_view[:3, :3] @ mesh.center + model_view[:3, 3]  # view space
        centred = mesh.positions - mesh.center
        self.position = (centred @ model_view[:3, :3].T).astype(dtype)
        self.normal = (mesh.normals @ normal_matrix(model_view).T).astype(dtype)
        self.lights = lights.relative_to(self.origin, dtype)
        homogeneous = np.hstack([centred @ model_view[:3, :3].T + self.origin, np.ones((len(centred), 1))])
        self.clip = homogeneous @ projection.T
        self.features = features  # this part's variant (features.drawable_features)
        self.material = object_material(obj, dtype, material)
        self.maps = material_maps(material, features)
        count = len(mesh.positions)
        # The vertex inputs of material.glsl: (0, 0) without UVs, white without colours (draw.py).
        self.uv = mesh.uvs.astype(dtype) if mesh.uvs is not None else np.zeros((count, 2), dtype)
        self.vertex_kd = None
        if features.vertex_colors:
            self.vertex_kd = mesh.colors.astype(dtype) if mesh.colors is not None else np.ones((count, 3), dtype)
        self.radiance_front = self.radiance_back = None
        if features.shading == "vertex":
            n = L.safe_normalize(self.normal, FACING_FALLBACK.astype(dtype))
            material = self.material_at(self.uv, self.vertex_kd, features)
            self.radiance_front = shade_surface(self.position, n, material, self.lights, features)
            self.radiance_back = shade_surface(self.position, -n, material, self.lights, features)

    def material_at(self, uv, vertex_kd, features: Features) -> L.Material:
        """The material at surface points (material.glsl's surface_material), or the constant one."""
        if not features.material_inputs:
            return self.material
        return surface_material(uv, vertex_kd, self.material, self.maps)


def clip_near(clip: np.ndarray, indices: np.ndarray):
    """Cut triangles against the near plane z + w >= 0 (Sutherland-Hodgman for one plane).

    Returns (corners (T, 3, 4) clip coordinates, weights (T, 3, 3) barycentrics of each
    corner in its source triangle, source (T,) index of the source triangle).
    """
    corners = clip[indices]  # (F, 3, 4)
    distance = corners[..., 2] + corners[..., 3]
    inside = distance >= 0.0
    count = inside.sum(axis=1)
    identity = np.broadcast_to(np.eye(3), (len(indices), 3, 3))
    keep = count == 3
    out_c, out_w, out_s = [corners[keep]], [identity[keep]], [np.nonzero(keep)[0]]

    for n_inside in (1, 2):
        sel = np.nonzero(count == n_inside)[0]
        if not len(sel):
            continue
        # Rotate corners so that the odd one out (the lone inside or lone outside vertex) is first.
        odd = inside[sel] if n_inside == 1 else ~inside[sel]
        first = np.argmax(odd, axis=1)
        order = (first[:, None] + np.arange(3)[None, :]) % 3
        c = np.take_along_axis(corners[sel], order[..., None], axis=1)
        w = np.eye(3)[order]
        d = np.take_along_axis(distance[sel], order, axis=1)

        def cut(i, j):
            t = (d[:, i] / (d[:, i] - d[:, j]))[:, None]  # noqa: B023 (called at once)
            return c[:, i] + t * (c[:, j] - c[:, i]), w[:, i] + t * (w[:, j] - w[:, i])  # noqa: B023 (called at once)

        (p01, w01), (p02, w02) = cut(0, 1), cut(0, 2)
        if n_inside == 1:  # A inside, B and C outside: one smaller triangle
            out_c.append(np.stack([c[:, 0], p01, p02], 1))
            out_w.append(np.stack([w[:, 0], w01, w02], 1))
            out_s.append(sel)
        else:  # A outside: the quad P01 B C P02, as two triangles
            out_c += [np.stack([p01, c[:, 1], c[:, 2]], 1), np.stack([p01, c[:, 2], p02], 1)]
            out_w += [np.stack([w01, w[:, 1], w[:, 2]], 1), np.stack([w01, w[:, 2], w02], 1)]
            out_s += [sel, sel]
    return np.concatenate(out_c), np.concatenate(out_w), np.concatenate(out_s)


class DepthBuffer:
    """The winning fragment per pixel: depth, object, source triangle, perspective barycentrics."""

    def __init__(self, width: int, height: int):
        self.width, self.height = width, height
        n = width * height
        self.depth = np.full(n, np.inf)
        self.object = np.full(n, -1, dtype=np.int32)
        self.triangle = np.zeros(n, dtype=np.int64)
        self.bary = np.zeros((n, 3))
        self.front = np.zeros(n, dtype=bool)

    def merge(self, pixel, depth, obj, triangle, bary, front):
        """LESS depth test; among equal depths the earliest fragment wins, as in GL."""
        order = np.lexsort((np.arange(len(pixel)), depth, pixel))
        pixel, depth = pixel[order], depth[order]
        first = np.ones(len(pixel), dtype=bool)
        first[1:] = pixel[1:] != pixel[:-1]
        sel = order[first]
        pixel, depth = pixel[first], depth[first]
        wins = depth < self.depth[pixel]
        pixel, sel = pixel[wins], sel[wins]
        self.depth[pixel] = depth[wins]
        self.object[pixel] = obj
        self.triangle[pixel] = triangle[sel]
        self.bary[pixel] = bary[sel]
        self.front[pixel] = front[sel]


class Rasterizer:
    """Viewport transform, coverage at pixel centres and perspective-correct barycentrics."""

    def __init__(self, width: int, height: int, depth_buffer: DepthBuffer):
        self.width, self.height = width, height
        self.depth = depth_buffer

    def draw(self, object_index: int, clip: np.ndarray, indices: np.ndarray, mirrored: bool):
        corners, weights, source = clip_near(clip, indices)
        if not len(corners):
            return
        w = corners[..., 3]
        ndc = corners[..., :3] / w[..., None]
        x = (ndc[..., 0] * 0.5 + 0.5) * self.width
        y = (ndc[..., 1] * 0.5 + 0.5) * self.height
        z = ndc[..., 2] * 0.5 + 0.5
        area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
        # Pixel (i, j) has its centre at (i + 0.5, j + 0.5); j counts rows from the bottom.
        x0 = np.clip(np.ceil(x.min(axis=1) - 0.5), 0, self.width).astype(np.int64)
        x1 = np.clip(np.floor(x.max(axis=1) - 0.5), -1, self.width - 1).astype(np.int64)
        y0 = np.clip(np.ceil(y.min(axis=1) - 0.5), 0, self.height).astype(np.int64)
        y1 = np.clip(np.floor(y.max(axis=1) - 0.5), -1, self.height - 1).astype(np.int64)
        bw, bh = np.maximum(x1 - x0 + 1, 0), np.maximum(y1 - y0 + 1, 0)
        counts = np.where(area != 0.0, bw * bh, 0)
        live = np.nonzero(counts)[0]
        # Batches of triangles whose candidate pixels fit PAIRS_PER_BATCH.
        cumulative = np.cumsum(counts[live])
        batch_of = cumulative // PAIRS_PER_BATCH
        for b in np.unique(batch_of):
            tris = live[batch_of == b]
            self._rasterize(object_index, tris, x, y, z, w, area, x0, y0, bw, counts, weights, source, mirrored)

    def _rasterize(self, object_index, tris, x, y, z, w, area, x0, y0, bw, counts, weights, source, mirrored):
        c = counts[tris]
        tri = np.repeat(tris, c)
        start = np.repeat(np.cumsum(c) - c, c)
        local = np.arange(c.sum()) - start
        px = x0[tri] + local % bw[tri]
        py = y0[tri] + local // bw[tri]
        cx, cy = px + 0.5, py + 0.5
        xs, ys = x[tri], y[tri]
        # Edge functions: e_k is twice the signed area of (corner k+1, corner k+2, centre).
        e0 = (xs[:, 2] - xs[:, 1]) * (cy - ys[:, 1]) - (ys[:, 2] - ys[:, 1]) * (cx - xs[:, 1])
        e1 = (xs[:, 0] - xs[:, 2]) * (cy - ys[:, 2]) - (ys[:, 0] - ys[:, 2]) * (cx - xs[:, 2])
        e2 = (xs[:, 1] - xs[:, 0]) * (cy - ys[:, 0]) - (ys[:, 1] - ys[:, 0]) * (cx - xs[:, 0])
        a = area[tri]
        b = np.stack([e0, e1, e2], axis=1) / a[:, None]  # screen-space barycentrics
        inside = (b >= 0.0).all(axis=1)
        depth = (b * z[tri]).sum(axis=1)
        inside &= (depth >= 0.0) & (depth <= 1.0)  # GL clips to the depth range
        b, tri, px, py, depth = b[inside], tri[inside], px[inside], py[inside], depth[inside]
        # Perspective-correct: weights b_k / w_k, renormalised; then into the source triangle.
        pb = b / w[tri]
        pb /= pb.sum(axis=1, keepdims=True)
        source_bary = np.einsum("fk,fkj->fj", pb, weights[tri])
        front = (a[inside] > 0.0) != mirrored
        row = self.height - 1 - py  # image row 0 is the top
        self.depth.merge(row * self.width + px, depth, object_index, source[tri], source_bary, front)


class FragmentStage:
    """Interpolated varyings and per-fragment lighting for the winning fragments, each part's
    with its own variant (``stage.features``), as the GPU draws each with its own program."""

    def __init__(self, dtype):
        self.dtype = dtype

    def shade(self, stage: VertexStage, triangle: np.ndarray, bary: np.ndarray, front: np.ndarray):
        features = stage.features
        idx = stage.indices[triangle]  # (N, 3) vertex indices
        bary = bary.astype(self.dtype)
        if features.shading == "vertex":
            f = np.einsum("nk,nkc->nc", bary, stage.radiance_front[idx])
            bk = np.einsum("nk,nkc->nc", bary, stage.radiance_back[idx])
            return np.where(front[:, None], f, bk)
        p = np.einsum("nk,nkc->nc", bary, stage.position[idx])
        n = np.einsum("nk,nkc->nc", bary, stage.normal[idx])
        n = np.where(front[:, None], n, -n)  # two-sided lighting
        if features.renormalize_normal:
            n = L.safe_normalize(n, facing_face_normal(stage.position[idx], p, stage.lights.eye))
        material = stage.material
        if features.material_inputs:
            uv = np.einsum("nk,nkc->nc", bary, stage.uv[idx])
            vertex_kd = None if stage.vertex_kd is None else np.einsum("nk,nkc->nc", bary, stage.vertex_kd[idx])
            material = stage.material_at(uv, vertex_kd, features)
        return shade_surface(p, n, material, stage.lights, features)


def facing_face_normal(corners: np.ndarray, p: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """The triangle's unit normal turned towards the eye (twin of mesh.frag's)."""
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face = L.safe_normalize(face, FACING_FALLBACK.astype(face.dtype))
    return np.where((L.dot(face, eye - p) < 0.0)[:, None], -face, face)


def render_frame(
    scene: Scene,
    width: int,
    height: int,
    features: Features,
    camera,
    dtype,
    buffers: dict | None = None,
    specialise: str = DEFAULT_SPECIALISE,
) -> np.ndarray:
    """Run the pipeline: (H, W, 4) linear L_e and coverage, row 0 on top.

    ``features`` are the frame's; ``specialise`` "object" shades each part with them narrowed
    to its material (:func:`~viewer.features.drawable_features`), "scene" with them as they are.

    ``buffers``, if given, receives the depth buffer's planes (H, W): ``depth`` (window
    depth, inf on background), ``object`` (the index of the drawn part, Scene.drawables, -1 on
    background) and ``front``.
    """
    with L.compiled_with(
        precision_half=features.precision == "half",
        specular_pow_schlick=features.specular_power == "schlick",
        term_view=TERM_CODES[features.term],
    ):
        return _render_frame(scene, width, height, features, camera, dtype, buffers, specialise)


def _render_frame(scene, width, height, features, camera, dtype, buffers, specialise):
    view = camera.view_matrix()
    projection = camera.projection_matrix(width / height)
    lights = LightSet.from_scene(scene, view, np.float64)
    stages = [
        VertexStage(scene.objects[i], view, projection, own, lights, dtype, mesh, material)
        for (i, mesh, material), own in zip(scene.drawables(), drawable_features(scene, features, specialise))
    ]
    depth = DepthBuffer(width, height)
    rasterizer = Rasterizer(width, height, depth)
    for k, stage in enumerate(stages):
        rasterizer.draw(k, stage.clip, stage.indices, stage.mirrored)
    image = np.zeros((height * width, 4), dtype=np.float64)
    image[:, :3] = scene.render.background
    fragments = FragmentStage(dtype)
    for k, stage in enumerate(stages):
        pix = np.nonzero(depth.object == k)[0]
        if len(pix):
            image[pix, :3] = fragments.shade(stage, depth.triangle[pix], depth.bary[pix], depth.front[pix])
            image[pix, 3] = 1.0
    if buffers is not None:
        buffers.update(
            depth=depth.depth.reshape(height, width),
            object=depth.object.reshape(height, width),
            front=depth.front.reshape(height, width),
        )
    return image.reshape(height, width, 4)
