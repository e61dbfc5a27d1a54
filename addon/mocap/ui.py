"""Panel, properties and operators of the mocap comparison (``scene.catch_motion_mocap``).

Thin layers over ``scene.py``: every operator reads the settings, calls one plain function with keyword
arguments and reports its error message. The sub-panel sits under the add-on's main panel
(``CATCH_MOTION_PT_catch``) when that is registered, else it stands alone in the "Catch" sidebar tab.
"""

from __future__ import annotations

import json
from pathlib import Path

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty,
                       PointerProperty, StringProperty)

from . import bonemap, bvh, metrics, scene

PARENT_PANEL = "CATCH_MOTION_PT_catch"
UNIT_ITEMS = (
    ('AUTO', "Auto", "Judge the units by the skeleton's size"),
    ('CMU', "CMU (x0.056444)", "CMU Graphics Lab BVH units"),
    ('METRES', "Metres", "The file is in metres"),
    ('CENTIMETRES', "Centimetres", "The file is in centimetres"),
    ('INCHES', "Inches", "The file is in inches"),
    ('CUSTOM', "Custom", "Metres per file unit given below"),
)
AXIS_ITEMS = tuple((a, a, f"File axis {a}") for a in ("X", "Y", "Z", "-X", "-Y", "-Z"))
PLACEMENT_ITEMS = (
    ('BESIDE', "Beside", "Stand the mocap next to the take (offset to the take's right)"),
    ('GHOST', "Ghost", "Overlay the mocap on the take, drawn as wire in front"),
)


def user_map_dir() -> str:
    """The extension's user folder for bone map presets (created on first use)."""
    try:
        return bpy.utils.extension_path_user(__package__.rsplit(".addon", 1)[0], path="bonemaps", create=True)
    except (ValueError, AttributeError):
        return ""


_MAP_ITEMS = []  # keep a reference: Blender needs the dynamic enum strings alive


def _map_items(self, context):
    _MAP_ITEMS.clear()
    for key, m in bonemap.available_maps(user_map_dir()).items():
        _MAP_ITEMS.append((key, m.name, f"Bone map {key}"))
    return _MAP_ITEMS


class CatchMotionBoneMapItem(bpy.types.PropertyGroup):
    """One row of the editable bone map: rig bone -> source joint."""

    bone: StringProperty(name="Rig Bone")
    source: StringProperty(name="Mocap Joint", description="Name of the matching joint in the BVH")


class CatchMotionMocapSettings(bpy.types.PropertyGroup):
    """Settings of the mocap comparison (``scene.catch_motion_mocap``)."""

    filepath: StringProperty(name="BVH", subtype='FILE_PATH', description="Reference mocap (.bvh)")
    ball_csv: StringProperty(name="Ball Track", subtype='FILE_PATH',
                             description="Optional ball-track CSV of the clip: its labelled contact is the catch")
    units: EnumProperty(name="Units", items=UNIT_ITEMS, default='AUTO',
                        description="Length unit of the BVH file, to read it in metres")
    custom_scale: FloatProperty(name="Scale", default=1.0, min=1e-6, precision=6,
                                description="Metres per file unit (Units: Custom)")
    axis_forward: EnumProperty(name="Forward", items=AXIS_ITEMS, default='-Z',
                               description="The file's axis that points forward (Blender's -Y)")
    axis_up: EnumProperty(name="Up", items=AXIS_ITEMS, default='Y',
                          description="The file's axis that points up (Blender's Z)")
    bone_map: EnumProperty(name="Bone Map", items=_map_items,
                           description="Joint correspondence from the rig to the mocap skeleton")
    bones: CollectionProperty(type=CatchMotionBoneMapItem, description="The edited bone map, one row per rig bone")
    bones_index: IntProperty(description="The chosen row of the edited bone map")
    preset_name: StringProperty(name="Preset", default="my_map", description="File name of the saved preset")
    placement: EnumProperty(name="Place", items=PLACEMENT_ITEMS, default='BESIDE',
                            description="Where the imported mocap stands: beside the take or over it")
    offset: FloatProperty(name="Offset", default=1.5, unit='LENGTH', description="Distance beside the take")
    take: PointerProperty(name="Take", type=bpy.types.Object, poll=lambda self, o: scene.take_info(o) is not None,
                          description="Baked take armature (default: the newest take)")
    mocap: PointerProperty(name="Mocap", type=bpy.types.Object,
                           poll=lambda self, o: o.type == 'ARMATURE' and scene.MOCAP_PROPERTY in o,
                           description="Imported mocap armature to compare")
    scale_by_height: BoolProperty(name="Scale by Height", default=False,
                                  description="Scale the mocap positions to the rig's body height before comparing")
    summary: StringProperty(name="Summary", default="", description="JSON figures of the last comparison")


def settings(context) -> CatchMotionMocapSettings:
    return context.scene.catch_motion_mocap


def current_map(s: CatchMotionMocapSettings) -> bonemap.BoneMap:
    """The edited rows if they were loaded, else the chosen map."""
    if len(s.bones):
        data = {"name": s.preset_name or "edited", "bones": {r.bone: r.source for r in s.bones}}
        return bonemap.check_map(data, "the edited bone map")
    maps = bonemap.available_maps(user_map_dir())
    if s.bone_map in maps:
        return maps[s.bone_map]
    raise ValueError("choose a bone map")


def fill_rows(s, bone_map: bonemap.BoneMap) -> None:
    s.bones.clear()
    for b in metrics.BODY_NAMES:
        row = s.bones.add()
        row.bone, row.source = b, bone_map.bones[b]


def _abs(path: str) -> str:
    return bpy.path.abspath(path) if path else ""


class CATCH_MOTION_OT_mocap_import(bpy.types.Operator):
    """Import reference mocap (BVH) with Blender's importer and place it beside or over the take"""

    bl_idname = "catch_motion.mocap_import"
    bl_label = "Import Mocap"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: StringProperty(subtype='FILE_PATH', options={'SKIP_SAVE'})
    filter_glob: StringProperty(default="*.bvh", options={'HIDDEN'})

    def invoke(self, context, event):
        if not settings(context).filepath:
            context.window_manager.fileselect_add(self)
            return {'RUNNING_MODAL'}
        return self.execute(context)

    def execute(self, context):
        s = settings(context)
        if self.filepath:
            s.filepath = self.filepath
        path = _abs(s.filepath)
        if not path:
            self.report({'ERROR'}, "choose a BVH file first")
            return {'CANCELLED'}
        try:
            bone_map = self.pick_map(s, path)
            arm = scene.import_mocap(context, path, bone_map=bone_map, units=s.units, custom_scale=s.custom_scale,
                                     axis_forward=s.axis_forward, axis_up=s.axis_up, placement=s.placement,
                                     offset=s.offset, take=s.take, ball_csv=_abs(s.ball_csv) or None,
                                     report=self.report)
        except (ValueError, RuntimeError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        s.mocap = arm
        return {'FINISHED'}


    def pick_map(self, s, path) -> bonemap.BoneMap:
        """The edited rows if loaded; else the chosen map if the file has its joints; else the best guess."""
        if len(s.bones):
            return current_map(s)
        clip = bvh.parse_bvh(path)
        maps = bonemap.available_maps(user_map_dir())
        chosen = maps.get(s.bone_map)
        if chosen is not None and all(v in clip.names for v in chosen.bones.values()):
            return chosen
        key, guessed = bonemap.guess_map(clip.names, user_map_dir())
        self.report({'INFO'}, f"using the bone map {guessed.name} for {Path(path).name}")
        return guessed


class CATCH_MOTION_OT_mocap_compare(bpy.types.Operator):
    """Measure the take against the mocap: per-frame errors keyed as custom properties, figures in the panel"""

    bl_idname = "catch_motion.mocap_compare"
    bl_label = "Compare"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        s = settings(context)
        try:
            cmp, frames = scene.compare_in_scene(context, s.mocap, s.take, scale_by_height=s.scale_by_height)
        except ValueError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        s.summary = s.mocap[scene.COMPARE_PROPERTY]
        d = json.loads(s.summary)
        self.report({'INFO'}, f"MPJPE {d['mpjpe_cm']} cm over {d['frames_compared']} frames; "
                              f"catch time difference {d['catch_time_diff']} s")
        return {'FINISHED'}


class CATCH_MOTION_OT_mocap_export_csv(bpy.types.Operator):
    """Write the per-frame metrics of the last comparison as CSV"""

    bl_idname = "catch_motion.mocap_export_csv"
    bl_label = "Export Metrics CSV"

    filepath: StringProperty(subtype='FILE_PATH', options={'SKIP_SAVE'})
    filter_glob: StringProperty(default="*.csv", options={'HIDDEN'})

    def invoke(self, context, event):
        if not self.filepath:
            self.filepath = "mocap_metrics.csv"
            context.window_manager.fileselect_add(self)
            return {'RUNNING_MODAL'}
        return self.execute(context)

    def execute(self, context):
        s = settings(context)
        if not self.filepath:
            self.report({'ERROR'}, "give a file path for the CSV")
            return {'CANCELLED'}
        try:
            cmp, frames = scene.compare_in_scene(context, s.mocap, s.take, scale_by_height=s.scale_by_height)
            path = _abs(self.filepath)
            metrics.write_csv(path, metrics.per_frame_columns(cmp), frame_offset=int(frames[0]))
        except (ValueError, OSError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        self.report({'INFO'}, f"wrote {path}")
        return {'FINISHED'}


class CATCH_MOTION_OT_mocap_load_map(bpy.types.Operator):
    """Load the chosen bone map into the editable rows"""

    bl_idname = "catch_motion.mocap_load_map"
    bl_label = "Edit Map"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        s = settings(context)
        maps = bonemap.available_maps(user_map_dir())
        if s.bone_map not in maps:
            self.report({'ERROR'}, "choose a bone map")
            return {'CANCELLED'}
        fill_rows(s, maps[s.bone_map])
        return {'FINISHED'}


class CATCH_MOTION_OT_mocap_save_map(bpy.types.Operator):
    """Save the edited bone map as a user preset (in the extension's user folder)"""

    bl_idname = "catch_motion.mocap_save_map"
    bl_label = "Save Preset"

    def execute(self, context):
        s = settings(context)
        folder = user_map_dir()
        if not folder:
            self.report({'ERROR'}, "the extension has no user folder (is it installed as an extension?)")
            return {'CANCELLED'}
        try:
            path = bonemap.save_user_map(current_map(s), folder, s.preset_name)
        except (ValueError, OSError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        self.report({'INFO'}, f"saved {path}")
        return {'FINISHED'}


class CATCH_MOTION_PT_mocap(bpy.types.Panel):
    """Reference mocap: import, bone map, compare, figures."""

    bl_label = "Mocap Comparison"
    bl_idname = "CATCH_MOTION_PT_mocap"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Catch"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        s = settings(context)
        lay = self.layout
        lay.use_property_split = True
        col = lay.column()
        col.prop(s, "filepath")
        col.prop(s, "ball_csv")
        col.prop(s, "units")
        if s.units == 'CUSTOM':
            col.prop(s, "custom_scale")
        row = col.row(align=True)
        row.prop(s, "axis_forward")
        row.prop(s, "axis_up")
        col.prop(s, "placement")
        if s.placement == 'BESIDE':
            col.prop(s, "offset")
        col.prop(s, "take")
        col.operator(CATCH_MOTION_OT_mocap_import.bl_idname, icon='IMPORT')
        col.separator()
        col.prop(s, "mocap")
        col.prop(s, "scale_by_height")
        row = col.row(align=True)
        row.operator(CATCH_MOTION_OT_mocap_compare.bl_idname, icon='DRIVER_DISTANCE')
        row.operator(CATCH_MOTION_OT_mocap_export_csv.bl_idname, text="CSV", icon='EXPORT')
        if s.summary:
            d = json.loads(s.summary)
            box = lay.box()
            box.label(text=f"MPJPE {d.get('mpjpe_cm')} cm ({d.get('frames_compared')} frames)")
            box.label(text=f"Catch time difference {d.get('catch_time_diff')} s")
            for key, label, unit in (("hand_speed_at_catch", "Hand speed", "m/s"),
                                     ("hand_height_at_catch", "Hand height", "m"),
                                     ("give_m", "Give", "m"), ("give_s", "Give time", "s")):
                v = d.get(key) or {}
                box.label(text=f"{label}: sim {v.get('sim')} / mocap {v.get('mocap')} {unit}")
            realism = d.get("realism") or {}
            sim, person = realism.get("sim") or {}, realism.get("mocap") or {}
            for key, label, unit in (("peak_hand_speed_lead", "Peak hand speed before contact", "s"),
                                     ("hand_speed_at_contact", "Hand speed at contact", "m/s"),
                                     ("gaze_error_deg", "Gaze off the ball", "deg")):
                box.label(text=f"{label}: sim {sim.get(key)} / mocap {person.get(key)} {unit}")
            box.label(text="Per-frame curves: cm_* properties of the mocap (Graph Editor)")


class CATCH_MOTION_PT_mocap_bones(bpy.types.Panel):
    """The editable joint correspondence."""

    bl_label = "Bone Map"
    bl_idname = "CATCH_MOTION_PT_mocap_bones"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Catch"
    bl_parent_id = "CATCH_MOTION_PT_mocap"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        s = settings(context)
        lay = self.layout
        row = lay.row(align=True)
        row.prop(s, "bone_map", text="")
        row.operator(CATCH_MOTION_OT_mocap_load_map.bl_idname, text="", icon='GREASEPENCIL')
        for r in s.bones:
            lay.prop(r, "source", text=r.bone)
        if len(s.bones):
            row = lay.row(align=True)
            row.prop(s, "preset_name", text="")
            row.operator(CATCH_MOTION_OT_mocap_save_map.bl_idname, icon='FILE_TICK')


CLASSES = (
    CatchMotionBoneMapItem,
    CatchMotionMocapSettings,
    CATCH_MOTION_OT_mocap_import,
    CATCH_MOTION_OT_mocap_compare,
    CATCH_MOTION_OT_mocap_export_csv,
    CATCH_MOTION_OT_mocap_load_map,
    CATCH_MOTION_OT_mocap_save_map,
    CATCH_MOTION_PT_mocap,
    CATCH_MOTION_PT_mocap_bones,
)


def register():
    # A sub-panel of the main "Catch Motion" panel when that exists (register this after it).
    if hasattr(bpy.types, PARENT_PANEL):
        CATCH_MOTION_PT_mocap.bl_parent_id = PARENT_PANEL
    elif "bl_parent_id" in CATCH_MOTION_PT_mocap.__dict__:
        del CATCH_MOTION_PT_mocap.bl_parent_id
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.catch_motion_mocap = PointerProperty(type=CatchMotionMocapSettings)


def unregister():
    if hasattr(bpy.types.Scene, "catch_motion_mocap"):
        del bpy.types.Scene.catch_motion_mocap
    for cls in reversed(CLASSES):
        if getattr(cls, "is_registered", False):
            bpy.utils.unregister_class(cls)
