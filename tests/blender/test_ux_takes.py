"""Takes the animator can switch: the Catch panel's take list, one ball shown per take, nothing deleted."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest


@pytest.fixture(scope="module")
def two_takes(bpy_session, catch_addon):
    """Add Catcher, Generate, move the thrower, Generate again: (armature, first action, second action)."""
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.catch_motion.add_catcher()
    arm = bpy.context.view_layer.objects.active
    actions = []
    for shift in (0.0, 1.0):
        bpy.context.scene.catch_motion.thrower.location.x += shift
        assert bpy.ops.catch_motion.generate() == {'FINISHED'}
        actions.append(arm.animation_data.action)
    first, second = actions
    return arm, first, second


def visible_balls(bpy, arm, frames=(1, 12, 30)) -> set:
    """Names of the take balls visible in the viewport and the render at every frame of ``frames``."""
    shown = set()
    for frame in frames:
        bpy.context.scene.frame_set(frame)
        for ball in (c for c in arm.children if "catch_motion_take" in c):
            if ball.visible_get() and not ball.hide_render:
                shown.add(ball.name)
            elif ball.name in shown:
                raise AssertionError(f"{ball.name} is visible at one frame and hidden at another")
    return shown


def test_only_the_newest_take_ball_is_shown(bpy_session, two_takes):
    arm, first, second = two_takes
    assert first != second and arm.animation_data.action == second
    assert visible_balls(bpy_session, arm) == {f"Ball.{second.name}"}


def test_choosing_a_take_plays_it_and_shows_only_its_ball(bpy_session, two_takes):
    bpy = bpy_session
    arm, first, second = two_takes
    counts = {k: len(getattr(bpy.data, k)) for k in ("actions", "objects", "meshes")}
    arm.catch_motion_take_index = bpy.data.actions.find(first.name)      # a click on the row
    assert arm.animation_data.action == first
    assert arm.catch_motion_take_index == bpy.data.actions.find(first.name)
    assert visible_balls(bpy, arm) == {f"Ball.{first.name}"}
    start, end = first.frame_range
    assert (bpy.context.scene.frame_start, bpy.context.scene.frame_end) == (round(start), round(end))
    assert {k: len(getattr(bpy.data, k)) for k in ("actions", "objects", "meshes")} == counts   # nothing deleted
    arm.catch_motion_take_index = bpy.data.actions.find(f"Ball.{second.name}")   # not a take: ignored
    assert arm.animation_data.action == first
    arm.catch_motion_take_index = bpy.data.actions.find(second.name)
    assert arm.animation_data.action == second and visible_balls(bpy, arm) == {f"Ball.{second.name}"}


def test_take_list_rows(bpy_session, two_takes):
    from bl_ext.dev.catch_motion.addon import takes

    arm, first, second = two_takes
    assert [a.name for a in takes.armature_takes(arm)] == [first.name, second.name]
    info = json.loads(first["catch_motion_result"])
    label = takes.take_label(info)
    assert label.startswith(info["outcome"])
    if info["outcome"] == "caught":
        assert f"frame {info['catch_frame']}" in label and "hand" in label
    assert takes.take_label({"outcome": "caught", "strategy": "both", "catch_frame": 31}) == \
        "caught, both hands, frame 31"
    assert takes.take_label({"outcome": "missed"}) == "missed"


def test_panel_draws_the_take_list(bpy_session, two_takes):
    """The Catch panel draws with the take list (a UIList over the armature's takes)."""
    from bl_ext.dev.catch_motion.addon import takes

    arm, first, second = two_takes

    class Row:
        def __init__(self):
            self.calls = []

        def __getattr__(self, name):
            def record(*args, **kwargs):
                self.calls.append((name, args, kwargs))
                return self
            return record

    layout = Row()
    takes.draw_takes(layout, arm)
    lists = [c for c in layout.calls if c[0] == "template_list"]
    assert lists and lists[0][1][0] == "CATCH_MOTION_UL_takes" and lists[0][1][5] == "catch_motion_take_index"
    ul = SimpleNamespace(bitflag_filter_item=1 << 30)
    flags, order = takes.CATCH_MOTION_UL_takes.filter_items(ul, bpy_session.context, bpy_session.data, "actions")
    chosen = {a.name for a, f in zip(bpy_session.data.actions, flags) if f}
    assert chosen == {first.name, second.name} and order == []
