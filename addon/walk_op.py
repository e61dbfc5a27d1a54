"""Operator ``catch_motion.walk_to_target``: the catcher walks to the target empty and stands, baked as a
take ("Walk.NNN"), so the gait can be seen and judged by eye."""

from __future__ import annotations

import math

import bpy
from mathutils import Vector

from . import bake, keys
from .request import check_armature, object_place, scene_fps
from .scene_setup import CatchInputError, describe_error


def walk_target(armature, target) -> tuple[float, float]:
    """The target object's position in the catcher frame (x, y) m: where the COM should end up."""
    if target is None:
        raise CatchInputError("No target: set the Target object in the Catch panel")
    local = object_place(armature, target, "Target")
    return float(local[0]), float(local[1])


def target_heading(armature, target) -> float:
    """The target object's facing in the catcher frame, degrees: the heading its -Y axis points to
    (0 faces the catcher's -Y, positive turns toward +X), as ``sim_core.walking.walk_to`` takes it."""
    rot = armature.matrix_world.to_3x3().normalized().inverted() @ target.matrix_world.to_3x3().normalized()
    fwd = rot @ Vector((0.0, -1.0, 0.0))
    return math.degrees(math.atan2(fwd.x, -fwd.y))


def next_walk_name() -> str:
    """``Walk.NNN``, one above the highest among the file's actions."""
    numbers = [int(a.name[5:8]) for a in bpy.data.actions
               if a.name.startswith("Walk.") and a.name[5:8].isdigit()]
    return f"Walk.{max(numbers, default=0) + 1:03d}"


class CATCH_MOTION_OT_walk_to_target(bpy.types.Operator):
    """Walk the catcher to the target empty and stand there, baked as a new take"""

    bl_idname = "catch_motion.walk_to_target"
    bl_label = "Walk to Target"
    bl_options = {'REGISTER', 'UNDO'}

    face_target: bpy.props.BoolProperty(
        name="Face Target's Direction",
        description="End facing the way the target object's -Y axis points (rotate the target about Z)",
        default=False)

    def execute(self, context):
        from ..sim_core.walking import walk_to
        try:
            armature = check_armature(context.view_layer.objects.active)
            target = context.scene.catch_motion.target
            xy = walk_target(armature, target)
            heading = target_heading(armature, target) if self.face_target else None
            result = walk_to(xy, heading, fps=scene_fps(context.scene))
            keys.check_result(result)
        except ValueError as e:
            self.report({'ERROR'}, describe_error(e))
            return {'CANCELLED'}
        name = next_walk_name()
        take = bake.bake_take(armature, result, scene=context.scene, name=name)
        bpy.data.objects.remove(take.ball)            # a walk has no ball
        bpy.data.actions.remove(take.ball_action)
        d = result.diagnostics
        self.report({'INFO'} if result.outcome == "arrived" else {'WARNING'},
                    f"{name}: {result.outcome}, {d['position_error'] * 100:.0f} cm from the target after "
                    f"{d['steps']} steps, heading off by {d['heading_error_deg']:.0f} deg; "
                    f"stance foot slip {d['mean_stance_slip'] * 100:.1f} cm")
        return {'FINISHED'}


def register():
    bpy.utils.register_class(CATCH_MOTION_OT_walk_to_target)


def unregister():
    bpy.utils.unregister_class(CATCH_MOTION_OT_walk_to_target)
