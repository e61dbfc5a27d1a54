"""What the speed work must keep: workers change no result, the cheap paths give the numbers of the full
ones, and the bench reports every figure it promises (timings themselves live in docs/speed.md)."""

import json

import mujoco
import numpy as np
import pytest

from sim_core.__main__ import main
from sim_core.evaluate import evaluate
from sim_core.model import BallSpec, Layout, load_model
from sim_core.reaching import FOREARM_SAMPLES
from sim_core.skills import WholeBody
from sim_core.walking import evaluate_hurry, evaluate_walks

BENCH_FIELDS = ("bare_step_us", "controlled_step_us", "step_ratio", "walking_step_ratio", "realtime_factor",
                "bare_realtime_factor", "eval_jobs2_speedup")


def _without_wall(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "realtime_factor"}


def test_eval_with_two_workers_gives_the_json_of_one():
    one, two = evaluate(4, 777, jobs=1), evaluate(4, 777, jobs=2)
    assert json.dumps(_without_wall(one), sort_keys=True) == json.dumps(_without_wall(two), sort_keys=True)


def _without_wall_episodes(out: dict) -> dict:
    return {**out, "episodes": [{k: v for k, v in e.items() if k != "wall_seconds"} for e in out["episodes"]]}


def test_walk_evaluations_with_two_workers_give_the_results_of_one():
    one, two = evaluate_walks(2, 5, with_heading=True, jobs=1), evaluate_walks(2, 5, with_heading=True, jobs=2)
    assert _without_wall_episodes(one) == _without_wall_episodes(two)
    one, two = evaluate_hurry(2, 6, max_time=1.0, jobs=1), evaluate_hurry(2, 6, max_time=1.0, jobs=2)
    assert _without_wall_episodes(one) == _without_wall_episodes(two)


def test_a_model_is_a_fresh_copy_each_time():
    a, b = load_model(BallSpec()), load_model(BallSpec())
    a.actuator_gainprm[0, 0] = 1234.0
    assert b.actuator_gainprm[0, 0] != 1234.0 and load_model().actuator_gainprm[0, 0] != 1234.0


def _clearance_by_samples(reaching, data, side) -> float:
    """The forearm's smallest gap m to the torso box over FOREARM_SAMPLES, computed in full."""
    elbow, wrist = data.xpos[reaching.forearm[side]], data.xpos[reaching.layout.hand[side]]
    points = elbow + FOREARM_SAMPLES * (wrist - elbow)
    frame = data.geom_xmat[reaching.torso_geom].reshape(3, 3)
    local = (points - data.geom_xpos[reaching.torso_geom]) @ frame
    excess = np.abs(local) - reaching.torso_half
    outside = np.linalg.norm(np.maximum(excess, 0.0), axis=1)
    return float(np.min(outside + np.minimum(excess.max(axis=1), 0.0) - reaching.forearm_radius))


@pytest.mark.parametrize("shoulder_x", np.linspace(-2.5, 1.0, 15))
def test_the_forearm_is_called_clear_only_when_its_full_clearance_says_so(shoulder_x):
    """``surely_clear`` (the cheap bound) never calls a forearm clear that the full computation finds
    within the margin, for arm poses from hanging to folded across the chest."""
    model = load_model()
    layout = Layout(model)
    data = mujoco.MjData(model)
    body = WholeBody(model, layout)
    for elbow in np.linspace(-2.5, 0.0, 6):
        for shoulder_z in (-1.0, 0.0, 1.0):
            data.qpos[:] = model.qpos0
            data.qpos[model.jnt_qposadr[model.joint("shoulder.L_x").id]] = shoulder_x
            data.qpos[model.jnt_qposadr[model.joint("shoulder.L_z").id]] = shoulder_z
            data.qpos[model.jnt_qposadr[model.joint("elbow.L_x").id]] = elbow
            mujoco.mj_kinematics(model, data)
            margin = body.reaching.reach["clear_margin"]
            if body.reaching.surely_clear(data, "L", margin):
                assert _clearance_by_samples(body.reaching, data, "L") > margin


def test_bench_reports_every_figure(capsys):
    assert main(["bench", "--repeat", "1", "--eval-n", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for field in BENCH_FIELDS:
        assert isinstance(out[field], float) and out[field] > 0.0, field
