"""The realism measures (sim_core/realism.py) on synthetic takes whose answers are known, and the human
ranges' data file."""

import math

import mujoco
import numpy as np
import pytest

from sim_core import realism
from sim_core.gaze import EYES
from sim_core.model import BODY_NAMES
from sim_core.rotations import rotate

FPS = 60.0
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def take(seconds: float = 2.0, fps: float = FPS):
    """A still catcher: times (F,), body positions (F, 15, 3) at the rest layout's rough places,
    identity orientations (F, 15, 4) and a ball (F, 3) straight ahead of the eyes."""
    times = np.arange(int(round(seconds * fps)) + 1) / fps
    n = len(times)
    places = {"pelvis": (0, 0, 0.93), "torso": (0, 0, 1.05), "head": (0, 0, 1.5), "hand.L": (0.2, -0.3, 1.1),
              "hand.R": (-0.2, -0.3, 1.1), "foot.L": (0.09, 0, 0.07), "foot.R": (-0.09, 0, 0.07)}
    pos = np.zeros((n, len(BODY_NAMES), 3))
    for name, p in places.items():
        pos[:, BODY_NAMES.index(name)] = p
    quat = np.tile(IDENTITY, (n, len(BODY_NAMES), 1))
    ball = np.tile([0.0, -5.0, 1.5 + EYES[2]], (n, 1))
    return times, pos, quat, ball


def col(name: str) -> int:
    return BODY_NAMES.index(name)


def test_rotate_agrees_with_mujoco():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(size=(5, 3))
    ours = rotate(q, v)
    for i in range(5):
        theirs = np.zeros(3)
        mujoco.mju_rotVecQuat(theirs, v[i], q[i])
        assert ours[i] == pytest.approx(theirs, abs=1e-12)
    back = realism.in_frame(q, np.zeros((5, 3)), ours)
    assert back == pytest.approx(v, abs=1e-12)


def test_speeds_of_a_steady_track():
    t = np.arange(10) / 30.0
    track = np.outer(t, [3.0, 4.0, 0.0])
    assert realism.speeds(t, track) == pytest.approx(np.full(10, 5.0))


def test_reaction_is_when_a_hand_starts_moving():
    times, pos, quat, ball = take()
    moving = times > 0.2
    pos[moving, col("hand.R"), 2] += 1.0 * (times[moving] - 0.2)          # 1 m/s up from 0.2 s
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, None)
    assert m["reaction_time"] == pytest.approx(0.2, abs=1.0 / FPS)
    assert m["peak_hand_speed_lead"] is None                             # no catch: only reaction, skate


def test_reaction_ignores_a_hand_carried_by_the_body_at_rest_relative_to_it():
    times, pos, quat, ball = take()
    late = times > 0.5
    pos[late, :, 1] -= 0.05 * (times[late, None] - 0.5)                      # the whole body creeps 5 cm/s
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, None)
    assert m["reaction_time"] is None


def test_peak_hand_speed_lead_and_hand_speed_at_contact():
    times, pos, quat, ball = take()
    peak, contact = 1.0, 1.24
    speed = 3.0 * np.exp(-0.5 * ((times - peak) / 0.1) ** 2)             # m/s, a bell peaking at 1 s
    y = -np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(times))])
    pos[:, col("hand.L"), 1] += y
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, contact, "L")
    assert m["peak_hand_speed_lead"] == pytest.approx(contact - peak, abs=1.0 / FPS)
    at_contact = 3.0 * math.exp(-0.5 * ((contact - peak) / 0.1) ** 2)
    assert m["hand_speed_at_contact"] == pytest.approx(at_contact, abs=0.1)


def test_the_catching_hand_defaults_to_the_one_nearer_the_ball():
    times, pos, quat, ball = take()
    ball[:] = pos[:, col("hand.R")]
    pos[:, col("hand.R"), 0] -= 2.0 * times                               # the right hand moves at 2 m/s
    ball[:] = pos[:, col("hand.R")]
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, 1.0)
    assert m["hand_speed_at_contact"] == pytest.approx(2.0)


def test_give_is_hand_travel_relative_to_the_pelvis_until_rest():
    times, pos, quat, ball = take()
    contact = 1.0
    giving = np.clip(times - contact, 0.0, 0.2)                           # 1 m/s for 0.2 s, then still
    pos[:, col("hand.R"), 1] += giving
    pos[:, :, 0] += 1.0 * times[:, None]                                 # the body walks at 1 m/s meanwhile
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, contact, "R")
    assert m["give_m"] == pytest.approx(0.2, abs=0.02)
    assert m["give_s"] == pytest.approx(0.2, abs=1.0 / FPS)


def test_a_hand_that_never_rests_has_no_give():
    times, pos, quat, ball = take()
    pos[:, col("hand.R"), 1] += 1.0 * np.clip(times - 1.0, 0.0, None)
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, 1.0, "R")
    assert m["give_m"] is None and m["give_s"] is None


def test_foot_skate_counts_a_flat_foot_sliding_not_a_swing():
    times, pos, quat, ball = take()
    pos[:, col("foot.L"), 0] += np.clip(times, 0.0, 0.5) * 0.04            # slides 2 cm while flat
    swing = (times > 1.0) & (times < 1.4)
    pos[swing, col("foot.R"), 2] += 0.1                                  # lifted...
    pos[times >= 1.2, col("foot.R"), 1] -= 0.5                           # ...and put down 0.5 m ahead
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, None)
    assert m["foot_skate_m"] == pytest.approx(0.02, abs=1e-6)


def test_gaze_error_is_the_angle_to_the_ball():
    times, pos, quat, ball = take()
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, 1.5, "L")
    assert m["gaze_error_deg"] == pytest.approx(0.0, abs=1e-6)
    eyes = pos[0, col("head")] + np.array(EYES)
    ball[:] = eyes + np.array([5.0, -5.0, 0.0])                           # 45 degrees to the left
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, 1.5, "L")
    assert m["gaze_error_deg"] == pytest.approx(45.0, abs=1e-6)
    turn = np.array([math.cos(math.pi / 8), 0.0, 0.0, math.sin(math.pi / 8)])   # the head turned 45 deg left
    quat[:, col("head")] = turn
    eyes = pos[0, col("head")] + rotate(turn[None], EYES)[0]
    ball[:] = eyes + np.array([5.0, -5.0, 0.0])
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, 1.5, "L")
    assert m["gaze_error_deg"] == pytest.approx(0.0, abs=1e-6)


def test_the_human_ranges_file_gives_every_measure_a_range_and_a_source():
    ranges = realism.human_ranges()
    assert set(ranges) == set(realism.MEASURES)
    for name, r in ranges.items():
        assert r.low <= r.high and r.unit and len(r.source) > 20, name
    assert (ranges["peak_hand_speed_lead"].low, ranges["peak_hand_speed_lead"].high) == (0.15, 0.35)
    assert ranges["foot_skate_m"].contains(0.01) and not ranges["foot_skate_m"].contains(0.011)
    assert not ranges["give_m"].contains(None)


def test_a_bad_ranges_file_is_named(tmp_path):
    bad = tmp_path / "ranges.toml"
    bad.write_text('[reaction_time]\nlow = 0.15\n')
    with pytest.raises(ValueError, match="ranges.toml.*reaction_time"):
        realism.human_ranges(str(bad))


def test_summarise_gives_medians_shares_and_overall():
    inside = {"reaction_time": 0.2, "peak_hand_speed_lead": 0.24, "hand_speed_at_contact": 2.0, "give_m": 0.2,
              "give_s": 0.2, "foot_skate_m": 0.0, "gaze_error_deg": 5.0}
    slow = dict(inside, hand_speed_at_contact=0.5)
    untaken = dict(inside, give_m=None, give_s=None)
    s = realism.summarise([inside, slow, untaken, inside])
    assert s["catches"] == 4
    assert s["overall"] == pytest.approx(0.5)
    assert s["hand_speed_at_contact"] == {"median": 2.0, "share_in_human_range": 0.75}
    assert s["give_m"]["median"] == pytest.approx(0.2) and s["give_m"]["share_in_human_range"] == 0.75
    empty = realism.summarise([])
    assert empty["overall"] is None and empty["reaction_time"]["median"] is None


# ---- gaze (sim_core/gaze.py) ----------------------------------------------------------------------------

def standing_catcher():
    """Model, data and layout of the catcher standing (ball parked)."""
    from sim_core.model import BallSpec, Layout, load_model
    from sim_core.simulation import standing_state
    ball = BallSpec()
    model = load_model(ball)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], _ = standing_state(ball)
    mujoco.mj_forward(model, data)
    return model, data, Layout(model)


def head_error_deg(model, data, layout, point) -> float:
    """deg between the head's forward axis and ``point`` seen from the eyes, as realism measures it."""
    head = layout.model_body("head")
    return realism.gaze_error(data.xpos[head][None], data.xquat[head][None], np.asarray(point, float)[None],
                              slice(0, 1))


@pytest.mark.parametrize("point", [(1.0, -4.0, 3.0), (-2.0, -3.0, 1.0), (0.3, -0.6, 1.0)])
def test_gaze_targets_point_the_head_at_the_ball(point):
    from sim_core.gaze import Gaze
    model, data, layout = standing_catcher()
    gaze = Gaze(model, layout, 60.0, 6.0, max_speed=1e9)
    for _ in range(3):                        # the eyes move with the head: a few rounds settle them
        data.time += 0.008
        x, z = gaze.targets(data, np.array(point))
        data.qpos[layout.qpos[gaze.x]], data.qpos[layout.qpos[gaze.z]] = x, z
        mujoco.mj_forward(model, data)
    assert head_error_deg(model, data, layout, point) < 0.5


def test_gaze_stays_within_the_neck_and_turns_at_most_max_speed():
    from sim_core.gaze import Gaze
    model, data, layout = standing_catcher()
    gaze = Gaze(model, layout, 60.0, 6.0, max_speed=1e9)
    x, z = gaze.targets(data, np.array([0.0, 3.0, 1.6]))            # behind the catcher's head
    lo_x, hi_x = model.jnt_range[layout.jnt[gaze.x]]
    lo_z, hi_z = model.jnt_range[layout.jnt[gaze.z]]
    assert lo_x <= x <= hi_x and lo_z <= z <= hi_z
    slow = Gaze(model, layout, 60.0, 6.0, max_speed=4.0)
    x0, z0 = slow.targets(data, np.array([0.0, -5.0, 1.65]))         # straight ahead: about (0, 0)
    data.time += 0.008
    x1, z1 = slow.targets(data, np.array([5.0, -5.0, 1.65]))         # 45 degrees aside, one tick later
    assert abs(z1 - z0) == pytest.approx(4.0 * 0.008) and abs(x1 - x0) <= 4.0 * 0.008 + 1e-12


def test_the_give_ends_at_the_hands_first_stop_not_where_the_ball_is_carried_after():
    times, pos, quat, ball = take()
    contact = 1.0
    giving = np.clip(times - contact, 0.0, 0.2)                           # 1 m/s for 0.2 s ...
    pos[:, col("hand.R"), 1] += giving
    later = np.clip(times - 1.3, 0.0, 0.4) * 0.5                          # ... then drawn 0.2 m further in
    pos[:, col("hand.R"), 1] += later
    m = realism.take_measures(times, BODY_NAMES, pos, quat, ball, contact, "R")
    assert m["give_m"] == pytest.approx(0.2, abs=0.02)
    assert m["give_s"] == pytest.approx(0.2, abs=1.0 / FPS)
