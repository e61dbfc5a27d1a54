"""Body facts read from the MJCF (sim_core/body.py): the bundled catcher's, and another body's."""

import mujoco
import numpy as np
import pytest

from sim_core.body import body_facts, catcher_body
from sim_core.model import model_xml


def _model_with(old: str, new: str) -> mujoco.MjModel:
    """The bundled catcher's MJCF with every ``old`` replaced by ``new``."""
    xml = model_xml()
    assert old in xml
    return mujoco.MjModel.from_xml_string(xml.replace(old, new))


def test_the_bundled_catchers_facts():
    body = catcher_body()
    assert body.shoulder["L"] == pytest.approx([0.19, 0.0, 1.43]) and body.shoulder["R"][0] == pytest.approx(-0.19)
    assert body.arm_reach == pytest.approx(0.661)               # 0.3255 + 0.2555 + the palm 0.08 m on
    assert body.palm_half_thickness == 0.025
    assert body.leg_length == pytest.approx(0.86) and body.ankle_height == pytest.approx(0.07)
    assert body.pelvis_height == pytest.approx(0.93)
    assert body.g == 9.81 and body.gravity.tolist() == [0.0, 0.0, -9.81]


def test_longer_forearms_give_a_longer_reach():
    longer = body_facts(_model_with('<body name="hand.L" pos="0 0 -0.2555"', '<body name="hand.L" pos="0 0 -0.3555"'))
    assert longer.arm_reach == pytest.approx(catcher_body().arm_reach + 0.1)
    assert longer.upper_arm == catcher_body().upper_arm


def test_longer_legs_are_measured_and_bend_lower():
    longer = body_facts(_model_with('<body name="foot.L" pos="0 0 -0.43"', '<body name="foot.L" pos="0 0 -0.53"'))
    assert longer.shin == pytest.approx(0.53) and longer.leg_length == pytest.approx(0.96)
    drop = longer.pelvis_height + 0.002 - longer.standing_pelvis_height(8.0)      # m, bending the knees
    assert drop == pytest.approx(0.96 * (1.0 - np.cos(np.radians(8.0))))


def test_gravity_comes_from_the_model():
    model = _model_with('gravity="0 0 -9.81"', 'gravity="0 0 -3.71"')      # Mars
    assert body_facts(model).g == pytest.approx(3.71)
    assert np.allclose(body_facts(model).gravity, [0.0, 0.0, -3.71])
