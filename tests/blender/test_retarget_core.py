"""Retargeting pieces on their own: presets and detection, the mapping editor and user presets, the
math (shortest arcs, two-bone IK, key reduction) and the retarget of the bundled rig onto itself."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest

from conftest import ADDON_MODULE

BODIES = ("pelvis", "torso", "head", "upper_arm.L", "forearm.L", "hand.L", "upper_arm.R", "forearm.R",
          "hand.R", "thigh.L", "shin.L", "foot.L", "thigh.R", "shin.R", "foot.R")


@pytest.fixture(scope="module")
def rt(catch_addon):
    class NS:
        presets = importlib.import_module(ADDON_MODULE + ".addon.retarget.presets")
        solve = importlib.import_module(ADDON_MODULE + ".addon.retarget.solve")
        apply = importlib.import_module(ADDON_MODULE + ".addon.retarget.apply")
        ui = importlib.import_module(ADDON_MODULE + ".addon.retarget.ui")
    return NS


# ---- presets -----------------------------------------------------------------------------------------

def test_bundled_presets(rt):
    p = rt.presets.available_presets()
    assert {"catcher", "rigify_fk", "rigify_def", "mixamo", "cmu", "smpl"} <= set(p)
    for preset in p.values():
        assert set(preset.bones) == set(BODIES)
    assert p["catcher"].bones == {b: b for b in BODIES}
    assert p["rigify_fk"].properties["upper_arm_parent.L"] == {"IK_FK": 1.0}


def rigify_names():
    limbs = [f"{k}{b}.{s}" for s in "LR" for b in ("upper_arm", "forearm", "hand", "thigh", "shin", "foot")
             for k in ("DEF-", "ORG-", "MCH-", "")]
    fk = [f"{b}_fk.{s}" for s in "LR" for b in ("upper_arm", "forearm", "hand", "thigh", "shin", "foot")]
    spine = ["root", "torso", "hips", "chest", "neck", "head"] + [f"DEF-spine{x}" for x in ("", ".001", ".002",
                                                                                             ".003", ".006")]
    return limbs + fk + spine


@pytest.mark.parametrize("names, key", [
    (lambda: rigify_names(), "rigify_fk"),
    (lambda: [n for n in rigify_names() if n.startswith("DEF-")], "rigify_def"),
    (lambda: ["mixamorig5:" + n for n in ("Hips", "Spine", "Spine1", "Neck", "LeftArm", "LeftForeArm", "LeftHand",
                                         "RightArm", "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg",
                                         "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot")], "mixamo"),
    (lambda: list(BODIES) + ["extra"], "catcher"),
])
def test_detect(rt, names, key):
    names = names()
    m = rt.presets.detect(names, rt.presets.available_presets())
    assert m.preset.key == key
    assert m.complete and not m.missing
    assert set(m.bones.values()) <= set(names)


def test_detect_incomplete_lists_missing(rt):
    names = ["mixamorig:" + n for n in ("Hips", "Spine", "Neck", "LeftArm", "LeftForeArm", "RightArm",
                                        "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg", "LeftFoot",
                                        "RightUpLeg", "RightLeg")]
    m = rt.presets.detect(names, rt.presets.available_presets())
    assert m.preset.key == "mixamo" and not m.complete
    assert m.missing == ["mixamorig:LeftHand (hand.L)", "mixamorig:RightFoot (foot.R)"]


def test_user_preset_round_trip(rt, tmp_path):
    bones = {b: f"my_{b}" for b in BODIES}
    path = rt.presets.save_user_preset("My Rig", bones, tmp_path)
    assert path.name == "My_Rig.json"
    p = rt.presets.available_presets(tmp_path)
    assert p["user:My_Rig"].bones == bones and p["user:My_Rig"].name == "My Rig"
    m = rt.presets.detect(list(bones.values()), p)
    assert m.preset.key == "user:My_Rig" and m.complete
    with pytest.raises(ValueError, match="hand.L"):
        rt.presets.save_user_preset("bad", {**bones, "hand.L": ""}, tmp_path)
    (tmp_path / "broken.json").write_text("{not json")
    assert "user:broken" not in rt.presets.available_presets(tmp_path)    # skipped, not fatal


# ---- math --------------------------------------------------------------------------------------------

def test_arc(rt):
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    a[0], b[0] = (0, 0, 1), (0, 0, -1)                       # opposite
    a[1], b[1] = (1, 0, 0), (2, 0, 0)                        # same
    r = rt.solve.arc(a, b)
    out = np.einsum("fij,fj->fi", r, a)
    np.testing.assert_allclose(out / np.linalg.norm(out, axis=1)[:, None],
                               b / np.linalg.norm(b, axis=1)[:, None], atol=1e-9)
    np.testing.assert_allclose(r @ np.swapaxes(r, 1, 2), np.broadcast_to(np.eye(3), r.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-9)


def test_two_bone_ik(rt):
    f = 20
    p1 = np.zeros((f, 3))
    p2 = np.tile([0.0, -0.02, -0.45], (f, 1))
    p3 = np.tile([0.0, 0.0, -0.9], (f, 1))
    rng = np.random.default_rng(2)
    goal = rng.uniform(-0.5, 0.5, size=(f, 3))
    goal[:, 2] -= 0.3
    goal[0] = (0.0, 0.0, -3.0)                               # out of reach
    r1, r2 = rt.solve.two_bone_ik(p1, p2, p3, goal, np.tile([0.0, -1.0, 0.0], (f, 1)))
    knee = p1 + np.einsum("fij,fj->fi", r1, p2 - p1)
    end = knee + np.einsum("fij,fj->fi", r2 @ r1, p3 - p2)
    np.testing.assert_allclose(np.linalg.norm(knee - p1, axis=1), 0.45044, atol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(end - knee, axis=1), 0.45044, atol=1e-4)
    reach = np.linalg.norm(goal, axis=1) < 0.9
    np.testing.assert_allclose(end[reach], goal[reach], atol=1e-6)
    assert np.allclose(end[0], (0.0, 0.0, -0.9), atol=1e-3)   # straight towards the far goal


def test_reduce_keys(rt):
    t = np.arange(100, dtype=float)
    line = np.column_stack([0.5 * t, -t])
    assert list(rt.solve.reduce_keys(line, 1e-6)) == [0, 99]
    wave = np.column_stack([np.sin(t / 30.0), np.cos(t / 45.0)])
    keep = rt.solve.reduce_keys(wave, 0.01)
    assert 2 < len(keep) < 30 and keep[0] == 0 and keep[-1] == 99
    approx = np.column_stack([np.interp(t, keep, wave[keep, k]) for k in range(2)])
    assert np.max(np.abs(approx - wave)) <= 0.01
    assert len(rt.solve.reduce_keys(wave, 0.0)) == 100


# ---- the bundled rig retargeted onto itself ---------------------------------------------------------

def test_identity_retarget(rt, context):
    """The bundled rig is its own target: joints land on the simulated bodies, rotations match bake.py."""
    import bpy

    throws = importlib.import_module(ADDON_MODULE + ".sim_core.throws")
    episode = importlib.import_module(ADDON_MODULE + ".sim_core.episode")
    config = importlib.import_module(ADDON_MODULE + ".sim_core.config")

    bpy.ops.catch_motion.add_catcher()
    arm = context.view_layer.objects.active
    throw = throws.ThrowSpec.aimed(np.array([0.0, -6.0, 1.6]), np.array([-0.3, 0.0, 1.3]), 1.0)
    result = episode.simulate(throw, config.CatchConfig(fps=30), seed=0)
    bones = {b: b for b in BODIES}
    frame = rt.apply.catcher_frame(arm, bones)
    np.testing.assert_allclose(np.array(frame), np.eye(4), atol=1e-5)      # the catcher frame is its space
    rig = rt.apply.rig_rest(arm, bones, frame)
    poses = rt.solve.retarget(result, rig, rt.apply.source_tails())
    assert poses.scale == pytest.approx(1.0, abs=1e-5)
    order = [list(result.body_names).index(b) for b in BODIES]
    np.testing.assert_allclose(poses.heads, np.asarray(result.body_pos)[:, order], atol=2e-3)
    bake = importlib.import_module(ADDON_MODULE + ".addon.bake")
    channels = bake.pose_channels(arm, result)
    q0 = rt.solve.quat_to_matrix(np.asarray(result.body_quat)[:, order])
    for body in ("forearm.R", "shin.L", "head"):
        i = BODIES.index(body)
        rest = np.array([list(r) for r in arm.data.bones[body].matrix_local])[:3, :3]
        expected = q0[:, i] @ rt.solve.quat_to_matrix(np.asarray(result.rest_quat)[order][i]).T @ rest
        np.testing.assert_allclose(poses.rotations[:, i], expected, atol=2e-3)
    assert set(channels) == set(BODIES)


# ---- mapping editor and user presets --------------------------------------------------------------------

def test_mapping_editor_and_user_preset(rt, context):
    import bpy
    from test_retarget_rigs import mixamo_armature

    arm = mixamo_armature(context, prefix="mixamorig:")
    s = arm.catch_motion_retarget
    assert s.preset == 'AUTO' and len(s.bones) == 0
    assert rt.ui.resolve(arm)[0] == "mixamo"
    assert rt.ui.CATCH_MOTION_PT_retarget.poll(context)
    assert bpy.ops.catch_motion.retarget_load() == {'FINISHED'}
    assert [r.body for r in s.bones] == list(BODIES)
    assert s.source_preset == "mixamo"
    row = next(r for r in s.bones if r.body == "torso")
    row.bone = "mixamorig:Spine1"                                       # the animator's choice
    key, bones, _ = rt.ui.resolve(arm)
    assert key == "edited" and bones["torso"] == "mixamorig:Spine1"
    s.preset_name = "Mixamo upper spine"
    assert bpy.ops.catch_motion.retarget_save_preset() == {'FINISHED'}
    folder = rt.ui.user_preset_dir()
    data = json.loads(open(f"{folder}/Mixamo_upper_spine.json").read())
    assert data["bones"]["torso"] == "mixamorig:Spine1"
    assert s.preset == "user:Mixamo_upper_spine"
    assert bpy.ops.catch_motion.retarget_clear() == {'FINISHED'}
    assert len(s.bones) == 0
    assert rt.ui.resolve(arm)[1]["torso"] == "mixamorig:Spine1"       # the saved preset is used
    s.preset = "rigify_fk"
    with pytest.raises(ValueError, match=r"lacks the bones .*upper_arm_fk\.L \(upper_arm\.L\)"):
        rt.ui.resolve(arm)


def test_user_preset_dir_is_the_extension_user_folder(rt, catch_addon):
    import os

    folder = rt.ui.user_preset_dir()
    assert os.path.isdir(folder)
    assert folder.replace(os.sep, "/").endswith("dev/catch_motion/presets")


def test_reach_assist_leans_only_when_short(rt):
    """A wrist goal beyond the arm: the torso leans about the waist until the shoulder is within reach."""
    s = rt.solve
    heads = np.zeros((3, 15, 3))
    idx = s.INDEX
    rest = np.zeros((15, 3))
    rest[idx["torso"]] = (0.0, 0.0, 1.0)
    rest[idx["upper_arm.R"]] = (-0.2, 0.0, 1.4)
    rest[idx["forearm.R"]] = (-0.2, 0.0, 1.1)
    rest[idx["hand.R"]] = (-0.2, 0.0, 0.85)
    mats = np.tile(np.eye(4), (15, 1, 1))
    mats[:, :3, 3] = rest
    rig = s.RigRest(matrices=mats, tails=rest + (0.0, 0.0, -0.1))
    heads[:] = rest
    goal = np.array([[-0.2, -0.4, 1.4], [-0.2, -0.62, 1.4], [-0.2, -5.0, 1.4]])   # in reach, just out, far
    lean = s.reach_assist(heads, {"R": goal}, rig)
    assert lean is not None
    np.testing.assert_allclose(lean[0], np.eye(3), atol=1e-12)                     # in reach: no lean
    shoulder = np.einsum("fij,j->fi", lean, rest[idx["upper_arm.R"]] - rest[idx["torso"]]) + rest[idx["torso"]]
    assert np.linalg.norm(goal[1] - shoulder[1]) <= 0.55 + 1e-6
    angle = np.degrees(np.arccos((np.trace(lean[2]) - 1.0) / 2.0))
    assert angle == pytest.approx(30.0, abs=1e-6)                                  # capped
