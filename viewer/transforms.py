"""4x4 transforms in float64, column-vector convention (p' = M @ p), and a camera's orbit.

Both renderers build their matrices here, so the GPU and the reference see the
same camera and projection. Matrices go to GLSL (column-major) as ``M.T``. Every camera
move that turns the eye about the target (the window's mouse camera, the notebook widget,
turntables) is :func:`rotate_eye`, :func:`orbit_camera` or :func:`orbit` here.
"""

from __future__ import annotations

import math
from dataclasses import replace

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


# -- a camera's eye turned about its target -----------------------------------------
# The functions take and return any camera dataclass with eye, target and up (viewer.scene.Camera);
# target, up and the lens stay as they are.


def rotate_eye(camera, axis, angle: float):
    """``camera`` with its eye turned by ``angle`` radians about the unit ``axis`` through the
    target (Rodrigues: e' = t + R(axis, angle) (e - t), right-handed)."""
    axis = np.asarray(axis, dtype=float)
    offset = np.subtract(camera.eye, camera.target)
    c, s = math.cos(angle), math.sin(angle)
    turned = offset * c + np.cross(axis, offset) * s + axis * np.dot(axis, offset) * (1.0 - c)
    return replace(camera, eye=tuple(float(x) for x in np.add(camera.target, turned)))


def orbit_camera(camera, angle: float):
    """``camera`` with its eye turned by ``angle`` radians about the axis along ``up`` through
    the target; the view stays on the target."""
    axis = np.asarray(camera.up, dtype=float)
    return rotate_eye(camera, axis / np.linalg.norm(axis), angle)


def orbit(camera, yaw: float, pitch: float, min_polar: float):
    """A turntable drag: ``yaw`` radians about ``up`` (:func:`orbit_camera`), then ``pitch``
    radians toward ``up`` about the view's right axis, the polar angle between the eye offset
    and ``up`` kept within [min_polar, pi - min_polar] (look_at needs up x (t - e) != 0)."""
    turned = orbit_camera(camera, yaw)
    up = np.asarray(turned.up, dtype=float) / np.linalg.norm(turned.up)
    offset = np.subtract(turned.eye, turned.target)
    polar = math.acos(float(np.clip(np.dot(offset, up) / np.linalg.norm(offset), -1.0, 1.0)))
    new_polar = float(np.clip(polar - pitch, min_polar, math.pi - min_polar))
    right = np.cross(up, offset)  # a positive turn about it moves the eye away from up
    if new_polar == polar or np.linalg.norm(right) < 1e-12:
        return turned
    return rotate_eye(turned, right / np.linalg.norm(right), new_polar - polar)
