"""Operators ``catch_motion.add_catcher``, ``catch_motion.preview_throw`` and ``catch_motion.generate``.

Thin layers: each reads the scene settings, calls the plain functions of ``scene_setup``, ``preview`` and
``bake``, and reports. Everything that can fail (checks, planning, simulation) runs before any Blender
data is created, so a cancelled operator leaves the file as it was.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import bpy

from . import bake, preview, scene_setup
from .scene_setup import describe_error


def _active(context):
    return context.view_layer.objects.active


@dataclass(frozen=True)
class RetargetTarget:
    """How a foreign rig is baked: preset key, bones body -> rig bone, preset properties, the rig's
    catcher frame (world Matrix), retarget options and key tolerance."""

    key: str
    bones: dict
    properties: dict
    frame: object
    options: object
    key_tolerance: float


def catch_request(context):
    """(armature, CatchRequest, RetargetTarget or None) for the active armature: the bundled rig is the
    catcher itself (None); any other armature is retargeted through its preset. Raises ValueError with a
    user message (missing bones included) before anything is created."""
    armature = scene_setup.check_armature(_active(context), require_bones=False)
    if scene_setup.is_bundled_rig(armature):
        return armature, scene_setup.request_from_settings(context, armature), None
    from .retarget import apply, ui
    key, bones, props = ui.resolve(armature)
    options, tolerance = ui.options_of(armature)
    context.view_layer.update()
    frame = apply.catcher_frame(armature, bones)
    request = scene_setup.request_from_settings(context, armature, frame=frame)
    return armature, request, RetargetTarget(key, bones, props, frame, options, tolerance)


def take_summary(take, result) -> str:
    """One line for the panel and the status bar about a baked take."""
    text = f"{take.name}: {result.outcome}"
    if result.outcome == "caught":
        text += f" ({result.strategy} hand{'s' if result.strategy == 'both' else ''}) at frame {take.catch_frame}"
    elif result.reason:
        text += f" ({result.reason})"
    return text


class CATCH_MOTION_OT_add_catcher(bpy.types.Operator):
    """Add the bundled catcher rig at the 3D cursor, with a thrower and a target to aim the throw"""

    bl_idname = "catch_motion.add_catcher"
    bl_label = "Add Catcher"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        objs = scene_setup.add_catcher(context, location=tuple(context.scene.cursor.location))
        self.report({'INFO'}, f"Added '{objs.armature.name}' with '{objs.thrower.name}' and '{objs.target.name}'")
        return {'FINISHED'}


class CATCH_MOTION_OT_preview_throw(bpy.types.Operator):
    """Show the predicted ball path and the planned interception point for the active catcher"""

    bl_idname = "catch_motion.preview_throw"
    bl_label = "Preview Throw"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.catch_motion
        try:
            armature, request, rig = catch_request(context)
            from ..sim_core.planner import plan as plan_throw
            plan = plan_throw(request.throw, request.config)
        except ValueError as e:
            self.report({'ERROR'}, describe_error(e))
            return {'CANCELLED'}
        shown = preview.draw_preview(armature, request.throw, plan, ball_radius=request.throw.ball.radius)
        if rig is not None:                       # a retargeted rig: the catcher frame is not its space
            inverse = armature.matrix_world.inverted() @ rig.frame
            for obj in (shown.path, shown.hand, shown.com):
                obj.matrix_parent_inverse = inverse
        settings.plan_text = preview.plan_summary(plan)
        settings.plan_strategy = "" if plan.declined else plan.strategy
        settings.plan_time = 0.0 if plan.declined else float(plan.interception_time)
        _active(context).select_set(True)
        self.report({'WARNING'} if plan.declined else {'INFO'}, settings.plan_text)
        return {'FINISHED'}


class CATCH_MOTION_OT_generate(bpy.types.Operator):
    """Simulate the catch and bake it as a new take (action, ball and markers) on the active armature; a
    rig other than the bundled catcher gets the catch retargeted through its bone-map preset"""

    bl_idname = "catch_motion.generate"
    bl_label = "Generate Catch"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.catch_motion
        try:
            armature, request, rig = catch_request(context)
            from ..sim_core.episode import simulate
            result = simulate(request.throw, request.config, seed=request.seed)
            bake.check_result(result)
            if rig is not None:
                from .retarget import apply
                take = apply.bake_retargeted_take(armature, result, rig.bones, preset_key=rig.key,
                                                  properties=rig.properties, scene=context.scene,
                                                  context=context, frame=rig.frame, options=rig.options,
                                                  key_tolerance=rig.key_tolerance)
        except ValueError as e:
            self.report({'ERROR'}, describe_error(e))
            return {'CANCELLED'}
        if rig is None:
            take = bake.bake_take(armature, result, scene=context.scene)
        settings.last_result = take_summary(take, result)
        self.report({'INFO'} if result.outcome == "caught" else {'WARNING'}, settings.last_result)
        if rig is not None:
            from .retarget import apply
            fit = json.loads(take.action[bake.RESULT_PROPERTY])["retarget"]
            if fit["max_joint_error"] > apply.JOINT_ERROR_WARNING:
                self.report({'WARNING'}, f"Bone '{fit['worst_bone']}' of '{armature.name}' ended up "
                                         f"{fit['max_joint_error'] * 100:.0f} cm from where the catch puts it: "
                                         f"check the bone map (preset {rig.key})")
        return {'FINISHED'}
