"""The body as data: BodySpec, the MJCF written for it, the scaling rule of the gains and the suite."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from sim_core import bodyspec, model as model_mod, planner
from sim_core.body import body_facts_of, catcher_body
from sim_core.bodyspec import BodySpec, scaled_gains
from sim_core.config import CatchConfig
from sim_core.model import CATCHER_XML, Layout, joint_table, load_model, segment_factors
from sim_core.skills import load_gains
from sim_core.throws import TIERS, suite_throw

SHORT, TALL = BodySpec.from_height(1.55), BodySpec.from_height(1.95)


def test_the_bundled_body_leaves_the_template_as_it_is():
    f = segment_factors(BodySpec.bundled())
    assert all(v == 1.0 for v in f.values())            # exactly: the bundled MJCF is the template
    root = ET.parse(CATCHER_XML).getroot()
    before = ET.tostring(root)
    model_mod.scale_body(root, BodySpec.bundled())
    assert ET.tostring(root) == before
    assert BodySpec.from_height(1.75, 70.0) == BodySpec.bundled()
    assert scaled_gains(load_gains(), BodySpec.bundled()) is load_gains()


@pytest.mark.parametrize("spec", [SHORT, TALL], ids=["1.55", "1.95"])
def test_a_scaled_body_compiles_with_its_mass_and_torque_limits(spec):
    m = load_model(body=spec)
    layout = Layout(m)
    assert layout.mass == pytest.approx(spec.mass, rel=1e-12)                # Winter's fractions sum to 1
    assert spec.mass == pytest.approx(22.0 * spec.height ** 2)               # BMI 22
    k = spec.mass_scale * spec.scale                                         # N m: M L^2 T^-2
    table = joint_table()
    for i, hinge in enumerate(layout.hinges):
        assert layout.torque_limit[i] == pytest.approx(table[hinge]["torque"] * k)


@pytest.mark.parametrize("spec", [SHORT, TALL], ids=["1.55", "1.95"])
def test_the_body_facts_scale_with_height(spec):
    facts, bundled, l = body_facts_of(spec), catcher_body(), spec.scale
    for name in ("upper_arm", "lower_arm", "thigh", "shin", "ankle_height", "pelvis_height", "arm_reach"):
        assert getattr(facts, name) == pytest.approx(getattr(bundled, name) * l), name
    assert facts.shoulder["L"] == pytest.approx(bundled.shoulder["L"] * l)
    assert facts.standing_com == pytest.approx(bundled.standing_com * l)
    data_top = _head_top(load_model(body=spec))
    assert data_top == pytest.approx(_head_top(load_model()) * l)


def _head_top(m) -> float:
    """m, the top of the head geom at rest."""
    import mujoco
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    g = m.geom("head").id
    return float(d.geom_xpos[g, 2] + m.geom_size[g, 0])


def test_given_segment_lengths_are_the_models():
    spec = BodySpec(height=1.8, mass=75.0, upper_arm=0.30, forearm=0.28, thigh=0.46, shin=0.41,
                    shoulder_width=0.36, hip_width=0.2)
    facts = body_facts_of(spec)
    assert facts.upper_arm == pytest.approx(0.30) and facts.thigh == pytest.approx(0.46)
    assert facts.shin == pytest.approx(0.41)
    assert facts.shoulder["L"][0] - facts.shoulder["R"][0] == pytest.approx(0.36)
    m = load_model(body=spec)
    assert m.body("thigh.L").pos[0] * 2 == pytest.approx(0.2)
    hip = m.body("pelvis").pos[2]
    assert hip == pytest.approx(spec.hip_height())
    assert Layout(m).mass == pytest.approx(75.0)


def test_resolved_and_summary_fill_every_length_from_winter():
    r = SHORT.resolved()
    assert all(getattr(r, n) is not None for n in bodyspec.SEGMENTS)
    assert r.thigh == pytest.approx(0.43 * 1.55 / 1.75) and r.source["thigh"] == "winter"
    s = SHORT.summary()
    assert set(s) == {"height", "mass", "segments", "source"} and s["source"]["height"] == "user"
    assert s["source"]["mass"] == "default" and s["segments"]["trunk"] == pytest.approx(0.5 * 1.55 / 1.75)
    assert BodySpec.from_summary(s) == SHORT                      # Winter's lengths come back as None
    config = CatchConfig(body=TALL)
    assert CatchConfig(**config.to_dict()) == config


def test_a_body_file_reads_back_as_written(tmp_path):
    spec = BodySpec(height=1.62, mass=58.0, thigh=0.40, neck=0.09, source={"thigh": "rig", "height": "rig"})
    path = tmp_path / "b.toml"
    spec.to_toml(path)
    back = BodySpec.from_toml(path)
    assert back == spec and back.source["thigh"] == "rig" and back.source["mass"] == "user"


@pytest.mark.parametrize("kwargs, words", [
    ({"height": 2.6}, "body height 2.6 m is outside 1.2-2.3 m"),
    ({"mass": 12.0}, "body mass 12 kg is outside 30-200 kg"),
    ({"thigh": 0.9}, "body thigh 0.9 m is outside"),
    ({"forearm": -0.2}, "body forearm -0.2 m is outside"),
    ({"trunk": 0.75, "neck": 0.2}, "leave"),
])
def test_a_body_out_of_range_names_the_field_and_the_range(kwargs, words):
    with pytest.raises(ValueError, match=words):
        BodySpec(**{"height": 1.75, "mass": 70.0, **kwargs})


def test_a_body_file_with_an_unknown_field_says_which(tmp_path):
    path = tmp_path / "b.toml"
    path.write_text("[body]\nheight = 1.7\nmass = 60\nshoulders = 0.4\n")
    with pytest.raises(ValueError, match="unknown body field.*shoulders"):
        BodySpec.from_toml(path)
    path.write_text("[body]\nheight = 1.7\n")
    with pytest.raises(ValueError, match="needs mass"):
        BodySpec.from_toml(path)
    path.write_text("[body]\nheight = 1.7\nmass = 60\nthigh = 0.9\n")
    with pytest.raises(ValueError, match=f"^{path}: body thigh 0.9 m is outside"):
        BodySpec.from_toml(path)


def test_every_gain_has_a_dimension_and_scales_by_its_rule():
    g, spec = load_gains(), TALL
    s = scaled_gains(g, spec)
    l, m = spec.scale, spec.mass_scale
    assert s["pd"]["hip.L"][0] == pytest.approx(g["pd"]["hip.L"][0] * m * l)            # N m/rad
    assert s["pd"]["hip.L"][1] == pytest.approx(g["pd"]["hip.L"][1] * m * l ** 1.5)     # N m s/rad
    assert s["stand"]["com_kp"] == pytest.approx(g["stand"]["com_kp"] * m / l)          # N/m
    assert s["walk"]["step_time"] == pytest.approx(g["walk"]["step_time"] * math.sqrt(l))
    assert s["walk"]["speed"] == pytest.approx(g["walk"]["speed"] * math.sqrt(l))
    assert s["hurry"]["stance_width"] == pytest.approx(g["hurry"]["stance_width"] * l)
    assert s["schedule"] == g["schedule"] and s["stand"]["knee_bend_deg"] == g["stand"]["knee_bend_deg"]
    with pytest.raises(KeyError, match="gains key extra has no dimension"):
        scaled_gains({**g, "extra": {"key": 1.0}}, spec)


def test_the_suite_scales_its_arrivals_with_the_body():
    for i in range(6):
        a, b = suite_throw(91, i, TIERS), suite_throw(91, i, TIERS, body=SHORT)
        assert a == suite_throw(91, i, TIERS, body=BodySpec.bundled())
        assert np.asarray(b.arrival) == pytest.approx(np.asarray(a.arrival) * SHORT.scale)
        assert b.throw.release == a.throw.release and b.flight_time == a.flight_time


def test_the_planner_reads_the_body():
    geo, bundled = planner.geometry(TALL), planner.geometry()
    assert bundled.reach == planner.REACH and bundled.height_limits == planner.HEIGHT_LIMITS
    assert geo.reach == pytest.approx(planner.REACH * TALL.scale)
    assert geo.height_limits[1] == pytest.approx(planner.HEIGHT_LIMITS[1] * TALL.scale, abs=0.01)
    for name in ("comfort", "both_centre", "nearest", "both_reach", "lunge_shifts", "walk_depth"):
        assert np.array_equal(getattr(bundled, name), getattr(planner, name.upper())), name
        assert np.asarray(getattr(geo, name)) == pytest.approx(np.asarray(getattr(bundled, name)) * TALL.scale)
    assert geo.ready_hand["L"] == pytest.approx(planner.READY_HAND["L"] * TALL.scale)


def test_a_short_armed_body_plans_with_its_arms():
    spec = BodySpec(height=1.9, mass=80.0, upper_arm=0.27, forearm=0.24)
    geo, facts = planner.geometry(spec), body_facts_of(spec)
    a = facts.arm_reach / planner.REACH
    assert a < spec.scale and geo.nearest == pytest.approx(planner.NEAREST * spec.scale)
    assert geo.ready_hand["L"] - geo.shoulder["L"] == pytest.approx((planner.READY_HAND["L"] - planner.SHOULDER["L"]) * a)
    assert geo.height_limits[1] == pytest.approx(facts.shoulder["L"][2] + facts.arm_reach, abs=0.02)


@pytest.mark.parametrize("spec", [SHORT, TALL], ids=["1.55", "1.95"])
def test_a_scaled_body_walks_and_stands_honestly(spec):
    from sim_core.walking import walk_to
    d = walk_to((0.8, -0.6), body=spec).diagnostics
    assert not d["fell"] and d["time_to_arrive"] is not None and d["position_error"] <= 0.1
    assert d["max_external_force"] == 0.0 and d["max_torque_fraction"] <= 1.0 + 1e-9


def test_the_schedule_sees_distances_relative_to_the_body():
    from sim_core.episode import Episode
    seen = []

    class Recorder:
        name = "recorder"

        def move_on(self, phase, t_ball, d_hand, d_com):
            seen.append((d_hand, d_com))
            return False

    st = suite_throw(91, 0, ("reach",), body=TALL)
    ep = Episode(st.throw, CatchConfig(body=TALL, max_time=1.0), 0, Recorder())
    measured, distances = [], ep.distances
    ep.distances = lambda: measured.append(distances()) or measured[-1]
    ep.run()
    assert seen and len(seen) <= len(measured)
    for (d_hand, d_com), (true_hand, _, true_com) in zip(seen, measured):
        assert (d_hand, d_com) == (true_hand / TALL.scale, true_com / TALL.scale)
    assert ep.sim.max_external == 0.0
