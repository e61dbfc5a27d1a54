"""Bake a simulated catch (``sim_core.result.EpisodeResult``) onto the bundled catcher's armature as one
take (what a take is: ``keys``).

The take's action holds quaternion rotation keys on every simulated bone and location keys on the root
bone (pelvis), one key per output frame, linear interpolation. Positions in the result are in the catcher
frame, which is the armature's local space.

Pose math, per frame and simulated body b with world (catcher frame) position p_b, orientation q_b and
rest orientation q0_b, and bone rest matrix R_b (``bone.matrix_local``, armature space):
    M_b = T(p_b) @ rot(q_b * q0_b^-1) @ rot(R_b)               (armature-space pose matrix, head at p_b)
    L_b = R_b^-1 @ R_parent @ M_parent^-1 @ M_b                 (the pose bone's local basis)
    L_b = R_b^-1 @ M_b                                          (bone without parent)
A parent that is not simulated is taken as following its own parent at rest.
"""

from __future__ import annotations

import bpy
import numpy as np
from mathutils import Matrix

from ..sim_core.model import BODY_NAMES
from ..sim_core.rotations import quat_to_matrix
from . import keys
from .keys import Take

ROOT_BONE = BODY_NAMES[0]          # "pelvis": the bone with location keys


# ---- quaternion and matrix helpers (numpy, wxyz) --------------------------------------------------

def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """(F, 3, 3) rotation matrices -> (F, 4) unit quaternions wxyz (through mathutils)."""
    return np.array([Matrix(r.tolist()).to_quaternion()[:] for r in m], dtype=float)


def continuous(q: np.ndarray) -> np.ndarray:
    """(F, 4) quaternions with signs flipped so consecutive keys have a non-negative dot product."""
    q = q.copy()
    for f in range(1, len(q)):
        if np.dot(q[f], q[f - 1]) < 0.0:
            q[f] = -q[f]
    return q


def _to_np(m: Matrix) -> np.ndarray:
    return np.array([list(row) for row in m], dtype=float)


# ---- pose channels --------------------------------------------------------------------------------

def pose_channels(armature, result) -> dict[str, tuple[np.ndarray | None, np.ndarray]]:
    """Local pose of each simulated bone: name -> (location (F, 3) or None, rotation (F, 4) wxyz).

    Location is given for the root bone (pelvis) and any simulated bone without a parent; the others
    follow their parents. Rotations are continuous over frames.
    """
    bones = armature.data.bones
    rest = {b.name: _to_np(b.matrix_local) for b in bones}
    index = {n: i for i, n in enumerate(result.body_names)}
    mapped = [n for n in BODY_NAMES if n in index and n in bones]
    n_frames = len(result.times)

    pose = {}
    for name in mapped:
        i = index[name]
        rot = quat_to_matrix(result.body_quat[:, i]) @ quat_to_matrix(result.rest_quat[i]).T @ rest[name][:3, :3]
        m = np.zeros((n_frames, 4, 4))
        m[:, :3, :3] = rot
        m[:, :3, 3] = result.body_pos[:, i]
        m[:, 3, 3] = 1.0
        pose[name] = m

    def pose_of(bone) -> np.ndarray:
        """(F, 4, 4) armature-space pose of ``bone`` (simulated, or following its parent at rest)."""
        if bone.name in pose:
            return pose[bone.name]
        if bone.parent is None:
            return np.broadcast_to(rest[bone.name], (n_frames, 4, 4))
        return pose_of(bone.parent) @ np.linalg.inv(rest[bone.parent.name]) @ rest[bone.name]

    channels = {}
    for name in mapped:
        bone = bones[name]
        if bone.parent is None:
            local = np.linalg.inv(rest[name]) @ pose[name]
        else:
            parent = bone.parent
            local = np.linalg.inv(rest[name]) @ rest[parent.name] @ np.linalg.inv(pose_of(parent)) @ pose[name]
        loc = local[:, :3, 3].copy() if name == ROOT_BONE or bone.parent is None else None
        channels[name] = (loc, continuous(matrix_to_quat(local[:, :3, :3])))
    return channels


# ---- the take -------------------------------------------------------------------------------------

def _bone_curves(channels) -> list:
    curves = []
    for name, (loc, quat) in channels.items():
        base = f'pose.bones["{bpy.utils.escape_identifier(name)}"]'
        if loc is not None:
            curves += [(f"{base}.location", k, name, loc[:, k]) for k in range(3)]
        curves += [(f"{base}.rotation_quaternion", k, name, quat[:, k]) for k in range(4)]
    return curves


def bake_take(armature, result, *, scene=None, frame_start: int | None = None, name: str | None = None) -> Take:
    """Bake ``result`` onto ``armature`` as a new take; returns the Take.

    armature: an armature with the BODY_NAMES bones (see ``request.check_armature``).
    result: an EpisodeResult whose fps matches the scene's (one key per scene frame).
    frame_start: scene frame of result frame 0 (default: ``scene.frame_start``).
    name: take name (default: the next free ``Catch.NNN``).
    Raises ValueError before creating anything if the result cannot be baked.
    """
    scene = scene or bpy.context.scene
    plan = keys.plan_take(result, scene, frame_start=frame_start, name=name)
    channels = pose_channels(armature, result)         # all numbers first: nothing is created on failure
    for pb in armature.pose.bones:                     # unkeyed channels back to rest
        if pb.name in channels:
            pb.rotation_mode = 'QUATERNION'
            pb.location = (0.0, 0.0, 0.0)
            pb.scale = (1.0, 1.0, 1.0)
    keys.keep_previous_action(armature)
    action = keys.new_take_action(plan, armature, _bone_curves(channels))
    return keys.finish_take(scene, armature, result, plan, action, keys.result_info(result, plan))
