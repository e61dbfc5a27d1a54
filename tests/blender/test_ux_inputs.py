"""Bad or awkward input in the Catch panel: a clear message in the panel's words, the scene unchanged.

A tilted or badly scaled catcher, a Thrower at an absurd place, a scene frame rate out of range, a Max
Hand Force of 0, Train Policy's Save As that cannot be written, and the tooltips of the operators.
"""

from __future__ import annotations

import math
import os
import time

import pytest


def snapshot(bpy):
    data = bpy.data
    return {"actions": sorted(data.actions.keys()), "objects": sorted(data.objects.keys()),
            "meshes": sorted(data.meshes.keys()), "curves": sorted(data.curves.keys()),
            "markers": sorted(m.name for m in bpy.context.scene.timeline_markers)}


def refused(bpy, op="generate") -> str:
    """Run the operator; it must be refused with an error and change nothing. Returns the message."""
    before = snapshot(bpy)
    with pytest.raises(RuntimeError) as e:
        getattr(bpy.ops.catch_motion, op)()
    assert snapshot(bpy) == before
    assert "Traceback" not in str(e.value)
    return str(e.value)


@pytest.fixture
def catcher(context):
    import bpy

    context.scene.cursor.location = (0.0, 0.0, 0.0)
    assert bpy.ops.catch_motion.add_catcher() == {'FINISHED'}
    return context.view_layer.objects.active


# ---- the catcher's transform ----------------------------------------------------------------------

@pytest.mark.parametrize("op", ["generate", "preview_throw", "walk_to_target"])
@pytest.mark.parametrize("axis", [0, 1])
def test_tilted_catcher_is_refused(context, catcher, op, axis):
    import bpy

    catcher.rotation_euler[axis] = math.radians(90.0)
    text = refused(bpy, op)
    assert f"Armature '{catcher.name}' does not stand upright" in text
    assert "Ctrl+A" in text


def test_catcher_turned_about_z_is_accepted(context, catcher):
    import bpy

    catcher.rotation_euler.z = math.radians(30.0)
    catcher.scale = (1.5, 1.5, 1.5)
    assert bpy.ops.catch_motion.preview_throw() == {'FINISHED'}


@pytest.mark.parametrize("scale, words", [
    ((0.0, 0.0, 0.0), "has the scale (0, 0, 0)"),
    ((1.0, 2.0, 1.0), "non-uniform scale (1, 2, 1)"),
    ((-1.0, -1.0, -1.0), "has the scale"),
])
@pytest.mark.parametrize("op", ["generate", "walk_to_target"])
def test_badly_scaled_catcher_is_refused(context, catcher, scale, words, op):
    import bpy

    catcher.scale = scale
    text = refused(bpy, op)
    assert words in text and "apply the scale (Ctrl+A > Scale)" in text
    assert "Release height" not in text and "inverse" not in text


# ---- the panel's words ----------------------------------------------------------------------------

def test_max_hand_force_zero_is_named_as_in_the_panel(context, catcher):
    import bpy

    context.scene.catch_motion.f_max = 0.0
    text = refused(bpy)
    assert "Max Hand Force 0 N must be above 0" in text and "f_max" not in text.lower()


def test_scene_frame_rate_out_of_range(context, catcher):
    import bpy

    context.scene.render.fps = 300
    text = refused(bpy)
    assert "The scene frame rate (300 fps) must be between 1 and 240" in text and "Frame Rate" in text
    assert "Fps 300" not in text


def test_active_empty_is_an_empty(context, catcher):
    import bpy

    context.view_layer.objects.active = context.scene.catch_motion.thrower
    assert "is an empty, not an armature" in refused(bpy)


@pytest.mark.parametrize("value", [math.nan, math.inf, 1e9])
@pytest.mark.parametrize("role, op", [("thrower", "generate"), ("target", "generate"), ("target", "walk_to_target")])
def test_thrower_or_target_at_an_absurd_place_is_named(context, catcher, role, op, value):
    import bpy

    obj = getattr(context.scene.catch_motion, role)
    obj.location.x = value
    text = refused(bpy, op)
    assert f"{role.title()} '{obj.name}' is at (" in text and "move it within 10 km" in text
    assert not any(len(word) > 20 for word in text.split())        # no 39-digit numbers


# ---- tooltips -------------------------------------------------------------------------------------

def test_operator_tooltips_are_one_clean_line(context):
    import bpy

    for name in ("generate", "add_throw_objects", "add_catcher", "preview_throw", "walk_to_target",
                 "train_policy", "mocap_import"):
        text = getattr(bpy.ops.catch_motion, name).get_rna_type().description
        assert text and "\n" not in text and "  " not in text, (name, text)


def test_mocap_settings_have_tooltips(context):
    props = context.scene.catch_motion_mocap.bl_rna.properties
    for name in ("units", "axis_forward", "axis_up", "placement"):
        assert props[name].description, name


# ---- Train Policy's output ------------------------------------------------------------------------

@pytest.mark.parametrize("where, words", [
    ("under_a_file", "is a file, not a folder"),
    ("proc", "Cannot save the policy in /proc"),
    ("folder", "is a folder"),
])
def test_train_policy_output_checked_before_training(context, tmp_path, where, words):
    import bpy

    afile = tmp_path / "a_file"
    afile.write_text("x")
    out = {"under_a_file": afile / "p.npz", "proc": "/proc/p.npz", "folder": tmp_path / "x.npz"}[where]
    if where == "folder":
        os.mkdir(out)
    context.scene.catch_motion_policy.train_out = str(out)
    t0 = time.perf_counter()
    with pytest.raises(RuntimeError, match=words):
        bpy.ops.catch_motion.train_policy(episodes=600)
    assert time.perf_counter() - t0 < 5.0                 # refused before any training


def test_train_policy_relative_path_in_an_unsaved_file(context, tmp_path, monkeypatch):
    import bpy

    monkeypatch.chdir(tmp_path)
    assert not bpy.data.filepath
    context.scene.catch_motion_policy.train_out = "//catch_policy.npz"
    with pytest.raises(RuntimeError, match="save the .blend file first or choose an absolute path"):
        bpy.ops.catch_motion.train_policy(episodes=1)
    assert not list(tmp_path.iterdir())
