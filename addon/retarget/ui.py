"""Retarget settings of a rig (``object.catch_motion_retarget``), the mapping editor and the sub-panel.

Each armature keeps its own settings, saved in the .blend: the preset (Auto detects it from the bone
names), an optional edited mapping (a list of catcher body <-> rig bone rows; when it has rows it is used
instead of the preset), the contact fixes and key reduction. ``rig_map`` reads them into a bone map.
Edited mappings are saved as user presets (JSON) in the extension's user folder, ``presets/`` (see
``rig_map.user_preset_dir``).
"""

from __future__ import annotations

import zlib

import bpy
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ...sim_core.model import BODY_NAMES
from .. import scene_setup
from ..request import catcher_frame_of
from ..scene_setup import CatchInputError, describe_error, is_bundled_rig
from . import presets
from .rig_map import AUTO, all_presets, resolve, user_preset_dir

PARENT_PANEL = "CATCH_MOTION_PT_catch"


_PRESET_ITEMS = []   # Blender needs the strings of a dynamic enum kept alive


def _enum_number(key: str) -> int:
    """A stable number per preset key: Blender stores a dynamic enum's number, so a preset added later
    must not shift the choice of saved files to another preset."""
    return zlib.crc32(key.encode("utf-8")) & 0x3FFFFFFF or 1


def _preset_items(self, context):
    _PRESET_ITEMS.clear()
    _PRESET_ITEMS.append((AUTO, "Auto", "Detect the preset from the rig's bone names", 'NONE', 0))
    for key, p in all_presets().items():
        _PRESET_ITEMS.append((key, p.name, p.description or f"Preset {key}", 'NONE', _enum_number(key)))
    return _PRESET_ITEMS


class CatchMotionRetargetBone(bpy.types.PropertyGroup):
    """One row of the mapping: a simulated body and the rig bone that carries it."""

    body: StringProperty(name="Body", description="Body of the simulated catcher")
    bone: StringProperty(name="Bone", description="Bone of this rig that follows the body")


class CatchMotionRetargetSettings(bpy.types.PropertyGroup):
    """How a catch is baked onto this (foreign) armature."""

    preset: EnumProperty(name="Preset", items=_preset_items,
                         description="Bone map from the catcher's bodies to this rig's bones")
    bones: CollectionProperty(type=CatchMotionRetargetBone)
    bones_index: IntProperty()
    source_preset: StringProperty(name="Loaded From", default="",
                                  description="Preset the edited rows were loaded from")
    preset_name: StringProperty(name="Name", default="my_rig", description="Name of the saved user preset")
    pin_feet: BoolProperty(name="Pin Feet", default=True,
                           description="Leg IK so the rig's planted feet stay planted")
    hand_to_ball: BoolProperty(name="Hand to Ball", default=True,
                               description="Arm IK so the ball ends in the rig's catching hand")
    reduce_keys: BoolProperty(name="Reduce Keys", default=False,
                              description="Drop keys that linear interpolation reproduces within the tolerance")
    key_tolerance: FloatProperty(name="Tolerance", default=0.002, min=0.0, soft_max=0.05, precision=4,
                                 description="Largest change a dropped key may cause (quaternion units, "
                                             "about 0.11 degree per 0.001; metres for the root)")


def retarget_settings(obj) -> CatchMotionRetargetSettings:
    return obj.catch_motion_retarget


def _foreign_armature(context):
    obj = context.view_layer.objects.active
    return obj if obj is not None and obj.type == 'ARMATURE' else None


class CATCH_MOTION_OT_retarget_load(bpy.types.Operator):
    """Fill the mapping rows from the chosen preset (Auto: the detected one) to edit them"""

    bl_idname = "catch_motion.retarget_load"
    bl_label = "Edit Mapping"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        arm = _foreign_armature(context)
        if arm is None:
            self.report({'ERROR'}, "Select an armature")
            return {'CANCELLED'}
        s = retarget_settings(arm)
        available = all_presets()
        names = [b.name for b in arm.data.bones]
        m = (presets.detect(names, available) if s.preset == AUTO or s.preset not in available
             else presets.match(available[s.preset], names))
        s.bones.clear()
        for body in BODY_NAMES:
            row = s.bones.add()
            row.body, row.bone = body, m.bones.get(body) or ""
        s.source_preset = m.preset.key
        text = f"Loaded {m.preset.name}: {m.found} of {len(BODY_NAMES)} bones found"
        self.report({'INFO'} if m.complete else {'WARNING'}, text)
        return {'FINISHED'}


class CATCH_MOTION_OT_retarget_clear(bpy.types.Operator):
    """Forget the edited rows and use the preset again"""

    bl_idname = "catch_motion.retarget_clear"
    bl_label = "Use Preset"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        arm = _foreign_armature(context)
        if arm is not None:
            retarget_settings(arm).bones.clear()
        return {'FINISHED'}


class CATCH_MOTION_OT_retarget_save_preset(bpy.types.Operator):
    """Save the edited mapping as a user preset (JSON in the extension's user folder)"""

    bl_idname = "catch_motion.retarget_save_preset"
    bl_label = "Save Preset"
    bl_options = {'REGISTER'}

    def execute(self, context):
        arm = _foreign_armature(context)
        if arm is None or not len(retarget_settings(arm).bones):
            self.report({'ERROR'}, "Nothing to save: click Edit Mapping first")
            return {'CANCELLED'}
        s = retarget_settings(arm)
        source = all_presets().get(s.source_preset)
        try:
            path = presets.save_user_preset(s.preset_name.strip(), {r.body: r.bone for r in s.bones},
                                            user_preset_dir(), properties=source.properties if source else None)
        except (ValueError, OSError) as e:
            self.report({'ERROR'}, describe_error(e))
            return {'CANCELLED'}
        s.preset = presets.USER_PREFIX + path.stem
        self.report({'INFO'}, f"Saved preset '{s.preset_name}' to {path}")
        return {'FINISHED'}


class CATCH_MOTION_OT_add_throw_objects(bpy.types.Operator):
    """Add a thrower and a target for the active rig, placed as Add Catcher places them"""

    bl_idname = "catch_motion.add_throw_objects"
    bl_label = "Add Thrower and Target"
    bl_description = ("Add a thrower 6 m in front of the active rig and a target beside its right shoulder, "
                      "as Add Catcher places them")
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        arm = _foreign_armature(context)
        try:
            if arm is None:
                raise CatchInputError("Select the armature that should catch")
            frame, _ = catcher_frame_of(context, arm)
        except ValueError as e:
            self.report({'ERROR'}, describe_error(e))
            return {'CANCELLED'}
        thrower, target = scene_setup.add_throw_objects(context, frame)
        self.report({'INFO'}, f"Added '{thrower.name}' and '{target.name}' for '{arm.name}'")
        return {'FINISHED'}


class CATCH_MOTION_UL_retarget_bones(bpy.types.UIList):
    """Rows of the mapping: catcher body | rig bone (searchable in the rig's bones)."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        arm = context.view_layer.objects.active
        row = layout.row(align=True)
        split = row.split(factor=0.4)
        split.label(text=item.body)
        if arm is not None and arm.type == 'ARMATURE':
            icon = 'BONE_DATA' if item.bone in arm.data.bones else 'ERROR'
            split.prop_search(item, "bone", arm.data, "bones", text="", icon=icon)
        else:
            split.prop(item, "bone", text="")


class CATCH_MOTION_PT_retarget(bpy.types.Panel):
    """Bake the catch onto this rig: bone map, contact fixes, key reduction"""

    bl_label = "Retarget"
    bl_idname = "CATCH_MOTION_PT_retarget"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Catch"
    bl_parent_id = PARENT_PANEL

    @classmethod
    def poll(cls, context):
        arm = _foreign_armature(context)
        return arm is not None and not is_bundled_rig(arm)

    def draw(self, context):
        layout = self.layout
        arm = _foreign_armature(context)
        s = retarget_settings(arm)
        settings = context.scene.catch_motion
        if settings.thrower is None or settings.target is None:
            layout.operator("catch_motion.add_throw_objects", icon='EMPTY_AXIS')
        layout.prop(s, "preset")
        if len(s.bones):
            layout.template_list("CATCH_MOTION_UL_retarget_bones", "", s, "bones", s, "bones_index", rows=6)
            row = layout.row(align=True)
            row.prop(s, "preset_name", text="")
            row.operator("catch_motion.retarget_save_preset", icon='FILE_TICK')
            layout.operator("catch_motion.retarget_clear", icon='X')
        else:
            try:
                key, _, _ = resolve(arm)
                layout.label(text=f"Uses: {all_presets()[key].name}", icon='CHECKMARK')
            except (ValueError, KeyError) as e:
                layout.label(text=describe_error(e)[:80], icon='ERROR')
            layout.operator("catch_motion.retarget_load", icon='GREASEPENCIL')
        col = layout.column(heading="Fix")
        col.prop(s, "pin_feet")
        col.prop(s, "hand_to_ball")
        row = layout.row(heading="Keys")
        row.prop(s, "reduce_keys", text="Reduce")
        sub = row.row()
        sub.active = s.reduce_keys
        sub.prop(s, "key_tolerance")


CLASSES = (
    CatchMotionRetargetBone,
    CatchMotionRetargetSettings,
    CATCH_MOTION_OT_retarget_load,
    CATCH_MOTION_OT_retarget_clear,
    CATCH_MOTION_OT_retarget_save_preset,
    CATCH_MOTION_OT_add_throw_objects,
    CATCH_MOTION_UL_retarget_bones,
    CATCH_MOTION_PT_retarget,
)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Object.catch_motion_retarget = bpy.props.PointerProperty(type=CatchMotionRetargetSettings)


def unregister():
    if hasattr(bpy.types.Object, "catch_motion_retarget"):
        del bpy.types.Object.catch_motion_retarget
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
