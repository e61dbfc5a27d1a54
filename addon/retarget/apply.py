"""Bake a simulated catch onto a foreign armature (Rigify, Mixamo, a custom rig) as a new take.

The rig's *catcher frame* (where the simulation runs, see ``catcher_frame``): origin on the rig's floor
between its hips, Z up (world), +X towards the rig's left side, so the rig faces -Y; unit scale (or the
scale of a Height the animator gave the rig, see ``catcher_frame``). The throw is read in that frame and
the ball is drawn in it, so neither the rig's object transform (a Mixamo import's 90 degree turn and 0.01
scale, say) nor its bone rolls matter.

``bake_retargeted_take`` computes the bone poses with ``solve.retarget`` (plain numpy), turns them into
each mapped pose bone's local rotation with Blender's own evaluation of the rig, one body level at a time
(so bones whose parents are driven by constraints, as Rigify's FK controls are, come out right), and writes
one new Action with ``keys.write_action``. Unmapped bones get no keys. The previous action is kept (fake
user); bone rest poses and rolls are not touched.
"""

from __future__ import annotations

import functools
import math

import bpy
import numpy as np
from mathutils import Euler, Matrix, Quaternion, Vector

from ...sim_core.model import BODY_NAMES, PARENT, load_model, skeleton
from .. import bake, keys
from . import measure, solve

LEFT = ("upper_arm.L", "thigh.L")
RIGHT = ("upper_arm.R", "thigh.R")
RETARGET_PROPERTY = "catch_motion_retarget"
JOINT_ERROR_WARNING = 0.05   # m: a bone head farther than this from where it should be -> the preset is wrong


def _levels() -> list:
    depth = {}
    for name in BODY_NAMES:
        depth[name] = 0 if PARENT[name] is None else depth[PARENT[name]] + 1
    return [tuple(n for n in BODY_NAMES if depth[n] == d) for d in range(max(depth.values()) + 1)]


LEVELS = _levels()


@functools.lru_cache(maxsize=8)
def source_tails(body=None) -> np.ndarray:
    """(15, 3) tails of the simulated body's bones at rest (for hand, foot and head directions and the
    hand length); ``body``: its BodySpec, None for the bundled catcher."""
    model = load_model() if body is None else load_model(body=body)
    return np.array([b["tail"] for b in skeleton(model)], dtype=float)


def _np(m) -> np.ndarray:
    return np.array([list(r) for r in m], dtype=float)


def _rotation(m: Matrix) -> Matrix:
    """The rotation of a 4x4 or 3x3 matrix with (uniform or not) scale removed."""
    return m.to_3x3().normalized()


def _axes(armature, bones: dict) -> Matrix:
    """3x3 world rotation of the rig's catcher frame: +X from its right hips and shoulders to the left
    ones seen from above, Z world up (the rig faces -Y); ValueError for a non-uniform scale or a rig
    whose sides cannot be told apart."""
    mw = armature.matrix_world
    sx, sy, sz = mw.to_scale()
    if max(abs(sx), abs(sy), abs(sz)) > 1.001 * min(abs(sx), abs(sy), abs(sz)):
        raise ValueError(f"armature '{armature.name}' has a non-uniform scale ({sx:.3g}, {sy:.3g}, {sz:.3g}); "
                         "apply the scale (Ctrl A) or make it uniform before baking a catch onto it")
    data = armature.data.bones
    head = {b: mw @ data[bones[b]].head_local for b in LEFT + RIGHT}
    side = sum((head[b] for b in LEFT), Vector()) - sum((head[b] for b in RIGHT), Vector())
    x = Vector((side.x, side.y, 0.0))
    if x.length < 1e-6:
        raise ValueError(f"cannot tell the left from the right side of '{armature.name}': its left and right "
                         "hips and shoulders are at the same place seen from above")
    x.normalize()
    z = Vector((0.0, 0.0, 1.0))
    return Matrix((x, z.cross(x), z)).transposed()


def catcher_frame(armature, bones: dict, *, floor: float | None = None, scale: float = 1.0) -> Matrix:
    """World matrix of the rig's catcher frame (rigid; uniform ``scale``, world metres per simulated
    metre, 1 unless the animator gave the rig another height than it measures); ``bones``: body -> rig
    bone name.

    From the rest pose and the object transform, then moved with the pelvis bone's parent as posed now
    (call after a depsgraph update). ``floor``: world z of the floor at rest (the rig's sole, see
    ``rig_points``, when the simulated body is the rig's own); default: where the bundled catcher's
    ankle height, scaled by the leg-length ratio, puts it below the rig's ankles."""
    mw = armature.matrix_world
    rot = _axes(armature, bones)
    head = {b: mw @ armature.data.bones[n].head_local for b, n in bones.items()}
    hips = (head["thigh.L"] + head["thigh.R"]) / 2.0
    if floor is None:
        ankle_height = (head["foot.L"].z + head["foot.R"].z) / 2.0
        src_heads = np.array([b["head"] for b in skeleton(load_model())])
        tgt_heads = np.array([list(head[b]) for b in BODY_NAMES])
        leg_ratio = solve.leg_length(tgt_heads) / solve.leg_length(src_heads)
        src_ankle = float(np.mean([src_heads[solve.INDEX[f], 2] for f in ("foot.L", "foot.R")]))
        floor = ankle_height - leg_ratio * src_ankle
    m = rot.to_4x4()
    m.translation = (hips.x, hips.y, floor)
    return _placed_by_root_parent(armature, bones, m) @ Matrix.Diagonal((scale, scale, scale, 1.0))


def _bones_at(armature, name: str, *, deform: bool = False) -> list:
    """The bones that start where bone ``name`` starts (within 0.1 mm), it included, and all their
    children: the whole hand at a wrist, the foot with its toes and heel at an ankle. ``deform``: only
    the deform bones among them when there are any (a rig's finger controls stick out past the
    fingertips)."""
    data = armature.data.bones
    unit = float(np.linalg.norm(_np(armature.matrix_world)[:3, 0]))          # m per armature unit
    at = data[name].head_local
    found = {}
    for bone in data:
        if (bone.head_local - at).length * unit < 1e-4:
            for b in [bone, *bone.children_recursive]:
                found[b.name] = b
    bones = list(found.values())
    deforming = [b for b in bones if b.use_deform]
    return deforming if deform and deforming else bones


def rig_points(armature, bones: dict) -> measure.RigPoints:
    """The points ``measure.measure`` reads, from the rig's rest pose: world positions (m) turned into the
    catcher frame's axes (``_axes``), so their z is the world's. Head and hands: their deform bones
    (``_bones_at``); feet: all their bones, so a foot-roll rig's heel pivot marks the sole."""
    mw = armature.matrix_world
    to_axes = _axes(armature, bones).transposed().to_4x4() @ mw

    def points(name: str, deform: bool = True) -> np.ndarray:
        return np.array([list(to_axes @ p) for b in _bones_at(armature, name, deform=deform)
                         for p in (b.head_local, b.tail_local)])

    data = armature.data.bones
    return measure.RigPoints(
        joints={b: np.array(list(to_axes @ data[n].head_local)) for b, n in bones.items()}, bones=dict(bones),
        head=points(bones["head"]), hands={s: points(bones[f"hand.{s}"]) for s in measure.SIDES},
        feet={s: points(bones[f"foot.{s}"], deform=False) for s in measure.SIDES})


def _placed_by_root_parent(armature, bones: dict, frame: Matrix) -> Matrix:
    """``frame`` moved with the pelvis bone's parent as it is posed now (turns about Z and translation
    only): a rig placed with a root control (Rigify's ``root``) catches where it stands."""
    bone = armature.data.bones[bones["pelvis"]]
    if bone.parent is None:
        return frame
    parent = armature.pose.bones[bone.parent.name]
    mw = armature.matrix_world
    delta = mw @ parent.matrix @ bone.parent.matrix_local.inverted() @ mw.inverted()   # world
    origin = delta @ frame.translation
    x = delta.to_3x3() @ frame.col[0].to_3d()
    x = Vector((x.x, x.y, 0.0))
    if x.length < 1e-6:
        return frame
    x.normalize()
    z = Vector((0.0, 0.0, 1.0))
    m = Matrix.Identity(4)
    m.col[0][:3], m.col[1][:3], m.col[2][:3] = x, z.cross(x), z
    m.translation = origin
    return m


def rig_rest(armature, bones: dict, frame: Matrix, *, posed: bool = False) -> solve.RigRest:
    """The mapped bones' rest matrices and tails in the catcher frame ``frame`` (world matrix).

    posed: also read the bones' current (evaluated) pose matrices as ``RigRest.pose``; call it with the
    mapped bones' own channels at rest (``bake_retargeted_take`` does)."""
    to_frame = frame.inverted() @ armature.matrix_world
    rot = _rotation(to_frame)
    mats, tails, pose = [], [], []
    for body in BODY_NAMES:
        bone = armature.data.bones[bones[body]]
        m = (rot @ _rotation(bone.matrix_local)).to_4x4()
        m.translation = to_frame @ bone.head_local
        mats.append(_np(m))
        tails.append(list(to_frame @ bone.tail_local))
        if posed:
            pm = armature.pose.bones[bone.name].matrix
            p = (rot @ _rotation(pm)).to_4x4()
            p.translation = to_frame @ pm.translation
            pose.append(_np(p))
    return solve.RigRest(matrices=np.array(mats), tails=np.array(tails),
                         pose=np.array(pose) if posed else None)


def _rotation_mode(pb) -> str:
    return 'QUATERNION' if pb.rotation_mode == 'AXIS_ANGLE' else pb.rotation_mode


def solve_local_poses(armature, bones: dict, poses: solve.Retargeted, frame: Matrix, *, context=None,
                      errors: dict | None = None) -> dict:
    """Local channels of the mapped pose bones: body -> (location (F, 3) or None, rotation (F, 4) wxyz).

    Each frame sets the bones level by level (pelvis; torso and thighs; ...) from their wanted armature
    space rotation and lets Blender evaluate the rig between levels, so a bone's parent is wherever the
    rig (constraints included) puts it. Only the root gets a location. ``errors``, if given, receives
    body -> largest distance (m) between where the rig put the bone's head and where the retargeting
    wanted it: large values mean the preset does not fit the rig (a bone that does not follow its body's
    parent, say).
    """
    context = context or bpy.context
    to_arm = armature.matrix_world.inverted() @ frame
    rot_arm = _np(_rotation(to_arm))
    rotations = np.einsum("ij,fbjk->fbik", rot_arm, poses.rotations)
    root = np.array([list(to_arm @ Vector(p)) for p in poses.heads[:, 0]])
    wanted = poses.heads @ _np(to_arm)[:3, :3].T + _np(to_arm)[:3, 3]       # (F, 15, 3) armature space
    unit = float(np.linalg.norm(_np(armature.matrix_world)[:3, 0]))          # m per armature unit
    worst = {b: 0.0 for b in BODY_NAMES}
    pbs = {b: armature.pose.bones[bones[b]] for b in BODY_NAMES}
    n = len(rotations)
    quat = {b: np.empty((n, 4)) for b in BODY_NAMES}
    loc = np.empty((n, 3))
    for f in range(n):
        for level in LEVELS:
            for body in level:
                pb = pbs[body]
                i = solve.INDEX[body]
                m = Matrix(rotations[f, i].tolist()).to_4x4()
                m.translation = root[f] if body == "pelvis" else pb.matrix.translation
                local = armature.convert_space(pose_bone=pb, matrix=m, from_space='POSE', to_space='LOCAL')
                q = local.to_quaternion()
                pb.rotation_quaternion = q
                if pb.rotation_mode not in ('QUATERNION', 'AXIS_ANGLE'):
                    pb.rotation_euler = q.to_euler(pb.rotation_mode)
                if body == "pelvis":
                    pb.location = local.translation
                    loc[f] = local.translation
                quat[body][f] = q[:]
            context.view_layer.update()
        for body in BODY_NAMES:
            d = (pbs[body].matrix.translation - Vector(wanted[f, solve.INDEX[body]])).length * unit
            worst[body] = max(worst[body], d)
    if errors is not None:
        errors.update(worst)
    return {b: (loc if b == "pelvis" else None, bake.continuous(quat[b])) for b in BODY_NAMES}


def _euler_keys(quats: np.ndarray, mode: str) -> np.ndarray:
    out = np.empty((len(quats), 3))
    prev = None
    for f, q in enumerate(quats):
        e = Quaternion(q).to_euler(mode) if prev is None else Quaternion(q).to_euler(mode, prev)
        out[f] = e[:]
        prev = Euler(e, mode)
    return out


def channel_curves(armature, bones: dict, channels: dict, frames: np.ndarray, *, tolerance: float = 0.0,
                   properties: dict | None = None) -> list:
    """The F-curves of a take for ``keys.write_action``: rotation (quaternion, or Euler in the bone's own
    mode) of every mapped bone, location of the root, constant keys of the preset's properties. With
    ``tolerance`` > 0 each bone keeps only the frames that ``solve.reduce_keys`` needs (quaternion
    components and metres; radians for Euler)."""
    curves = []
    unit = float(np.linalg.norm(_np(armature.matrix_world)[:3, 0]))          # m per armature unit
    for body in BODY_NAMES:
        name = bones[body]
        pb = armature.pose.bones[name]
        base = f'pose.bones["{bpy.utils.escape_identifier(name)}"]'
        loc, quat = channels[body]
        mode = _rotation_mode(pb)
        if mode == 'QUATERNION':
            rot_path, rot = "rotation_quaternion", quat
        else:
            rot_path, rot = "rotation_euler", _euler_keys(quat, mode)
        columns = [rot] + ([loc * unit] if loc is not None else [])         # root location in metres
        keep = solve.reduce_keys(np.hstack(columns), tolerance) if tolerance > 0 else np.arange(len(frames))
        if loc is not None:
            curves += [(f"{base}.location", k, name, loc[keep, k], frames[keep]) for k in range(3)]
        curves += [(f"{base}.{rot_path}", k, name, rot[keep, k], frames[keep]) for k in range(rot.shape[1])]
    for bone, props in (properties or {}).items():
        if bone not in armature.pose.bones:
            continue
        for prop, value in props.items():
            path = f'pose.bones["{bpy.utils.escape_identifier(bone)}"]["{bpy.utils.escape_identifier(prop)}"]'
            curves.append((path, 0, bone, np.array([float(value)]), frames[:1]))
    return curves


def bake_retargeted_take(armature, result, bones: dict, *, preset_key: str = "", properties: dict | None = None,
                         scene=None, context=None, frame: Matrix | None = None, frame_start: int | None = None,
                         name: str | None = None, options: solve.RetargetOptions = solve.RetargetOptions(),
                         key_tolerance: float = 0.0, body=None) -> keys.Take:
    """Bake ``result`` onto the foreign ``armature`` as a new take (action, ball, markers); returns the Take.

    bones: body -> bone name of the rig (all 15, see ``presets.match``); properties: the preset's
    ``{pose_bone: {property: value}}`` keyed as constants; frame: the catcher frame the result was
    simulated in (default ``catcher_frame``); key_tolerance: drop keys that linear interpolation
    reproduces within this (quaternion units / metres; 0 keeps one key per frame).
    Raises ValueError before creating anything if the result or the map cannot be used.
    """
    context = context or bpy.context
    scene = scene or context.scene
    plan = keys.plan_take(result, scene, frame_start=frame_start, name=name)
    missing = [f"{bones.get(b)} ({b})" for b in BODY_NAMES if bones.get(b) not in armature.data.bones]
    if missing:
        raise ValueError(f"armature '{armature.name}' lacks the bones {', '.join(missing)}")
    if not (math.isfinite(key_tolerance) and key_tolerance >= 0):
        raise ValueError(f"key tolerance {key_tolerance!r} must be 0 or more")
    frame = frame if frame is not None else catcher_frame(armature, bones)
    poses, channels, errors = _solve_on_rest(armature, result, bones, frame, properties or {}, context, options,
                                             body)
    action = keys.new_take_action(plan, armature, channel_curves(armature, bones, channels, plan.frames,
                                                                 tolerance=key_tolerance, properties=properties))
    action[RETARGET_PROPERTY] = preset_key
    info = keys.result_info(result, plan, body)
    info["retarget"] = {"preset": preset_key, "bones": dict(bones), "root_scale": round(poses.scale, 4),
                        "hand_to_ball": list(poses.ik_sides), "key_tolerance": key_tolerance,
                        "proportions": poses.proportions, "max_lean_deg": round(math.degrees(poses.max_lean), 2),
                        "max_joint_error": round(max(errors.values()), 4),
                        "worst_bone": bones[max(errors, key=errors.get)]}
    return keys.finish_take(scene, armature, result, plan, action, info,
                            parent_inverse=armature.matrix_world.inverted() @ frame)


def _rest_mapped_channels(armature, bones: dict, properties: dict) -> dict:
    """Set the preset's ``properties`` ({pose bone: {property: value}}) and the mapped bones' channels to
    rest (unmapped bones keep their pose); returns the properties' old values to restore afterwards."""
    saved = {}
    for bone, props in properties.items():
        pb = armature.pose.bones.get(bone)
        for prop, value in (props.items() if pb is not None else ()):
            saved[(bone, prop)] = pb.get(prop)
            pb[prop] = type(pb[prop])(value) if prop in pb else value
    for body in BODY_NAMES:
        pb = armature.pose.bones[bones[body]]
        pb.location = (0.0, 0.0, 0.0)
        pb.scale = (1.0, 1.0, 1.0)
        if pb.rotation_mode == 'AXIS_ANGLE':
            pb.rotation_mode = 'QUATERNION'
        pb.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
        pb.rotation_euler = (0.0, 0.0, 0.0)
    return saved


def _solve_on_rest(armature, result, bones: dict, frame: Matrix, properties: dict, context, options, body):
    """(solve.Retargeted, local channels, body -> joint error m) of ``result`` on the rig, solved with the
    previous take unassigned (it must not drive the bones meanwhile) and the mapped channels at rest. On an
    error the rig is left on its previous take."""
    previous, previous_slot = keys.keep_previous_action(armature)
    if previous is not None:
        armature.animation_data.action = None
    saved_props = _rest_mapped_channels(armature, bones, properties)
    context.view_layer.update()
    try:
        poses = solve.retarget(result, rig_rest(armature, bones, frame, posed=True), source_tails(body), options)
        errors = {}
        channels = solve_local_poses(armature, bones, poses, frame, context=context, errors=errors)
    except Exception:
        if previous is not None:
            armature.animation_data.action = previous
            if previous_slot is not None:
                armature.animation_data.action_slot = previous_slot
        raise
    finally:
        for (bone, prop), value in saved_props.items():
            if value is not None:
                armature.pose.bones[bone][prop] = value
    return poses, channels, errors
