"""The "Catch" panel in the 3D View sidebar (View3D > Sidebar > Catch)."""

from __future__ import annotations

import bpy

from .takes import draw_takes


def draw_body(layout, context, armature) -> None:
    """The "Body" box: the simulated body's height and mass, read from the rig (or the bundled
    catcher's), with the Height and Mass overrides; a rig that cannot be measured shows why."""
    from ..sim_core.bodyspec import BodySpec
    from .request import rig_body
    from .scene_setup import describe_error, is_bundled_rig

    settings = context.scene.catch_motion
    box = layout.box()
    box.label(text="Body", icon='OUTLINER_OB_ARMATURE')
    bundled = BodySpec.bundled()
    bundled_text = f"Bundled catcher: {bundled.height:g} m, {bundled.mass:g} kg"
    if is_bundled_rig(armature):
        box.label(text=bundled_text)
        return
    box.prop(settings, "body_from_rig")
    if not settings.body_from_rig:
        box.label(text=f"{bundled_text}, fitted to the rig")
        return
    try:
        from .retarget import rig_map
        _, bones, _ = rig_map.resolve(armature)
        body = rig_body(context, armature, bones)
    except ValueError as e:
        box.label(text=describe_error(e)[:90], icon='ERROR')
        body = None
    if body is not None:
        spec, m = body.spec, body.measured
        box.label(text=f"Height {spec.height:.2f} m ({'override' if settings.use_body_height else 'from the rig'}), "
                       f"mass {spec.mass:.1f} kg ({'override' if settings.use_body_mass else 'BMI 22'})")
        if settings.use_body_height:
            box.label(text=f"The rig measures {m.height:.2f} m head to sole")
        guessed = [n.replace("_", " ") for n, v in spec.source.items() if v == "winter" and n != "foot"]
        if guessed:
            box.label(text=f"Winter's {', '.join(guessed)} (implausible on the rig)", icon='INFO')
    for use, value in (("use_body_height", "body_height"), ("use_body_mass", "body_mass")):
        row = box.row(heading=settings.bl_rna.properties[value].name)
        row.prop(settings, use, text="")
        sub = row.row()
        sub.active = getattr(settings, use)
        sub.prop(settings, value, text="")


class CATCH_MOTION_PT_catch(bpy.types.Panel):
    """Set up a throw, preview it and generate the catch"""

    bl_label = "Catch Motion"
    bl_idname = "CATCH_MOTION_PT_catch"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Catch"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.catch_motion
        layout.use_property_split = True
        layout.use_property_decorate = False

        layout.operator("catch_motion.add_catcher", icon='ARMATURE_DATA')
        active = context.view_layer.objects.active
        if active is None or active.type != 'ARMATURE':
            layout.label(text="Select the catcher armature", icon='INFO')

        box = layout.box()
        box.label(text="Throw", icon='FORCE_FORCE')
        box.prop(settings, "thrower")
        box.prop(settings, "target")
        box.prop(settings, "flight_time")
        box.prop(settings, "ball_mass")
        box.prop(settings, "ball_radius")

        box = layout.box()
        box.label(text="Catch", icon='VIEW_PAN')
        box.prop(settings, "strategy")
        box.prop(settings, "f_max")
        box.prop(settings, "seed")
        box.label(text=f"Frame rate: {context.scene.render.fps / context.scene.render.fps_base:g} fps (scene)")

        if active is not None and active.type == 'ARMATURE':
            draw_body(layout, context, active)

        row = layout.row(align=True)
        row.operator("catch_motion.preview_throw", icon='HIDE_OFF')
        row.operator("catch_motion.generate", icon='PLAY')
        layout.operator("catch_motion.walk_to_target", icon='MOD_DYNAMICPAINT')

        if settings.plan_text:
            col = layout.column(align=True)
            col.label(text=f"Plan: {settings.plan_text}")
            if settings.plan_strategy:
                col.label(text=f"Hands: {settings.plan_strategy}, time to interception "
                               f"{settings.plan_time:.2f} s")
        if settings.last_result:
            layout.label(text=f"Last: {settings.last_result}")
        if active is not None and active.type == 'ARMATURE':
            draw_takes(layout, active)
