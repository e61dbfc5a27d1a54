"""The simulation core without Blender: balance, catching, honesty, determinism, files, bad input.

Seeds used here are not the ones the controllers were tuned on (tools/tune.py uses 1000+).
"""

from __future__ import annotations

import dataclasses
import json
import math

import mujoco
import numpy as np
import pytest

from sim_core import controllers as ctl
from sim_core import reachability
from sim_core.body import STANDING_COM
from sim_core.__main__ import main
from sim_core.config import CatchConfig
from sim_core.episode import Episode, simulate
from sim_core.evaluate import evaluate
from sim_core.locomotion import Gait, Stepper
from sim_core.model import BODY_NAMES, BallSpec, Layout, load_model
from sim_core.planner import choose_strategy, plan
from sim_core.result import EpisodeResult
from sim_core.command import Command, HandTarget
from sim_core.skills import WholeBody, load_gains
from sim_core.throws import ThrowError, ThrowSpec, standard_suite
from sim_core.walking import walk_to

DEFAULT = ThrowSpec.aimed([0.5, -6.0, 1.6], [0.3, 0.0, 1.3], 1.0)


def test_model_has_the_thesis_character():
    model = load_model()
    layout = Layout(model)
    assert len(BODY_NAMES) == 15 and len(layout.bodies) == 15
    joints_to_parents = {h.rsplit("_", 1)[0] for h in layout.hinges}
    assert len(joints_to_parents) == 14
    assert layout.mass == pytest.approx(70.0)
    assert model.nu == len(layout.hinges)
    # every actuator drives a hinge of the character; none touches the root's free joint
    assert set(model.actuator_trnid[:, 0]) == set(layout.jnt)
    assert model.jnt_type[model.actuator_trnid[:, 0]].tolist() == [mujoco.mjtJoint.mjJNT_HINGE] * model.nu
    assert np.all(model.body_gravcomp == 0)


def test_the_wrist_twists_first_then_bends_within_peoples_ranges():
    """Each hand hangs from the forearm by the twist (_z, about the forearm's axis), then deviation (_x)
    and flexion (_y), so the two bends act on the twisted hand; ranges from joints.toml (degrees)."""
    model = load_model()
    layout = Layout(model)
    for side in "LR":
        names = [h for h in layout.hinges if h.startswith(f"wrist.{side}")]
        assert names == [f"wrist.{side}_z", f"wrist.{side}_x", f"wrist.{side}_y"]      # model order
        hand = model.body(f"hand.{side}").id
        assert all(model.jnt_bodyid[model.joint(n).id] == hand for n in names)
        ranges = {n[-1]: np.degrees(model.jnt_range[model.joint(n).id]) for n in names}
        assert ranges["z"] == pytest.approx([-85, 85]) and ranges["x"] == pytest.approx([-25, 25])
        assert ranges["y"] == pytest.approx([-70, 70])


def test_stands_ten_seconds_with_feet_planted(capsys):
    assert main(["stand", "--seconds", "10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["fell"] is False
    assert out["max_external_force"] == 0.0
    assert out["mean_stance_slip"] < 0.01
    assert out["position_error"] < 0.02


def test_a_catcher_waits_in_a_ready_stance_feet_apart():
    """Catch episodes start in the ready stance (gains.toml [stand] ready_abduction_deg), the feet wider
    apart than in plain standing, so a sidestep can start sooner."""
    from sim_core.simulation import standing_state
    model = load_model()
    layout = Layout(model)
    data = mujoco.MjData(model)
    widths = {}
    for ready in (False, True):
        data.qpos[:] = standing_state(BallSpec(), ready=ready)[0]
        mujoco.mj_forward(model, data)
        feet = [data.geom_xpos[layout.foot_geom[s]][0] for s in ("L", "R")]
        widths[ready] = feet[0] - feet[1]                                   # m, left foot at +X
    assert widths[False] == pytest.approx(0.18, abs=0.02)
    assert widths[True] > widths[False] + 0.12
    episode = Episode(DEFAULT, CatchConfig(), seed=0)
    assert episode.body.q_stand == pytest.approx(
        WholeBody(episode.model, episode.layout, ready=True).q_stand)
    feet = [episode.data.geom_xpos[episode.layout.foot_geom[s]][0] for s in ("L", "R")]
    assert feet[0] - feet[1] == pytest.approx(widths[True], abs=1e-3)


@pytest.mark.parametrize("com_gains", [None, (882.4, 88.24)])
def test_fast_controller_tick_matches_reference_functions(com_gains):
    model = load_model()
    data = mujoco.MjData(model)
    layout = Layout(model)
    body = WholeBody(model, layout)
    body.standing_com_height = 0.99
    data.qpos[layout.qpos] = body.q_stand + np.random.default_rng(3).normal(0, 0.05, len(layout.hinges))
    data.qpos[2] = 0.92
    mujoco.mj_forward(model, data)
    hand = HandTarget(np.array([0.4, -0.4, 1.3]), kp=500.0, kd=20.0)
    tau = body.step(data, Command(hands={"L": hand}, com_gains=com_gains))

    kin = ctl.Kinematics(model, layout).update(data)
    ref = ctl.anti_gravity(kin)
    mid = 0.5 * (data.geom_xpos[layout.foot_geom["L"]] + data.geom_xpos[layout.foot_geom["R"]])
    target = np.array([mid[0], mid[1], 0.99])
    stand = body.gains["stand"]
    kp, kd = com_gains or (stand["com_kp"], stand["com_kd"])
    force = kp * (target - kin.com) - kd * kin.com_vel
    for side, share in zip("LR", body.balance.weight_shares(data)):
        ref += ctl.com_force(kin, 0.5 * force, layout.leg[side])
        hip = data.xpos[layout.model_body(f"thigh.{side}")]
        support = np.array([0.0, 0.0, share * layout.mass * body.facts.g])
        ref -= ctl.point_force(kin, hip, support, layout.leg[side])
    t_pelvis = (stand["pelvis_kp"] * ctl.orientation_error(np.array([1.0, 0, 0, 0]), data.xquat[layout.pelvis])
                - stand["pelvis_kd"] * data.cvel[layout.pelvis, :3])
    for side in "LR":
        ref += ctl.world_torque(kin, -0.5 * t_pelvis, layout.hip[side])
    palm = data.site_xpos[layout.palm["L"]]
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, layout.palm["L"], vel, 0)
    f = hand.kp * (hand.pos - palm) + hand.kd * (hand.vel - vel[3:])
    cap = body.gains["reach"]["max_hand_force"]
    f *= min(1.0, cap / np.linalg.norm(f))
    ref += ctl.point_force(kin, palm, f, layout.arm["L"])
    ref += body.gains["reach"]["waist_share"] * ctl.point_force(kin, palm, f, layout.waist)
    np.testing.assert_allclose(tau, ref, atol=1e-9)
    # a reaching hand frees the waist: its servo targets are where it is, the hand force bends it
    q_des = data.ctrl[layout.act] - tau / body.servo.kp
    np.testing.assert_allclose(q_des[layout.waist], kin.q[layout.waist], atol=1e-9)


def test_catching_phases_use_the_com_gains_of_table_4_1():
    episode = Episode(DEFAULT, CatchConfig(), seed=0)
    gains = episode.body.gains
    ready, adapting = episode.phase_gains["ready"]["com"], episode.phase_gains["adapting"]["com"]
    assert ready[0] == pytest.approx(gains["stand"]["com_kp"], rel=0.01)    # waiting stands as firmly
    assert adapting == pytest.approx((gains["phases"]["adapting"]["com_kp"] * gains["phase_scale"]["com_scale"],
                                      gains["phases"]["adapting"]["com_kd"] * gains["phase_scale"]["com_scale"]))
    assert adapting[0] < ready[0]


def test_default_throw_is_caught_honestly():
    r = simulate(DEFAULT, seed=0)
    assert r.outcome == "caught", r.reason
    assert r.diagnostics["max_external_force"] == 0.0
    assert r.diagnostics["max_torque_fraction"] <= 1.0
    assert [p["phase"] for p in r.phases] == ["ready", "reaching", "adapting", "catching"]
    # the hand gives with the ball over the work-energy stopping distance (thesis Eq. 4.2)
    assert r.diagnostics["hand_travel"] == pytest.approx(r.diagnostics["stopping_distance"], rel=0.3)
    # at the catch frame the ball touches the catching hand
    f = r.catch_frame + 1
    hand = r.body_pos[f, BODY_NAMES.index("hand.L")]
    assert np.linalg.norm(r.ball_pos[f] - hand) < 0.2


def test_reach_tier_is_caught_on_fresh_seeds():
    out = evaluate(20, seed=2026, tiers=("reach",))
    assert out["catch_rate"] >= 0.9, out["failures"]
    assert out["fall_rate"] == 0.0
    assert out["max_external_force"] == 0.0
    assert out["max_torque_fraction"] <= 1.0
    # the contact bounds (peak force within 1.5 F_max, travel within 30 % of d_s), as shares of the catches
    assert 0.0 <= out["share_peak_within_1.5_f_max"] <= 1.0 and 0.0 <= out["share_travel_within_30pct"] <= 1.0
    assert out["median_peak_over_f_max"] == pytest.approx(out["median_peak_hand_force"] / CatchConfig.f_max)
    assert out["median_peak_give_force"] < out["median_peak_hand_force"]
    assert 0.0 <= out["share_give_within_1.5_f_max"] <= 1.0


def test_same_throw_and_seed_give_identical_results():
    a, b = simulate(DEFAULT, seed=5), simulate(DEFAULT, seed=5)
    for name in EpisodeResult.ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.summary() | {"wall_seconds": 0} == b.summary() | {"wall_seconds": 0}


def test_result_saves_and_loads(tmp_path):
    r = simulate(DEFAULT, seed=1)
    path = r.save(tmp_path / "take.npz")
    back = EpisodeResult.load(path)
    assert back.outcome == r.outcome and back.body_names == r.body_names
    assert np.array_equal(back.body_quat, r.body_quat)
    (tmp_path / "bad.npz").write_bytes(b"not a take")
    with pytest.raises(ValueError, match="bad.npz"):
        EpisodeResult.load(tmp_path / "bad.npz")


@pytest.mark.parametrize("kwargs, message", [
    (dict(release=[0, -6, 1.6], arrival=[0.3, 0, 1.3], flight_time=0.0), "flight time"),
    (dict(release=[0, -6, 1.6], arrival=[0.3, 0, 1.3], flight_time=-1.0), "flight time"),
    (dict(release=[0, -6, 1.6], arrival=[0.3, 0, 1.3], flight_time=math.nan), "flight time"),
    (dict(release=[0, -6, math.nan], arrival=[0.3, 0, 1.3], flight_time=1.0), "finite"),
    (dict(release=[0, -0.1, 1.2], arrival=[0.3, 0, 1.3], flight_time=1.0), "inside the catcher"),
    (dict(release=[0, -6, 1.6], arrival=[0.3, 0, 1.3], flight_time=0.01), "speed"),
    (dict(release=[0, -6, 1e6], arrival=[0.3, 0, 1.3], flight_time=1.0), "height"),
])
def test_bad_throws_are_refused_with_a_message(kwargs, message):
    with pytest.raises(ThrowError, match=message):
        ThrowSpec.aimed(**kwargs)


def test_bad_ball_and_config_are_refused():
    with pytest.raises(ValueError, match="mass"):
        BallSpec(mass=-1.0)
    with pytest.raises(ValueError, match="radius"):
        BallSpec(radius=math.inf)
    with pytest.raises(ValueError, match="fps"):
        CatchConfig(fps=0)


def test_cli_reports_bad_input_with_exit_2(capsys):
    code = main(["catch", "--release", "0", "-6", "1.6", "--arrival", "0.3", "0", "1.3", "--flight-time", "0"])
    assert code == 2
    assert "flight time" in json.loads(capsys.readouterr().out.strip().splitlines()[-1])["error"]


def test_catch_cli_prints_the_design_fields(capsys):
    assert main(["catch", "--release", "0.5", "-6", "1.6", "--arrival", "0.3", "0", "1.3",
                 "--flight-time", "1.0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in ("outcome", "strategy", "catch_time", "interception_point", "interception_com", "phases",
                "max_external_force", "max_torque_fraction", "sim_seconds", "wall_seconds"):
        assert key in out


def test_strategy_follows_the_ball():
    right = ThrowSpec.aimed([0, -6, 1.6], [-0.4, 0, 1.3], 1.0)
    left = ThrowSpec.aimed([0, -6, 1.6], [0.4, 0, 1.3], 1.0)
    midline_high = ThrowSpec.aimed([0, -6, 1.6], [0.02, 0, 1.6], 1.0)
    assert choose_strategy(right) == "right"
    assert choose_strategy(left) == "left"
    assert choose_strategy(midline_high) == "both"


def test_unreachable_ball_is_declined_with_a_reason():
    far = ThrowSpec.aimed([0, -6, 1.6], [3.0, 0, 1.3], 1.0)
    p = plan(far, CatchConfig())
    assert p.declined and "reach" in p.reason
    r = simulate(far)
    assert r.outcome == "declined" and r.reason == p.reason


@pytest.mark.parametrize("strategy, words", [("left", "with the left hand,"), ("both", "with both hands,")])
def test_a_declined_throw_names_its_hands_in_plain_words(strategy, words):
    p = plan(ThrowSpec.aimed([0, -6, 1.6], [3.0, 0, 1.3], 1.0), CatchConfig(strategy=strategy))
    assert p.declined and words in p.reason and "hand(s)" not in p.reason


def test_suite_throws_depend_only_on_seed_and_index():
    a = standard_suite(10, 4)
    b = standard_suite(5, 4)
    assert [t.throw for t in a[:5]] == [t.throw for t in b]


def test_a_far_ball_is_planned_with_the_widest_lunge_and_a_lean(monkeypatch):
    from sim_core import planner
    far = ThrowSpec.aimed([1.0, -6, 1.6], [1.25, 0, 1.43], 1.4)     # 1.25 m to the left at shoulder height
    p = plan(far, CatchConfig())
    assert not p.declined and p.strategy == "left"
    assert p.interception_com[0] == pytest.approx(max(planner.LUNGE_SHIFTS) + STANDING_COM[0])
    assert p.step[0] == "L" and p.step[1][0] > 0.7                  # the left foot steps out wide
    geo = planner.geometry()
    no_lean = dataclasses.replace(geo, lean_reach=geo.reach, walk_lateral=())   # without the lean it is out
    monkeypatch.setattr(planner, "geometry", lambda spec=None: no_lean)         # of reach (and without walking)
    assert plan(far, CatchConfig()).declined


def test_a_ball_out_of_lunging_reach_is_planned_as_a_walk_when_there_is_time():
    from sim_core import planner
    far = ThrowSpec.aimed([0.5, -6, 1.6], [1.8, -0.2, 1.4], 1.6)     # 1.8 m to the left
    p = plan(far, CatchConfig())
    assert not p.declined and p.strategy == "left" and p.step is None
    assert 0.3 <= p.walk_to[0] <= 1.5 and p.interception_com[:2] == pytest.approx(p.walk_to)
    walk = float(np.hypot(*(p.walk_to - STANDING_COM[:2])))
    timing = load_gains()["plan"]
    assert p.interception_time >= timing["walk_start"] + walk / timing["walk_speed"] - 1e-9
    soon = ThrowSpec.aimed([0.5, -6, 1.6], [1.8, -0.2, 1.4], 0.8)    # the same place, too soon to walk there
    p = plan(soon, CatchConfig())
    assert p.declined and "walking" in p.reason


def test_a_body_not_where_it_was_planned_meets_the_ball_where_its_arm_reaches():
    """replan: with the shoulder 0.2 m behind and 0.2 m below where it was planned, the palm target moves to
    a point of the ball's path within the arm's reach from there, still ahead of the ball; a body where it
    was planned keeps its plan."""
    from sim_core import planner
    throw = ThrowSpec.aimed([0.5, -6, 1.6], [0.6, 0.0, 1.3], 1.0)     # a standing one-hand catch on the left
    p = plan(throw, CatchConfig())
    assert p.strategy == "left" and p.walk_to is None and p.step is None
    planned = planner.SHOULDER["L"]
    assert planner.replan(p, throw, planned, 0.6) is p
    low_back = planned + np.array([0.0, 0.2, -0.2])
    q = planner.replan(p, throw, low_back, 0.6)
    assert np.linalg.norm(p.hands["L"] - low_back) > planner.REACH
    assert np.linalg.norm(q.hands["L"] - low_back) <= planner.REACH
    assert q.interception_time >= 0.6 + planner.EARLIEST_LEFT
    assert q.interception_point == pytest.approx(throw.position(q.interception_time))
    assert q.strategy == p.strategy and q.interception_com is p.interception_com
    up = ThrowSpec(release=np.array([0.5, -0.45, 1.0]), velocity=np.array([0.0, 0.0, 4.5]))  # never crosses
    p = plan(up, CatchConfig())                                          # the frontal plane: up to max_time
    assert planner.replan(p, up, low_back, 0.5).interception_time <= CatchConfig().max_time


def test_a_meet_speeds_the_palms_up_along_the_ball_then_stops_them():
    from sim_core.planner import Meet
    meet = Meet.begin(1.0, np.array([0.0, 6.0, -2.0]), lead=0.06, fraction=0.5, top=4.0)
    assert meet.speed == pytest.approx(0.5 * np.sqrt(40.0)) and np.linalg.norm(meet.u) == pytest.approx(1.0)
    assert Meet.begin(1.0, np.array([0.0, 6.0, -2.0]), lead=0.06, fraction=0.5, top=2.5).speed == 2.5
    shift, vel = meet.offset(1.06)
    assert vel == pytest.approx(meet.speed * meet.u) and shift == pytest.approx(0.03 * meet.speed * meet.u)
    late, still = meet.offset(2.0)
    assert not still.any() and late == pytest.approx(0.09 * meet.speed * meet.u)   # ramp, then 0.06 s at speed


def test_standing_catches_meet_the_ball_with_a_persons_hand_speed():
    """The meet asks the palm for at most [transport] meet_top m/s over meet_lead s, which the arm follows:
    the catching hand touches the ball at people's 1.4-3.1 m/s in most standing catches (7 of these 12
    when it was asked for more than half the ball's speed over 0.04 s and lagged behind)."""
    from sim_core import realism
    from sim_core.throws import episode_seed, suite_throw
    human = realism.human_ranges()["hand_speed_at_contact"]
    inside = 0
    for index in range(12):
        r = simulate(suite_throw(94012, index, ("reach",)).throw, CatchConfig(fps=120),
                     seed=episode_seed(94012, index))
        assert r.outcome == "caught", r.reason
        inside += human.contains(realism.episode_measures(r)["hand_speed_at_contact"])
    assert inside >= 10


def test_a_bounce_pass_rising_toward_the_palms_is_met_only_when_near():
    """SkillMimic clip 012 as `compare --reproduce` throws it (a basketball from its bounce 1.5 m in
    front, rising steeply): along its path it is as near the palms' height early in its flight as a ball
    about to touch; the meet starts when it is within the meet's lead of flight of a palm, and both hands
    catch it (begun at the path's gap alone, the palms were drawn up along the path and missed it)."""
    throw = ThrowSpec((0.2121, -1.504, 0.1591), (-0.722, 2.1057, 4.8995), BallSpec(0.6, 0.12))
    ep = Episode(throw, CatchConfig(), seed=0)
    r = ep.run()
    assert r.strategy == "both" and r.outcome == "caught", r.reason
    start = next(p["start"] for p in r.phases if p["phase"] == "catching")
    assert r.catch_time - start <= 2 * ep.meet_gains[0] + 1e-9


def test_the_palm_meets_the_ball_moving_with_it():
    """The catching phase starts when the ball is almost touching (gains.toml [transport] meet_lead s from the
    palm): at contact the palm already moves along the ball's path, and with the grasp as soft as the
    contacts the peak force stays in tens of newtons (a palm at rest with a stiffer grasp took about 75 N)."""
    ep = Episode(DEFAULT, CatchConfig(), seed=0)
    r = ep.run()
    assert r.outcome == "caught", r.reason
    start = next(p["start"] for p in r.phases if p["phase"] == "catching")
    assert 0.0 < r.catch_time - start <= 2 * ep.meet_gains[0] + 1e-9
    assert ep.grasp.give.speed > 1.0                                       # m/s along the ball's path
    assert r.diagnostics["peak_hand_force"] < 40.0
    # the episode reports the contact bounds: 1.5 F_max (not met, docs/results.md) and 30 % of d_s
    assert r.diagnostics["peak_within_bound"] is (r.diagnostics["peak_hand_force"] <= 1.5 * CatchConfig.f_max)
    assert r.diagnostics["travel_within_bound"] is True
    # the peak is the impact's: once it is over, the give stops the ball within 1.5 F_max
    assert r.diagnostics["peak_give_force"] <= 1.5 * CatchConfig.f_max < r.diagnostics["peak_hand_force"]


def test_a_walking_catch_moves_the_body_by_its_feet_alone():
    # the planner walks 0.85 m for this one (1.7 m aside: inside what the walk reaches; at 1.8 m some of
    # the neighbouring throws are missed)
    far = ThrowSpec.aimed([0.5, -6, 1.6], [1.7, -0.2, 1.4], 1.6)
    episode = Episode(far, CatchConfig(), seed=0)
    r = episode.run()
    assert r.outcome == "caught", r.reason
    d = r.diagnostics
    assert d["max_external_force"] == 0.0 and d["max_torque_fraction"] <= 1.0
    # the stance feet of the hurried walk slip (a known defect, docs/results.md): here 1.4 cm per step
    # (median) and 4 cm on its fastest step; the results seeds' episodes that step, 1.7-2.0 cm on average
    assert d["steps"] >= 2 and np.median(episode.sim.slips) < 0.03 and max(episode.sim.slips) < 0.15    # m
    pelvis = r.body_pos[:, BODY_NAMES.index("pelvis")]
    at_catch = int(np.searchsorted(r.times, r.catch_time))
    assert pelvis[at_catch, 0] - pelvis[0, 0] > 0.6                 # it walked toward the ball


def test_a_walking_catch_stops_where_its_momentum_takes_it():
    """After the ball touches, a walking catch walks no more to its standing point but to where its capture
    point was then, and it stays up with the ball held for 3 s."""
    far = ThrowSpec.aimed([0.5, -6, 1.6], [1.7, -0.2, 1.4], 1.6)
    episode = Episode(far, CatchConfig(hold=3.0, max_time=5.0), seed=0)
    r = episode.run()
    assert r.outcome == "caught", r.reason
    assert r.body_pos.shape[0] / r.fps > r.catch_time + 2.9                     # held 3 s, no fall
    stop = episode.stop_at
    assert stop is not None and np.linalg.norm(stop - episode.plan.walk_to) > 0.1
    assert episode.walk_target() is stop
    assert stop[0] > episode.plan.walk_to[0]              # it caught on the move, past its standing point


def test_only_the_last_resort_meets_a_ball_a_little_behind_the_body():
    from sim_core.planner import LEAN_BEHIND, reachable
    beside_behind = np.array([[1.0, 0.05, 1.45]])          # 0.8 m left of the shoulder, 5 cm behind it
    shift = np.array([0.36, 0.0, 0.0])
    assert not reachable(beside_behind, "left", shift, 0.72)[0][0]
    assert reachable(beside_behind, "left", shift, 0.72, LEAN_BEHIND)[0][0]


def _touching(angles_deg: dict, a: str, b: str) -> bool:
    """Whether geoms ``a`` and ``b`` are in contact with the hinges ``angles_deg`` (name -> degrees) so
    bent and the rest at zero."""
    model = load_model()
    data = mujoco.MjData(model)
    layout = Layout(model)
    for hinge, angle in angles_deg.items():
        data.qpos[layout.qpos[layout.index(hinge)]] = math.radians(angle)
    mujoco.mj_forward(model, data)
    pair = {model.geom(a).id, model.geom(b).id}
    return any(set(p) == pair for p in data.contact.geom[:data.ncon].tolist())


def test_the_legs_collide_with_each_other_and_the_arms_with_the_body():
    """Self-collision is on for chosen pairs only (rigs/catcher/catcher.xml): a foot set down on the other
    foot touches it, a hand swung into the thigh touches it, and so does a forearm turned in across the
    chest; a hand hanging at rest touches nothing."""
    assert _touching({"hip.L_y": 11}, "foot.L", "foot.R")          # the left foot swung in onto the right one
    assert _touching({"shoulder.L_y": 30}, "hand.L", "thigh.R")     # the left arm swung across the body
    assert _touching({"elbow.L_x": -100, "shoulder.L_z": -60}, "forearm.L", "torso")
    assert not _touching({"elbow.L_x": -100}, "forearm.L", "torso")  # the forearm held straight forward
    assert not _touching({"shoulder.L_y": 0}, "hand.L", "thigh.L")


def test_a_two_handed_catch_in_front_of_the_chest_keeps_the_forearms_out_of_it():
    """Two palms meeting a ball close in front of the chest: the planner meets it at least NEAREST from the
    shoulders and the torso clearance keeps the forearms off the chest (without them the forearms go 11 cm
    into it, docs/results.md); only the contact's softness is left."""
    episode = Episode(ThrowSpec.aimed([0.3, -6, 1.6], [0.05, 0.0, 1.35], 1.0), CatchConfig(), seed=0)
    model, data = episode.model, episode.data
    torso, nearest, ft = model.geom("torso").id, [1.0], np.zeros(6)
    forearms = [model.geom(f"forearm.{s}").id for s in ("L", "R")]
    control = episode.control

    def control_and_measure(t):
        control(t)
        nearest[0] = min([nearest[0]] + [mujoco.mj_geomDistance(model, data, g, torso, 0.3, ft) for g in forearms])

    episode.control = control_and_measure
    r = episode.run()
    assert episode.plan.strategy == "both" and r.outcome == "caught", r.reason
    assert nearest[0] > -0.01                                        # m


def test_a_swing_foot_lands_beside_the_stance_foot():
    """foot_gap: however the COM moves, the swing foot is not set down on or past the stance foot."""
    stepper = Stepper(Layout(load_model()), Gait(stance_width=0.0, own_side=-0.2, foot_gap=0.1))
    com, fast_left = np.array([0.0, 0.0, 0.95]), np.array([1.2, 0.0, 0.0])     # yaw 0: left is +X
    free = stepper.landing(com, fast_left, np.zeros(2), 0.0, "R")
    assert free[0] > 0.1                                 # the pendulum alone would set the right foot left of the COM
    beside = stepper.landing(com, fast_left, np.zeros(2), 0.0, "R", stance_foot=np.array([0.05, 0.0, 0.0]))
    assert beside[0] == pytest.approx(0.05 - 0.1)


def test_a_swing_foot_that_touches_the_floor_lands_once_its_step_is_past_touch_down():
    stepper = Stepper(Layout(load_model()), Gait(step_time=0.4, touch_down=0.5))
    stepper.start(0.0, "L", np.zeros(3))
    assert not stepper.update(0.16, swing_down=True)           # 40 % of the step: still carried on its path
    assert not stepper.update(0.24, swing_down=False)          # 60 %, in the air
    assert stepper.update(0.24, swing_down=True)               # 60 %, touching: landed
    assert stepper.update(0.40, swing_down=False)              # the step's time is up


def test_an_ideal_sidestep_bounds_the_hurried_walk():
    """reachability: the pendulum bound on a walking sidestep is faster at a quicker step, starts after the
    reaction time, and lies above what the hurried walk really covers."""
    tool = reachability
    assert tool.fastest_sidestep(0.22) > tool.fastest_sidestep(0.27) > 1.0          # m/s
    assert tool.sidestep_distance(0.15) == 0.0                                   # still reacting
    d = [tool.sidestep_distance(t, reaction=0.0) for t in (0.6, 1.0, 1.4)]
    assert d[1] - d[0] < d[2] - d[1] == pytest.approx(0.4 * tool.fastest_sidestep(0.27), rel=1e-3)
    r = walk_to([1.4, -0.09], hurry=True, max_time=1.0, fps=50)
    pelvis = r.body_pos[:, BODY_NAMES.index("pelvis"), 0]
    assert 0.5 < pelvis[-1] - pelvis[0] < d[1]


def test_the_first_step_of_a_walk_from_rest_lasts_first_step_step_times():
    stepper = Stepper(Layout(load_model()), Gait(step_time=0.3, first_step=1.5, touch_down=0.9))
    stepper.start(0.0, "R", np.zeros(3), first=True)
    assert not stepper.update(0.35, swing_down=False)          # past one step time, still swinging
    assert stepper.update(0.45, swing_down=False)              # 1.5 step times: landed
    stepper.start(0.45, "L", np.zeros(3))
    assert stepper.update(0.75, swing_down=False)              # the next steps take one step time


def test_a_walking_catch_with_time_to_spare_paces_its_walk():
    """The walk's speed is capped so that the COM reaches the standing point [plan] arrive_before s before
    the ball; once that time has come the gait's own top speed holds, and once the ball has touched the walk
    only steps to come to rest."""
    far = ThrowSpec.aimed([0.5, -6, 1.6], [1.7, -0.2, 1.4], 1.6)
    episode = Episode(far, CatchConfig(), seed=0)
    p, lead = episode.plan, episode.arrive_before
    com = episode.data.subtree_com[episode.layout.pelvis][:2]
    t = 0.3
    expected = np.linalg.norm(p.walk_to - com) / (p.interception_time - lead - t)
    assert episode.walk_pace(t, p.walk_to) == pytest.approx(expected)
    assert episode.walk_pace(p.interception_time - lead, p.walk_to) is None
    episode.grasp.contact_time = t
    assert episode.walk_pace(t, p.walk_to) == 0.0


def test_a_ball_in_front_out_of_reach_is_met_by_walking_straight_in():
    """A ball 0.75 m in front of the body at the belly, out of both hands' reach standing and reached by
    no walk to the side in time, is caught after a short walk straight ahead (planner.WALK_NEAR); a ball
    that a walk to the side reaches keeps it."""
    ahead = ThrowSpec.aimed([0.0, -6.0, 1.6], [0.0, -0.75, 0.9], 1.0)
    p = plan(ahead, CatchConfig())
    assert p.strategy == "both" and not p.declined and abs(p.walk_to[0]) < 0.05 and p.walk_to[1] < -0.2
    r = simulate(ahead, CatchConfig(), seed=1)
    assert r.outcome == "caught" and r.diagnostics["max_external_force"] == 0.0
    aside = plan(ThrowSpec.aimed([0.0, -6.0, 1.6], [0.0, -0.8, 1.3], 1.0), CatchConfig())
    assert abs(aside.walk_to[0]) == pytest.approx(0.3)


def test_a_lunging_foot_lifts_before_it_moves():
    """[walk] lift_first: the lunging foot still carries weight as its step begins; it lifts first and
    then moves out, instead of being drawn 5-12 cm along the floor (docs/realism.md, where the feet
    slide). Until its sole is 1 cm up it moves less than 1 cm; a step of a walk is not held back."""
    from sim_core.evaluate import episode_seed, suite_throw
    from sim_core.realism import SOLE
    from sim_core.rotations import rotate
    assert load_gains()["walk"]["lift_first"] > 0.2
    for seed, index in ((99103, 0), (94012, 21)):
        r = simulate(suite_throw(seed, index, ("step",)).throw, CatchConfig(fps=120),
                     seed=episode_seed(seed, index))
        assert r.outcome == "caught"
        names = list(r.body_names)
        for foot in ("foot.L", "foot.R"):
            k = names.index(foot)
            sole = r.body_pos[:, k] + rotate(r.body_quat[:, k], SOLE)
            up = np.flatnonzero(sole[:, 2] > sole[0, 2] + 0.01)
            if up.size:                                               # the foot that lunges
                slide = np.linalg.norm(sole[:up[0], :2] - sole[0, :2], axis=1).max()
                assert slide < 0.01, (seed, index, foot, slide)
    gait = Gait(step_time=0.4, swing_lead=0.1, lift_first=0.35)
    st = Stepper(Layout(load_model()), gait)
    st.start(0.0, "L", np.array([0.0, 0.0, 0.0]))
    st.phi = 0.1
    assert st.swing_point(np.array([0.4, 0.0, 0.0]))[0] > 0.0           # a walking step moves at once
    st.fixed_landing = np.array([0.4, 0.0, 0.0])
    assert st.swing_point(st.fixed_landing)[0] == 0.0                   # a lunge's waits


def test_a_lunging_foot_comes_down_onto_its_landing_point():
    """[walk] set_down and glide_slope: the lunging foot lags its path by about 0.1 m and came down
    moving at about 1.4 m/s, skimming the last centimetre above the floor for 5-6 cm before it planted
    (step throw 34 of suite seed 88201). Its path now reaches the landing point before the step's end,
    and it is kept above the floor by glide_slope times its distance from there: it plants within 1 cm."""
    from sim_core.evaluate import episode_seed, suite_throw
    from sim_core.realism import episode_measures
    gains = load_gains()
    assert gains["walk"]["set_down"] > 0 and gains["walk"]["glide_slope"] > 0
    throw, seed = suite_throw(88201, 34).throw, episode_seed(88201, 34)
    r = simulate(throw, CatchConfig(fps=120), seed=seed)
    assert r.outcome == "caught" and r.diagnostics["steps"] == 1
    assert episode_measures(r)["foot_skate_m"] <= 0.01
    skimming = {**gains, "walk": {**gains["walk"], "set_down": 0.0, "glide_slope": 0.0}}
    assert episode_measures(simulate(throw, CatchConfig(fps=120), seed=seed, gains=skimming))["foot_skate_m"] > 0.04
    gait = Gait(step_time=0.4, swing_lead=0.1, set_down=0.3)
    st = Stepper(Layout(load_model()), gait)
    st.start(0.0, "L", np.array([0.0, 0.0, 0.0]))
    st.phi = 0.6
    assert st.swing_point(np.array([0.4, 0.0, 0.0]))[0] < 0.4               # a walking step is on its way
    st.fixed_landing = np.array([0.4, 0.0, 0.0])
    assert st.swing_point(st.fixed_landing)[0] == pytest.approx(0.4)       # a lunge's is over its landing


def test_the_smallest_lunge_steps_out_far_enough_to_stop_on_its_foot(monkeypatch):
    """A lunge falls onto its stepping foot: planned with a 0.12 m body shift (its foot 0.33 m out), the
    catcher of this ball beside the body falls; the smallest lunge (0.2 m, its foot 0.49 m out, times l for
    every body) catches it and stands."""
    from sim_core import planner
    from sim_core.evaluate import episode_seed, suite_throw
    from sim_core.bodyspec import BodySpec
    for spec in (BodySpec.bundled(), BodySpec.from_height(1.55), BodySpec.from_height(1.95)):
        geo = planner.geometry(spec)
        assert min(geo.lunge_shifts) == pytest.approx(0.2 * spec.scale)
        foot = geo.lunge_foot[0] + planner.LUNGE_FOOT_RATIO * min(geo.lunge_shifts)
        assert foot == pytest.approx(0.49 * spec.scale)
    throw = suite_throw(88402, 22, ("step",)).throw
    seed = episode_seed(88402, 22)
    r = simulate(throw, CatchConfig(), seed=seed)
    assert r.outcome == "caught" and r.diagnostics["max_external_force"] == 0.0
    geo = planner.geometry()
    near = dataclasses.replace(geo, lunge_shifts=(0.12,) + geo.lunge_shifts)
    monkeypatch.setattr(planner, "geometry", lambda spec=None: near)
    assert plan(throw, CatchConfig()).step[1][0] == pytest.approx(0.33)
    assert simulate(throw, CatchConfig(), seed=seed).outcome == "fell"


def test_a_hanging_arm_is_raised_through_the_front():
    """Reaching.lift_hanging_arm: along an arm hanging straight down an upward hand force turns no hinge
    (a Jacobian-transpose singularity). With the target above the shoulder, the force's part toward the
    shoulder is added again along the torso's forward axis (-Y, square to the arm); with the target below
    the shoulder, the arm raised, or the force across the arm, the force is left as it is."""
    model = load_model()
    layout, data = Layout(model), mujoco.MjData(model)
    reaching = WholeBody(model, layout).reaching
    mujoco.mj_kinematics(model, data)                                   # arms hanging
    shoulder = data.xpos[reaching.upper_arm["L"]]
    above, below = float(shoulder[2]) + 0.3, float(shoulder[2]) - 0.2          # m, target heights

    def lift(target_z, *force):
        return reaching.lift_hanging_arm(data, "L", data.site_xpos[layout.palm["L"]].tolist(), target_z, *force)

    fx, fy, fz = lift(above, 0.0, 0.0, 100.0)
    assert fy < -50.0 and fz == pytest.approx(100.0, abs=15.0) and abs(fx) < 15.0
    assert lift(below, 0.0, 0.0, 100.0) == (0.0, 0.0, 100.0)
    assert lift(above, 100.0, 0.0, 0.0) == (100.0, 0.0, 0.0)
    data.qpos[model.jnt_qposadr[model.joint("shoulder.L_x").id]] = -1.6    # the arm raised forward
    mujoco.mj_kinematics(model, data)
    assert lift(above, 0.0, 0.0, 100.0) == (0.0, 0.0, 100.0)


def test_a_two_handed_catch_over_the_shoulder_raises_the_far_hand_from_the_hip():
    """SkillMimic clip 021 as `compare --reproduce` throws it (a basketball over the right shoulder and
    just behind it, met after a short walk): the left hand, whose target is across the head, starts at
    the hip; raised through the front (Reaching.lift_hanging_arm), both hands meet the ball."""
    throw = ThrowSpec((-1.1638, -2.7403, 1.2), (0.6917, 3.6183, 4.8001), BallSpec(0.6, 0.12))
    r = simulate(throw, CatchConfig(fps=60))
    assert r.strategy == "both" and r.outcome == "caught"
    assert r.diagnostics["max_external_force"] == 0.0
