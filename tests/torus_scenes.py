"""The torus scene the big-mesh tests share: one closed torus (viewer.bench.speed.bigmesh's
torus_arrays) written as a binary PLY, under one point light, turned 30 degrees so no face is
edge-on."""

from __future__ import annotations

from viewer.bench.speed.bigmesh import torus_arrays
from viewer.io.ply import write_binary_ply

TORUS_SCENE = """[render]
size = [{width}, {height}]
[camera]
eye = [0.0, 1.6, 3.2]
fov_y = 40.0
[[lights]]
type = "point"
position = [2.0, 3.0, 3.0]
[[objects]]
mesh = "{mesh}"
rotate = [0.0, 30.0, 0.0]
[objects.material]
kd = [0.8, 0.6, 0.4]
ks = 0.5
"""


def torus_scene_text(mesh: str, size: tuple[int, int]) -> str:
    """TORUS_SCENE drawing ``mesh`` (a path beside the scene file) at ``size``."""
    return TORUS_SCENE.format(mesh=mesh, width=size[0], height=size[1])


def write_torus_ply(path: str, rings: int, sides: int):
    """torus_arrays(rings, sides) (rings x sides x 2 faces) written as a binary PLY at ``path``;
    returns (positions, faces)."""
    positions, faces = torus_arrays(rings, sides)
    write_binary_ply(str(path), positions, faces)
    return positions, faces
