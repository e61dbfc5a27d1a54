"""Baking the simulated catch onto the animator's own rig (Rigify, Mixamo, BVH imports, custom rigs).

Modules: ``presets`` (bone-map presets as data files, detection from bone names; no bpy), ``solve`` (the
retargeting math in plain numpy: rest-pose offsets, root scaling, foot and hand IK, key reduction),
``apply`` (the rig's catcher frame, Blender-side evaluation and baking of the take), ``ui`` (per-rig
settings, the mapping editor and the "Retarget" sub-panel). See docs/retargeting.md.
"""

from __future__ import annotations


def register():
    from . import ui
    ui.register()


def unregister():
    from . import ui
    ui.unregister()
