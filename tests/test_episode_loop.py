"""The one simulation loop (sim_core/simulation.py): frames, the fall rule and divergence, for catches,
walks and stands alike."""

import copy
import json
import math

import mujoco
import numpy as np
import pytest

from sim_core.config import CatchConfig
from sim_core.episode import Episode, simulate
from sim_core.model import BallSpec
from sim_core.result import EpisodeResult
from sim_core.simulation import FALL_PELVIS_HEIGHT, Simulation, standing_state
from sim_core.skills import load_gains
from sim_core.throws import ThrowSpec
from sim_core.walking import LONGEST, walk_to

THROW = ThrowSpec.aimed([0.5, -6.0, 1.6], [0.3, 0.0, 1.3], 1.0)


def test_a_walk_records_its_frames_at_the_output_rate():
    """Frames are taken at the physics step nearest each multiple of 1 / fps, for walks as for catches
    (30 fps is not a whole number of 2 ms steps: one frame every 17 steps would play 2 % slow)."""
    r = walk_to(None, max_time=2.0, fps=30.0)
    assert r.n_frames == 61
    assert np.abs(r.times - np.arange(61) / 30.0).max() <= 0.001 + 1e-9      # s, half a step
    assert r.times[-1] == pytest.approx(2.0)


def test_a_stand_pushed_with_a_billion_newtons_is_reported_as_diverged(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = walk_to(None, push=(np.array([1e9, 0.0, 0.0]), 0.5, 0.2), max_time=2.0)
    assert r.outcome == "fell" and r.outcome != "stood"
    assert r.diagnostics["fell"] is True and r.diagnostics["diverged"] is True
    assert r.reason.startswith("the simulation diverged at t = 0.5")
    assert r.diagnostics["sim_seconds"] < 0.6                   # it ended at once
    json.dumps(r.summary(), allow_nan=False)                   # valid JSON
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()           # MuJoCo's own log is kept quiet
    assert mujoco.get_mju_user_warning() is None               # and its handler given back


@pytest.mark.parametrize("kwargs", [
    {"push": (np.array([math.nan, 0.0, 0.0]), 0.5, 0.2)}, {"push": (np.array([0.0, 0.0, 0.0]), math.inf, 0.2)},
    {"push": (1.0, 2.0)}, {"max_time": math.nan}, {"max_time": math.inf}, {"max_time": LONGEST + 1.0},
    {"max_time": -1.0}, {"heading_deg": math.nan}],
    ids=["nan-push", "inf-start", "short-push", "nan-time", "inf-time", "too-long", "negative-time", "nan-heading"])
def test_walk_to_refuses_what_it_cannot_simulate_in_plain_words(kwargs):
    with pytest.raises(ValueError, match="push|walk time|heading"):
        walk_to(None, **kwargs)


def test_a_catch_whose_state_turns_non_finite_is_a_fall_reported_as_divergence(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    episode = Episode(THROW, CatchConfig(), seed=0)
    control = episode.control

    def control_then_break(t):
        control(t)
        if t > 0.3:
            episode.data.qvel[0] = math.nan

    episode.control = control_then_break
    r = episode.run()
    assert r.outcome == "fell" and r.diagnostics["diverged"] is True
    assert r.reason.startswith("the simulation diverged at t = 0.3") and "non-finite" in r.reason
    assert r.diagnostics["sim_seconds"] < 0.35
    assert np.all(np.isfinite(r.body_pos))                      # frames stop before the bad state
    json.dumps(r.summary(), allow_nan=False)


def test_a_summary_and_a_saved_take_never_hold_nan_or_infinity(tmp_path):
    r = walk_to(None, max_time=0.2)
    r.diagnostics.update(peak=math.nan, far=math.inf, nested={"x": [1.0, -math.inf]})
    s = r.summary()
    assert s["peak"] is None and s["far"] is None and s["nested"] == {"x": [1.0, None]}
    json.dumps(s, allow_nan=False)
    back = EpisodeResult.load(r.save(tmp_path / "take.npz"))        # the file's JSON holds None too
    assert back.diagnostics["peak"] is None and back.diagnostics["nested"] == {"x": [1.0, None]}


def _sim_in_pose(pelvis_height: float, roll: float = 0.0) -> Simulation:
    """A Simulation of the rest pose with the pelvis at ``pelvis_height`` m, rolled ``roll`` rad about Y."""
    sim = Simulation(BallSpec(), load_gains(), ready=False, settled=False)
    sim.data.qpos[2] = pelvis_height
    sim.data.qpos[3:7] = [math.cos(roll / 2), 0.0, math.sin(roll / 2), 0.0]
    mujoco.mj_forward(sim.model, sim.data)
    return sim


def test_one_fall_rule_the_pelvis_low_or_a_body_other_than_the_feet_on_the_ground():
    assert _sim_in_pose(0.93).fall_check() == ""
    assert _sim_in_pose(FALL_PELVIS_HEIGHT - 0.05).fall_check() == f"the pelvis dropped below {FALL_PELVIS_HEIGHT} m"
    headstand = _sim_in_pose(0.75, roll=math.pi)          # upside down, the pelvis still above 0.6 m
    assert headstand.fall_check() == "the head touched the ground"


def test_the_standing_state_is_settled_and_cached():
    first = standing_state(BallSpec())
    assert standing_state(BallSpec()) is first
    assert 0.9 < first[2] < 1.05                                 # m, COM height


def test_a_catch_reports_its_realism_measures_and_eval_summarises_them():
    """``catch --json`` carries the take's realism measures (sim_core/realism.py); ``eval --json`` their
    medians and shares in the human ranges over the catches."""
    from sim_core.evaluate import evaluate
    from sim_core.realism import MEASURES
    r = simulate(THROW, CatchConfig(fps=60.0), seed=3)
    m = r.summary()["realism"]
    assert set(m) == set(MEASURES)
    assert r.outcome == "caught" and r.summary()["catch_hand"] in ("L", "R")
    assert all(m[k] is not None for k in ("reaction_time", "peak_hand_speed_lead", "hand_speed_at_contact",
                                         "foot_skate_m", "gaze_error_deg"))
    assert m["gaze_error_deg"] < 15.0                      # the head follows the ball (sim_core/gaze.py)
    drawn = r.diagnostics["reaction_time"]                 # s, the catcher's visual delay
    assert drawn - 1 / 60 <= m["reaction_time"] <= drawn + 0.1
    json.dumps(r.summary(), allow_nan=False)
    e = evaluate(3, 93011)
    assert set(e["realism"]) == set(MEASURES) | {"overall", "catches"}
    assert e["realism"]["catches"] == round(e["catch_rate"] * 3)


def test_a_basketball_is_never_caught_one_handed():
    """A ball too large or heavy for one hand (rigs/human_ranges.toml [one_hand]) is caught with both:
    a basketball (0.6 kg, radius 0.12 m) on throws that a tennis ball is caught one-handed on."""
    from sim_core.grasp import one_hand_holds
    from sim_core.model import BallSpec
    from sim_core.planner import choose_strategy
    from sim_core.throws import sample_throw
    basketball = BallSpec(0.6, 0.12)
    assert not one_hand_holds(basketball) and one_hand_holds(BallSpec())
    rng = np.random.default_rng(93013)
    throws = [sample_throw(rng, "reach").throw for _ in range(12)]
    assert {choose_strategy(t) for t in throws} != {"both"}                  # a tennis ball: one hand too
    for t in throws:
        assert choose_strategy(ThrowSpec(t.release, t.velocity, basketball)) == "both"
    one_handed = next(t for t in throws if choose_strategy(t) != "both")
    r = simulate(ThrowSpec(one_handed.release, one_handed.velocity, basketball), seed=1)
    assert r.strategy == "both" and r.outcome in ("caught", "missed", "declined")


def test_a_standing_catch_moves_its_hands_just_in_time():
    """A standing catch takes its palms from the ready pose to the interception target on a minimum-jerk
    schedule ending gains.toml [transport] end s before the interception time: at rest at both ends,
    fastest half way, swinging about the shoulder (episode.transport)."""
    from sim_core.episode import transport as move
    from sim_core.planner import hand_goal
    ep = Episode(THROW, CatchConfig(), seed=0)
    assert ep.plan.step is None and ep.plan.walk_to is None and not ep.plan.declined
    span, end = ep.transport_times
    t_end = ep.plan.interception_time - end
    com = ep.data.subtree_com[ep.layout.pelvis]
    side = ep.sides[0]
    shoulder = ep.plan.geometry.shoulder[side]
    ready, final = hand_goal("ready", side, ep.plan, com), hand_goal("adapting", side, ep.plan, com)
    start, v0 = move(t_end - span, side, ep.plan, com, span, end)
    done, v1 = move(t_end + 0.01, side, ep.plan, com, span, end)
    mid, _ = move(t_end - span / 2, side, ep.plan, com, span, end)
    assert start == pytest.approx(ready) and done == pytest.approx(final)
    assert np.allclose(v0, 0.0) and np.allclose(v1, 0.0)
    ends = np.linalg.norm(ready - shoulder), np.linalg.norm(final - shoulder)
    assert np.linalg.norm(mid - shoulder) == pytest.approx(0.5 * sum(ends))
    speeds = [np.linalg.norm(move(t_end - span * (1 - f), side, ep.plan, com, span, end)[1])
              for f in np.linspace(0.05, 0.95, 19)]
    assert int(np.argmax(speeds)) in (8, 9, 10)                         # fastest about half way


def test_a_lunging_catch_moves_its_hands_just_in_time_carried_with_the_body():
    """A lunge follows the standing catch's schedule, its ready pose and shoulder carried along with the
    COM (planner.carried): the palm sets out from the ready pose where the body is now and swings about
    the shoulder where it is now. Simulated, the hand is fastest 0.15-0.35 s before contact (people's
    range, rigs/human_ranges.toml), not held out early."""
    from sim_core.episode import transport as move
    from sim_core.evaluate import episode_seed, suite_throw
    from sim_core.planner import carried, hand_goal
    from sim_core.realism import episode_measures
    throw, seed = suite_throw(94012, 21, ("step",)).throw, episode_seed(94012, 21)
    ep = Episode(throw, CatchConfig(fps=120), seed=seed)
    assert ep.plan.step is not None and ep.plan.walk_to is None
    span, end = ep.transport_times
    t_end, side = ep.plan.interception_time - end, ep.sides[0]
    com = ep.plan.interception_com                                    # the body where the lunge ends
    shift = carried(ep.plan, com)
    assert np.linalg.norm(shift) > 0.1 and shift[2] == 0.0
    assert carried(ep.plan, None) == pytest.approx(np.zeros(3))
    ready = ep.plan.geometry.ready_hand[side] + shift
    assert hand_goal("ready", side, ep.plan, com) == pytest.approx(ready)
    assert move(t_end - span, side, ep.plan, com, span, end)[0] == pytest.approx(ready)
    assert move(t_end, side, ep.plan, com, span, end)[0] == pytest.approx(ep.plan.hands[side])
    shoulder = ep.plan.geometry.shoulder[side] + shift
    ends = np.linalg.norm(ready - shoulder), np.linalg.norm(ep.plan.hands[side] - shoulder)
    mid = move(t_end - span / 2, side, ep.plan, com, span, end)[0]
    assert np.linalg.norm(mid - shoulder) == pytest.approx(0.5 * sum(ends))
    r = ep.run()
    assert r.outcome == "caught"
    assert 0.15 <= episode_measures(r)["peak_hand_speed_lead"] <= 0.35


def test_the_hands_rise_to_the_ready_pose_no_faster_than_rise_speed():
    """At the reaction a standing catch's palms rise from where they hang to the ready pose on a
    minimum-jerk schedule whose peak speed is gains.toml [transport] rise_speed (episode.Rise); the swing
    to the ball sets out from wherever the rise has got to, with its velocity, and still ends at the
    interception target at rest."""
    from sim_core.episode import Rise, transport as move
    from sim_core.planner import hand_goal
    ep = Episode(THROW, CatchConfig(), seed=0)
    d, com = ep.data, ep.data.subtree_com[ep.layout.pelvis].copy()
    palms = {s: d.site_xpos[ep.layout.palm[s]].copy() for s in ep.sides}
    rise = Rise.begin(0.2, palms, com, ep.plan, ep.rise_speed)
    times = np.linspace(0.2, 0.2 + rise.span, 201)
    fastest = 0.0
    for s in ep.sides:
        ready = hand_goal("ready", s, ep.plan, com)
        assert rise.point(0.1, s, com, ep.plan)[0] == pytest.approx(palms[s])
        assert rise.point(0.2 + rise.span, s, com, ep.plan)[0] == pytest.approx(ready)
        fastest = max(fastest, *(np.linalg.norm(rise.point(t, s, com, ep.plan)[1]) for t in times))
        h = 1e-6
        lo, hi = (rise.point(0.25 + e, s, com, ep.plan)[0] for e in (-h, h))
        assert rise.point(0.25, s, com, ep.plan)[1] == pytest.approx((hi - lo) / (2 * h), abs=1e-5)
    assert fastest == pytest.approx(ep.rise_speed, rel=1e-3)        # the farther palm, at half way
    span, end = ep.transport_times
    t_end, side = ep.plan.interception_time - end, ep.sides[0]
    start = rise.point(t_end - span, side, com, ep.plan)
    assert move(t_end - span, side, ep.plan, com, span, end, start=start)[0] == pytest.approx(start[0])
    assert move(t_end - span, side, ep.plan, com, span, end, start=start)[1] == pytest.approx(start[1])
    done, still = move(t_end, side, ep.plan, com, span, end, start=start)
    assert done == pytest.approx(ep.plan.hands[side]) and np.allclose(still, 0.0)


def test_standing_catches_are_fastest_in_the_swing_to_the_ball():
    """Simulated, the catching hand of a standing catch is fastest in its swing to the ball, 0.15-0.4 s
    before contact, in each of these 20 throws, and inside people's 0.15-0.35 s in most: with the palms
    snapped up to the ready pose at the reaction, 3 of them were fastest then, 0.6-0.8 s before contact,
    and 2 at contact, out of a swing too slow for the meet."""
    from sim_core.realism import episode_measures, human_ranges
    from sim_core.throws import episode_seed, suite_throw
    human = human_ranges()["peak_hand_speed_lead"]
    leads = []
    for index in range(20):
        r = simulate(suite_throw(94012, index, ("reach",)).throw, CatchConfig(fps=120),
                     seed=episode_seed(94012, index))
        assert r.outcome == "caught", r.reason
        leads.append(episode_measures(r)["peak_hand_speed_lead"])
    assert all(0.15 <= lead <= 0.4 for lead in leads), leads
    assert sum(human.contains(lead) for lead in leads) >= 16


def test_transport_swings_about_the_shoulder_and_its_velocity_is_the_derivative():
    """episode.swing: the distance from the centre goes linearly, the direction along the great circle,
    and the rate it returns is the derivative of the point (checked by finite differences)."""
    from sim_core.episode import swing
    centre = np.array([0.2, 0.0, 1.4])
    a, b = np.array([0.2, -0.3, 1.1]), np.array([0.6, 0.1, 1.8])
    for s in (0.0, 0.3, 0.7, 1.0):
        p, dp = swing(a, b, centre, s)
        r = (1 - s) * np.linalg.norm(a - centre) + s * np.linalg.norm(b - centre)
        assert np.linalg.norm(p - centre) == pytest.approx(r)
        h = 1e-6
        lo, hi = swing(a, b, centre, max(s - h, 0.0))[0], swing(a, b, centre, min(s + h, 1.0))[0]
        assert dp == pytest.approx((hi - lo) / (min(s + h, 1.0) - max(s - h, 0.0)), abs=1e-5)
    assert swing(a, b, centre, 1.0)[0] == pytest.approx(b)


def test_a_wide_swing_ahead_raises_the_arm_through_the_front():
    """episode.swing with ``ahead`` (a walking catch's): from a hanging arm to a palm target above and
    behind the shoulder the path passes straight ahead of it, where the great circle goes out to the
    side and back; the rate is still the derivative, and narrower swings keep the great circle."""
    from sim_core.episode import FORWARD, swing
    centre = np.array([-0.19, 0.0, 1.43])
    hang, high = centre + np.array([0.0, -0.16, -0.66]), centre + np.array([-0.35, 0.43, 0.54])
    ahead = [swing(hang, high, centre, s, ahead=True)[0] - centre for s in np.linspace(0, 1, 41)]
    around = [swing(hang, high, centre, s)[0] - centre for s in np.linspace(0, 1, 41)]
    assert max(p @ FORWARD for p in ahead) > 0.67          # straight ahead, the arm's length out
    assert max(p @ FORWARD for p in around) < 0.2          # out to the side and back
    for s in (0.1, 0.4, 0.8):
        h = 1e-6
        p, dp = swing(hang, high, centre, s, ahead=True)
        lo, hi = swing(hang, high, centre, s - h, ahead=True)[0], swing(hang, high, centre, s + h, ahead=True)[0]
        assert dp == pytest.approx((hi - lo) / (2 * h), abs=1e-4)
    near = centre + np.array([-0.3, -0.4, 0.2])
    assert swing(hang, near, centre, 0.5, ahead=True)[0] == pytest.approx(swing(hang, near, centre, 0.5)[0])


def test_the_give_is_at_least_give_min_and_only_longer_than_the_work_energy_one():
    """After contact the palm gives over m v^2 / (2 F_max) (thesis Eq. 4.2), or gains.toml [catch]
    give_min if that is longer (episode.at_least): a longer give stops the ball with less force."""
    from sim_core.episode import at_least
    from sim_core.planner import Give
    least = load_gains()["catch"]["give_min"]
    slow = Give.at_contact(np.zeros(3), np.array([0.0, 5.0, 0.0]), 0.057, 8.0)
    fast = Give.at_contact(np.zeros(3), np.array([0.0, 20.0, 0.0]), 0.057, 8.0)
    assert slow.distance < least < fast.distance
    assert at_least(slow, least).distance == least and at_least(slow, least).speed == slow.speed
    assert at_least(fast, least) is fast

    ep = Episode(THROW, CatchConfig(), seed=0)
    assert ep.catch["give_min"] == least


def test_a_two_handed_give_is_turned_down_to_end_in_front_of_chest_and_head():
    """planner.Give.clear_of: a give that would carry the ball to within ``clearance`` of the chest or
    the head along the body's forward axis is turned down so that it ends that far in front; its
    distance and speed stay, and a give that ends far enough in front is left as it is."""
    from sim_core.planner import Give
    head, chest, forward = np.array([0.0, 0.0, 1.6]), np.array([0.0, 0.0, 1.3]), np.array([0.0, -1.0, 0.0])
    ball = np.array([0.0, -0.3, 1.6])                       # in front of the face, coming straight at it
    give = Give(ball.copy(), np.array([0.0, 1.0, 0.0]), 2.0, 0.25)
    turned = give.clear_of(ball, [chest, head], forward, 0.25)
    end = ball + turned.distance * turned.u
    assert min((end - p) @ forward for p in (chest, head)) >= 0.25 - 0.03    # the turned path is as long
    assert turned.u[2] < -0.5 and turned.u[1] > 0                            # down and back
    assert (turned.distance, turned.speed) == (give.distance, give.speed)
    far = Give(np.array([0.0, -0.8, 1.6]), np.array([0.0, 1.0, 0.0]), 2.0, 0.25)
    assert far.clear_of(far.start, [chest, head], forward, 0.25) is far


class HeadWatched(Episode):
    """An episode that notes the head's contacts with the body parts named ``parts`` (geom name prefixes)
    while the palms give with the ball."""
    parts = ("hand", "forearm")
    hit_head = False

    def follow_give(self, t, command):
        super().follow_give(t, command)
        m, d = self.model, self.data
        for c in d.contact[:d.ncon]:
            names = {m.geom(int(c.geom1)).name, m.geom(int(c.geom2)).name}
            self.hit_head |= "head" in names and any(n.startswith(self.parts) for n in names)


def test_two_handed_catches_in_front_of_the_face_keep_the_hands_off_the_head():
    """Simulated, these two-handed reach catches in front of the face are given down in front of the
    chest (gains.toml [catch] give_clearance): neither hand nor forearm touches the head while the palms
    give with the ball. Given straight back along the ball's path (give_clearance off), a hand struck
    the head in each of them."""
    from sim_core.throws import episode_seed, suite_throw

    straight = copy.deepcopy(load_gains())
    straight["catch"]["give_clearance"] = -math.inf
    straight["catch"]["head_clearance"] = 0.0
    hits = {"turned": 0, "straight": 0}
    for index in (34, 37, 55, 62, 78, 84):
        st = suite_throw(12324, index, ("reach",))
        for way, gains in (("turned", None), ("straight", straight)):
            ep = HeadWatched(st.throw, CatchConfig(), episode_seed(12324, index), gains=gains)
            result = ep.run()
            assert result.outcome == "caught" and result.strategy == "both"
            hits[way] += ep.hit_head
    assert hits == {"turned": 0, "straight": 6}


def test_a_give_is_turned_to_pass_the_head():
    """planner.Give.passing: a give whose straight path passes within ``radius`` of a centre is turned,
    its distance and speed kept, to pass it at that radius or more; one that passes farther is left as it
    is. Simulated, the one-handed reach catches beside and above the head of suite seed 88501 (throws 21
    and 39) give past it without touching it; given straight back along the ball's path ([catch]
    head_clearance 0), the hand struck the head in both."""
    from sim_core.planner import Give
    from sim_core.throws import episode_seed, suite_throw
    head = np.array([0.0, 0.0, 1.6])
    give = Give(np.array([-0.2, -0.1, 1.8]), np.array([0.2, 0.65, -0.73]) / np.linalg.norm([0.2, 0.65, -0.73]),
                2.0, 0.25)
    turned = give.passing(head, 0.25)
    way = turned.distance * turned.u
    s = np.linspace(0.0, 1.0, 201)[:, None]
    assert np.linalg.norm(turned.start + s * way - head, axis=1).min() >= 0.25 - 0.01
    assert (turned.distance, turned.speed) == (give.distance, give.speed)
    assert give.passing(head, 0.05) is give

    class Watched(HeadWatched):
        parts = ("hand",)

    straight = copy.deepcopy(load_gains())
    straight["catch"]["head_clearance"] = 0.0
    for index in (21, 39):
        st = suite_throw(88501, index)
        for gains, hit in ((None, False), (straight, True)):
            ep = Watched(st.throw, CatchConfig(), episode_seed(88501, index), gains=gains)
            result = ep.run()
            assert result.outcome == "caught" and result.strategy == "right"
            assert ep.hit_head is hit, (index, hit)


def test_a_catching_hand_is_capped_higher_than_a_reach():
    """A catch's hand targets carry gains.toml [transport] max_hand_force, above [reach]'s, so a palm held
    out high keeps up with its meet: standing and walking catches alike."""
    from sim_core.throws import episode_seed, suite_throw
    gains = load_gains()
    assert gains["transport"]["max_hand_force"] > gains["reach"]["max_hand_force"]
    standing = Episode(THROW, CatchConfig(), seed=0)
    assert standing.plan.walk_to is None and standing.hand_force == gains["transport"]["max_hand_force"]
    walking = next(ep for ep in (Episode(suite_throw(4321, i, ("walk",)).throw, CatchConfig(), episode_seed(4321, i))
                                 for i in range(30)) if ep.plan.walk_to is not None)
    assert walking.hand_force == gains["transport"]["max_hand_force"]


def test_walking_catches_are_fastest_in_the_swing_to_the_ball():
    """Simulated, a walking catch's hand is fastest in its swing to the ball: inside people's 0.15-0.35 s
    before contact in 13 of these 18 catches, 0.44-0.51 s in the 5 that ran late and set out at once.
    Walking to the reaching phase's target, the hand was fastest as that phase began, 0.7-0.8 s before
    contact, in 16 of them, and inside people's range in 1."""
    from sim_core.realism import episode_measures, human_ranges
    from sim_core.throws import episode_seed, suite_throw
    human = human_ranges()["peak_hand_speed_lead"]
    leads = []
    for index in range(24):
        r = simulate(suite_throw(94013, index, ("walk",)).throw, CatchConfig(fps=120),
                     seed=episode_seed(94013, index))
        if r.outcome == "caught":
            leads.append(episode_measures(r)["peak_hand_speed_lead"])
    assert len(leads) >= 12, leads
    assert sum(human.contains(lead) for lead in leads) >= 0.6 * len(leads), leads


def test_a_walking_catch_running_late_sets_out_on_its_swing_at_once():
    """Episode.swing_times: a walking catch takes [transport] time and end while its shoulder will reach
    the palm target; from the first tick its target lies more than late_margin beyond the arm's reach, it
    swings over the time left to the end of the swing, and keeps that once its shoulder has caught up."""
    from sim_core.throws import episode_seed, suite_throw
    ep = next(ep for ep in (Episode(suite_throw(4321, i, ("walk",)).throw, CatchConfig(), episode_seed(4321, i))
                            for i in range(30)) if ep.plan.walk_to is not None)
    span, end = ep.transport_times
    late = [True]
    ep.running_late = lambda t: late[0]
    ep.phase = "reaching"
    t = ep.plan.interception_time - 0.8
    late[0] = False
    assert ep.swing_times(t) == (span, end) and ep.late_from is None
    late[0] = True
    assert ep.swing_times(t) == pytest.approx((0.8 - end, end))
    late[0] = False
    assert ep.swing_times(t + 0.1) == pytest.approx((0.8 - end, end))
    standing = Episode(THROW, CatchConfig(), seed=0)
    standing.running_late = lambda t: True
    assert standing.swing_times(0.5) == (span, end)
