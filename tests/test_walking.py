"""Locomotion (issue 3): walking to random targets and surviving pushes, by joint torques alone."""

import numpy as np
import pytest

from sim_core.walking import evaluate_walks, walk_to


def test_walks_to_random_targets_without_falling():
    r = evaluate_walks(4, seed=2026)
    assert r["fall_rate"] == 0.0
    assert r["success_rate"] >= 0.75          # arrived within 10 cm and at rest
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
