"""Reference mocap in the Blender scene: import, placement, sampling, metric keys and CSV.

The operators in ``ui.py`` are thin layers over these functions (as ``io_anim_bvh`` is over ``load``).
Every check happens before the scene is touched: a BVH that is truncated, has no frames or lacks the
mapped joints raises ``BvhError`` and nothing is created.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import bpy
import numpy as np
from mathutils import Matrix

from ...sim_core import mocap_fit
from .cli import mocap_realism
from ..keys import RESULT_PROPERTY, TAKE_PROPERTY, action_fcurves, object_fcurves, set_keys, write_action
from ..scene_setup import fill_mesh, material
from . import bonemap, bvh, metrics

MOCAP_PROPERTY = "catch_motion_mocap"        # JSON on the imported armature: source, map, scale, catch
COMPARE_PROPERTY = "catch_motion_compare"    # JSON summary of the last comparison, on the same object
METRIC_PREFIX = "cm_"                        # animated custom properties: cm_mpjpe_cm, cm_err_hand.L_cm, ...


# ---- reading the scene -------------------------------------------------------------------------------

def take_info(obj) -> dict | None:
    """The ``catch_motion_result`` dict of an armature's current action, or None if it is not a take."""
    ad = getattr(obj, "animation_data", None)
    action = ad.action if ad else None
    if obj is None or obj.type != 'ARMATURE' or action is None or RESULT_PROPERTY not in action:
        return None
    try:
        return json.loads(action[RESULT_PROPERTY])
    except (TypeError, ValueError):
        return None


def find_take(scene) -> bpy.types.Object | None:
    """The first armature in ``scene`` whose action is a baked take (newest take name wins)."""
    takes = [o for o in scene.objects if take_info(o) is not None]
    return max(takes, key=lambda o: take_info(o).get("take", ""), default=None)


def take_frames(obj) -> tuple[int, int]:
    """(first, last) scene frame of a take armature's action."""
    info = take_info(obj)
    lo, hi = obj.animation_data.action.frame_range
    return int(info.get("frame_start", round(lo))), int(round(hi))


def sample_heads(scene, obj, bones, frames) -> np.ndarray:
    """World positions (F, J, 3) m of the heads of pose bones ``bones`` of ``obj`` at scene ``frames``
    (floats allowed). The current frame is restored afterwards."""
    current, sub = scene.frame_current, scene.frame_subframe
    out = np.empty((len(frames), len(bones), 3))
    pbs = [obj.pose.bones[b] for b in bones]
    try:
        for i, f in enumerate(frames):
            whole = math.floor(f)
            scene.frame_set(int(whole), subframe=float(f - whole))
            mw = np.array(obj.matrix_world)
            heads = np.array([pb.head for pb in pbs])
            out[i] = heads @ mw[:3, :3].T + mw[:3, 3]
    finally:
        scene.frame_set(current, subframe=sub)
    return out


def fps(scene) -> float:
    return scene.render.fps / scene.render.fps_base


# ---- import ------------------------------------------------------------------------------------------

def axis_matrix(axis_forward: str, axis_up: str) -> np.ndarray:
    """3x3 conversion from a file's (forward, up) axes to Blender's, as the BVH importer uses it."""
    from bpy_extras.io_utils import axis_conversion
    if axis_forward[-1] == axis_up[-1]:
        raise ValueError(f"forward axis {axis_forward} and up axis {axis_up} must differ")
    return np.array(axis_conversion(from_forward=axis_forward, from_up=axis_up).to_3x3())


def units_scale(units: str, clip: bvh.BvhClip, bone_map: bonemap.BoneMap, custom: float = 1.0) -> float:
    """Metres per file unit: a preset name (CMU, METRES, ...), CUSTOM (``custom``) or AUTO (by size)."""
    if units == "CUSTOM":
        if not (math.isfinite(custom) and custom > 0):
            raise ValueError(f"custom scale {custom!r} must be a positive number")
        return float(custom)
    from .cli import guess_scale
    return guess_scale(units, clip, bone_map)


def check_mocap(filepath, bone_map: bonemap.BoneMap) -> bvh.BvhClip:
    """Parse and check ``filepath`` against ``bone_map`` without touching the scene (BvhError if bad)."""
    clip = bvh.parse_bvh(filepath)
    clip.require(bone_map.sources())
    return clip


def mocap_event(pos, times, ball_csv: str | None):
    """The mocap catch: the ball track's labelled contact, else detected from the hands."""
    if ball_csv:
        track = mocap_fit.read_ball_csv(ball_csv)
        return metrics.catch_from_ball(pos, times, track.contact_time, track.pos[track.contact_index])
    return metrics.detect_catch(pos, times)


def take_event_in_scene(scene, take, pos, frames) -> metrics.CatchEvent:
    """The take's catch from its ``catch_motion_result`` (catch frame, strategy), else from the hands."""
    info = take_info(take) or {}
    times = (np.asarray(frames, dtype=float) - frames[0]) / fps(scene)
    if info.get("catch_frame") is not None:
        k = int(np.argmin(np.abs(np.asarray(frames) - info["catch_frame"])))
        return metrics.CatchEvent(float(times[k]), k, metrics.hands_for_strategy(info.get("strategy", "")), "take")
    return metrics.detect_catch(pos, times)


def import_mocap(context, filepath, *, bone_map: bonemap.BoneMap, units: str = "AUTO", custom_scale: float = 1.0,
                 axis_forward: str = "-Z", axis_up: str = "Y", placement: str = "BESIDE", offset: float = 1.5,
                 take=None, ball_csv: str | None = None, report=print) -> bpy.types.Object:
    """Import ``filepath`` with Blender's BVH importer and place it by the take.

    bone_map: rig bone -> BVH joint. units: "AUTO", "CMU" (x0.056444), "METRES", "CENTIMETRES", "INCHES"
    or "CUSTOM" (custom_scale metres per unit). axis_forward / axis_up: the file's axes ("-Z", "Y" for
    BVH). placement: "BESIDE" (the take's catch pose ``offset`` m to its right) or "GHOST" (over the take,
    drawn as wire in front). take: a baked take armature (default: the newest in the scene); without one
    the mocap stands at the origin facing -Y at the catch. ball_csv: the clip's ball track (labelled
    catch). Time: the mocap's catch is moved onto the take's catch frame.
    Raises BvhError / ValueError before changing the scene.
    """
    scene = context.scene
    if placement not in ("BESIDE", "GHOST"):
        raise ValueError(f"placement {placement!r} must be BESIDE or GHOST")
    clip = check_mocap(filepath, bone_map)
    scale = units_scale(units, clip, bone_map, custom_scale)
    axes = axis_matrix(axis_forward, axis_up)
    mpos = clip.positions(bone_map.sources(), scale=scale, axes=axes)
    mev = mocap_event(mpos, clip.times, ball_csv)
    take = take if take is not None else find_take(scene)
    rate = fps(scene)
    if take is not None:
        first, last = take_frames(take)
        frames = np.arange(first, last + 1)
        tpos = sample_heads(scene, take, metrics.BODY_NAMES, frames)
        tev = take_event_in_scene(scene, take, tpos, frames)
        target_pose, take_catch_frame = tpos[tev.frame], first + tev.frame
    else:
        target_pose, take_catch_frame = None, scene.frame_start + round(mev.time * rate)
    placement_matrix = _placement(mpos[mev.frame], target_pose, placement, offset)

    # --- the scene changes from here on ---
    names_before = set(bpy.data.objects.keys())
    result = bpy.ops.import_anim.bvh(filepath=str(filepath), global_scale=scale, axis_forward=axis_forward,
                                     axis_up=axis_up, rotate_mode='NATIVE', frame_start=1, use_fps_scale=True,
                                     update_scene_fps=False, update_scene_duration=False)
    new = [bpy.data.objects[n] for n in set(bpy.data.objects.keys()) - names_before]
    arm = next((o for o in new if o.type == 'ARMATURE'), None)
    if 'FINISHED' not in result or arm is None:
        raise RuntimeError(f"Blender's BVH importer did not import {filepath}")
    # BVH frame 0 is scene frame 1 after import; put the mocap catch on the take's catch frame.
    shift = take_catch_frame - (1.0 + mev.time * rate)
    shift_action(arm.animation_data.action, shift)
    arm.matrix_world = placement_matrix
    arm.name = f"Mocap.{Path(filepath).stem}"
    if placement == "GHOST":
        arm.data.display_type = 'WIRE'
        arm.show_in_front = True
    arm[MOCAP_PROPERTY] = json.dumps({
        "source": str(Path(filepath).resolve()), "bone_map": {"name": bone_map.name, "bones": bone_map.bones},
        "scale": scale, "axis_forward": axis_forward, "axis_up": axis_up, "fps": clip.fps,
        "frames": clip.n_frames, "catch_time": mev.time, "catch_method": mev.method,
        "catch_frame": take_catch_frame, "frame_shift": shift, "ball_csv": str(ball_csv or ""),
        "placement": placement, "take": take.name if take is not None else ""})
    report({'INFO'}, f"imported {Path(filepath).name}: {clip.n_frames} frames, catch at {mev.time:.3f} s "
                     f"({mev.method}) on frame {take_catch_frame}")
    return arm


def _placement(mocap_pose: np.ndarray, take_pose, placement: str, offset: float) -> Matrix:
    """Object matrix putting the mocap pose at its catch (15, 3) onto the take's catch pose (or the origin
    facing -Y), shifted ``offset`` m to the take's right for BESIDE."""
    if take_pose is None:
        rot = -math.pi / 2 - metrics.heading(mocap_pose)
        target = np.zeros(3)
        facing = -math.pi / 2
    else:
        rot = metrics.heading(take_pose) - metrics.heading(mocap_pose)
        target = np.array([take_pose[0, 0], take_pose[0, 1], 0.0])
        facing = metrics.heading(take_pose)
    if placement == "BESIDE":
        right = np.array([math.sin(facing), -math.cos(facing), 0.0])   # forward rotated by -90 degrees
        target = target + offset * right
    root = np.array([mocap_pose[0, 0], mocap_pose[0, 1], 0.0])
    return (Matrix.Translation(target) @ Matrix.Rotation(rot, 4, 'Z') @ Matrix.Translation(-root))


def add_stick_figure(arm, *, bones=None, radius: float = 0.025, color=(0.35, 0.55, 0.85, 1.0)) -> bpy.types.Object:
    """A mesh of capsules along the bones of ``arm`` (all bones, or ``bones``), deformed by it, so the mocap
    shows in renders (armatures do not render). Returns the mesh object, a child of ``arm``."""
    import bmesh
    from mathutils import Vector
    name = f"{arm.name} Figure"
    mesh = bpy.data.meshes.new(name)
    obj = bpy.data.objects.new(name, mesh)
    bm = bmesh.new()
    deform = bm.verts.layers.deform.verify()
    chosen = [b for b in arm.data.bones if bones is None or b.name in bones]
    for i, b in enumerate(chosen):
        obj.vertex_groups.new(name=b.name)
        head, tail = b.head_local, b.tail_local
        length = (tail - head).length
        if length < 1e-3:
            continue
        rot = Vector((0, 0, 1)).rotation_difference((tail - head).normalized()).to_matrix().to_4x4()
        mid = Matrix.Translation((head + tail) / 2)
        verts = bmesh.ops.create_cone(bm, cap_ends=True, segments=10, radius1=radius, radius2=radius,
                                      depth=length, matrix=mid @ rot)["verts"]
        verts += bmesh.ops.create_uvsphere(bm, u_segments=10, v_segments=6, radius=radius * 1.2,
                                           matrix=Matrix.Translation(head))["verts"]
        for v in verts:
            v[deform][i] = 1.0
    fill_mesh(mesh, bm, material("Catch Mocap", color))
    obj.parent = arm
    mod = obj.modifiers.new("Armature", 'ARMATURE')
    mod.object = arm
    for coll in arm.users_collection:
        coll.objects.link(obj)
    return obj


def add_ball_track(context, arm, ball_csv, *, radius: float = 0.12) -> bpy.types.Object:
    """The tracked ball of the clip as an animated sphere ``Ball.<mocap name>``, a child of the mocap
    armature ``arm`` (whose space is the clip's Z-up frame), on the mocap's scene frames."""
    import bmesh
    info = mocap_info(arm)
    track = mocap_fit.read_ball_csv(ball_csv)
    name = f"Ball.{arm.name}"
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=radius)
    fill_mesh(mesh, bm, material("Catch Mocap Ball", (0.9, 0.45, 0.1, 1.0)))
    ball = bpy.data.objects.new(name, mesh)
    ball.parent = arm
    ball[TAKE_PROPERTY] = arm.name
    for coll in arm.users_collection:
        coll.objects.link(ball)
    frames = 1.0 + info["frame_shift"] + track.times * fps(context.scene)
    write_action(bpy.data.actions.new(name), ball, frames,
                 [("location", i, "Ball", track.pos[:, i]) for i in range(3)], linear=False)
    return ball


# ---- action helpers ----------------------------------------------------------------------------------

def shift_action(action, frames: float) -> None:
    """Move every key of ``action`` by ``frames`` (float) scene frames."""
    if abs(frames) < 1e-9:
        return
    for fc in action_fcurves(action):
        n = len(fc.keyframe_points)
        for attr in ("co", "handle_left", "handle_right"):
            a = np.empty(2 * n, dtype=np.float32)
            fc.keyframe_points.foreach_get(attr, a)
            a[0::2] += frames
            fc.keyframe_points.foreach_set(attr, a)
        fc.update()


def write_metric_keys(obj, frames, columns: dict, group: str = "Mocap metrics") -> list:
    """Key custom properties ``obj[name]`` = values at scene ``frames`` (F,) for each name -> (F,) array in
    ``columns`` (NaN frames are not keyed). Old curves of the same names are replaced. Returns the names."""
    fcurves, new = object_fcurves(obj)
    frames = np.asarray(frames, dtype=float)
    for name, values in columns.items():
        values = np.asarray(values, dtype=float)
        ok = np.isfinite(values)
        obj[name] = float(values[ok][0]) if ok.any() else 0.0
        path = f'["{bpy.utils.escape_identifier(name)}"]'
        old = fcurves.find(path)
        if old is not None:
            fcurves.remove(old)
        if not ok.any():
            continue
        set_keys(new(path, group), frames[ok], values[ok])
    obj.update_tag()   # new ID properties reach the evaluated copy only after a tag; then animation drives them
    return list(columns)


# ---- comparison --------------------------------------------------------------------------------------

def mocap_info(obj) -> dict:
    """The ``catch_motion_mocap`` dict of an imported mocap armature; ValueError if it is not one."""
    if obj is None or obj.type != 'ARMATURE' or MOCAP_PROPERTY not in obj:
        raise ValueError("choose a mocap armature imported with Catch Motion's Import Mocap")
    return json.loads(obj[MOCAP_PROPERTY])


def compare_in_scene(context, mocap_obj, take=None, *, scale_by_height: bool = False):
    """Compare ``take`` (default: the newest take) with the imported ``mocap_obj`` as they are in the
    scene; key the per-frame metrics on ``mocap_obj`` and store the summary. Returns (Comparison, frames)."""
    scene = context.scene
    info = mocap_info(mocap_obj)
    take = take if take is not None else find_take(scene)
    if take is None or take_info(take) is None:
        raise ValueError("no baked take in the scene: generate a catch first, or pick the take armature")
    bones = [info["bone_map"]["bones"][b] for b in metrics.BODY_NAMES]
    missing = [b for b in bones if b not in mocap_obj.pose.bones]
    if missing:
        raise ValueError(f"the mocap armature lacks the mapped bones {', '.join(missing)}")
    rate = fps(scene)
    first, last = take_frames(take)
    frames = np.arange(first, last + 1)
    tpos = sample_heads(scene, take, metrics.BODY_NAMES, frames)
    ttimes = (frames - first) / rate
    tev = take_event_in_scene(scene, take, tpos, frames)
    # the mocap at its own frame rate, on the scene clock after its shift
    mframes = 1.0 + info["frame_shift"] + np.arange(info["frames"]) * rate / info["fps"]
    mpos = sample_heads(scene, mocap_obj, bones, mframes)
    mtimes = np.arange(info["frames"]) / info["fps"]
    ball_csv = info.get("ball_csv") or None
    mev = mocap_event(mpos, mtimes, ball_csv)
    # with a ball track the take is taken to reproduce its throw: take t = 0 is the fitted release time
    offset = mocap_fit.fit_throw(mocap_fit.read_ball_csv(ball_csv)).release_time if ball_csv else 0.0
    cmp = metrics.compare(tpos, ttimes, tev, mpos, mtimes, mev, scale_by_height=scale_by_height,
                          take_time_offset=offset)
    columns = metrics.per_frame_columns(cmp)
    write_metric_keys(mocap_obj, frames, {METRIC_PREFIX + k: v for k, v in columns.items()
                                          if k not in ("frame", "time_s")})
    summary = cmp.summary()
    summary.update({"take": take.name, "mocap": mocap_obj.name, "first_frame": int(first)})
    summary["realism"] = {"sim": take_info(take).get("realism"),                 # measured when it was baked
                          "mocap": mocap_realism(mpos, mtimes, mev.time, ball_csv)}
    mocap_obj[COMPARE_PROPERTY] = json.dumps(summary)
    return cmp, frames
