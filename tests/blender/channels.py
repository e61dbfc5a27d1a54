"""F-curve access for the Blender tests, on both the slotted (4.4+) and the legacy action API."""

import numpy as np


def fcurves_of(obj):
    """The F-curves animating ``obj`` (through its slot's channelbag on Blender 4.4+)."""
    import bpy

    ad = obj.animation_data
    if bpy.app.version >= (4, 4, 0):
        from bpy_extras.anim_utils import animdata_get_channelbag_for_assigned_slot
        return animdata_get_channelbag_for_assigned_slot(ad).fcurves
    return ad.action.fcurves


def action_fcurves(action) -> list:
    """The F-curves of ``action`` (its first slot on Blender 4.4+)."""
    import bpy

    if bpy.app.version >= (4, 4, 0):
        from bpy_extras.anim_utils import action_get_channelbag_for_slot
        return list(action_get_channelbag_for_slot(action, action.slots[0]).fcurves)
    return list(action.fcurves)


def action_keys(action) -> np.ndarray:
    """All key coordinates of ``action``, shape (n, 2)."""
    return np.array([tuple(kp.co) for fc in action_fcurves(action) for kp in fc.keyframe_points])
