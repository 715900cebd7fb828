"""4x4 transforms in float64, column-vector convention (p' = M @ p).

Both renderers build their matrices here, so the GPU and the reference see the
same camera and projection. Matrices go to GLSL (column-major) as ``M.T``.
"""

from __future__ import annotations

import math

import numpy as np


def translation(t) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def scaling(s) -> np.ndarray:
    return np.diag([s[0], s[1], s[2], 1.0])


def rotation_x(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], dtype=float)


def rotation_y(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]], dtype=float)


def rotation_z(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)


def model_matrix(translate, rotate_deg, scale) -> np.ndarray:
    """M = T Rz Ry Rx S: scale, then rotate about X, then Y, then Z, then translate."""
    rx, ry, rz = rotate_deg
    return translation(translate) @ rotation_z(rz) @ rotation_y(ry) @ rotation_x(rx) @ scaling(scale)


def look_at(eye, target, up) -> np.ndarray:
    """World-to-view matrix: the eye at the origin looking down -z, y up."""
    eye = np.asarray(eye, dtype=float)
    f = np.asarray(target, dtype=float) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, np.asarray(up, dtype=float))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL projection (glFrustum convention): view space to clip space."""
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def normal_matrix(model_view: np.ndarray) -> np.ndarray:
    """N = (M_3x3^-1)^T: maps normals so they stay perpendicular to the surface (of one 4x4
    matrix, or of each in a stack (..., 4, 4))."""
    return np.swapaxes(np.linalg.inv(model_view[..., :3, :3]), -1, -2)
