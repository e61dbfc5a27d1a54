"""Mocap in the scene: Blender's BVH importer, placement by a take, checks that leave the scene alone,
keyed metric properties, CSV export, the sub-panel and bone-map presets."""

from __future__ import annotations

import csv
import importlib
import json
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "mocap"
CMU = DATA / "cmu_141_11_throw_catch_60fps.bvh"
SKILL = DATA / "skillmimic_catch_013.bvh"
BALL = DATA / "skillmimic_catch_013_ball.csv"
ROOT = "bl_ext.dev.catch_motion"
PKG = ROOT + ".addon.mocap"


@pytest.fixture(scope="module")
def mocap_ui(catch_addon, bpy_session):
    """The mocap sub-package, registered (by the add-on's register() once it calls it, else here)."""
    pkg = importlib.import_module(PKG)
    ours = not hasattr(bpy_session.types.Scene, "catch_motion_mocap")
    if ours:
        pkg.register()
    yield pkg
    if ours:
        pkg.unregister()


@pytest.fixture
def ctx(context, mocap_ui):
    context.scene.render.fps = 30
    return context


@pytest.fixture(scope="module")
def reproduced(catch_addon):
    """The simulated take of the SkillMimic throw (EpisodeResult), or skip if simulate is missing."""
    cli = importlib.import_module(PKG + ".cli")
    episode = importlib.import_module(ROOT + ".sim_core.episode")
    config = importlib.import_module(ROOT + ".sim_core.config")
    fit_mod = importlib.import_module(ROOT + ".sim_core.mocap_fit")
    clip, _, pos, _ = cli.load_mocap(SKILL)
    fit = fit_mod.fit_throw(fit_mod.read_ball_csv(BALL))
    throw = cli.reproduce_throw(fit, pos, clip.times, mass=0.6, radius=0.12)
    return episode.simulate(throw, config.CatchConfig(), seed=0)


def baked_take(ctx, result):
    setup = importlib.import_module(ROOT + ".addon.scene_setup")
    bake = importlib.import_module(ROOT + ".addon.bake")
    arm = setup.add_catcher(ctx).armature
    bake.bake_take(arm, result, scene=ctx.scene, frame_start=1)
    return arm


def counts(bpy):
    return {k: len(getattr(bpy.data, k)) for k in ("objects", "armatures", "actions", "meshes")}


def maps(mocap_ui):
    return importlib.import_module(PKG + ".bonemap").available_maps()


@pytest.mark.parametrize("path, key, axes", [(CMU, "cmu", ("-Z", "Y")), (SKILL, "smpl", ("-Z", "Y")),
                                             (SKILL, "smpl", ("X", "-Y"))])
def test_blender_import_matches_the_plain_reader(ctx, mocap_ui, bpy_session, path, key, axes):
    """Joint positions of the imported armature equal bvh.py's forward kinematics (under the placement),
    also with other axis options."""
    scene = importlib.import_module(PKG + ".scene")
    cli = importlib.import_module(PKG + ".cli")
    bone_map = maps(mocap_ui)[key]
    arm = scene.import_mocap(ctx, path, bone_map=bone_map, placement="GHOST", axis_forward=axes[0],
                             axis_up=axes[1])
    info = json.loads(arm[scene.MOCAP_PROPERTY])
    clip, _, pos, s = cli.load_mocap(path)
    pos = pos @ scene.axis_matrix("-Z", "Y") @ scene.axis_matrix(*axes).T      # load_mocap assumes -Z, Y
    assert info["scale"] == pytest.approx(s) and info["frames"] == clip.n_frames
    assert arm.data.display_type == 'WIRE' and arm.show_in_front
    # at 30 fps scene frames, BVH frame k (60 fps) sits on scene frame 1 + shift + k / 2
    ks = np.array([0, 20, 40, clip.n_frames - 1])
    frames = 1.0 + info["frame_shift"] + ks * 30.0 / clip.fps
    got = scene.sample_heads(ctx.scene, arm, bone_map.sources(), frames)
    mw = np.array(arm.matrix_world)
    want = pos[ks] @ mw[:3, :3].T + mw[:3, 3]
    assert np.abs(got - want).max() < 1e-3
    # no take: the catch pose stands at the origin facing -Y
    M = importlib.import_module(PKG + ".metrics")
    k = int(np.argmin(np.abs(clip.times - info["catch_time"])))
    at_catch = pos[k] @ mw[:3, :3].T + mw[:3, 3]
    assert np.hypot(*at_catch[0, :2]) < 1e-6
    assert M.heading(at_catch) == pytest.approx(-np.pi / 2, abs=1e-6)


@pytest.mark.parametrize("kind, words", [
    ("truncated", "truncated"),
    ("no frames", "has no frames"),
    ("missing joints", "lacks the mapped joint(s) L_Wrist"),
])
def test_bad_bvh_is_refused_and_the_scene_is_unchanged(ctx, mocap_ui, bpy_session, tmp_path, kind, words):
    text = SKILL.read_text()
    head, motion = text.split("MOTION", 1)
    if kind == "truncated":
        bad = text[: len(text) * 2 // 3]
    elif kind == "no frames":
        bad = head + "MOTION\nFrames: 0\nFrame Time: 0.0166667\n"
    else:
        bad = text.replace("L_Wrist", "L_Hand")
    path = tmp_path / "bad.bvh"
    path.write_text(bad)
    s = ctx.scene.catch_motion_mocap
    s.filepath = str(path)
    s.bone_map = "smpl"
    s.bones.clear()
    mocap_ui.ui.fill_rows(s, maps(mocap_ui)["smpl"])   # an explicit map, so no guessing
    before = counts(bpy_session)
    with pytest.raises(RuntimeError) as e:
        bpy_session.ops.catch_motion.mocap_import()
    assert words in str(e.value)
    assert counts(bpy_session) == before


def test_take_and_mocap_compare_with_keys_panel_and_csv(ctx, mocap_ui, bpy_session, reproduced, tmp_path):
    if reproduced.catch_time is None:      # the comparison aligns on the take's first hand-ball contact
        pytest.xfail(f"the reproduced SkillMimic throw never touched a hand ({reproduced.outcome}: "
                     f"{reproduced.reason})")
    bpy = bpy_session
    take = baked_take(ctx, reproduced)
    s = ctx.scene.catch_motion_mocap
    s.filepath, s.ball_csv, s.placement, s.offset = str(SKILL), str(BALL), 'BESIDE', 1.5
    assert bpy.ops.catch_motion.mocap_import() == {'FINISHED'}
    mocap = s.mocap
    scene = importlib.import_module(PKG + ".scene")
    info = json.loads(mocap[scene.MOCAP_PROPERTY])
    assert info["take"] == take.name and info["catch_method"] == "ball track"
    # the mocap's catch lands on the take's catch frame, 1.5 m to the take's right
    assert info["catch_frame"] == scene.take_info(take)["catch_frame"]
    assert bpy.ops.catch_motion.mocap_compare() == {'FINISHED'}
    d = json.loads(s.summary)
    assert np.isfinite(d["mpjpe_cm"]) and d["frames_compared"] > 10
    assert np.isfinite(d["catch_time_diff"]) and abs(d["catch_time_diff"]) < 0.3
    for k in ("hand_speed_at_catch", "give_m"):
        assert np.isfinite(d[k]["sim"]) and np.isfinite(d[k]["mocap"])
    # the realism measures of take (stored when it was baked) and person, side by side
    sim, person = d["realism"]["sim"], d["realism"]["mocap"]
    assert sim["hand_speed_at_contact"] is not None and np.isfinite(person["hand_speed_at_contact"])
    assert sim["gaze_error_deg"] < 15.0 and person["gaze_error_deg"] is None
    # beside: the alignment measures through the offset (the same numbers as the command line)
    cli = importlib.import_module(PKG + ".cli")
    path = reproduced.save(tmp_path / "take.npz")
    out = cli.run_compare(mocap=SKILL, ball=BALL, take=path)
    assert d["mpjpe_cm"] == pytest.approx(out["mpjpe_cm"], abs=1.0)
    # animated custom properties, one key per compared frame
    curves = {fc.data_path: fc for fc in scene.action_fcurves(mocap.animation_data.action)}
    fc = curves['["cm_mpjpe_cm"]']
    assert len(fc.keyframe_points) == d["frames_compared"]
    assert '["cm_err_hand.L_cm"]' in curves and '["cm_hand_speed_sim"]' in curves
    ctx.scene.frame_set(info["catch_frame"])
    assert mocap["cm_mpjpe_cm"] == pytest.approx(d["mpjpe_at_catch_cm"], abs=0.01)
    # compare twice: curves are replaced, not doubled
    assert bpy.ops.catch_motion.mocap_compare() == {'FINISHED'}
    curves = [fc for fc in scene.action_fcurves(mocap.animation_data.action) if fc.data_path == '["cm_mpjpe_cm"]']
    assert len(curves) == 1
    # CSV
    out_csv = tmp_path / "metrics.csv"
    assert bpy.ops.catch_motion.mocap_export_csv(filepath=str(out_csv)) == {'FINISHED'}
    rows = list(csv.DictReader(out_csv.open()))
    assert len(rows) == len(reproduced.times) and "err_hand.R_cm" in rows[0]
    assert int(rows[0]["frame"]) == 1
    # the panel draws (sub-panel of the main panel when that is registered)
    assert mocap_ui.ui.CATCH_MOTION_PT_mocap.is_registered
    if hasattr(bpy.types, "CATCH_MOTION_PT_catch"):
        assert mocap_ui.ui.CATCH_MOTION_PT_mocap.bl_parent_id == "CATCH_MOTION_PT_catch"


def test_ghost_sits_on_the_take_at_the_catch(ctx, mocap_ui, bpy_session, reproduced):
    if reproduced.catch_time is None:
        pytest.xfail(f"the reproduced SkillMimic throw never touched a hand ({reproduced.outcome})")
    scene = importlib.import_module(PKG + ".scene")
    M = importlib.import_module(PKG + ".metrics")
    take = baked_take(ctx, reproduced)
    arm = scene.import_mocap(ctx, SKILL, bone_map=maps(mocap_ui)["smpl"], placement="GHOST", ball_csv=str(BALL))
    f = json.loads(arm[scene.MOCAP_PROPERTY])["catch_frame"]
    m = scene.sample_heads(ctx.scene, arm, maps(mocap_ui)["smpl"].sources(), [f])[0]
    t = scene.sample_heads(ctx.scene, take, M.BODY_NAMES, [f])[0]
    assert np.hypot(*(m[0, :2] - t[0, :2])) < 0.02             # pelvis over pelvis
    assert M.heading(m) == pytest.approx(M.heading(t), abs=0.02)


def test_bone_map_edit_and_user_preset(ctx, mocap_ui, bpy_session, tmp_path):
    bpy = bpy_session
    s = ctx.scene.catch_motion_mocap
    s.bone_map = "cmu"
    assert bpy.ops.catch_motion.mocap_load_map() == {'FINISHED'}
    assert len(s.bones) == 15
    row = next(r for r in s.bones if r.bone == "head")
    row.source = "Head"
    s.preset_name = "cmu head"
    assert bpy.ops.catch_motion.mocap_save_map() == {'FINISHED'}
    folder = Path(mocap_ui.ui.user_map_dir())
    saved = json.loads((folder / "cmu_head.json").read_text())
    assert saved["bones"]["head"] == "Head" and saved["name"] == "cmu head"
    s.bone_map = "user:cmu_head"            # the preset is now one of the maps to choose
    assert s.bone_map == "user:cmu_head"
    # the edited map is the one used on import
    s.filepath = str(CMU)
    assert bpy.ops.catch_motion.mocap_import() == {'FINISHED'}
    info = json.loads(s.mocap["catch_motion_mocap"])
    assert info["bone_map"]["bones"]["head"] == "Head"


def test_stick_figure_and_ball_track_follow_the_mocap(ctx, mocap_ui, bpy_session):
    """For renders: a mesh deformed by the mocap armature and the clip's ball, both under its placement."""
    scene = importlib.import_module(PKG + ".scene")
    smpl = maps(mocap_ui)["smpl"]
    arm = scene.import_mocap(ctx, SKILL, bone_map=smpl, placement="BESIDE", ball_csv=str(BALL))
    fig = scene.add_stick_figure(arm, bones=set(smpl.bones.values()))
    ball = scene.add_ball_track(ctx, arm, BALL, radius=0.12)
    assert fig.parent == arm and fig.modifiers[0].object == arm and len(fig.data.vertices) > 100
    assert ball.name.startswith("Ball.")
    f = json.loads(arm[scene.MOCAP_PROPERTY])["catch_frame"]
    ctx.scene.frame_set(f)
    wrists = scene.sample_heads(ctx.scene, arm, ["L_Wrist", "R_Wrist"], [f])[0].mean(axis=0)
    # at the labelled contact the ball (radius 0.12 m) is in the hands
    assert np.linalg.norm(np.array(ball.matrix_world.translation) - wrists) < 0.25
