"""Small mesh files with materials, written into a test's folder: an OBJ + MTL with three
usemtl groups and maps of awkward sizes, a vertex-coloured PLY, a GLB with two nodes."""

from __future__ import annotations

import math
import os

import numpy as np
from PIL import Image


def write_image(path, values) -> str:
    """8-bit image from values in [0, 1] ((H, W) or (H, W, 3)), top row first."""
    Image.fromarray(np.clip(np.round(np.asarray(values) * 255.0), 0, 255).astype(np.uint8)).save(path)
    return path


def grid(n: int, uv_scale: float = 1.0):
    """An n x n quad grid over [-1, 1]^2 (z = 0, facing +z) with UVs [0, uv_scale]^2."""
    g = np.linspace(0.0, 1.0, n + 1)
    x, y = np.meshgrid(g, g, indexing="xy")
    positions = np.stack([x * 2 - 1, y * 2 - 1, np.zeros_like(x)], -1).reshape(-1, 3)
    uvs = np.stack([x, y], -1).reshape(-1, 2) * uv_scale
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return positions, uvs, faces


def obj_text(groups, mtllib="m.mtl") -> str:
    """groups: (material, positions, uvs or None, faces)."""
    lines = [f"mtllib {mtllib}"] if mtllib else []
    v = t = 1
    for name, positions, uvs, faces in groups:
        lines += [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in positions]
        if uvs is not None:
            lines += [f"vt {float(a)!r} {float(b)!r}" for a, b in uvs]
        lines.append(f"usemtl {name}")
        for f in faces:
            lines.append("f " + " ".join(f"{v + k}/{t + k}" if uvs is not None else f"{v + k}" for k in f))
        v += len(positions)
        t += 0 if uvs is None else len(uvs)
    return "\n".join(lines) + "\n"


MTL = """newmtl checker
Ka 0.2 0.2 0.2
Kd 0.9 0.8 0.7
Ks 0.5
Ns 64
map_Kd kd.png
map_Ks ks.png
map_Ns ns.png
newmtl red
Ka 0.1 0.1 0.1
Kd 0.64 0.1 0.1
Ks 0.3 0.3 0.3
Ns 10
newmtl glossy
Kd 0.1 0.2 0.64
Ks 0.9 0.9 0.9
Ns 200
"""


def three_group_obj(folder, uv_scale: float = 1.0, n: int = 8) -> str:
    """A textured square (maps: k_d 7x5, non-power-of-two; k_s 1x1; shininess 4x4) and two
    plain side panels, each group its own material."""
    rng = np.random.default_rng(5)
    write_image(os.path.join(folder, "kd.png"), rng.random((5, 7, 3)))
    write_image(os.path.join(folder, "ks.png"), np.full((1, 1, 3), 0.6))
    write_image(os.path.join(folder, "ns.png"), 0.25 + 0.75 * rng.random((4, 4)))
    positions, uvs, faces = grid(n, uv_scale)
    left = positions * [0.5, 1.0, 1.0] + [-1.5, 0.0, 0.6]
    right = positions * [0.5, 1.0, 1.0] + [1.5, 0.0, 0.6]
    with open(os.path.join(folder, "m.mtl"), "w") as fh:
        fh.write(MTL)
    path = os.path.join(folder, "groups.obj")
    with open(path, "w") as fh:
        fh.write(
            obj_text([("checker", positions, uvs, faces), ("red", left, None, faces), ("glossy", right, None, faces)])
        )
    return path


def coloured_ply(folder) -> str:
    import trimesh

    sphere = trimesh.creation.icosphere(3)
    p = sphere.vertices
    colours = np.stack([0.5 + 0.5 * p[:, 0], 0.5 + 0.5 * p[:, 1], 0.5 - 0.5 * p[:, 2]], 1)
    sphere.visual.vertex_colors = np.hstack([np.round(colours * 255), np.full((len(p), 1), 255)]).astype(np.uint8)
    path = os.path.join(folder, "coloured.ply")
    sphere.export(path)
    return path


def textured_glb(folder, materials: bool = True) -> str:
    """Two nodes: a textured square (translated, rotated) and a metallic one (scaled)."""
    import trimesh
    from trimesh.visual import TextureVisuals
    from trimesh.visual.material import PBRMaterial

    rng = np.random.default_rng(9)
    texture = Image.fromarray((rng.random((16, 16, 3)) * 255).astype(np.uint8))
    positions, uvs, faces = grid(6)
    square = trimesh.Trimesh(positions, faces, process=False)
    other = trimesh.Trimesh(positions.copy(), faces, process=False)
    if materials:
        square.visual = TextureVisuals(
            uv=uvs,
            material=PBRMaterial(name="painted", baseColorTexture=texture, metallicFactor=0.0, roughnessFactor=0.5),
        )
        other.visual = TextureVisuals(
            material=PBRMaterial(
                name="metal", baseColorFactor=[200, 150, 100, 255], metallicFactor=1.0, roughnessFactor=0.6
            )
        )
    scene = trimesh.Scene()
    scene.add_geometry(
        square,
        node_name="a",
        geom_name="a",
        transform=trimesh.transformations.rotation_matrix(math.radians(30), [0, 1, 0]),
    )
    scene.add_geometry(
        other,
        node_name="b",
        geom_name="b",
        transform=trimesh.transformations.translation_matrix([0.0, -1.5, -1.0]) @ np.diag([2.0, 0.5, 1.0, 1.0]),
    )
    path = os.path.join(folder, "nodes.glb" if materials else "bare.glb")
    with open(path, "wb") as fh:
        fh.write(scene.export(file_type="glb"))
    return path


def scene_dict(mesh: str, eye=(0.0, 0.5, 4.0), shading: str = "fragment", size=(128, 96), **object_fields) -> dict:
    return {
        "render": {"size": list(size), "shading": shading},
        "camera": {"eye": list(eye)},
        "ambient": {"color": 0.1},
        "lights": [
            {"type": "point", "position": [2.0, 3.0, 4.0]},
            {"type": "directional", "direction": [1.0, -0.2, -0.7], "color": 0.4},
        ],
        "objects": [{"mesh": mesh, "materials": "file", **object_fields}],
    }
