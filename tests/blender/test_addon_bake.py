"""Baking a synthetic EpisodeResult: the pose math, keys, ball, markers and the result property.

The result is not simulated: the bodies move along known paths made by MuJoCo forward kinematics of the
bundled model (root sliding and turning, every hinge sweeping part of its range), so these tests check
the rest-offset and parent-chain math independently of the physics.
"""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from channels import action_keys, fcurves_of


def _qmul(a, b):
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], -1)


def synthetic_result(core, *, n_frames: int = 15, fps: float = 30.0, seed: int = 3, twist: bool = False):
    """An EpisodeResult of the bundled model moving through known poses (n_frames at fps).

    twist: describe every body with a frame turned by a random constant rotation (the same physical
    motion with rest orientations that are not the identity), to exercise the rest-offset math.
    """
    model_mod = core.model
    model = model_mod.load_model()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    layout = model_mod.Layout(model)
    lo, hi = model.jnt_range[layout.jnt, 0], model.jnt_range[layout.jnt, 1]
    target = rng.uniform(lo, hi) * 0.8
    ids = [model.body(n).id for n in model_mod.BODY_NAMES]
    root = model.joint("root").qposadr[0]
    body_pos, body_quat = [], []
    for f in range(n_frames):
        s = f / max(n_frames - 1, 1)
        data.qpos[:] = model.qpos0
        data.qpos[root: root + 3] = (0.3 * s, -0.2 * s, 0.93 - 0.1 * s)
        yaw = 1.2 * s
        data.qpos[root + 3: root + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        data.qpos[layout.qpos] = s * target
        mujoco.mj_kinematics(model, data)
        body_pos.append(data.xpos[ids].copy())
        body_quat.append(data.xquat[ids].copy())
    rest_pos, rest_quat = model_mod.rest_frames(model)
    body_quat = np.array(body_quat)
    if twist:
        c = rng.normal(size=(len(ids), 4))
        c /= np.linalg.norm(c, axis=1, keepdims=True)
        body_quat = _qmul(body_quat, c[None])
        rest_quat = _qmul(rest_quat, c)
    times = np.arange(n_frames) / fps
    phase = np.minimum(np.arange(n_frames) * 4 // n_frames, 3)
    ball = np.stack([np.zeros(n_frames), -5.0 + 5.0 * times, 1.5 + 0 * times], axis=1)
    return core.result.EpisodeResult(
        fps=fps, times=times, body_names=tuple(model_mod.BODY_NAMES),
        body_pos=np.array(body_pos), body_quat=body_quat, rest_pos=rest_pos, rest_quat=rest_quat,
        ball_pos=ball, phase=phase, outcome="caught", strategy="right", catch_time=float(times[10]),
        phases=[], throw={"release": [0, -5, 1.5], "velocity": [0, 5, 0], "ball": {"mass": 0.057, "radius": 0.04}},
        seed=7, policy="fixed", version="test",
    )


def quat_to_matrix(q):
    from mathutils import Quaternion
    return np.array(Quaternion(q).to_matrix())


@pytest.fixture
def rig(context, catch_addon):
    """The bundled catcher, moved and turned away from the origin."""
    from bl_ext.dev.catch_motion.addon import scene_setup

    objs = scene_setup.add_catcher(context, location=(1.0, 2.0, 0.0))
    objs.armature.rotation_euler = (0.0, 0.0, 0.6)
    context.view_layer.update()
    return objs


@pytest.mark.parametrize("twist", [False, True], ids=["identity_rest", "turned_rest"])
def test_baked_bones_follow_the_bodies(context, core, rig, twist):
    """Bone heads within 1 mm of the bodies and bone turns equal to body turns, in the moved armature."""
    from bl_ext.dev.catch_motion.addon import bake

    result = synthetic_result(core, twist=twist)
    arm = rig.armature
    take = bake.bake_take(arm, result, scene=context.scene, frame_start=5)
    world = np.array(arm.matrix_world)
    for f in (0, 6, len(result.times) - 1):
        context.scene.frame_set(5 + f)
        for i, name in enumerate(result.body_names):
            pb = arm.pose.bones[name]
            m = world @ np.array(pb.matrix)
            expected = world[:3, :3] @ result.body_pos[f, i] + world[:3, 3]
            assert np.linalg.norm(m[:3, 3] - expected) < 1e-3, (f, name, m[:3, 3], expected)
            # Orientation: the bone turned from its rest as the body turned from its rest.
            turned = np.array(pb.matrix)[:3, :3] @ np.array(pb.bone.matrix_local)[:3, :3].T
            body_turn = quat_to_matrix(result.body_quat[f, i]) @ quat_to_matrix(result.rest_quat[i]).T
            assert np.abs(turned - body_turn).max() < 1e-3, (f, name)
        ball = np.array(take.ball.matrix_world.translation)
        assert np.linalg.norm(ball - (world[:3, :3] @ result.ball_pos[f] + world[:3, 3])) < 1e-4


def test_keys_on_every_bone_every_frame(context, core, rig):
    from bl_ext.dev.catch_motion.addon import bake

    result = synthetic_result(core, n_frames=20)
    arm = rig.armature
    take = bake.bake_take(arm, result, scene=context.scene, frame_start=1)
    assert arm.animation_data.action == take.action
    assert take.action.name == "Catch.001"
    curves = {(fc.data_path, fc.array_index): fc for fc in fcurves_of(arm)}
    frames = np.arange(1, 21, dtype=float)
    for name in result.body_names:
        paths = [(f'pose.bones["{name}"].rotation_quaternion', k) for k in range(4)]
        if name == "pelvis":
            paths += [(f'pose.bones["{name}"].location', k) for k in range(3)]
        for key in paths:
            fc = curves[key]
            co = np.zeros(2 * len(fc.keyframe_points))
            fc.keyframe_points.foreach_get("co", co)
            assert np.array_equal(co[0::2], frames), key
        quat = np.array([[curves[(paths[0][0], k)].evaluate(f) for k in range(4)] for f in frames])
        assert np.all(np.sum(quat[1:] * quat[:-1], axis=1) > 0.0), f"{name}: quaternion keys flip sign"
        assert arm.pose.bones[name].rotation_mode == 'QUATERNION'
    assert len(curves) == 15 * 4 + 3
    assert (context.scene.frame_start, context.scene.frame_end) == (1, 20)


def test_take_ball_markers_and_result_property(context, core, rig):
    from bl_ext.dev.catch_motion.addon import bake

    result = synthetic_result(core)
    take = bake.bake_take(rig.armature, result, scene=context.scene, frame_start=10)
    assert take.ball.name == "Ball.Catch.001" and take.ball.type == 'MESH'
    assert take.ball.animation_data.action == take.ball_action
    assert len(fcurves_of(take.ball)) == 3
    info = json.loads(take.action["catch_motion_result"])
    for key in ("outcome", "strategy", "catch_frame", "throw", "seed", "policy", "version"):
        assert key in info, key
    assert info["outcome"] == "caught" and info["strategy"] == "right" and info["seed"] == 7
    assert info["catch_frame"] == 10 + 10 == take.catch_frame
    markers = {m.name: m.frame for m in context.scene.timeline_markers}
    assert markers["Catch.001 throw"] == 10
    assert markers["Catch.001 catch"] == 20
    changes = [n for n in markers if n.split()[-1] in ("reaching", "adapting", "catching")]
    assert len(changes) == 3


def test_second_take_keeps_the_first(context, core, rig):
    from bl_ext.dev.catch_motion.addon import bake

    arm = rig.armature
    first = bake.bake_take(arm, synthetic_result(core, seed=1), scene=context.scene)
    first_keys = action_keys(first.action)
    second = bake.bake_take(arm, synthetic_result(core, seed=2), scene=context.scene)
    assert (first.name, second.name) == ("Catch.001", "Catch.002")
    assert arm.animation_data.action == second.action
    assert first.action.name in context.blend_data.actions and first.action.use_fake_user
    assert first.ball.name in context.blend_data.objects and second.ball.name == "Ball.Catch.002"
    assert len(first_keys) == 63 * 15
    assert np.array_equal(action_keys(first.action), first_keys)
    assert "Catch.001 throw" in context.scene.timeline_markers and "Catch.002 throw" in context.scene.timeline_markers


def test_bad_result_creates_nothing(context, core, rig):
    from bl_ext.dev.catch_motion.addon import bake

    result = synthetic_result(core)
    result.body_pos[3, 2, 1] = np.nan
    before = (set(context.blend_data.actions.keys()), set(context.blend_data.objects.keys()))
    with pytest.raises(ValueError, match="non-finite"):
        bake.bake_take(rig.armature, result, scene=context.scene)
    assert before == (set(context.blend_data.actions.keys()), set(context.blend_data.objects.keys()))


def test_take_names_skip_leftovers(context, core, rig):
    """A ball left from a deleted take keeps its number: the next take does not collide with it."""
    from bl_ext.dev.catch_motion.addon import bake

    leftover = context.blend_data.objects.new("Ball.Catch.003", None)
    context.scene.collection.objects.link(leftover)
    take = bake.bake_take(rig.armature, synthetic_result(core), scene=context.scene)
    assert (take.name, take.ball.name, take.action.name) == ("Catch.004", "Ball.Catch.004", "Catch.004")


def test_rig_with_extra_bones(context, core, rig):
    """Bones the simulation does not drive (a root above the pelvis, a chest between torso and arm)
    stay at rest and the driven bones still land on the bodies."""
    import bpy
    from bl_ext.dev.catch_motion.addon import bake

    arm = rig.armature
    context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode='EDIT')
    eb = arm.data.edit_bones
    root = eb.new("root")
    root.head, root.tail = (0.0, 0.0, 0.0), (0.0, 0.3, 0.0)
    eb["pelvis"].parent = root
    chest = eb.new("chest")
    chest.head, chest.tail, chest.roll = eb["torso"].tail, eb["torso"].tail + eb["torso"].vector * 0.2, 0.7
    chest.parent = eb["torso"]
    eb["upper_arm.L"].parent = chest
    bpy.ops.object.mode_set(mode='OBJECT')

    result = synthetic_result(core, twist=True)
    bake.bake_take(arm, result, scene=context.scene, frame_start=1)
    world = np.array(arm.matrix_world)
    for f in (4, len(result.times) - 1):
        context.scene.frame_set(1 + f)
        for i, name in enumerate(result.body_names):
            head = (world @ np.array(arm.pose.bones[name].matrix))[:3, 3]
            expected = world[:3, :3] @ result.body_pos[f, i] + world[:3, 3]
            assert np.linalg.norm(head - expected) < 1e-3, (f, name)
