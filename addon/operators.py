"""Operators ``catch_motion.add_catcher``, ``catch_motion.preview_throw`` and ``catch_motion.generate``.

Thin layers: each reads the scene settings through ``request``, calls the plain functions of
``scene_setup``, ``preview``, ``bake`` and ``takes``, and reports. Everything that can fail (checks,
planning, simulation) runs before any take is created, so a cancelled operator leaves the file as it was.
"""

from __future__ import annotations

import json

import bpy

from . import bake, keys, preview, scene_setup, takes
from .request import catch_request, catcher_frame_of, check_armature
from .scene_setup import describe_error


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
        settings.plan_text = preview.plan_summary(plan, request.config.body)
        settings.plan_strategy = "" if plan.declined else plan.strategy
        settings.plan_time = 0.0 if plan.declined else float(plan.interception_time)
        context.view_layer.objects.active.select_set(True)
        self.report({'WARNING'} if plan.declined else {'INFO'}, settings.plan_text)
        return {'FINISHED'}


def default_throw_objects(context) -> tuple:
    """When the scene has neither a Thrower nor a Target, add both for the active armature (placed in its
    catcher frame as Add Thrower and Target does) and return them; else (). ValueError if the active
    object cannot catch."""
    settings = context.scene.catch_motion
    if settings.thrower is not None or settings.target is not None:
        return ()
    armature = check_armature(context.view_layer.objects.active, require_bones=False)
    frame, _ = catcher_frame_of(context, armature)
    return scene_setup.add_throw_objects(context, frame)


def bake_request(context, armature, request, rig):
    """(take, result): simulate ``request`` and bake it onto ``armature`` (retargeted through ``rig``
    unless it is None). ValueError before anything is made if the result cannot be baked."""
    from ..sim_core.episode import simulate
    result = simulate(request.throw, request.config, seed=request.seed)
    keys.check_result(result)
    if rig is None:
        return bake.bake_take(armature, result, scene=context.scene), result
    from .retarget import apply
    take = apply.bake_retargeted_take(armature, result, rig.bones, preset_key=rig.key,
                                      properties=rig.properties, scene=context.scene, context=context,
                                      frame=rig.frame, options=rig.options, key_tolerance=rig.key_tolerance,
                                      body=rig.body)
    return take, result


def retarget_warning(armature, take, rig) -> str:
    """A warning when a bone of the retargeted take ended up far from where the catch puts it, else ""."""
    from .retarget import apply
    fit = json.loads(take.action[keys.RESULT_PROPERTY])["retarget"]
    if fit["max_joint_error"] <= apply.JOINT_ERROR_WARNING:
        return ""
    return (f"Bone '{fit['worst_bone']}' of '{armature.name}' ended up {fit['max_joint_error'] * 100:.0f} cm "
            f"from where the catch puts it: check the bone map (preset {rig.key})")


class CATCH_MOTION_OT_generate(bpy.types.Operator):
    """Simulate the catch and bake it as a new take on the active armature"""

    bl_idname = "catch_motion.generate"
    bl_label = "Generate Catch"
    bl_description = ("Simulate the catch and bake it as a new take (action, ball and markers) on the active "
                      "armature; another rig than the bundled catcher gets it retargeted through its bone map")
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.catch_motion
        made = ()
        try:
            made = default_throw_objects(context)
            armature, request, rig = catch_request(context)
            take, result = bake_request(context, armature, request, rig)
        except ValueError as e:
            scene_setup.remove_objects(made)
            self.report({'ERROR'}, describe_error(e))
            return {'CANCELLED'}
        takes.show_take(armature, take.action, context.scene)
        settings.last_result = take_summary(take, result)
        if made:
            self.report({'INFO'}, f"Added '{made[0].name}' and '{made[1].name}' for '{armature.name}' "
                                  "(move them to aim the throw)")
        self.report({'INFO'} if result.outcome == "caught" else {'WARNING'}, settings.last_result)
        warning = retarget_warning(armature, take, rig) if rig is not None else ""
        if warning:
            self.report({'WARNING'}, warning)
        return {'FINISHED'}
