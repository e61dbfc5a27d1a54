"""The takes of an armature, and switching between them without deleting anything.

A take ``Catch.NNN`` is an action carrying ``catch_motion_result`` (JSON) and a ball object
``Ball.Catch.NNN`` parented to the armature whose custom property ``catch_motion_take`` names the take
(see ``bake``). The armature's takes are the actions its balls name. ``show_take`` assigns one take's
action to the armature, shows that take's ball and hides every other take's ball of the armature in the
viewport and in renders (``hide_viewport``, ``hide_render``: the same at every frame), and sets the scene's
frame range to the take. Other actions, balls and markers stay as they are.

``Object.catch_motion_take_index`` is the index, in ``bpy.data.actions``, of the armature's current
action; setting it (clicking a row of the Catch panel's take list) calls ``show_take``. It is computed
from the armature, never stored, so it cannot go stale when actions are added or renamed.
"""

from __future__ import annotations

import json

import bpy
from bpy.props import IntProperty

from .bake import RESULT_PROPERTY

TAKE_PROPERTY = "catch_motion_take"   # on a take's ball: the take's name


def take_balls(armature) -> dict:
    """Take name -> ball object, for the balls parented to ``armature``."""
    return {child[TAKE_PROPERTY]: child for child in armature.children if TAKE_PROPERTY in child}


def armature_takes(armature) -> list:
    """The take actions of ``armature`` (those its balls name and that carry a result), by name."""
    actions = (bpy.data.actions.get(name) for name in take_balls(armature))
    return sorted((a for a in actions if a is not None and RESULT_PROPERTY in a), key=lambda a: a.name)


def take_info(action) -> dict:
    """The action's ``catch_motion_result`` as a dict ({} if it has none or it does not parse)."""
    try:
        info = json.loads(action.get(RESULT_PROPERTY, "{}"))
    except (TypeError, ValueError):
        return {}
    return info if isinstance(info, dict) else {}


def take_label(info: dict) -> str:
    """One row of the take list, e.g. "caught, right hand, frame 34" or "missed"."""
    outcome = info.get("outcome", "unknown")
    if outcome != "caught":
        return outcome
    strategy = info.get("strategy", "")
    hands = "both hands" if strategy == "both" else f"{strategy} hand"
    return f"{outcome}, {hands}, frame {info.get('catch_frame')}"


def current_take(armature):
    """The action the armature plays now (None without one)."""
    ad = armature.animation_data
    return ad.action if ad is not None else None


def _assign(armature, action) -> None:
    """Give ``armature`` the action ``action`` (and, on Blender 4.4+, the action's slot for objects)."""
    ad = armature.animation_data or armature.animation_data_create()
    ad.action = action
    slots = getattr(action, "slots", None)
    if slots is not None and ad.action_slot is None:
        ad.action_slot = next((s for s in slots if s.target_id_type == 'OBJECT'), None)


def show_take(armature, action, scene=None) -> None:
    """Make ``action`` (a take of ``armature``) the one it plays: assign it, show only its ball (viewport
    and render), and set ``scene``'s frame range (default: the current scene) to the take's frames."""
    name = take_info(action).get("take", action.name)
    if current_take(armature) != action:
        _assign(armature, action)
    for take, ball in take_balls(armature).items():
        hidden = take != name
        if ball.hide_viewport != hidden:
            ball.hide_viewport = hidden
        if ball.hide_render != hidden:
            ball.hide_render = hidden
    start, end = (int(round(f)) for f in action.frame_range)
    scene = scene or bpy.context.scene
    scene.frame_start, scene.frame_end = start, max(end, start)


def _get_index(obj) -> int:
    action = current_take(obj) if obj.type == 'ARMATURE' else None
    return bpy.data.actions.find(action.name) if action is not None else -1


def _set_index(obj, index: int) -> None:
    if obj.type != 'ARMATURE' or not 0 <= index < len(bpy.data.actions):
        return
    action = bpy.data.actions[index]
    if action in armature_takes(obj):
        show_take(obj, action)


class CATCH_MOTION_UL_takes(bpy.types.UIList):
    """The takes of the active armature: name | outcome, hands, catch frame. Clicking one plays it."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        split = layout.split(factor=0.35)
        split.label(text=item.name, icon='ACTION')
        split.label(text=take_label(take_info(item)))

    def filter_items(self, context, data, propname):
        actions = getattr(data, propname)
        arm = context.view_layer.objects.active
        names = set(take_balls(arm)) if arm is not None and arm.type == 'ARMATURE' else set()
        flags = [self.bitflag_filter_item if a.name in names and RESULT_PROPERTY in a else 0 for a in actions]
        return flags, []


def draw_takes(layout, armature) -> None:
    """The take list of ``armature`` in ``layout`` (nothing when it has no takes)."""
    if not take_balls(armature):
        return
    box = layout.box()
    box.label(text="Takes", icon='ACTION')
    box.template_list("CATCH_MOTION_UL_takes", "", bpy.data, "actions", armature, "catch_motion_take_index",
                      rows=3)


def register():
    bpy.utils.register_class(CATCH_MOTION_UL_takes)
    bpy.types.Object.catch_motion_take_index = IntProperty(
        name="Take", get=_get_index, set=_set_index,
        description="The take the armature plays; choosing one shows only its ball")


def unregister():
    if hasattr(bpy.types.Object, "catch_motion_take_index"):
        del bpy.types.Object.catch_motion_take_index
    bpy.utils.unregister_class(CATCH_MOTION_UL_takes)
