"""Blender side of Catch Motion: scene settings, the "Catch" sidebar panel, operators and baking.

Modules:

- ``properties``: ``scene.catch_motion`` (CatchSettings), the throw and catch options of the panel.
- ``scene_setup``: the bundled catcher rig (armature + mannequin), thrower and target empties, and the
  messages the panel shows for bad input.
- ``request``: the scene settings read into checked sim_core data (``ThrowSpec``, ``CatchConfig``, seed,
  the catcher frame and, for a foreign rig, its bone map): the checks on the armature and the throw.
- ``bake``: writes one simulated ``EpisodeResult`` as a take: a new Action, the ball, timeline markers.
- ``takes``: the armature's takes, the take list of the panel and switching between takes.
- ``preview``: viewport objects showing the predicted ball path and the planned interception.
- ``operators`` / ``panel``: thin UI layers over the plain functions above (the command-line entry reuses
  those functions directly).
- ``mocap``: reference mocap import and comparison; its own register() adds a sub-panel under "Catch".
- ``retarget``: bakes the catch onto a foreign rig (presets, mapping editor, retargeting); "Retarget"
  sub-panel.
- ``walk_op``: "Walk to Target", a baked walk to the target empty (to judge the gait by eye).
- ``train_op``: the timing-policy selector (``scene.catch_motion_policy``), the "Train Policy" operator and
  its "Timing Policy" sub-panel.
"""

from __future__ import annotations

import bpy

from . import cli, mocap, operators, panel, properties, retarget, takes, train_op, walk_op

_cli_handle = None
_CLASSES = (
    properties.CatchSettings,
    operators.CATCH_MOTION_OT_add_catcher,
    operators.CATCH_MOTION_OT_preview_throw,
    operators.CATCH_MOTION_OT_generate,
    panel.CATCH_MOTION_PT_catch,
)


def register():
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.catch_motion = bpy.props.PointerProperty(type=properties.CatchSettings)
    takes.register()
    mocap.register()   # after the main panel: its panel is a child of CATCH_MOTION_PT_catch
    retarget.register()
    train_op.register()   # after the main panel too (a sub-panel of it)
    walk_op.register()
    global _cli_handle
    _cli_handle = bpy.utils.register_cli_command(cli.CLI_ID, cli.execute)   # blender -b -c catch_motion ...


def unregister():
    global _cli_handle
    if _cli_handle is not None:
        bpy.utils.unregister_cli_command(_cli_handle)
        _cli_handle = None
    walk_op.unregister()
    train_op.unregister()
    retarget.unregister()
    mocap.unregister()
    takes.unregister()
    if hasattr(bpy.types.Scene, "catch_motion"):
        del bpy.types.Scene.catch_motion
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
