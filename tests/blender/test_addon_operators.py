"""The add-on through its operators: register/unregister, add_catcher, preview_throw, generate, bad input.

Runs in this process with the bpy module (see conftest.py). ``generate`` runs the real simulation
(sim_core.episode.simulate), so the catch tests check physics and baking together.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import ADDON_MODULE, disable_addon, enable_addon
from channels import action_keys, fcurves_of

BONES = ("pelvis", "torso", "head", "upper_arm.L", "forearm.L", "hand.L", "upper_arm.R", "forearm.R",
         "hand.R", "thigh.L", "shin.L", "foot.L", "thigh.R", "shin.R", "foot.R")
OPERATORS = ["add_catcher", "generate", "preview_throw"]


def snapshot(bpy):
    """Names of everything an operator could create, to check that a cancelled one made nothing."""
    data = bpy.data
    return {
        "actions": sorted(data.actions.keys()), "objects": sorted(data.objects.keys()),
        "meshes": sorted(data.meshes.keys()), "curves": sorted(data.curves.keys()),
        "markers": sorted(m.name for m in bpy.context.scene.timeline_markers),
    }


@pytest.fixture
def catcher(context):
    """add_catcher at the origin; returns the armature (active)."""
    assert context.scene.catch_motion.thrower is None
    assert context.active_object is None
    context.scene.cursor.location = (0.0, 0.0, 0.0)
    import bpy

    assert bpy.ops.catch_motion.add_catcher() == {'FINISHED'}
    return context.view_layer.objects.active


@pytest.fixture(scope="module")
def generated(bpy_session, catch_addon):
    """One default generate on a fresh catcher: (armature, action, ball, catch frame). Shared (slow)."""
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.context.scene.render.fps = 30
    bpy.ops.catch_motion.add_catcher()
    arm = bpy.context.view_layer.objects.active
    assert bpy.ops.catch_motion.generate() == {'FINISHED'}
    action = arm.animation_data.action
    info = json.loads(action["catch_motion_result"])
    ball = bpy.data.objects["Ball." + action.name]
    return {"armature": arm, "action": action, "ball": ball, "info": info, "bpy": bpy}


# ---- register / unregister ------------------------------------------------------------------------

def state(bpy):
    return {
        "enabled": ADDON_MODULE in bpy.context.preferences.addons,
        "scene_prop": hasattr(bpy.types.Scene, "catch_motion"),
        "operators": sorted(dir(bpy.ops.catch_motion)),
        "panel": hasattr(bpy.types, "CATCH_MOTION_PT_catch"),
        "classes": sorted(n for n in dir(bpy.types) if n.startswith(("CATCH_MOTION", "CatchMotion", "CatchSettings"))),
    }


def test_register_unregister_twice(bpy_session, catch_addon):
    bpy = bpy_session
    on = state(bpy)
    assert on["enabled"] and on["scene_prop"] and on["panel"]
    assert set(OPERATORS) <= set(on["operators"])
    for _ in range(2):
        disable_addon(bpy)
        assert state(bpy) == {"enabled": False, "scene_prop": False, "operators": [], "panel": False,
                              "classes": []}
        enable_addon(bpy)
        assert state(bpy) == on


def test_panel_draws_existing_settings(context, catcher):
    """Draw the panel into a recording layout: every property it shows exists, every operator is ours."""
    import bpy
    from bl_ext.dev.catch_motion.addon.panel import CATCH_MOTION_PT_catch

    seen = {"props": [], "ops": []}

    class Layout:
        use_property_split = use_property_decorate = False

        def __getattr__(self, name):
            return lambda *a, **k: self

        def prop(self, data, name, **kw):
            assert name in data.bl_rna.properties, name
            seen["props"].append(name)
            return self

        def operator(self, idname, **kw):
            assert idname.split(".")[1] in dir(bpy.ops.catch_motion), idname
            seen["ops"].append(idname)
            return self

    class Panel:
        layout = Layout()

    CATCH_MOTION_PT_catch.draw(Panel(), context)
    assert {"thrower", "target", "flight_time", "ball_mass", "ball_radius", "strategy", "f_max",
            "seed"} <= set(seen["props"])
    assert set(OPERATORS) <= {op.split(".")[1] for op in seen["ops"]}
    assert CATCH_MOTION_PT_catch.bl_category == "Catch" and CATCH_MOTION_PT_catch.bl_space_type == 'VIEW_3D'


# ---- add_catcher ----------------------------------------------------------------------------------

def test_add_catcher_builds_rig_mannequin_and_aim(context, catcher):
    import bpy

    arm = catcher
    assert arm.type == 'ARMATURE' and arm.name == "Catcher"
    assert sorted(arm.data.bones.keys()) == sorted(BONES)
    assert arm.data.bones["hand.L"].parent.name == "forearm.L"
    assert all(pb.rotation_mode == 'QUATERNION' for pb in arm.pose.bones)
    mannequin = next(o for o in bpy.data.objects if o.type == 'MESH' and o.parent == arm)
    mods = [m for m in mannequin.modifiers if m.type == 'ARMATURE']
    assert len(mods) == 1 and mods[0].object == arm
    assert sorted(g.name for g in mannequin.vertex_groups) == sorted(BONES)
    for v in mannequin.data.vertices:   # every vertex follows exactly one bone, fully
        assert len(v.groups) == 1 and v.groups[0].weight == 1.0
    used = {mannequin.vertex_groups[g.group].name for v in mannequin.data.vertices for g in v.groups}
    assert used == set(BONES)
    s = context.scene.catch_motion
    thrower, target = s.thrower, s.target
    assert thrower.name == "Catch Thrower" and target.name == "Catch Target"
    assert thrower.location.y < -4.0 and 1.2 < thrower.location.z < 2.0        # in front (-Y)
    assert abs(target.location.y) < 1e-6 and 0.9 < target.location.z < 1.6     # frontal plane
    assert 0.0 < abs(target.location.x) <= 0.5                                   # reach tier


def test_add_catcher_at_cursor(context):
    import bpy

    context.scene.cursor.location = (2.0, -1.0, 0.5)
    bpy.ops.catch_motion.add_catcher()
    arm = context.view_layer.objects.active
    assert tuple(arm.location) == pytest.approx((2.0, -1.0, 0.5))
    assert context.scene.catch_motion.thrower.location.x == pytest.approx(2.0)


# ---- bad input ------------------------------------------------------------------------------------

def _expect_error(bpy, match: str, op="generate"):
    """Run the operator; it must report an error matching ``match`` and change nothing."""
    before = snapshot(bpy)
    with pytest.raises(RuntimeError, match=match):
        getattr(bpy.ops.catch_motion, op)()
    assert snapshot(bpy) == before


@pytest.mark.parametrize("op", ["generate", "preview_throw"])
@pytest.mark.parametrize("flight_time", [0.0, -1.0, math.nan, 1e6])
def test_bad_flight_time(context, catcher, op, flight_time):
    import bpy

    context.scene.catch_motion.flight_time = flight_time
    _expect_error(bpy, "(?i)flight time", op)


def test_ball_released_inside_the_body(context, catcher):
    import bpy

    context.scene.catch_motion.thrower.location = (0.05, -0.1, 1.2)
    _expect_error(bpy, "inside the catcher's body")


def test_absurd_throw_speed(context, catcher):
    import bpy

    context.scene.catch_motion.thrower.location = (0.0, -300.0, 1.6)
    _expect_error(bpy, "speed")


@pytest.mark.parametrize("field,value,match", [
    ("ball_mass", 0.0, "mass"), ("ball_mass", 500.0, "mass"), ("ball_radius", math.nan, "(?i)radius"),
    ("ball_radius", 2.0, "radius"), ("f_max", -1.0, "Max Hand Force"), ("f_max", math.inf, "(?i)hand force"),
])
def test_bad_ball_and_force(context, catcher, field, value, match):
    import bpy

    setattr(context.scene.catch_motion, field, value)
    _expect_error(bpy, match)


def test_thrower_missing(context, catcher):
    import bpy

    context.scene.catch_motion.thrower = None
    _expect_error(bpy, "Thrower")


def test_no_active_object(context, catcher):
    import bpy

    context.view_layer.objects.active = None
    _expect_error(bpy, "No active object")


def test_active_object_not_an_armature(context, catcher):
    import bpy

    context.view_layer.objects.active = context.scene.catch_motion.thrower
    _expect_error(bpy, "not an armature")
    _expect_error(bpy, "not an armature", "preview_throw")


def test_armature_lacking_bones(context, catcher):
    import bpy

    catcher.data.bones["hand.L"].name = "Hand_L"
    catcher.data.bones["foot.R"].name = "Foot_R"
    _expect_error(bpy, r"lacks the bones hand\.L, foot\.R")


# ---- the throw in the catcher frame ---------------------------------------------------------------

def test_throw_is_read_in_the_catcher_frame(context, catcher):
    """Moving and turning the whole setup (armature, thrower, target) leaves the simulated throw as is."""
    from mathutils import Matrix
    from bl_ext.dev.catch_motion.addon import request

    before = request.request_from_settings(context, catcher).throw
    s = context.scene.catch_motion
    move = Matrix.Translation((3.0, 1.0, 0.2)) @ Matrix.Rotation(math.radians(90.0), 4, 'Z')
    for obj in (catcher, s.thrower, s.target):
        obj.matrix_world = move @ obj.matrix_world
    after = request.request_from_settings(context, catcher).throw
    assert np.allclose(after.release, before.release, atol=1e-5)
    assert np.allclose(after.velocity, before.velocity, atol=1e-5)
    # Turning only the catcher changes the throw it sees: the thrower is no longer in front.
    catcher.rotation_euler.z += math.radians(90.0)
    turned = request.request_from_settings(context, catcher).throw
    assert abs(turned.release[1]) < 1.0 and abs(turned.release[0]) > 5.0


def test_settings_reach_the_request(context, catcher):
    from bl_ext.dev.catch_motion.addon import request

    s = context.scene.catch_motion
    s.strategy, s.f_max, s.seed, s.ball_mass, s.ball_radius, s.flight_time = 'LEFT', 12.0, 5, 0.2, 0.05, 1.2
    context.scene.render.fps, context.scene.render.fps_base = 60, 1.0
    req = request.request_from_settings(context, catcher)
    assert (req.config.strategy, req.config.f_max, req.config.fps, req.seed) == ("left", 12.0, 60.0, 5)
    assert (req.throw.ball.mass, req.throw.ball.radius) == pytest.approx((0.2, 0.05))
    target = np.array(s.target.location)
    assert np.allclose(req.throw.position(1.2), target, atol=1e-4)


# ---- preview --------------------------------------------------------------------------------------

def test_preview_draws_path_and_interception(context, catcher):
    import bpy

    assert bpy.ops.catch_motion.preview_throw() == {'FINISHED'}
    s = context.scene.catch_motion
    assert s.plan_strategy in ("left", "right", "both") and 0.3 < s.plan_time < 2.0
    names = {"Catch Preview Path", "Catch Preview Hand", "Catch Preview COM"}
    assert names <= set(bpy.data.objects.keys())
    path = bpy.data.objects["Catch Preview Path"]
    assert path.type == 'CURVE' and len(path.data.splines) > 3 and path.parent == catcher
    # The red hand point lies on the drawn path (both in the catcher frame).
    pts = np.array([tuple(p.co)[:3] for sp in path.data.splines for p in sp.points])
    hand = np.array(bpy.data.objects["Catch Preview Hand"].location)
    assert np.min(np.linalg.norm(pts - hand, axis=1)) < 0.1
    before = len(bpy.data.objects)
    assert bpy.ops.catch_motion.preview_throw() == {'FINISHED'}          # replaces, not adds
    assert len(bpy.data.objects) == before
    assert not any(n.endswith(".001") for n in bpy.data.objects.keys())
    s.strategy = 'LEFT'
    assert bpy.ops.catch_motion.preview_throw() == {'FINISHED'}
    assert s.plan_strategy == "left"


def test_preview_of_a_far_throw_shows_the_walk_to_the_standing_point(context, catcher):
    import bpy

    s = context.scene.catch_motion
    s.target.location, s.flight_time = (1.8, -0.2, 1.4), 1.6        # 1.8 m to the catcher's left
    assert bpy.ops.catch_motion.preview_throw() == {'FINISHED'}
    assert s.plan_strategy == "left" and "after walking" in s.plan_text
    assert bpy.data.objects["Catch Preview COM"].location.x > 0.3    # the red disc where the body stands


# ---- generate -------------------------------------------------------------------------------------

def test_generate_keys_every_bone_every_frame(generated):
    bpy, arm, action = generated["bpy"], generated["armature"], generated["action"]
    scene = bpy.context.scene
    assert action.name == "Catch.001"
    n = scene.frame_end - scene.frame_start + 1
    assert n > 30
    frames = np.arange(scene.frame_start, scene.frame_end + 1, dtype=float)
    curves = {(fc.data_path, fc.array_index): fc for fc in fcurves_of(arm)}
    for bone in BONES:
        keys = [(f'pose.bones["{bone}"].rotation_quaternion', k) for k in range(4)]
        if bone == "pelvis":
            keys += [(f'pose.bones["{bone}"].location', k) for k in range(3)]
        for key in keys:
            co = np.zeros(2 * len(curves[key].keyframe_points))
            curves[key].keyframe_points.foreach_get("co", co)
            assert np.array_equal(co[0::2], frames), key
    info = generated["info"]
    for key in ("outcome", "strategy", "catch_frame", "throw", "seed", "policy", "version"):
        assert key in info
    assert len(fcurves_of(generated["ball"])) == 3
    markers = [m.name for m in scene.timeline_markers]
    assert "Catch.001 throw" in markers
    assert scene.catch_motion.last_result.startswith("Catch.001: ")


def _segment_gap(centre, head, tail, radius) -> float:
    """Distance (m) from a ball's surface to the segment head-tail (negative if the ball overlaps it)."""
    u = np.clip(np.dot(centre - head, tail - head) / np.dot(tail - head, tail - head), 0.0, 1.0)
    return float(np.linalg.norm(head + u * (tail - head) - centre) - radius)


def _box_gap(centre, frame, half, radius) -> float:
    """Distance (m) from a ball's surface to a box with world 4x4 ``frame`` and half extents ``half``."""
    local = frame[:3, :3].T @ (centre - frame[:3, 3])
    return float(np.linalg.norm(np.maximum(np.abs(local) - half, 0.0)) - radius)


def test_default_throw_is_caught_hand_at_ball(generated, core):
    """At the catch frame the catching hand bone lies within 3 cm of the ball's surface, and from then
    on the ball stays in the hand (its surface within 1.5 cm of the hand's box, as simulated)."""
    from mathutils import Matrix, Quaternion

    bpy, arm, ball, info = generated["bpy"], generated["armature"], generated["ball"], generated["info"]
    assert info["outcome"] == "caught", info
    assert "Catch.001 catch" in [m.name for m in bpy.context.scene.timeline_markers]
    radius = info["throw"]["ball"]["radius"]
    sides = {"left": ["L"], "right": ["R"], "both": ["L", "R"]}[info["strategy"]]
    model = core.model.load_model()
    _, rest_quat = core.model.rest_frames(model)
    scene = bpy.context.scene
    world = arm.matrix_world
    for frame in range(info["catch_frame"], scene.frame_end + 1):
        scene.frame_set(frame)
        centre = np.array(ball.matrix_world.translation)
        bone_gaps, box_gaps = [], []
        for side in sides:
            name = f"hand.{side}"
            pb = arm.pose.bones[name]
            bone_gaps.append(_segment_gap(centre, np.array(world @ pb.head), np.array(world @ pb.tail), radius))
            # The simulated hand frame from the bone: undo the bone's rest orientation, apply the body's.
            body_rest = Quaternion(rest_quat[core.model.BODY_NAMES.index(name)]).to_matrix().to_4x4()
            body = world @ pb.matrix @ pb.bone.matrix_local.to_quaternion().to_matrix().to_4x4().inverted() @ body_rest
            body.translation = (world @ pb.matrix).translation
            geom = model.geom(name)
            box = np.array(body @ Matrix.Translation(tuple(geom.pos)) @ Quaternion(tuple(geom.quat)).to_matrix().to_4x4())
            box_gaps.append(_box_gap(centre, box, np.array(geom.size), radius))
        if frame == info["catch_frame"]:
            assert min(bone_gaps) <= 0.03, ("catch frame", frame, bone_gaps)
        assert min(box_gaps) <= 0.015, ("held", frame, box_gaps)


def test_second_generate_keeps_the_first_take(generated):
    bpy, arm, first = generated["bpy"], generated["armature"], generated["action"]
    first_keys = action_keys(first)
    first_ball = generated["ball"]
    bpy.context.view_layer.objects.active = arm
    bpy.context.scene.catch_motion.seed = 1
    assert bpy.ops.catch_motion.generate() == {'FINISHED'}
    second = arm.animation_data.action
    assert second.name == "Catch.002" and second != first
    assert first.name in bpy.data.actions and first.use_fake_user
    assert first_ball.name in bpy.data.objects and "Ball.Catch.002" in bpy.data.objects
    assert json.loads(first["catch_motion_result"])["take"] == "Catch.001"
    assert json.loads(second["catch_motion_result"])["seed"] == 1
    assert np.array_equal(action_keys(first), first_keys)
