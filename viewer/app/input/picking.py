"""Click a surface point: which triangle is under a pixel, and the lighting vectors there.

GL-free float64. The ray goes through the same pixel-centre convention as both
renderers, and the vectors and terms come from the reference's twin of
lighting.glsl (:mod:`viewer.reference.lighting`), so the overlay shows the very
quantities the shader combines, not a third copy of the equations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...features import SPECULAR_CODES, Features
from ...reference import lighting as L
from ...reference.pipeline import LightSet, object_material, shade_surface
from ...scene import Camera, Scene
from ...transforms import normal_matrix

# Rays meeting a triangle's plane at |det| below this are parallel to it (no hit).
PARALLEL_EPSILON = 1e-14


@dataclass
class Hit:
    object_index: int
    triangle: int
    barycentric: np.ndarray  # (3,) weights of the triangle's corners
    point: np.ndarray  # world space
    distance: float  # along the (unit) ray


@dataclass
class LightTerms:
    index: int  # in scene.lights
    type: str
    l: np.ndarray  # unit vector to the light (view space)
    r: np.ndarray  # mirror of l about n
    h: np.ndarray  # half vector (l + v)/|l + v|
    n_dot_l: float
    v_dot_r: float
    n_dot_h: float
    attenuation: float  # F_att(d), 1 for directional lights or without attenuation
    diffuse: np.ndarray  # F_att L_s k_d max(n.l, 0)
    specular: np.ndarray  # F_att L_s k_s S


@dataclass
class SurfaceReport:
    """Everything the vector overlay shows for one picked point."""

    hit: Hit
    front_facing: bool
    p_view: np.ndarray
    n: np.ndarray  # view space, unit, towards the side seen
    v: np.ndarray
    ambient: np.ndarray  # k_a L_a (0 when the scene has no ambient term)
    eye_attenuation: float
    lights: list[LightTerms] = field(default_factory=list)
    radiance: np.ndarray | None = None  # L_e, from the reference's shade_surface
    view_to_world: np.ndarray | None = None
    material: object = None  # the lighting's Material at the point: the part's, its maps and colours applied
    part: str = ""  # the part's name (an object drawn with its file's materials), else ""

    def world(self, vector: np.ndarray) -> np.ndarray:
        """A view-space direction in world space (the view matrix is a rotation + shift)."""
        return self.view_to_world[:3, :3] @ vector


def camera_ray(camera: Camera, size: tuple[int, int], pixel: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """World-space (origin, unit direction) through framebuffer point ``pixel`` = (x, y),
    measured from the top-left corner; pixel (i, j)'s centre is (i + 0.5, j + 0.5)."""
    width, height = size
    ndc = np.array([2.0 * pixel[0] / width - 1.0, 1.0 - 2.0 * pixel[1] / height])
    inverse = np.linalg.inv(camera.projection_matrix(width / height) @ camera.view_matrix())
    near = inverse @ np.array([ndc[0], ndc[1], -1.0, 1.0])
    far = inverse @ np.array([ndc[0], ndc[1], 1.0, 1.0])
    near, far = near[:3] / near[3], far[:3] / far[3]
    direction = far - near
    return near, direction / np.linalg.norm(direction)


def view_pixel(camera: Camera, size: tuple[int, int], point) -> tuple[float, float] | None:
    """The framebuffer point (x, y) from the top-left corner where the world ``point`` is
    seen (the inverse of :func:`camera_ray`), or None behind the eye."""
    width, height = size
    if not width or not height:
        return None
    clip = camera.projection_matrix(width / height) @ camera.view_matrix() @ np.append(point, 1.0)
    if clip[3] <= 1e-9:
        return None
    ndc = clip[:3] / clip[3]
    return ((ndc[0] * 0.5 + 0.5) * width, (0.5 - ndc[1] * 0.5) * height)


def intersect(origin, direction, corners: np.ndarray):
    """Moller-Trumbore for every triangle at once: (t, b1, b2) arrays, t = inf on a miss."""
    p0, p1, p2 = corners[:, 0], corners[:, 1], corners[:, 2]
    e1, e2 = p1 - p0, p2 - p0
    pvec = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    ok = np.abs(det) > PARALLEL_EPSILON
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tvec = origin - p0
    b1 = np.einsum("ij,ij->i", tvec, pvec) * inv
    qvec = np.cross(tvec, e1)
    b2 = (qvec @ direction) * inv
    t = np.einsum("ij,ij->i", e2, qvec) * inv
    hit = ok & (b1 >= 0.0) & (b2 >= 0.0) & (b1 + b2 <= 1.0) & (t > 0.0)
    return np.where(hit, t, np.inf), b1, b2


def pick(scene: Scene, camera: Camera, size: tuple[int, int], pixel: tuple[float, float]) -> Hit | None:
    """The nearest surface point under ``pixel`` in front of the near plane, or None."""
    origin, direction = camera_ray(camera, size, pixel)
    best = None
    for k, obj in enumerate(scene.objects):
        mesh = obj.geometry
        m = obj.model_matrix()
        world = mesh.positions @ m[:3, :3].T + m[:3, 3]
        t, b1, b2 = intersect(origin, direction, world[mesh.indices])
        i = int(np.argmin(t))
        if np.isfinite(t[i]) and (best is None or t[i] < best.distance):
            bary = np.array([1.0 - b1[i] - b2[i], b1[i], b2[i]])
            best = Hit(k, i, bary, origin + t[i] * direction, float(t[i]))
    return best


def surface_report(scene: Scene, camera: Camera, hit: Hit, features: Features) -> SurfaceReport:
    """n, v and per light l, r, h, the dot products and terms at ``hit``, in view space,
    exactly as the per-fragment shader computes them:

        L_e = F_eye(|p|) (k_a L_a + sum_i F_att(d_i) L_s,i (k_d max(n.l_i, 0) + S_i))
    """
    view = camera.view_matrix()
    obj = scene.objects[hit.object_index]
    mesh = obj.geometry
    model_view = view @ obj.model_matrix()
    corners = mesh.indices[hit.triangle]
    p_corners = mesh.positions[corners] @ model_view[:3, :3].T + model_view[:3, 3]
    p = hit.barycentric @ p_corners
    n = hit.barycentric @ (mesh.normals[corners] @ normal_matrix(model_view).T)
    # Front = counter-clockwise on screen, as gl_FrontFacing; a mirrored transform swaps it
    # and the renderer compensates, so "front" stays the mesh's outer side.
    face = np.cross(p_corners[1] - p_corners[0], p_corners[2] - p_corners[0])
    mirrored = np.linalg.det(model_view[:3, :3]) < 0.0
    front = bool((np.dot(face, -p) > 0.0) != mirrored)
    if not front:
        n = -n
    facing = L.safe_normalize(face, np.array([0.0, 0.0, 1.0]))
    facing = -facing if np.dot(facing, -p) < 0.0 else facing
    n = L.safe_normalize(n, facing)
    v = L.safe_normalize(-p, n)

    part, drawn = drawn_part(obj, hit.triangle)
    material = material_at(mesh, corners, hit.barycentric, drawn)
    lights = LightSet.from_scene(scene, view, np.float64)
    specular_model = SPECULAR_CODES[features.specular]
    report = SurfaceReport(
        hit,
        front,
        p,
        n,
        v,
        ambient=material.ka * lights.ambient if features.ambient else np.zeros(3),
        eye_attenuation=float(L.distance_attenuation(np.linalg.norm(p), lights.eye_attenuation))
        if features.eye_attenuation
        else 1.0,
        view_to_world=np.linalg.inv(view),
    )
    point_index = directional_index = 0
    for index, light in enumerate(scene.lights):
        if not light.enabled:
            continue
        if light.type == "point":
            to_light = lights.point_positions[point_index] - p
            l = L.safe_normalize(to_light, n)
            attenuation = (
                float(L.distance_attenuation(np.linalg.norm(to_light), lights.point_attenuation[point_index]))
                if features.light_attenuation
                else 1.0
            )
            radiance = lights.point_radiance[point_index]
            point_index += 1
        else:
            l = lights.directional_l[directional_index]
            attenuation = 1.0
            radiance = lights.directional_radiance[directional_index]
            directional_index += 1
        if specular_model == L.SPECULAR_PHONG:
            s = float(L.phong_specular(n, l, v, material.shininess))
        elif specular_model == L.SPECULAR_BLINN:
            s = float(L.blinn_specular(n, l, v, material.shininess))
        else:
            s = 0.0
        r, h = L.reflect_light(n, l), L.half_vector(l, v, n)
        report.lights.append(
            LightTerms(
                index,
                light.type,
                l,
                r,
                h,
                float(L.dot(n, l)),
                float(L.dot(v, r)),
                float(L.dot(n, h)),
                attenuation,
                diffuse=attenuation * radiance * material.kd * float(L.lambert(n, l)),
                specular=attenuation * radiance * material.ks * s,
            )
        )
    report.radiance = shade_surface(p[None], n[None], material, lights, features)[0]
    report.material, report.part = material, part
    return report


def drawn_part(obj, triangle: int):
    """(part name, Material drawn) of the object's ``triangle`` (an index into its whole mesh):
    with the file's materials the part holding it (parts are consecutive runs of the whole's
    triangles, viewer/io/materials.py mesh_parts), else the object's material."""
    drawables = obj.drawables()
    if len(drawables) == 1:
        return (obj.parts[0].name if obj.materials == "file" and obj.parts else ""), drawables[0][1]
    stops = np.cumsum([mesh.face_count for mesh, _ in drawables])
    k = min(int(np.searchsorted(stops, triangle, side="right")), len(drawables) - 1)
    return obj.parts[k].name, drawables[k][1]


def material_at(mesh, corners, barycentric, drawn) -> L.Material:
    """The lighting's Material at a point of ``mesh`` (float64): ``drawn``'s factors times its maps
    at the point's texture coordinate and its vertex colours, as the shader's surface_material."""
    from ...reference.texture import surface_material

    factors = object_material(None, np.float64, drawn)
    maps = {name: texture.texels for name, texture in drawn.maps().items()} if mesh.uvs is not None else {}
    colours = mesh.colors if drawn.vertex_colors else None
    if not maps and colours is None:
        return factors
    uv = (barycentric @ mesh.uvs[corners])[None] if mesh.uvs is not None else np.zeros((1, 2))
    vertex_kd = None if colours is None else (barycentric @ colours[corners])[None]
    at = surface_material(uv, vertex_kd, factors, maps)
    return L.Material(at.ka, at.kd[0], at.ks[0], float(at.shininess[0]))


class Picking:
    """A part of :class:`~viewer.app.app.App` (``app.picking``): the surface point picked
    (``hit``) and the lighting vectors there (``report``: recomputed after a draw, since an
    edit may have changed them). Given the document, the view options (picking turns the
    vector overlay on), ``message(text, level)``, the frame clock and two of the App's:
    ``view_camera()`` and ``features()`` (the view's shader features: the terms reported)."""

    def __init__(self, document, options, message, clock, view_camera, features):
        self.document, self.options, self._message, self._clock = document, options, message, clock
        self._view_camera, self._features = view_camera, features
        self.hit: Hit | None = None
        self.report: SurfaceReport | None = None

    def clear(self) -> None:
        self.hit = self.report = None

    def pick_at(self, px: float, py: float) -> bool:
        """Pick the surface point under view pixel (px, py): the vector overlay shows it."""
        camera = self._view_camera()
        if not all(camera.size):
            return False
        self.hit = pick(self.document.scene, camera, camera.size, (px, py))
        self.report = None
        self._clock.dirty = True
        if self.hit is None:
            self._message("no surface under the cursor")
            return False
        self.options.vectors = True
        return True

    def update_report(self) -> None:
        """After a frame's draw: the picked point's vectors in the scene drawn."""
        if self.hit is not None and self.report is None:
            try:
                self.report = surface_report(self.document.scene, self._view_camera(), self.hit, self._features())
            except (IndexError, ValueError):
                self.hit = None  # the picked object went away
