"""Locomotion: walking to random targets and surviving pushes, by joint torques alone."""

import math

import mujoco
import numpy as np
import pytest

from sim_core.model import BODY_NAMES, Layout, load_model
from sim_core.feet import SOLE_HALF_LENGTH, SOLE_HALF_WIDTH
from sim_core.skills import Command, WholeBody, load_gains
from sim_core.walking import evaluate_walks, top_speed, walk_to


def test_walks_to_random_targets_without_falling():
    r = evaluate_walks(4, seed=2026)
    assert r["fall_rate"] == 0.0
    assert r["success_rate"] == 1.0           # arrived within 10 cm and at rest
    assert r["mean_stance_slip"] < 0.01       # m
    assert r["max_external_force"] == 0.0
    assert r["max_torque_fraction"] <= 1.0


@pytest.mark.parametrize("direction", [(0, 1), (0, -1), (1, 0), (-1, 0)])
def test_standing_survives_a_150_newton_push(direction):
    force = 150.0 * np.array([*direction, 0.0])
    d = walk_to(None, push=(force, 0.5, 0.2), max_time=4.0).diagnostics
    assert not d["fell"]
    assert d["push_force"] == 150.0
    assert d["max_external_force"] == 0.0     # the test push is the only external force


@pytest.mark.parametrize("target, heading", [((0.0, -0.08), 90.0), ((0.8, -1.0), 60.0)],
                         ids=["turn-90-on-the-spot", "walk-and-face-60"])
def test_walks_to_a_point_and_a_heading(target, heading):
    d = walk_to(np.array(target), heading).diagnostics
    assert not d["fell"]
    assert d["time_to_arrive"] is not None          # came to rest within 10 cm
    assert d["position_error"] <= 0.10
    assert d["heading_error_deg"] <= 15.0
    assert d["max_external_force"] == 0.0
    assert d["max_torque_fraction"] <= 1.0



def posed_catcher(noise: float = 0.0, yaw_deg: float = 0.0, vx: float = 0.0):
    """The catcher in its standing pose (hinges jittered by ``noise`` rad), turned ``yaw_deg`` about +Z and
    moving at ``vx`` m/s along X: (data, layout, body) after mj_forward and a kinematics update."""
    model = load_model()
    data = mujoco.MjData(model)
    layout = Layout(model)
    body = WholeBody(model, layout)
    body.standing_com_height = 0.99
    data.qpos[layout.qpos] = body.q_stand + np.random.default_rng(4).normal(0, noise, len(layout.hinges))
    data.qpos[2] = 0.92
    half = math.radians(yaw_deg) / 2
    data.qpos[3:7] = [math.cos(half), 0.0, 0.0, math.sin(half)]
    data.qvel[0] = vx
    mujoco.mj_forward(model, data)
    body.kin.update(data)
    return data, layout, body


def test_standing_during_a_walk_keeps_the_centre_of_pressure_under_each_sole():
    data, layout, body = posed_catcher(noise=0.08)
    stepping = body.stepping
    tau = body.balance.double_stance(data, Command(walk_to=np.array([0.3, -0.5])), stepping.target_yaw,
                                     stepping.lunge_height, stepping.gait)
    weight = layout.mass * body.facts.g
    for side, share in zip("LR", body.balance.weight_shares(data, body.capture_point())):
        h = body.stepper.hinge[side]
        assert abs(tau[h["ankle_x"]]) <= share * weight * SOLE_HALF_LENGTH + 1e-9
        assert abs(tau[h["ankle_y"]]) <= share * weight * SOLE_HALF_WIDTH + 1e-9


def test_a_turned_stance_leans_only_toward_points_over_its_feet():
    data, _, body = posed_catcher(yaw_deg=60.0)
    feet = body.feet
    x0, y0, x1, y1 = feet.box(data)
    mid = ((x0 + x1) / 2, (y0 + y1) / 2)
    corner = (x1 - 0.05, y1 - 0.05)                     # inside the world-aligned box, beside the feet
    assert abs(math.degrees(feet.yaw(data)) - 60.0) < 1.0
    assert feet.over(data, mid, margin=-0.04)
    assert feet.inside(data, corner, margin=-0.04)
    assert not feet.over(data, corner, margin=-0.04)


def test_a_walk_shares_the_weight_by_the_capture_point():
    data, _, body = posed_catcher(vx=0.3)               # moving toward +X, the catcher's left
    left_by_com, _ = body.balance.weight_shares(data)
    left_by_capture, _ = body.balance.weight_shares(data, body.capture_point())
    assert body.capture_point()[0] > float(body.kin.com[0]) + 0.05
    assert left_by_capture > left_by_com + 0.2


def test_a_hurried_walk_gets_to_a_catch_standing_point_sooner_than_a_walk():
    target = np.array([0.9, -0.3])            # where a walk-tier catch may stand: 0.9 m to the left
    hurried = walk_to(target, max_time=3.0, hurry=True).diagnostics
    plain = walk_to(target, max_time=3.0).diagnostics
    assert not hurried["fell"] and hurried["max_external_force"] == 0.0
    assert hurried["time_near"] is not None and hurried["time_near"] < 2.0     # s, within 12 cm (1.83 s)
    assert plain["time_near"] is None or hurried["time_near"] < plain["time_near"] - 0.3
    assert hurried["top_speed"] > plain["top_speed"] + 0.2                   # m/s (0.88 against 0.52)


def test_top_speed_averages_the_sway_of_the_steps_out():
    t = np.arange(0.0, 2.0, 0.008)
    x = np.minimum(t, 1.0) + 0.02 * np.sin(2 * np.pi * t / 0.36)      # 1 m/s for 1 s, then still, swaying
    track = np.stack([t, x, np.zeros_like(t)], axis=1)
    assert top_speed(track) == pytest.approx(1.0, abs=0.1)
    assert top_speed(track, window=1.0) == pytest.approx(1.0, abs=0.05)
    assert top_speed(track[:10]) == 0.0                                 # shorter than the window


def test_a_hurried_walk_from_rest_gets_going_sooner_with_its_longer_first_step():
    """[hurry] first_step: the COM falls toward the stepping foot and gets over it before that foot lands
    again, so it is farther on 0.8 s in than with a first step as long as the others (0.48 against 0.39 m)."""
    gains = load_gains()
    even = {**gains, "hurry": {**gains["hurry"], "first_step": 1.0}}
    pelvis = BODY_NAMES.index("pelvis")
    ahead = {}
    for name, g in (("longer", gains), ("even", even)):
        r = walk_to([0.9, -0.3], max_time=1.0, fps=50, gains=g, hurry=True)
        ahead[name] = float(r.body_pos[40, pelvis, 0] - r.body_pos[0, pelvis, 0])   # m, at 0.8 s
        assert not r.diagnostics["fell"]
    assert gains["hurry"]["first_step"] > 1.2
    assert ahead["longer"] > ahead["even"] + 0.05


def test_a_hurried_walk_takes_its_pelvis_twist_back_standing_and_stops():
    """[hurry] turn_deadband_deg: the hurried walk keeps its facing, and its pelvis twists 10-45 degrees
    as it sidesteps. Turned back standing, this walk stops 13 steps and 4.7 s in; with the plain walk's 8
    degrees it keeps stepping at its target to turn back, and stops 23 steps and 8.6 s in."""
    gains = load_gains()
    assert gains["hurry"]["turn_deadband_deg"] >= 45.0
    target = np.array([-1.16, 0.22])
    arrived = walk_to(target, max_time=8.0, hurry=True).diagnostics
    assert not arrived["fell"] and arrived["time_to_arrive"] is not None and arrived["position_error"] < 0.1
    strict = {**gains, "hurry": {**gains["hurry"], "turn_deadband_deg": 8.0}}
    stepping = walk_to(target, hurry=True, gains=strict).diagnostics
    assert stepping["steps"] > 1.5 * arrived["steps"]
    assert stepping["time_to_arrive"] is None or stepping["time_to_arrive"] > arrived["time_to_arrive"] + 2.0
