"""Rotation helpers shared by baking, retargeting and the realism measures (numpy only; quaternions are
(w, x, y, z))."""

from __future__ import annotations

import numpy as np


def quat_to_matrix(q) -> np.ndarray:
    """(..., 4) quaternions wxyz (normalised here) -> (..., 3, 3) rotation matrices."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def rotate(quat: np.ndarray, v) -> np.ndarray:
    """Vectors (F, 3): ``v`` (3,) or (F, 3) turned by the unit quaternions ``quat`` (F, 4) (w, x, y, z)."""
    quat = np.asarray(quat, float)
    w, u = quat[:, :1], quat[:, 1:]
    v = np.broadcast_to(np.asarray(v, float), u.shape)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)
