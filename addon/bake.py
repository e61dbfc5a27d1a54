"""Bake a simulated catch (``sim_core.result.EpisodeResult``) onto an armature as one take.

A take named ``Catch.NNN`` is:

- a new Action ``Catch.NNN`` on the armature: quaternion rotation keys on every simulated bone and
  location keys on the root bone (pelvis), one key per output frame, linear interpolation. Blender 4.4+
  writes through a slot's channelbag, 4.2/4.3 through ``action.fcurves``; keys are written in bulk with
  ``foreach_set``. The action carries ``catch_motion_result`` (JSON) and a fake user, so it survives when
  a later take replaces it on the armature;
- the ball ``Ball.Catch.NNN``: a sphere mesh parented to the armature, with its own location action;
- timeline markers ``Catch.NNN throw``, ``Catch.NNN <phase>`` at each phase change and ``Catch.NNN catch``.

Result frame 0 (the release) lands on scene frame ``frame_start``; the scene frame range is set to the
take. Positions in the result are in the catcher frame, which is the armature's local space.

Pose math, per frame and simulated body b with world (catcher frame) position p_b, orientation q_b and
rest orientation q0_b, and bone rest matrix R_b (``bone.matrix_local``, armature space):
    M_b = T(p_b) @ rot(q_b * q0_b^-1) @ rot(R_b)               (armature-space pose matrix, head at p_b)
    L_b = R_b^-1 @ R_parent @ M_parent^-1 @ M_b                 (the pose bone's local basis)
    L_b = R_b^-1 @ M_b                                          (bone without parent)
A parent that is not simulated is taken as following its own parent at rest.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import bmesh
import bpy
import numpy as np
from mathutils import Matrix

from ..sim_core.model import BODY_NAMES
from ..sim_core.result import PHASES
from ..sim_core.rotations import quat_to_matrix
from .scene_setup import fill_mesh, material

ROOT_BONE = BODY_NAMES[0]          # "pelvis": the bone with location keys
TAKE_PREFIX = "Catch"
RESULT_PROPERTY = "catch_motion_result"
_MANIFEST = Path(__file__).resolve().parent.parent / "blender_manifest.toml"
_SLOTTED = bpy.app.version >= (4, 4, 0)


def addon_version() -> str:
    """The extension's version from its manifest ("unknown" if it cannot be read)."""
    try:
        with open(_MANIFEST, "rb") as f:
            return str(tomllib.load(f)["version"])
    except (OSError, KeyError, tomllib.TOMLDecodeError):
        return "unknown"


@dataclass
class Take:
    """What ``bake_take`` made. Frames are scene frames."""

    name: str
    action: bpy.types.Action
    ball: bpy.types.Object
    ball_action: bpy.types.Action
    frame_start: int
    frame_end: int
    catch_frame: int | None
    markers: list = field(default_factory=list)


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


# ---- writing keys ---------------------------------------------------------------------------------

def _new_fcurves(action, obj):
    """(slot or None, new(data_path, index, group) -> FCurve): where ``obj``'s curves go in ``action``."""
    if _SLOTTED:
        from bpy_extras.anim_utils import action_ensure_channelbag_for_slot
        slot = action.slots.new(id_type='OBJECT', name=obj.name)
        fcurves = action_ensure_channelbag_for_slot(action, slot).fcurves
        return slot, lambda path, i, group: fcurves.new(path, index=i, group_name=group)
    fcurves = action.fcurves
    return None, lambda path, i, group: fcurves.new(path, index=i, action_group=group)


def write_action(action, obj, frames: np.ndarray, curves) -> None:
    """Key ``curves`` into ``action`` and assign it to ``obj``.

    curves: [(data_path, index, group, values)] keyed at ``frames`` (F,), values (F,); an entry may carry
    its own key frames as a fifth item, (data_path, index, group, values (K,), frames (K,)), for curves
    with fewer keys (reduced keys, constants). Keys are linear and written in bulk. ``obj`` gets the
    action (and its slot on Blender 4.4+).
    """
    slot, new_fcurve = _new_fcurves(action, obj)
    linear = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value
    for curve in curves:
        path, i, group, values = curve[:4]
        at = frames if len(curve) < 5 else curve[4]
        fc = new_fcurve(path, i, group)
        co = np.empty((len(at), 2), dtype=np.float32)
        co[:, 0] = at
        co[:, 1] = values
        fc.keyframe_points.add(len(at))
        fc.keyframe_points.foreach_set("co", co.ravel())
        fc.keyframe_points.foreach_set("interpolation", [linear] * len(at))
        fc.update()
    ad = obj.animation_data or obj.animation_data_create()
    ad.action = action
    if slot is not None:
        ad.action_slot = slot


def _bone_curves(channels) -> list:
    curves = []
    for name, (loc, quat) in channels.items():
        base = f'pose.bones["{bpy.utils.escape_identifier(name)}"]'
        if loc is not None:
            curves += [(f"{base}.location", k, name, loc[:, k]) for k in range(3)]
        curves += [(f"{base}.rotation_quaternion", k, name, quat[:, k]) for k in range(4)]
    return curves


# ---- the take -------------------------------------------------------------------------------------

def next_take_name() -> str:
    """``Catch.NNN`` one above the highest take number among the file's actions and ball objects."""
    pattern = re.compile(rf"(?:Ball\.)?{TAKE_PREFIX}\.(\d+)")
    names = [a.name for a in bpy.data.actions] + [o.name for o in bpy.data.objects]
    numbers = [int(m.group(1)) for n in names if (m := pattern.fullmatch(n))]
    return f"{TAKE_PREFIX}.{max(numbers, default=0) + 1:03d}"


def check_result(result) -> None:
    """ValueError if ``result`` cannot be baked (missing bodies, wrong shapes, non-finite values)."""
    missing = [n for n in BODY_NAMES if n not in result.body_names]
    if missing:
        raise ValueError(f"the result lacks the bodies {', '.join(missing)}")
    n = len(result.times)
    nb = len(result.body_names)
    if n < 1:
        raise ValueError("the result has no frames")
    shapes = {"body_pos": (n, nb, 3), "body_quat": (n, nb, 4), "rest_quat": (nb, 4), "ball_pos": (n, 3)}
    for key, shape in shapes.items():
        arr = np.asarray(getattr(result, key))
        if arr.shape != shape:
            raise ValueError(f"result.{key} has shape {arr.shape}, expected {shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"result.{key} has non-finite values")


def _ball_object(name: str, radius: float, armature) -> bpy.types.Object:
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=radius)
    fill_mesh(mesh, bm, material("Catch Ball", (0.85, 0.9, 0.2, 1.0)), smooth=True)
    ball = bpy.data.objects.new(name, mesh)
    ball.parent = armature            # positions are in the catcher frame = armature space
    ball["catch_motion_take"] = name.removeprefix("Ball.")
    collections = armature.users_collection or (bpy.context.scene.collection,)
    collections[0].objects.link(ball)
    return ball


def _phase_changes(result) -> list[tuple[int, str]]:
    """[(result frame, phase name)] where the phase differs from the previous frame."""
    phase = np.asarray(result.phase, dtype=int)
    return [(f, PHASES[phase[f]]) for f in range(1, len(phase)) if phase[f] != phase[f - 1]]


def catch_frame_index(result) -> int | None:
    """Result frame of the catch: the first output frame at or after the catch time (the ball is in the
    hand there; rounding to the nearest frame can land just before contact). None if not caught."""
    if result.catch_time is None:
        return None
    return min(int(math.ceil(result.catch_time * result.fps - 1e-6)), len(result.times) - 1)


def result_info(result, *, take: str, frame_start: int, catch_frame: int | None) -> dict:
    """The ``catch_motion_result`` object stored on the action."""
    return {
        "take": take,
        "outcome": result.outcome,
        "reason": result.reason,
        "strategy": result.strategy,
        "catch_frame": catch_frame,
        "catch_time": result.catch_time,
        "frame_start": frame_start,
        "fps": float(result.fps),
        "throw": result.throw,
        "seed": int(result.seed),
        "policy": result.policy,
        "version": addon_version(),
        "sim_version": result.version,
    }


def add_take_ball(name: str, result, armature, frames, *, parent_inverse=None):
    """(ball object, its action): the take's ball parented to ``armature``, keyed at ``frames`` from
    ``result.ball_pos`` (catcher frame). ``parent_inverse`` (4x4 Matrix) maps the catcher frame into the
    armature's space when the two differ (a retargeted rig); default identity."""
    radius = float(result.throw.get("ball", {}).get("radius", 0.033)) if result.throw else 0.033
    ball = _ball_object(f"Ball.{name}", radius, armature)
    if parent_inverse is not None:
        ball.matrix_parent_inverse = parent_inverse
    ball_action = bpy.data.actions.new(f"Ball.{name}")
    write_action(ball_action, ball, frames,
                 [("location", k, "Ball", np.asarray(result.ball_pos)[:, k]) for k in range(3)])
    return ball, ball_action


def add_take_markers(scene, name: str, result, frame_start: int, catch_frame) -> list[str]:
    """Timeline markers of the take (throw, phase changes, catch); returns their labels."""
    markers = [(frame_start, f"{name} throw")]
    markers += [(frame_start + f, f"{name} {phase}") for f, phase in _phase_changes(result)]
    if catch_frame is not None:
        markers.append((catch_frame, f"{name} catch"))
    for frame, label in markers:
        scene.timeline_markers.new(label, frame=int(frame))
    return [m[1] for m in markers]


def bake_take(armature, result, *, scene=None, frame_start: int | None = None, name: str | None = None) -> Take:
    """Bake ``result`` onto ``armature`` as a new take; returns the Take.

    armature: an armature with the BODY_NAMES bones (see ``scene_setup.check_armature``).
    result: an EpisodeResult whose fps matches the scene's (one key per scene frame).
    frame_start: scene frame of result frame 0 (default: ``scene.frame_start``).
    name: take name (default: the next free ``Catch.NNN``).
    Raises ValueError before creating anything if the result cannot be baked.
    """
    scene = scene or bpy.context.scene
    check_result(result)
    frame_start = scene.frame_start if frame_start is None else int(frame_start)
    name = name or next_take_name()
    channels = pose_channels(armature, result)         # all numbers first: nothing is created on failure
    n = len(result.times)
    frames = frame_start + np.arange(n, dtype=float)
    catch_index = catch_frame_index(result)
    catch_frame = None if catch_index is None else frame_start + catch_index

    for pb in armature.pose.bones:                     # unkeyed channels back to rest
        if pb.name in channels:
            pb.rotation_mode = 'QUATERNION'
            pb.location = (0.0, 0.0, 0.0)
            pb.scale = (1.0, 1.0, 1.0)

    previous = armature.animation_data.action if armature.animation_data else None
    if previous is not None:
        previous.use_fake_user = True
    action = bpy.data.actions.new(name)
    action.use_fake_user = True
    write_action(action, armature, frames, _bone_curves(channels))
    action[RESULT_PROPERTY] = json.dumps(result_info(result, take=name, frame_start=frame_start,
                                                     catch_frame=catch_frame))

    ball, ball_action = add_take_ball(name, result, armature, frames)
    markers = add_take_markers(scene, name, result, frame_start, catch_frame)

    scene.frame_start = frame_start
    scene.frame_end = frame_start + n - 1
    return Take(name=name, action=action, ball=ball, ball_action=ball_action, frame_start=frame_start,
                frame_end=frame_start + n - 1, catch_frame=catch_frame, markers=markers)
