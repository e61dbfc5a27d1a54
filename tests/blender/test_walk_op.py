"""The "Walk to Target" operator: a baked walk to the target empty (bpy module)."""

import json


def _catcher(bpy):
    assert bpy.ops.catch_motion.add_catcher() == {'FINISHED'}
    arm = bpy.data.objects["Catcher"]
    bpy.context.view_layer.objects.active = arm
    return arm


def test_walk_to_target_bakes_a_walk_take(bpy_session, context):
    bpy = bpy_session
    arm = _catcher(bpy)
    target = context.scene.catch_motion.target
    target.location = (0.3, -0.7, 0.0)            # a short walk forward and to the catcher's left
    before = set(bpy.data.objects.keys())
    assert bpy.ops.catch_motion.walk_to_target() == {'FINISHED'}
    action = arm.animation_data.action
    assert action.name == "Walk.001"
    info = json.loads(action["catch_motion_result"])
    assert info["outcome"] in ("arrived", "not arrived", "fell")
    assert not any(name.startswith("Ball.Walk") for name in bpy.data.objects.keys())
    assert set(bpy.data.objects.keys()) == before
    context.scene.frame_set(context.scene.frame_end)
    pelvis = arm.matrix_world @ arm.pose.bones["pelvis"].head
    assert abs(pelvis.y - (-0.7)) < 0.4           # it went forward (-Y), toward the target


def test_walk_with_a_mesh_active_reports_and_bakes_nothing(bpy_session, context):
    bpy = bpy_session
    _catcher(bpy)
    actions = set(bpy.data.actions.keys())
    context.view_layer.objects.active = bpy.data.objects["Catcher Mannequin"]
    try:
        result = bpy.ops.catch_motion.walk_to_target()
    except RuntimeError as e:                # an operator reporting ERROR raises in the bpy module
        assert "not an armature" in str(e)
    else:
        assert result == {'CANCELLED'}
    assert set(bpy.data.actions.keys()) == actions


def test_walk_can_end_facing_the_target_direction(bpy_session, context):
    import math
    bpy = bpy_session
    arm = _catcher(bpy)
    target = context.scene.catch_motion.target
    target.location = (0.0, -0.08, 0.0)           # where it stands: a turn on the spot
    target.rotation_euler = (0.0, 0.0, math.radians(45.0))
    context.view_layer.update()
    from bl_ext.dev.catch_motion.addon.walk_op import target_heading
    assert abs(target_heading(arm, target) - 45.0) < 1e-3
    assert bpy.ops.catch_motion.walk_to_target(face_target=True) == {'FINISHED'}
    info = json.loads(arm.animation_data.action["catch_motion_result"])
    assert abs(info["throw"]["heading_deg"] - 45.0) < 1e-3
