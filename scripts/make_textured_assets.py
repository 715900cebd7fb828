"""Writes the shipped textured models, made here from nothing but NumPy (no outside art):

- assets/meshes/brick_torus.obj + .mtl + brick_*.png: a torus of bricks (map_Kd, map_Ks,
  map_Ns: mortar is dull, bricks glossy) on a plinth with a plain material: two usemtl groups.
- assets/meshes/globe.glb: a textured globe (baseColorTexture, a dielectric) on a brass stand
  (metallic), each a node with its own transform.

    python scripts/make_textured_assets.py
"""

import math
import os

import numpy as np
from PIL import Image

from viewer.mesh.meshes import cube
from viewer.tonemap import srgb_encode

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "assets", "meshes")


def torus(major=1.0, minor=0.38, rings=96, sides=48):
    """Vertices with UVs: u runs round the ring (8 repeats of the brick map), v round the tube (2);
    the seam vertices are doubled so UVs do not wrap back inside a triangle."""
    u = np.linspace(0, 1, rings + 1)
    v = np.linspace(0, 1, sides + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    a, b = uu * 2 * math.pi, vv * 2 * math.pi
    r = major + minor * np.cos(b)
    positions = np.stack([r * np.cos(a), minor * np.sin(b), -r * np.sin(a)], -1).reshape(-1, 3)
    uvs = np.stack([uu * 8.0, vv * 2.0], -1).reshape(-1, 2)
    idx = np.arange((rings + 1) * (sides + 1)).reshape(rings + 1, sides + 1)
    p00, p10, p11, p01 = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    faces = np.concatenate([np.stack([p00, p10, p11], -1).reshape(-1, 3), np.stack([p00, p11, p01], -1).reshape(-1, 3)])
    return positions, uvs, faces


def plinth(y=-0.55, half=1.7, height=0.15):
    """A flat box under the torus, without UVs (its material has no maps)."""
    unit, faces = cube()  # the built-in cube's corners and triangles, stretched into the box
    corners = np.column_stack([half * unit[:, 0], np.where(unit[:, 1] < 0, y - height, y), half * unit[:, 2]])
    return corners, faces


def brick_maps(width=128, height=64):
    """(colour, specular, shininess) 8-bit images: running-bond bricks with mortar lines."""
    y, x = np.mgrid[0:height, 0:width] + 0.5
    row = np.floor(y / 16.0)
    shifted = x + 16.0 * (row % 2)
    mortar = (np.mod(y, 16.0) < 2.0) | (np.mod(shifted, 32.0) < 2.0)
    rng = np.random.default_rng(7)
    brick_id = (row * 7 + np.floor(shifted / 32.0)).astype(int)
    tint = rng.uniform(0.75, 1.1, size=brick_id.max() + 1)[brick_id]
    noise = rng.uniform(0.9, 1.05, size=(height, width))
    colour = np.stack([0.72 * tint, 0.28 * tint, 0.18 * tint], -1) * noise[..., None]
    colour[mortar] = (0.78, 0.76, 0.7)
    specular = np.where(mortar, 0.05, 0.8)[..., None].repeat(3, -1)
    shininess = np.where(mortar, 0.1, 1.0)
    to8 = lambda a: Image.fromarray(np.clip(np.round(a * 255.0), 0, 255).astype(np.uint8))
    return to8(srgb_encode(colour)), to8(specular), to8(shininess)


def write_obj(path, groups, mtllib):
    """groups: (material, positions, uvs or None, faces); one vertex and uv numbering."""
    lines = [f"# {os.path.basename(path)}: written by scripts/make_textured_assets.py", f"mtllib {mtllib}"]
    v_base = t_base = 1
    for material, positions, uvs, faces in groups:
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in positions]
        if uvs is not None:
            lines += [f"vt {u:.6f} {v:.6f}" for u, v in uvs]
        lines.append(f"usemtl {material}")
        for face in faces:
            if uvs is not None:
                lines.append("f " + " ".join(f"{v_base + k}/{t_base + k}" for k in face))
            else:
                lines.append("f " + " ".join(f"{v_base + k}" for k in face))
        v_base += len(positions)
        t_base += 0 if uvs is None else len(uvs)
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


MTL = """# brick_torus.mtl: written by scripts/make_textured_assets.py
newmtl bricks
Ka 0.6 0.6 0.6
Kd 1.0 1.0 1.0
Ks 0.35 0.35 0.35
Ns 60
map_Kd brick_kd.png
map_Ks brick_ks.png
map_Ns brick_ns.png

newmtl plinth
Ka 0.3 0.32 0.36
Kd 0.3 0.32 0.36
Ks 0.2 0.2 0.2
Ns 12
"""


def globe_texture(width=256, height=128):
    """An equirectangular map: blue sea, green-brown land from smooth noise, white caps (sRGB 8-bit)."""
    rng = np.random.default_rng(3)
    lat = (np.arange(height) + 0.5) / height * math.pi - math.pi / 2
    lon = (np.arange(width) + 0.5) / width * 2 * math.pi
    lo, la = np.meshgrid(lon, lat)
    field = np.zeros_like(lo)
    for k in range(1, 6):
        phase = rng.uniform(0, 2 * math.pi, 2)
        field += np.sin(k * lo + phase[0]) * np.cos(k * la * 1.7 + phase[1]) / k
    land = field > 0.25
    image = np.empty((height, width, 3))
    image[:] = (20, 60, 140)
    image[land] = (70, 120, 50)
    image[land & (field > 0.7)] = (130, 110, 70)
    image[np.abs(la) > 1.25] = (235, 240, 245)
    return Image.fromarray(image[::-1].astype(np.uint8))  # row 0 the north pole (glTF: v down)


def write_glb(path):
    import trimesh
    from trimesh.visual import TextureVisuals
    from trimesh.visual.material import PBRMaterial

    # A latitude-longitude grid whose seam column is doubled (u = 0 and u = 1), so no triangle
    # interpolates across the whole map; v up, as trimesh keeps glTF's UVs.
    stacks, slices = 48, 96
    theta = np.linspace(0, math.pi, stacks + 1)
    phi = np.linspace(0, 2 * math.pi, slices + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    # The seam column (phi = 2 pi) takes phi = 0's exact positions, so smooth normals weld across it
    # (sin(2 pi) is -2.4e-16, not 0: the seam would be a crease in the normals).
    at = np.where(ph >= 2 * math.pi, 0.0, ph)
    p = np.stack([np.sin(th) * np.cos(at), np.cos(th), -np.sin(th) * np.sin(at)], -1).reshape(-1, 3)
    uv = np.stack([ph / (2 * math.pi), 1.0 - th / math.pi], -1).reshape(-1, 2)
    idx = np.arange((stacks + 1) * (slices + 1)).reshape(stacks + 1, slices + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    corners = p[faces]
    faces = faces[
        np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1) > 1e-12
    ]
    sphere = trimesh.Trimesh(p, faces, process=False)
    sphere.visual = TextureVisuals(
        uv=uv,
        material=PBRMaterial(
            name="globe",
            baseColorTexture=globe_texture(),
            baseColorFactor=[255, 255, 255, 255],
            metallicFactor=0.0,
            roughnessFactor=0.45,
        ),
    )
    stand = trimesh.creation.cylinder(radius=0.45, height=0.25, sections=48)
    stand.visual = TextureVisuals(
        material=PBRMaterial(name="brass", baseColorFactor=[230, 180, 80, 255], metallicFactor=1.0, roughnessFactor=0.5)
    )
    scene = trimesh.Scene()
    tilt = trimesh.transformations.rotation_matrix(math.radians(23.4), [0, 0, 1])
    scene.add_geometry(sphere, node_name="globe", geom_name="globe", transform=tilt)
    lift = trimesh.transformations.translation_matrix([0.0, -1.15, 0.0]) @ trimesh.transformations.rotation_matrix(
        math.radians(90), [1, 0, 0]
    )
    scene.add_geometry(stand, node_name="stand", geom_name="stand", transform=lift)
    with open(path, "wb") as fh:
        fh.write(scene.export(file_type="glb"))


def main():
    os.makedirs(ROOT, exist_ok=True)
    positions, uvs, faces = torus()
    base, base_faces = plinth()
    write_obj(
        os.path.join(ROOT, "brick_torus.obj"),
        [("bricks", positions, uvs, faces), ("plinth", base, None, base_faces)],
        "brick_torus.mtl",
    )
    with open(os.path.join(ROOT, "brick_torus.mtl"), "w") as fh:
        fh.write(MTL)
    for image, name in zip(brick_maps(), ("brick_kd.png", "brick_ks.png", "brick_ns.png")):
        image.save(os.path.join(ROOT, name))
    write_glb(os.path.join(ROOT, "globe.glb"))


if __name__ == "__main__":
    main()
