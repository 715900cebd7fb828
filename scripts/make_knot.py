"""Writes assets/meshes/trefoil.obj: a trefoil-knot tube (a non-convex mesh with self-occlusion)."""

import math
import os

import numpy as np

RINGS, SIDES, RADIUS = 192, 16, 0.28


def knot(t):
    return np.stack([np.sin(t) + 2 * np.sin(2 * t), np.cos(t) - 2 * np.cos(2 * t), -np.sin(3 * t)], -1) / 3.0


t = np.linspace(0, 2 * math.pi, RINGS, endpoint=False)
c = knot(t)
tangent = knot(t + 1e-4) - knot(t - 1e-4)
tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
normal = np.cross(tangent, [0.0, 0.0, 1.0])
normal /= np.linalg.norm(normal, axis=1, keepdims=True)
binormal = np.cross(tangent, normal)
a = np.linspace(0, 2 * math.pi, SIDES, endpoint=False)
v = c[:, None] + RADIUS * (np.cos(a)[None, :, None] * normal[:, None] + np.sin(a)[None, :, None] * binormal[:, None])
v = v.reshape(-1, 3)
i, j = np.meshgrid(np.arange(RINGS), np.arange(SIDES), indexing="ij")
p00 = i * SIDES + j
p10 = ((i + 1) % RINGS) * SIDES + j
p11 = ((i + 1) % RINGS) * SIDES + (j + 1) % SIDES
p01 = i * SIDES + (j + 1) % SIDES
faces = np.concatenate([np.stack([p00, p10, p11], -1).reshape(-1, 3), np.stack([p00, p11, p01], -1).reshape(-1, 3)])
# Orient outward: the first face's normal must point away from the tube's centre line.
f0 = v[faces[0]]
if np.dot(np.cross(f0[1] - f0[0], f0[2] - f0[0]), f0.mean(0) - c[0]) < 0:
    faces = faces[:, ::-1]
out = os.path.join(os.path.dirname(__file__), "..", "assets", "meshes", "trefoil.obj")
with open(out, "w") as fh:
    fh.write(f"# trefoil knot tube, {len(faces)} faces (scripts/make_knot.py)\n")
    fh.writelines(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in v)
    fh.writelines(f"f {a + 1} {b + 1} {c_ + 1}\n" for a, b, c_ in faces)
print(out, len(faces))
