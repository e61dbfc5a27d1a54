"""The mocap comparison's plain functions: BVH reading, bone maps, catch detection, metrics, ``compare``.

These need no scene, but they live in the add-on package (imported as bl_ext.dev.catch_motion...), so
they run in the bpy test process.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "mocap"
CMU = DATA / "cmu_141_11_throw_catch_60fps.bvh"
SKILL = DATA / "skillmimic_catch_013.bvh"
BALL = DATA / "skillmimic_catch_013_ball.csv"
PKG = "bl_ext.dev.catch_motion.addon.mocap"


@pytest.fixture(scope="module")
def mc(bpy_session):
    """Namespace with the mocap modules: bvh, bonemap, metrics, cli."""
    class NS:
        pass
    ns = NS()
    for name in ("bvh", "bonemap", "metrics", "cli"):
        setattr(ns, name, importlib.import_module(f"{PKG}.{name}"))
    return ns


def load(mc, path):
    clip, bone_map, pos, scale = mc.cli.load_mocap(path)
    return clip, bone_map, pos


def test_both_clips_parse_with_their_maps_and_units(mc):
    cmu, cmu_map, cmu_pos = load(mc, CMU)
    assert (cmu.n_frames, round(cmu.fps)) == (230, 60)
    assert cmu_map.name.startswith("CMU") and cmu_pos.shape == (230, 15, 3)
    sk, sk_map, sk_pos = load(mc, SKILL)
    assert (sk.n_frames, round(sk.fps)) == (102, 60)
    assert sk_map.name.startswith("SMPL") and sk_pos.shape == (102, 15, 3)
    for pos in (cmu_pos, sk_pos):
        # Z up, metres: feet near the floor, head well above the pelvis
        J = mc.metrics.J
        assert abs(pos[0, J["foot.L"], 2]) < 0.2 and pos[0, J["head"], 2] > pos[0, J["pelvis"], 2] + 0.2
        assert 0.7 < pos[0, J["pelvis"], 2] < 1.1


def test_bundled_maps_cover_the_rig(mc):
    maps = mc.bonemap.available_maps()
    assert {"cmu", "smpl", "mixamo"} <= set(maps)
    for m in maps.values():
        assert set(m.bones) == set(mc.metrics.BODY_NAMES)
    assert all(v.startswith("mixamorig:") for v in maps["mixamo"].bones.values())
    assert maps["smpl"].bones["hand.L"] == "L_Wrist"


def test_user_preset_round_trip_and_bad_map(mc, tmp_path):
    m = mc.bonemap.available_maps()["cmu"]
    bones = dict(m.bones, **{"head": "Head"})
    path = mc.bonemap.save_user_map(mc.bonemap.BoneMap("mine", bones), tmp_path, "my map")
    maps = mc.bonemap.available_maps(tmp_path)
    assert maps["user:my_map"].bones["head"] == "Head" and path.exists()
    with pytest.raises(ValueError, match="maps no source joint for hand.L"):
        mc.bonemap.check_map({"name": "x", "bones": {k: v for k, v in bones.items() if k != "hand.L"}})


def test_cmu_catch_is_found_from_the_hands_near_1_2_s(mc):
    clip, _, pos = load(mc, CMU)
    event = mc.metrics.detect_catch(pos, clip.times)
    assert event.method == "hands meet"
    assert abs(event.time - 1.2) <= 0.1


def test_skillmimic_catch_from_hands_matches_the_labelled_contact(mc):
    clip, _, pos = load(mc, SKILL)
    event = mc.metrics.detect_catch(pos, clip.times)
    assert abs(event.time - 0.667) <= 0.1


def test_mocap_figures_are_finite_and_plausible(mc):
    for path, ball in ((CMU, None), (SKILL, BALL)):
        out = mc.cli.run_compare(mocap=path, ball=ball)
        for key in ("hand_speed_at_catch", "give_m", "give_s", "hand_height_at_catch", "peak_hand_speed"):
            assert np.isfinite(out[key]["mocap"]), (path.name, key)
        assert 1.0 < out["hand_speed_at_catch"]["mocap"] < 4.0
        assert 0.05 < out["give_m"]["mocap"] < 0.5
    assert out["fit_residual_m"] <= 0.02 and out["mocap_catch_time"] == pytest.approx(0.667, abs=0.01)


def test_alignment_undoes_a_turn_and_a_shift(mc):
    clip, _, pos = load(mc, SKILL)
    M = mc.metrics
    ev = M.detect_catch(pos, clip.times)
    a = 0.7
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    moved = pos @ rz.T + np.array([3.0, -2.0, 0.0])
    cmp = M.compare(moved, clip.times, ev, pos, clip.times, ev)
    assert np.nanmax(cmp.mpjpe_cm) < 1e-6
    assert cmp.summary()["heading_offset_deg"] == pytest.approx(np.degrees(a), abs=1e-3)
    # scaling by body height: a mocap twice as big is brought back to size
    big = pos * 2.0
    cmp = M.compare(pos, clip.times, ev, big, clip.times, ev, scale_by_height=True)
    assert cmp.alignment.scale == pytest.approx(0.5) and np.nanmax(cmp.mpjpe_cm) < 1e-6


def test_time_alignment_uses_the_catch_moments(mc):
    clip, _, pos = load(mc, CMU)
    M = mc.metrics
    ev = M.detect_catch(pos, clip.times)
    # the same motion starting 0.5 s later on its own clock
    later = M.CatchEvent(ev.time + 0.5, ev.frame, ev.hands, ev.method)
    cmp = M.compare(pos, clip.times + 0.5, later, pos, clip.times, ev)
    assert cmp.catch_time_diff == pytest.approx(0.5)
    assert np.nanmax(cmp.mpjpe_cm) < 1e-6 and cmp.summary()["frames_compared"] == clip.n_frames


def test_metric_math_on_arrays(mc):
    M = mc.metrics
    a = np.zeros((2, 15, 3))
    b = a.copy()
    b[0, :, 0] = 0.1
    b[1, 0, 2] = np.nan
    err = M.joint_errors_cm(a, b)
    assert err.shape == (2, 15) and np.allclose(err[0], 10.0) and np.isnan(err[1, 0])
    assert np.allclose(M.mpjpe_cm(err), [10.0, 0.0])


def _bad_bvh(tmp_path, kind):
    text = SKILL.read_text()
    head, motion = text.split("MOTION", 1)
    lines = motion.strip().splitlines()
    if kind == "truncated":
        body = "\n".join(lines[:40]) + "\n" + lines[40][: len(lines[40]) // 2]
        out = head + "MOTION\n" + body
    elif kind == "short":
        out = head + "MOTION\n" + "\n".join(lines[:40]) + "\n"
    elif kind == "no frames":
        out = head + "MOTION\nFrames: 0\nFrame Time: 0.0166667\n"
    elif kind == "no motion":
        out = head
    elif kind == "missing joints":
        out = text.replace("L_Wrist", "L_Hand").replace("R_Knee", "R_Shin")
    path = tmp_path / f"{kind.replace(' ', '_')}.bvh"
    path.write_text(out)
    return path


@pytest.mark.parametrize("kind, words", [
    ("truncated", "truncated or corrupt at line"),
    ("short", "is truncated: the header declares 102 frames but only 38"),
    ("no frames", "has no frames"),
    ("no motion", "no MOTION section"),
    ("missing joints", "lacks the mapped joint(s) L_Wrist, R_Knee"),
])
def test_bad_bvh_names_what_is_wrong(mc, tmp_path, kind, words):
    path = _bad_bvh(tmp_path, kind)
    smpl = mc.bonemap.available_maps()["smpl"]
    with pytest.raises(mc.bvh.BvhError) as e:
        mc.bvh.parse_bvh(path).require(smpl.sources())
    assert words in str(e.value)


def test_compare_cli_prints_one_json_line(mc, capsys):
    assert mc.cli.compare_main(["--mocap", str(CMU), "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    out = json.loads(lines[-1])
    assert {"catch_time_diff", "mpjpe_cm", "hand_speed_at_catch", "give_m"} <= set(out)
    assert abs(out["mocap_catch_time"] - 1.2) <= 0.1
    assert mc.cli.compare_main(["--mocap", str(SKILL), "--take", "x.npz", "--reproduce", "--json"]) == 2
    err = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert "either --take or --reproduce" in err["error"]
    assert mc.cli.compare_main(["--mocap", str(DATA / "nope.bvh"), "--json"]) == 2
    err = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert "cannot read BVH" in err["error"]


@pytest.mark.parametrize("aim", ["catch", "start"])
def test_aimed_throw_arrives_at_the_cmu_catch_point(mc, aim):
    """Without a ball track, --reproduce aims a throw at where the hands caught, in the catcher frame."""
    clip, _, pos = load(mc, CMU)
    ev = mc.metrics.detect_catch(pos, clip.times)
    throw, t_release = mc.cli.aimed_throw(pos, clip.times, ev, flight_time=1.0, relative_to=aim, mass=0.3,
                                          radius=0.09)
    assert t_release == pytest.approx(ev.time - 1.0, abs=0.01)
    k0 = ev.frame if aim == "catch" else int(round(t_release * clip.fps))
    origin, rot = mc.cli.catcher_frame(pos, k0, ev.frame)
    want = rot @ (pos[ev.frame, list(ev.hands)].mean(axis=0) - origin)
    assert np.allclose(throw.position(1.0), want, atol=1e-6)
    # in the catcher frame the person faces -Y at the catch
    assert mc.metrics.heading((pos[ev.frame] - origin) @ rot.T) == pytest.approx(-np.pi / 2, abs=1e-6)
    if aim == "start":   # the CMU subject lunges about 1 m towards the ball
        assert 0.8 < np.hypot(*want[:2]) < 1.5


def test_compare_with_a_saved_take(mc, tmp_path, bpy_session):
    """A take file of the mocap itself, moved and turned: the metrics say they are the same motion."""
    core = importlib.import_module("bl_ext.dev.catch_motion.sim_core.result")
    clip, _, pos = load(mc, SKILL)
    a = 0.4
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    take_pos = pos[::2] @ rz.T
    n = len(take_pos)
    res = core.EpisodeResult(
        fps=30.0, times=np.arange(n) / 30.0, body_names=tuple(mc.metrics.BODY_NAMES), body_pos=take_pos,
        body_quat=np.tile([1.0, 0, 0, 0], (n, 15, 1)), rest_pos=take_pos[0], rest_quat=np.tile([1.0, 0, 0, 0], (15, 1)),
        ball_pos=np.zeros((n, 3)), phase=np.zeros(n, dtype=np.uint8), outcome="caught", strategy="both",
        catch_time=0.6667)
    path = res.save(tmp_path / "take.npz")
    csv_path = tmp_path / "m.csv"
    out = mc.cli.run_compare(mocap=SKILL, ball=BALL, take=path, csv=csv_path)
    assert out["outcome"] == "caught"
    assert out["mpjpe_cm"] < 0.5 and abs(out["catch_time_diff"]) < 0.02
    assert out["hand_speed_at_catch"]["sim"] == pytest.approx(out["hand_speed_at_catch"]["mocap"], rel=0.15)
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[:3] == ["frame", "time_s", "mpjpe_cm"] and "err_hand.L_cm" in header


def test_reproduce_the_skillmimic_throw(mc, tmp_path):
    episode = pytest.importorskip("bl_ext.dev.catch_motion.sim_core.episode")
    if not hasattr(episode, "simulate"):
        pytest.xfail("sim_core.episode.simulate is not there yet")
    out = mc.cli.run_compare(mocap=SKILL, ball=BALL, reproduce=True, save_take=tmp_path / "take.npz")
    assert out["fit_residual_m"] <= 0.02
    assert (tmp_path / "take.npz").exists()
    assert out["outcome"] in ("caught", "missed", "fell", "declined")
    assert out["strategy"] == "both"                      # a basketball: two hands (rigs/human_ranges.toml)
    person = out["realism"]["mocap"]                      # the person's realism measures beside the take's
    assert person["reaction_time"] is None and person["gaze_error_deg"] is None
    assert 1.0 < person["hand_speed_at_contact"] < 2.5 and 0.1 < person["give_m"] < 0.4
    if out["mpjpe_cm"] is not None:        # the take touched the ball: everything is measured
        assert np.isfinite(out["mpjpe_cm"]) and np.isfinite(out["catch_time_diff"])
        for key in ("hand_speed_at_catch", "give_m"):
            assert np.isfinite(out[key]["sim"]) and np.isfinite(out[key]["mocap"])
    if out["outcome"] != "caught":
        pytest.xfail(f"the simulated catcher {out['outcome']} the reproduced SkillMimic ball "
                     f"(sim_core's catch controller, not the comparison): {out.get('reason') or out.get('note', '')}")


@pytest.mark.parametrize("clip", ["012", "015"])
def test_reproduce_gives_the_sim_the_flight_the_person_saw(mc, clip):
    """A bounce pass (012) is thrown from its bounce, on the arc after it; a track that starts mid-flight
    (015) is extended back to where it rose through a thrower's hand height; both are caught."""
    out = mc.cli.run_compare(mocap=DATA / f"skillmimic_catch_{clip}.bvh",
                             ball=DATA / f"skillmimic_catch_{clip}_ball.csv", reproduce=True)
    fit = out["fit"]
    if clip == "012":
        assert fit["bounce_time"] is not None and fit["lead"] == 0.0 and "bounce" in out["throw_source"]
    else:
        assert fit["bounce_time"] is None and 0.1 < fit["lead"] < 0.3
        assert fit["release"][2] == pytest.approx(1.2, abs=0.01)      # mocap_fit.RELEASE_HEIGHT, Z up
    assert 0.0 <= out["throw"]["release"][2] <= 4.0 and out["fit_residual_m"] <= 0.02
    assert out["strategy"] == "both"
    if out["outcome"] != "caught":
        pytest.xfail(f"the simulated catcher {out['outcome']} clip {clip}: {out.get('reason')}")
    assert out["catch_time_diff"] is not None and abs(out["catch_time_diff"]) < 0.3
