"""Scene settings ``scene.catch_motion``: the throw, the catch options and what the panel reports.

Values are read into frozen sim_core dataclasses (``ThrowSpec``, ``CatchConfig``) by
``request.request_from_settings``; checks happen there, not through property limits, so a bad value
gets a message that says what is wrong instead of being silently clamped.
"""

from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

STRATEGY_ITEMS = (
    ('AUTO', "Auto", "Let the planner choose the hand(s)"),
    ('LEFT', "Left", "Catch with the left hand"),
    ('RIGHT', "Right", "Catch with the right hand"),
    ('BOTH', "Both", "Catch with both hands"),
)


class CatchSettings(bpy.types.PropertyGroup):
    """Throw and catch options of one scene (``scene.catch_motion``)."""

    thrower: PointerProperty(
        name="Thrower", type=bpy.types.Object,
        description="Object whose location is the ball's release point")
    target: PointerProperty(
        name="Target", type=bpy.types.Object,
        description="Object whose location the ball passes after the flight time")
    flight_time: FloatProperty(
        name="Flight Time", default=1.0, soft_min=0.3, soft_max=3.0, unit='TIME_ABSOLUTE', precision=2,
        description="Seconds from release until the ball passes the target")
    ball_mass: FloatProperty(
        name="Ball Mass", default=0.057, soft_min=0.01, soft_max=2.0, precision=3, unit='MASS',
        description="Mass of the ball in kg (a tennis ball is 0.057 kg)")
    ball_radius: FloatProperty(
        name="Ball Radius", default=0.033, soft_min=0.01, soft_max=0.3, precision=3, unit='LENGTH',
        description="Radius of the ball in m (a tennis ball is 0.033 m)")
    strategy: EnumProperty(
        name="Hands", items=STRATEGY_ITEMS, default='AUTO',
        description="Which hand(s) catch the ball")
    f_max: FloatProperty(
        name="Max Hand Force", default=8.0, soft_min=1.0, soft_max=100.0, precision=1,
        description="Largest force in N the hand may use to stop the ball; lower gives a softer catch")
    seed: IntProperty(
        name="Seed", default=0, min=0,
        description="Random seed of the simulation (the same seed gives the same take)")

    # The simulated body on a rig other than the bundled catcher (request.rig_body).
    body_from_rig: BoolProperty(
        name="Body from Rig", default=True,
        description="Simulate the catch with a body of the rig's own height and segment lengths, measured "
                    "through its bone map (off: the bundled 1.75 m catcher, fitted to the rig afterwards)")
    use_body_height: BoolProperty(
        name="Override Height", default=False,
        description="Use the Height below instead of the rig's measured height (the rig's proportions stay)")
    body_height: FloatProperty(
        name="Height", default=1.75, soft_min=1.2, soft_max=2.3, precision=2, unit='LENGTH',
        description="Height of the simulated body in m, head to sole (1.2 to 2.3 m)")
    use_body_mass: BoolProperty(
        name="Override Mass", default=False,
        description="Use the Mass below instead of BMI 22 (22 kg/m^2 x height^2: a rig has no mass)")
    body_mass: FloatProperty(
        name="Mass", default=70.0, soft_min=30.0, soft_max=200.0, precision=1, unit='MASS',
        description="Mass of the simulated body in kg (30 to 200 kg)")

    # What the panel shows (written by the operators).
    plan_text: StringProperty(name="Plan", default="", description="Result of the last preview")
    plan_strategy: StringProperty(name="Planned Hands", default="",
                                  description="Hand(s) the last preview plans to catch with")
    plan_time: FloatProperty(name="Time to Interception", default=0.0, unit='TIME_ABSOLUTE',
                             description="Seconds from release until the planned interception (last preview)")
    last_result: StringProperty(name="Last Take", default="", description="Outcome of the last take")
