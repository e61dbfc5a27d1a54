"""Retargeting the simulated catch onto foreign rigs through ``catch_motion.generate``.

Two rigs: a Rigify rig generated here from Blender's human metarig (Rigify is a core add-on; generated
once per test run and reused) and a Mixamo-named armature built here the way an FBX import leaves it
(bones in centimetres, Y up, object turned 90 degrees about X and scaled 0.01, arbitrary bone rolls, an
idle action already assigned). For each: the bake succeeds, every mapped bone is keyed, the old action is
kept, at the catch frame the rig's hand holds the ball (within 5 cm of the hand bone) and the planted feet
slide at most 2 cm (the catcher stands during reach-tier catches). A rig lacking bones is refused with a
message naming them and nothing is created.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import ADDON_MODULE
from channels import action_fcurves

HAND_TO_SURFACE = 0.03  # m, the ball's surface to the nearest bone of the catching hand (the hand bone or
                        # one of its fingers) at the catch frame
HOLD_SLACK = 0.035      # m, how much farther it may get while held: the grasp weld gives up to about 3 cm
                        # during the catch's give (docs/results.md, the force at contact)
FOOT_SLIDE = 0.02       # m, horizontal travel of a planted ankle


# ---- helpers -----------------------------------------------------------------------------------------

def keyed_paths(action) -> dict:
    return {(fc.data_path, fc.array_index): len(fc.keyframe_points) for fc in action_fcurves(action)}


def world_head_tail(obj, bone):
    pb = obj.pose.bones[bone]
    mw = obj.matrix_world
    return np.array(mw @ pb.head), np.array(mw @ pb.tail)


def segment_distance(p, a, b) -> float:
    ab = b - a
    u = float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + u * ab)))


def place_throw(context, armature, arrival, *, release=(0.0, -6.0, 1.6)):
    """Thrower and target empties at catcher-frame points of ``armature`` (its catcher frame as Generate
    Catch uses it, the floor on the rig's sole)."""
    import importlib

    import bpy
    from mathutils import Vector

    request = importlib.import_module(ADDON_MODULE + ".addon.request")
    context.view_layer.update()
    frame, _ = request.catcher_frame_of(context, armature)
    empties = []
    for name, p in (("Thrower", release), ("Target", arrival)):
        e = bpy.data.objects.new(name, None)
        e.location = frame @ Vector(p)
        context.scene.collection.objects.link(e)
        empties.append(e)
    settings = context.scene.catch_motion
    settings.thrower, settings.target = empties
    settings.flight_time = 1.0
    context.scene.render.fps = 30
    return frame


def generate_on(context, armature) -> dict:
    """Run generate with ``armature`` active; returns what the tests look at."""
    import bpy

    for obj in context.view_layer.objects:
        obj.select_set(False)
    context.view_layer.objects.active = armature
    armature.select_set(True)
    assert bpy.ops.catch_motion.generate() == {'FINISHED'}
    action = armature.animation_data.action
    info = json.loads(action["catch_motion_result"])
    ball = bpy.data.objects["Ball." + action.name]
    scene = context.scene
    return {"armature": armature, "action": action, "info": info, "ball": ball,
            "frames": range(scene.frame_start, scene.frame_end + 1)}


def sample(context, take, bones) -> dict:
    """World heads and tails of ``bones`` and the ball at every frame of the take."""
    out = {b: [] for b in bones}
    out["ball"] = []
    for f in take["frames"]:
        context.scene.frame_set(f)
        for b in bones:
            out[b].append(world_head_tail(take["armature"], b))
        out["ball"].append(np.array(take["ball"].matrix_world.translation))
    return {k: np.array(v) for k, v in out.items()}


def hand_chain(armature, bone) -> list:
    """``bone`` and the bones below it that deform (the palm, fingers and thumb), or all of them on a rig
    whose hand bones do not deform (a BVH import's)."""
    root = armature.data.bones[bone]
    chain = [root, *root.children_recursive]
    deform = [b.name for b in chain if b.use_deform]
    return deform if bone in deform else [b.name for b in chain]


def hand_gap(samples: dict, k: int, bones: list, radius: float) -> tuple:
    """(m, bone): the gap from the ball's surface to the nearest of ``bones`` at sample ``k`` of
    ``samples`` (``sample``), for a ball of ``radius`` m."""
    return min((segment_distance(samples["ball"][k], *samples[b][k]) - radius, b) for b in bones)


def check_take(context, take, *, hand_bones, foot_bones, mapped):
    info = take["info"]
    assert info["outcome"] == "caught", info
    assert info["retarget"]["bones"] == mapped
    # the rig put every joint in place: within 2 cm (Rigify's FK hand and arm controls come out 1.2 cm off)
    assert info["retarget"]["max_joint_error"] < 0.02, info["retarget"]
    paths = keyed_paths(take["action"])
    n = len(take["frames"])
    import bpy

    for body, bone in mapped.items():
        base = f'pose.bones["{bpy.utils.escape_identifier(bone)}"]'
        mode = take["armature"].pose.bones[bone].rotation_mode
        if mode == 'QUATERNION':
            rot = [paths.get((f"{base}.rotation_quaternion", k), 0) for k in range(4)]
        else:
            rot = [paths.get((f"{base}.rotation_euler", k), 0) for k in range(3)]
        assert min(rot) >= 1, f"{bone} ({body}) has no rotation keys"
        if body == "pelvis":
            assert all(paths.get((f"{base}.location", k), 0) >= 1 for k in range(3))
    keyed_bones = {p.split('"')[1] for p, _ in paths if p.startswith("pose.bones")}
    assert set(mapped.values()) <= keyed_bones

    side = {"left": "L", "right": "R"}.get(info["strategy"], "R")
    hand = hand_chain(take["armature"], hand_bones[side])
    s = sample(context, take, hand + list(foot_bones))
    f = info["catch_frame"] - take["frames"].start
    radius = info["throw"]["ball"]["radius"]
    gap, bone = hand_gap(s, f, hand, radius)
    assert gap <= HAND_TO_SURFACE, f"the ball's surface {gap * 100:.1f} cm from {bone} at the catch frame"
    # held: the ball stays in the hand after the catch
    after = [hand_gap(s, k, hand, radius)[0] for k in range(f, n)]
    assert max(after) <= HAND_TO_SURFACE + HOLD_SLACK
    for foot in foot_bones:
        heads = s[foot][:, 0]
        slide = np.max(np.linalg.norm(heads[:, :2] - heads[0, :2], axis=1))
        assert slide <= FOOT_SLIDE, f"{foot} slides {slide * 100:.1f} cm"
        assert np.ptp(heads[:, 2]) <= FOOT_SLIDE
    return s


# ---- Rigify ------------------------------------------------------------------------------------------

@pytest.fixture(scope="session")
def rigify_blend(bpy_session, tmp_path_factory):
    """A .blend holding a rig generated by Rigify from the human metarig (about 5-15 s, once)."""
    import addon_utils

    bpy = bpy_session
    addon_utils.enable("rigify", default_set=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.object.armature_human_metarig_add()
    metarig = bpy.context.view_layer.objects.active
    bpy.ops.pose.rigify_generate()
    rig = bpy.context.view_layer.objects.active
    assert rig is not metarig and rig.type == 'ARMATURE'
    rig.name = "RigifyRig"
    bpy.data.objects.remove(metarig)
    path = tmp_path_factory.mktemp("rigify") / "rigify.blend"
    bpy.data.libraries.write(str(path), {rig}, fake_user=True)
    return path


def append_rig(bpy, context, path, name):
    with bpy.data.libraries.load(str(path), link=False) as (src, dst):
        dst.objects = [name]
    rig = dst.objects[0]
    context.scene.collection.objects.link(rig)
    return rig


@pytest.fixture(scope="module")
def rigify_take(bpy_session, catch_addon, rigify_blend):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = append_rig(bpy, context, rigify_blend, "RigifyRig")
    old = bpy.data.actions.new("RigifyIdle")
    rig.animation_data_create().action = old
    place_throw(context, rig, (-0.35, 0.0, 1.25))
    take = generate_on(context, rig)
    take["old"] = old
    return take


def test_rigify_detected_and_baked(rigify_take):
    info = rigify_take["info"]
    assert info["retarget"]["preset"] == "rigify_fk"
    assert rigify_take["action"].name.startswith("Catch.")
    assert rigify_take["old"].name in __import__("bpy").data.actions and rigify_take["old"].use_fake_user
    assert rigify_take["action"].use_fake_user


def test_rigify_hand_holds_ball_and_feet_stay(bpy_session, rigify_take):
    mapped = rigify_take["info"]["retarget"]["bones"]
    assert mapped["hand.R"] == "hand_fk.R" and mapped["pelvis"] == "torso"
    # measured on the deform bones: what the mesh follows after Rigify's constraints
    check_take(bpy_session.context, rigify_take, hand_bones={"L": "DEF-hand.L", "R": "DEF-hand.R"},
               foot_bones=("DEF-foot.L", "DEF-foot.R"), mapped=mapped)


def test_rigify_limbs_switched_to_fk_in_the_take(rigify_take):
    paths = keyed_paths(rigify_take["action"])
    for bone in ("upper_arm_parent.L", "upper_arm_parent.R", "thigh_parent.L", "thigh_parent.R"):
        assert (f'pose.bones["{bone}"]["IK_FK"]', 0) in paths


# ---- Mixamo ------------------------------------------------------------------------------------------

MIXAMO_BONES = [  # name, parent, head, tail (cm, Y up, facing +Z as an FBX import leaves it)
    ("Hips", None, (0, 98, 0), (0, 108, 0)),
    ("Spine", "Hips", (0, 108, 0), (0, 120, 1)),
    ("Spine1", "Spine", (0, 120, 1), (0, 133, 1)),
    ("Spine2", "Spine1", (0, 133, 1), (0, 146, 0)),
    ("Neck", "Spine2", (0, 146, 0), (0, 156, 1)),
    ("Head", "Neck", (0, 156, 1), (0, 175, 1)),
    ("LeftShoulder", "Spine2", (5, 141, -1), (16, 142, -2)),
    ("LeftArm", "LeftShoulder", (16, 142, -2), (44, 142, -3)),
    ("LeftForeArm", "LeftArm", (44, 142, -3), (70, 142, -2)),
    ("LeftHand", "LeftForeArm", (70, 142, -2), (79, 142, -1)),
    ("LeftHandMiddle1", "LeftHand", (79, 142, -1), (88, 142, -1)),
    ("LeftUpLeg", "Hips", (9, 94, 0), (9, 51, 1)),
    ("LeftLeg", "LeftUpLeg", (9, 51, 1), (9, 9, -2)),
    ("LeftFoot", "LeftLeg", (9, 9, -2), (9, 2, 11)),
    ("LeftToeBase", "LeftFoot", (9, 2, 11), (9, 1, 18)),
]


def mixamo_armature(context, *, name="MixamoRig", prefix="mixamorig:", drop=(), location=(1.5, 0.5, 0.0),
                    yaw_deg=25.0):
    """A Mixamo-named armature built like an FBX import (see the module docstring)."""
    import bpy
    from mathutils import Euler, Vector

    bones = list(MIXAMO_BONES)
    bones += [(n.replace("Left", "Right"), p.replace("Left", "Right") if p else p, (-h[0], h[1], h[2]),
               (-t[0], t[1], t[2])) for n, p, h, t in MIXAMO_BONES if n.startswith("Left")]
    arm = bpy.data.objects.new(name, bpy.data.armatures.new(name))
    context.scene.collection.objects.link(arm)
    arm.rotation_euler = Euler((math.radians(90.0), 0.0, math.radians(yaw_deg)), 'XYZ')
    arm.scale = (0.01, 0.01, 0.01)
    arm.location = location
    context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode='EDIT')
    eb = arm.data.edit_bones
    for k, (n, p, h, t) in enumerate(bones):
        if n in drop:
            continue
        b = eb.new(prefix + n)
        b.head, b.tail = Vector(h), Vector(t)
        b.roll = math.radians(37.0 * k % 180 - 90)          # arbitrary rolls, as in real exports
    for n, p, h, t in bones:
        if n in drop or p is None:
            continue
        parent = p
        while parent in drop:
            parent = next(q for m, q, _, _ in bones if m == parent)
        eb[prefix + n].parent = eb[prefix + parent]
    bpy.ops.object.mode_set(mode='OBJECT')
    for pb in arm.pose.bones:
        pb.rotation_mode = 'QUATERNION'
    context.view_layer.update()
    return arm


@pytest.fixture(scope="module")
def mixamo_take(bpy_session, catch_addon):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = mixamo_armature(context, prefix="mixamorig1:")   # a numbered namespace, as Mixamo exports have
    rest = {b.name: [list(r) for r in b.matrix_local] for b in rig.data.bones}
    idle = bpy.data.actions.new("MixamoIdle")
    rig.animation_data_create().action = idle
    place_throw(context, rig, (0.3, 0.0, 1.35))          # to the rig's left
    take = generate_on(context, rig)
    take.update(old=idle, rest=rest)
    return take


def test_mixamo_bake(bpy_session, mixamo_take):
    info = mixamo_take["info"]
    assert info["retarget"]["preset"] == "mixamo"
    assert info["strategy"] == "left"
    mapped = info["retarget"]["bones"]
    assert mapped["pelvis"] == "mixamorig1:Hips"
    check_take(bpy_session.context, mixamo_take,
               hand_bones={"L": "mixamorig1:LeftHand", "R": "mixamorig1:RightHand"},
               foot_bones=("mixamorig1:LeftFoot", "mixamorig1:RightFoot"), mapped=mapped)


def test_mixamo_non_destructive(bpy_session, mixamo_take):
    bpy = bpy_session
    rig = mixamo_take["armature"]
    assert mixamo_take["old"].name in bpy.data.actions and mixamo_take["old"].use_fake_user
    rest = {b.name: [list(r) for r in b.matrix_local] for b in rig.data.bones}
    assert rest == mixamo_take["rest"]                                   # rest pose and rolls untouched
    paths = keyed_paths(mixamo_take["action"])
    for unmapped in ("mixamorig1:Spine1", "mixamorig1:Head", "mixamorig1:LeftShoulder", "mixamorig1:LeftToeBase"):
        assert not any(p.startswith(f'pose.bones["{unmapped}"]') for p, _ in paths), unmapped
        assert tuple(rig.pose.bones[unmapped].rotation_quaternion) == (1.0, 0.0, 0.0, 0.0)


def test_second_take_keeps_the_first(bpy_session, mixamo_take):
    bpy = bpy_session
    context = bpy.context
    rig = mixamo_take["armature"]
    first = mixamo_take["action"]
    settings = rig.catch_motion_retarget
    settings.reduce_keys, settings.key_tolerance = True, 0.002
    euler = ("mixamorig1:LeftArm", "mixamorig1:LeftForeArm", "mixamorig1:RightUpLeg")
    for bone in euler:                                    # as a BVH import leaves them
        rig.pose.bones[bone].rotation_mode = 'ZXY'
    try:
        take = generate_on(context, rig)
    finally:
        settings.reduce_keys = False
    paths = keyed_paths(take["action"])
    for bone in euler:
        assert (f'pose.bones["{bone}"].rotation_euler', 2) in paths
        assert (f'pose.bones["{bone}"].rotation_quaternion', 0) not in paths
    assert take["action"] != first and first.name in bpy.data.actions
    full = sum(keyed_paths(first).values())
    reduced = sum(keyed_paths(take["action"]).values())
    assert reduced < 0.7 * full, (reduced, full)
    assert take["info"]["retarget"]["key_tolerance"] == pytest.approx(0.002)
    mapped = take["info"]["retarget"]["bones"]
    check_take(context, take, hand_bones={"L": "mixamorig1:LeftHand", "R": "mixamorig1:RightHand"},
               foot_bones=("mixamorig1:LeftFoot", "mixamorig1:RightFoot"), mapped=mapped)


def test_preview_and_throw_objects_on_a_foreign_rig(bpy_session, catch_addon):
    """Add Thrower and Target places the empties in the rig's catcher frame; the preview is drawn there."""
    import importlib

    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = mixamo_armature(context, location=(-2.0, 3.0, 0.0), yaw_deg=-60.0)
    request = importlib.import_module(ADDON_MODULE + ".addon.request")
    frame, _ = request.catcher_frame_of(context, rig)
    assert abs(frame.translation.z - 0.01) < 1e-4                # the floor on the rig's toe tips
    forward = -np.array(frame.col[1][:3])
    yaw = math.radians(-60.0)                                # the rig faces its turned -Y
    assert np.dot(forward, (math.sin(yaw), -math.cos(yaw), 0.0)) > 0.999
    assert bpy.ops.catch_motion.add_throw_objects() == {'FINISHED'}
    s = context.scene.catch_motion
    from mathutils import Vector

    assert (s.thrower.location - frame @ Vector((0.0, -6.0, 1.6))).length < 1e-4
    assert bpy.ops.catch_motion.preview_throw() == {'FINISHED'}
    path = bpy.data.objects["Catch Preview Path"]
    context.view_layer.update()
    first = path.matrix_world @ Vector(path.data.splines[0].points[0].co[:3])
    assert (first - s.thrower.location).length < 1e-3


# ---- refused rigs ------------------------------------------------------------------------------------

def snapshot(bpy):
    data = bpy.data
    return {"actions": sorted(data.actions.keys()), "objects": sorted(data.objects.keys()),
            "meshes": sorted(data.meshes.keys()), "markers": sorted(m.name for m in bpy.context.scene.timeline_markers)}


def test_rig_lacking_bones_is_refused(bpy_session, catch_addon):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = mixamo_armature(context, drop=("LeftHand", "RightFoot"))
    thrower = bpy.data.objects.new("T", None)
    target = bpy.data.objects.new("A", None)
    for e, loc in ((thrower, (0, -6, 1.6)), (target, (-0.3, 0, 1.3))):
        e.location = loc
        context.scene.collection.objects.link(e)
    context.scene.catch_motion.thrower, context.scene.catch_motion.target = thrower, target
    context.view_layer.objects.active = rig
    before = snapshot(bpy)
    with pytest.raises(RuntimeError) as err:
        bpy.ops.catch_motion.generate()
    text = str(err.value)
    assert "lacks the bones" in text
    assert "mixamorig:LeftHand" in text and "(hand.L)" in text
    assert "mixamorig:RightFoot" in text and "(foot.R)" in text
    assert "mixamorig:Hips" not in text
    assert snapshot(bpy) == before
    assert rig.animation_data is None or rig.animation_data.action is None


def stance_segments(positions, fps, *, speed=0.1):
    """[(start, end)] frame ranges (end exclusive, at least 3 frames) where a foot (F, 3) moves slower than
    ``speed`` m/s: the stance phases."""
    v = np.linalg.norm(np.diff(positions, axis=0), axis=1) * fps
    still = np.concatenate([[v[0] < speed], (v[:-1] < speed) & (v[1:] < speed), [v[-1] < speed]])
    segments, start = [], None
    for f, s in enumerate(list(still) + [False]):
        if s and start is None:
            start = f
        elif not s and start is not None:
            if f - start >= 3:
                segments.append((start, f))
            start = None
    return segments


def test_step_tier_catch_keeps_stance_feet_planted(bpy_session, catch_addon):
    """A throw 1 m to the side: the catcher steps. Wherever its foot stands still the rig's does too."""
    import importlib

    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    context.scene.render.fps = 30
    rig = mixamo_armature(context)
    apply = importlib.import_module(ADDON_MODULE + ".addon.retarget.apply")
    ui = importlib.import_module(ADDON_MODULE + ".addon.retarget.ui")
    episode = importlib.import_module(ADDON_MODULE + ".sim_core.episode")
    throws = importlib.import_module(ADDON_MODULE + ".sim_core.throws")
    config = importlib.import_module(ADDON_MODULE + ".sim_core.config")
    key, bones, props = ui.resolve(rig)
    throw = throws.ThrowSpec.aimed(np.array([0.0, -6.0, 1.6]), np.array([-1.0, 0.0, 1.2]), 1.2)
    result = episode.simulate(throw, config.CatchConfig(fps=30), seed=0)
    if result.outcome != "caught":
        pytest.skip(f"the simulation did not catch this step-tier throw ({result.outcome})")
    take = apply.bake_retargeted_take(rig, result, bones, preset_key=key, properties=props)
    feet = {"foot.L": "mixamorig:LeftFoot", "foot.R": "mixamorig:RightFoot"}
    hand = hand_chain(rig, {"left": "mixamorig:LeftHand"}.get(result.strategy, "mixamorig:RightHand"))
    s = sample(context, {"armature": rig, "ball": take.ball,
                         "frames": range(take.frame_start, take.frame_end + 1)},
               list(feet.values()) + hand)
    names = list(result.body_names)
    stepped = False
    for body, bone in feet.items():
        src = np.asarray(result.body_pos)[:, names.index(body)]
        stepped |= np.ptp(src[:, 0]) > 0.1
        for a, b in stance_segments(src, result.fps):
            heads = s[bone][a:b, 0]
            slide = np.max(np.linalg.norm(heads[:, :2] - heads[0, :2], axis=1))
            # the simulated ankle itself moves a little when its foot rolls onto an edge late in a stance
            # (2.1 cm in frames 23-45 here): the rig may follow that, and add nothing of its own
            own = np.max(np.linalg.norm(src[a:b, :2] - src[a, :2], axis=1))
            assert slide <= max(FOOT_SLIDE, own + 0.005), \
                f"{bone} slides {slide * 100:.1f} cm in stance frames {a}-{b} (the simulated foot {own * 100:.1f} cm)"
    assert stepped, "expected a step for a throw 1 m to the side"
    f = take.catch_frame - take.frame_start
    gap, bone = hand_gap(s, f, hand, throw.ball.radius)
    assert gap <= HAND_TO_SURFACE, f"the ball's surface {gap * 100:.1f} cm from {bone} at the catch frame"


def deform_only_rig(bpy, context, rig, name="RigifyDeform"):
    """The deform skeleton of a generated Rigify rig as its own armature, as game exports make it: every
    DEF bone parented to its nearest DEF ancestor (through the ORG bone of the same name), no constraints."""
    src = {b.name: (b.head_local.copy(), b.tail_local.copy(), b.parent.name if b.parent else None)
           for b in rig.data.bones}
    rolls = {}
    context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    for eb in rig.data.edit_bones:
        if eb.name.startswith("DEF-"):
            rolls[eb.name] = eb.roll
    bpy.ops.object.mode_set(mode='OBJECT')

    def def_parent(name):
        p = src[name][2]
        while p is not None:
            for cand in (p, "DEF-" + p[4:] if p.startswith(("ORG-", "MCH-")) else p):
                if cand.startswith("DEF-") and cand in src and cand != name:
                    return cand
            p = src[p][2]
        return None

    arm = bpy.data.objects.new(name, bpy.data.armatures.new(name))
    context.scene.collection.objects.link(arm)
    context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode='EDIT')
    for n, roll in rolls.items():
        eb = arm.data.edit_bones.new(n)
        eb.head, eb.tail, eb.roll = src[n][0], src[n][1], roll
    for n in rolls:
        p = def_parent(n)
        if p is not None:
            arm.data.edit_bones[n].parent = arm.data.edit_bones[p]
    bpy.ops.object.mode_set(mode='OBJECT')
    for pb in arm.pose.bones:
        pb.rotation_mode = 'QUATERNION'
    return arm


def test_rigify_deform_only_rig(bpy_session, catch_addon, rigify_blend):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = append_rig(bpy, context, rigify_blend, "RigifyRig")
    arm = deform_only_rig(bpy, context, rig)
    bpy.data.objects.remove(rig)
    assert arm.data.bones["DEF-thigh.L"].parent.name == "DEF-spine"
    place_throw(context, arm, (-0.35, 0.0, 1.25))
    take = generate_on(context, arm)
    info = take["info"]["retarget"]
    assert info["preset"] == "rigify_def"
    assert info["max_joint_error"] < 0.005, info
    check_take(context, take, hand_bones={"L": "DEF-hand.L", "R": "DEF-hand.R"},
               foot_bones=("DEF-foot.L", "DEF-foot.R"), mapped=info["bones"])


def test_rigify_placed_with_its_root_control(bpy_session, catch_addon, rigify_blend):
    """The character is moved and turned with Rigify's root control, not the object: it still catches."""
    from mathutils import Quaternion

    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = append_rig(bpy, context, rigify_blend, "RigifyRig")
    root = rig.pose.bones["root"]
    root.location = (0.8, -1.2, 0.0)                     # the root bone lies along +Y, its Z is up
    root.rotation_quaternion = Quaternion((0.0, 0.0, 1.0), math.radians(35.0))
    context.view_layer.update()
    moved = np.array(rig.matrix_world @ rig.pose.bones["torso"].head)
    assert np.linalg.norm(moved[:2] - np.array(rig.data.bones["torso"].head_local[:2])) > 0.5
    place_throw(context, rig, (-0.35, 0.0, 1.25))
    take = generate_on(context, rig)
    info = take["info"]["retarget"]
    check_take(context, take, hand_bones={"L": "DEF-hand.L", "R": "DEF-hand.R"},
               foot_bones=("DEF-foot.L", "DEF-foot.R"), mapped=info["bones"])
