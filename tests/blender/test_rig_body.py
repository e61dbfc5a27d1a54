"""The animator's rig gives the simulated body: Generate Catch on a rig measures its height and segment
lengths through the bone map, simulates a body of that size and proportions and bakes it without a
kinematic lean.

A Rigify rig generated from the human metarig (1.98 m) is scaled to 1.55 m and to 1.95 m (object scale):
each catches a reach-tier throw placed for its size (arrival height and sideways offset scaled by
height / 1.75 m, as the standard suite scales them), the catching hand's DEF bones (hand, palm,
fingers) are within 3 cm of the ball's surface at the catch frame, the recorded body is as tall as the rig (within 2 cm) and no lean is added.
The Mixamo test rig gets its own body too; Height and Mass overrides are recorded as the user's; a rig
too tall for the body's range or with a zero-length forearm is refused with a message and nothing is
made; the bundled rig keeps the bundled body.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from conftest import ADDON_MODULE
from test_retarget_rigs import (HAND_TO_SURFACE, append_rig, generate_on, hand_chain, hand_gap,  # noqa: F401
                                mixamo_armature, place_throw, rigify_blend, sample, snapshot)

HEIGHT_TOLERANCE = 0.02   # m, the recorded body's height to the rig's own
RIGIFY_HEIGHT = 1.983     # m, the human metarig's standing height as measured (head top above the hips,
                          # legs along their bones, ankle above the heel pivot)


def rig_height(armature) -> float:
    """m, the rig's own height measured here without the add-on: the highest deform bone point above the
    lowest bone point, world z (the add-on's standing height differs from it by the legs' slant, 4 mm on
    the metarig)."""
    mw = armature.matrix_world
    tops = [(mw @ p).z for b in armature.data.bones if b.use_deform for p in (b.head_local, b.tail_local)]
    lows = [(mw @ p).z for b in armature.data.bones for p in (b.head_local, b.tail_local)]
    return max(tops) - min(lows)


def fair_arrival(height: float, sideways: float = -0.3, up: float = 1.25) -> tuple:
    """A reach-tier arrival point for a body ``height`` m tall: the bundled catcher's point scaled."""
    k = height / 1.75
    return (sideways * k, 0.0, up * k)


def scaled_rigify(bpy, context, path, height: float):
    """The generated Rigify rig scaled (object scale) so that it stands ``height`` m tall."""
    rig = append_rig(bpy, context, path, "RigifyRig")
    s = height / rig_height(rig)
    rig.scale = (s, s, s)
    context.view_layer.update()
    return rig


@pytest.fixture(scope="module", params=[1.55, 1.95], ids=["155cm", "195cm"])
def sized_take(request, bpy_session, catch_addon, rigify_blend):
    bpy = bpy_session
    height = request.param
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = scaled_rigify(bpy, context, rigify_blend, height)
    place_throw(context, rig, fair_arrival(height))
    take = generate_on(context, rig)
    take["height"] = rig_height(rig)
    return take


def test_sized_rigify_rig_catches_with_its_own_body(bpy_session, sized_take):
    info = sized_take["info"]
    assert info["outcome"] == "caught", info
    body = info["body"]
    assert abs(body["height"] - sized_take["height"]) <= HEIGHT_TOLERANCE, (body["height"], sized_take["height"])
    assert body["source"]["height"] == "rig" and body["source"]["upper_arm"] == "rig"
    assert body["mass"] == pytest.approx(22.0 * body["height"] ** 2, abs=0.1)
    assert info["retarget"]["max_lean_deg"] == 0.0
    assert info["retarget"]["root_scale"] == pytest.approx(1.0, abs=0.02)    # the body's legs are the rig's
    side = {"left": "L", "right": "R"}.get(info["strategy"], "R")
    rig = sized_take["armature"]
    hand = hand_chain(rig, f"DEF-hand.{side}")       # DEF-hand and its palm, finger and thumb bones
    s = sample(bpy_session.context, sized_take, hand)
    f = info["catch_frame"] - sized_take["frames"].start
    gap, bone = hand_gap(s, f, hand, info["throw"]["ball"]["radius"])
    assert gap <= HAND_TO_SURFACE, f"{bone}, the nearest hand bone, {gap * 100:.1f} cm from the ball's surface"


def test_sized_bodies_scale_their_segments(sized_take):
    body = sized_take["info"]["body"]
    k = body["height"] / RIGIFY_HEIGHT
    seg = body["segments"]
    assert seg["thigh"] == pytest.approx(0.536 * k, rel=0.01)           # the metarig's own thigh
    assert seg["upper_arm"] == pytest.approx(0.289 * k, rel=0.01)
    assert body["source"]["foot"] == "winter"


def test_mixamo_rig_gives_its_body(bpy_session, catch_addon):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = mixamo_armature(context, prefix="mixamorig1:")
    place_throw(context, rig, (0.3, 0.0, 1.3))
    take = generate_on(context, rig)
    body = take["info"]["body"]
    assert abs(body["height"] - rig_height(rig)) <= HEIGHT_TOLERANCE
    assert body["segments"]["forearm"] == pytest.approx(0.26, abs=0.002)   # 26 cm in MIXAMO_BONES
    assert take["info"]["retarget"]["max_lean_deg"] == 0.0
    assert take["info"]["outcome"] == "caught", take["info"]


def test_overrides_and_bundled_body(bpy_session, catch_addon):
    """Height and Mass overrides are the user's (the rig's proportions stay); Body from Rig off gives the
    bundled body; the bundled rig always has the bundled body."""
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    request = importlib.import_module(ADDON_MODULE + ".addon.request")
    rig = mixamo_armature(context)
    place_throw(context, rig, (0.3, 0.0, 1.3))
    context.view_layer.objects.active = rig
    settings = context.scene.catch_motion
    settings.use_body_height, settings.body_height = True, 1.60
    settings.use_body_mass, settings.body_mass = True, 58.0
    _, req, target = request.catch_request(context)
    body = req.config.body
    assert (body.height, body.mass) == (1.60, 58.0)
    assert body.source["height"] == "user" and body.source["mass"] == "user" and body.source["thigh"] == "rig"
    assert body.thigh == pytest.approx(0.43 * 1.60 / 1.74, abs=0.002)
    assert target.body == body and not target.options.reach_assist
    settings.use_body_height = settings.use_body_mass = False
    settings.body_from_rig = False
    _, req, target = request.catch_request(context)
    assert target.body is None and target.options.reach_assist
    assert req.config.body.height == 1.75 and req.config.body.mass == 70.0
    settings.body_from_rig = True
    assert bpy.ops.catch_motion.add_catcher() == {'FINISHED'}
    _, req, target = request.catch_request(context)
    assert target is None and req.config.body.height == 1.75


def test_rig_too_tall_is_refused(bpy_session, catch_addon, rigify_blend):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = scaled_rigify(bpy, context, rigify_blend, 2.6)
    settings = context.scene.catch_motion
    settings.body_from_rig = False                   # only to place the throw: its frame needs no body
    place_throw(context, rig, fair_arrival(2.0))
    settings.body_from_rig = True
    context.view_layer.objects.active = rig
    before = snapshot(bpy)
    with pytest.raises(RuntimeError) as err:
        bpy.ops.catch_motion.generate()
    text = str(err.value)
    assert "The height of 'RigifyRig' (2.60 m, head to sole) is outside 1.2-2.3 m" in text, text
    assert "override Height in Catch > Body" in text
    assert snapshot(bpy) == before
    settings.use_body_height, settings.body_height = True, 1.9
    try:
        assert bpy.ops.catch_motion.preview_throw() == {'FINISHED'}      # the override makes it usable
    finally:
        settings.use_body_height = False


def test_zero_length_forearm_is_refused(bpy_session, catch_addon):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = mixamo_armature(context)
    place_throw(context, rig, (0.3, 0.0, 1.3))
    context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    eb = rig.data.edit_bones
    eb["mixamorig:LeftHand"].head = eb["mixamorig:LeftForeArm"].head.copy()
    bpy.ops.object.mode_set(mode='OBJECT')
    context.view_layer.objects.active = rig
    before = snapshot(bpy)
    with pytest.raises(RuntimeError) as err:
        bpy.ops.catch_motion.generate()
    text = str(err.value)
    assert "Cannot measure the body of 'MixamoRig'" in text
    assert "'mixamorig:LeftForeArm' (forearm.L) and 'mixamorig:LeftHand' (hand.L)" in text, text
    assert snapshot(bpy) == before


def test_measure_math():
    """``measure.measure`` on hand-made points: lengths, height and the sole."""
    measure = importlib.import_module(ADDON_MODULE + ".addon.retarget.measure")
    joints = {"pelvis": (0, 0, 1.0), "torso": (0, 0, 1.1), "head": (0, 0, 1.5),
              "upper_arm.L": (0.2, 0, 1.45), "forearm.L": (0.2, 0, 1.15), "hand.L": (0.2, 0, 0.9),
              "upper_arm.R": (-0.2, 0, 1.45), "forearm.R": (-0.2, 0, 1.15), "hand.R": (-0.2, 0, 0.9),
              "thigh.L": (0.1, 0, 0.95), "shin.L": (0.1, 0, 0.5), "foot.L": (0.1, 0, 0.1),
              "thigh.R": (-0.1, 0, 0.95), "shin.R": (-0.1, 0, 0.5), "foot.R": (-0.1, 0, 0.1)}
    pts = measure.RigPoints(
        joints={k: np.array(v, float) for k, v in joints.items()}, bones={k: k for k in joints},
        head=np.array([[0, 0, 1.5], [0, 0, 1.8]], float),
        hands={s: np.array([[x, 0, 0.9], [x, 0, 0.72]], float) for s, x in (("L", 0.2), ("R", -0.2))},
        feet={s: np.array([[x, 0, 0.1], [x, -0.2, 0.02], [x, 0.05, 0.0]], float) for s, x in (("L", 0.1), ("R", -0.1))})
    m = measure.measure(pts)
    assert m.height == pytest.approx(1.8) and m.sole == pytest.approx(0.0)
    expect = {"upper_arm": 0.3, "forearm": 0.25, "hand": 0.18, "thigh": 0.45, "shin": 0.4,
              "shoulder_width": 0.4, "hip_width": 0.2, "trunk": 0.5, "neck": 0.05}
    assert m.lengths == pytest.approx(expect)
    spec = measure.body_spec(m, height=1.62)
    assert spec.height == 1.62 and spec.thigh == pytest.approx(0.45 * 0.9)
    assert spec.mass == pytest.approx(22.0 * 1.62 ** 2, abs=0.05)


def panel_text(context) -> dict:
    """Draw the Catch panel into a recording layout: {"labels": [...], "props": [...]}."""
    from bl_ext.dev.catch_motion.addon.panel import CATCH_MOTION_PT_catch

    seen = {"labels": [], "props": []}

    class Layout:
        use_property_split = use_property_decorate = False
        active = True

        def __getattr__(self, name):
            return lambda *a, **k: self

        def label(self, text="", **kw):
            seen["labels"].append(text)
            return self

        def prop(self, data, name, **kw):
            assert name in data.bl_rna.properties, name
            seen["props"].append(name)
            return self

    class Panel:
        layout = Layout()

    CATCH_MOTION_PT_catch.draw(Panel(), context)
    return seen


def test_panel_shows_the_rig_body(bpy_session, catch_addon):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    rig = mixamo_armature(context)
    context.view_layer.objects.active = rig
    shown = panel_text(context)
    assert "Height 1.74 m (from the rig), mass 66.7 kg (BMI 22)" in shown["labels"], shown
    assert {"body_from_rig", "use_body_height", "body_height", "use_body_mass", "body_mass"} <= set(shown["props"])
    settings = context.scene.catch_motion
    settings.use_body_height, settings.body_height = True, 1.8
    shown = panel_text(context)
    assert "Height 1.80 m (override), mass 71.3 kg (BMI 22)" in shown["labels"], shown
    assert "The rig measures 1.74 m head to sole" in shown["labels"]
    settings.body_height = 2.5
    shown = panel_text(context)
    assert any("Height 2.50 m is outside 1.2-2.3 m" in t for t in shown["labels"]), shown
    settings.use_body_height = False
    assert bpy.ops.catch_motion.add_catcher() == {'FINISHED'}
    assert "Bundled catcher: 1.75 m, 70 kg" in panel_text(context)["labels"]


def test_a_step_catch_leans_only_without_the_rig_body(bpy_session, catch_addon, rigify_blend):
    """A throw 1 m to the side of the metarig: its own body catches it with no lean; the bundled body's
    motion, fitted to the rig's relatively shorter arm, needs the kinematic lean (``reach_assist``)."""
    bpy = bpy_session
    lean = {}
    for from_rig in (True, False):
        bpy.ops.wm.read_homefile(use_empty=True)
        context = bpy.context
        rig = append_rig(bpy, context, rigify_blend, "RigifyRig")
        context.scene.catch_motion.body_from_rig = from_rig
        place_throw(context, rig, (-1.0, 0.0, 1.2))
        take = generate_on(context, rig)
        assert take["info"]["outcome"] == "caught", take["info"]
        lean[from_rig] = take["info"]["retarget"]["max_lean_deg"]
        assert take["info"]["body"]["height"] == pytest.approx(1.983 if from_rig else 1.75, abs=0.002)
        frame = place_throw(context, rig, (-1.0, 0.0, 1.2))
        assert frame.to_scale()[0] == pytest.approx(1.0, abs=1e-6)          # the frame is rigid either way
        # the bundled body's legs are 15 % shorter than the metarig's: its root motion is scaled up
        assert take["info"]["retarget"]["root_scale"] == pytest.approx(1.0 if from_rig else 1.152, abs=0.01)
    assert lean[True] == 0.0 and lean[False] > 5.0, lean


def test_height_override_reads_the_scene_at_that_size(bpy_session, catch_addon):
    """Height 1.60 m on the 1.74 m Mixamo rig: the catcher frame is scaled 1.74 / 1.60, so the rig, the
    throw objects and the ball are read at the character's given size; the body still has the rig's
    proportions and the bake needs neither a root scale nor a lean."""
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    request = importlib.import_module(ADDON_MODULE + ".addon.request")
    rig = mixamo_armature(context)
    settings = context.scene.catch_motion
    settings.use_body_height, settings.body_height = True, 1.60
    frame = place_throw(context, rig, (0.3 * 1.6 / 1.75, 0.0, 1.3 * 1.6 / 1.75))
    assert frame.to_scale()[0] == pytest.approx(1.7412 / 1.60, abs=1e-3)
    _, req, _ = request.catch_request(context)
    assert req.throw.to_dict()["release"] == pytest.approx([0.0, -6.0, 1.6], abs=1e-4)
    take = generate_on(context, rig)
    info = take["info"]
    assert info["outcome"] == "caught", info
    assert info["body"]["height"] == 1.60 and info["body"]["source"]["height"] == "user"
    assert info["retarget"]["root_scale"] == pytest.approx(1.0, abs=0.01)
    assert info["retarget"]["max_lean_deg"] == 0.0
    assert take["ball"].matrix_world.to_scale()[0] == pytest.approx(1.7412 / 1.60, abs=1e-3)
