<!--
  The catcher of Catch Motion: 15 rigid bodies, 14 joints to their parents, a free root (thesis Fig. 3.1).

  World frame: Z up, metres, the catcher stands at the origin facing -Y, so its left side is +X
  (the same frame as Blender's scene; no axis conversion anywhere).

  Anthropometry for an adult of height H = 1.75 m and mass 70 kg from
  D. A. Winter, "Biomechanics and Motor Control of Human Movement", 4th ed. (2009), Table 4.1
  (segment masses as fractions of body mass, segment lengths as fractions of height):
    segment            mass fraction   mass kg   length fraction   length m
    hand                  0.006         0.42       0.108 (wrist-fingertip)  0.189
    forearm               0.016         1.12       0.146             0.256
    upper arm             0.028         1.96       0.186             0.326
    foot                  0.0145        1.015      0.152 (length)    0.266, ankle height 0.039 H = 0.068
    shank (leg)           0.0465        3.255      0.246             0.43
    thigh                 0.100         7.00       0.245             0.43
    head and neck         0.081         5.67       (vertex-C7 0.13 H)
    thorax + abdomen      0.355        24.85       (shoulder height 0.818 H = 1.43)
    pelvis                0.142         9.94       (hip joint height 0.530 H = 0.93)
  Total 70.0 kg. Geom masses below carry these values; MuJoCo derives inertias from the shapes.
  This is the bundled body and the template of every other: sim_core/model.py scales it segment by segment
  for a sim_core.bodyspec.BodySpec of another height, mass or proportions (docs/method.md).

  Joints are groups of hinges named <joint>_<axis> (for example hip.L_x); the wrist's _z hinge, first in
  the hand, is the forearm's twist (pronation and supination). Their ranges, torque limits and
  actuators are not written here: sim_core/model.py adds them from joints.toml, the single table keyed by
  joint name. Self-collision is on only for the contact pairs at the end: the two legs against each other
  (without it a hurried sidestep sets one foot through the other; docs/results.md), and
  the forearms and hands against the torso, pelvis, head, thighs and the other forearm (a resting hand
  sank into its thigh, a reaching forearm passed into the chest). The upper arms, which touch the torso at
  the shoulder, are left out. Forearm and torso slide on each other with little friction (skin on
  clothing), so a reaching arm is not held on the chest. The character touches the floor and the ball.

  Friction uses elliptic cones with impratio 10: MuJoCo's soft contacts let a foot below its friction limit
  creep, and with the default pyramidal cone a planted foot slid a few millimetres per step; a frictional
  impedance ten times the normal one holds it (the friction coefficient itself is unchanged; docs/realism.md).
-->
<mujoco model="catcher">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 -9.81" cone="elliptic" impratio="10">
    <flag speculative="enable"/>
  </option>

  <default>
    <joint type="hinge" armature="0.02" damping="1" limited="true"/>
    <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.02 0.002" rgba="0.75 0.72 0.68 1"/>
    <default class="foot">
      <geom friction="1.2 0.02 0.002" solref="0.008 1" rgba="0.35 0.35 0.38 1"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1" contype="1" conaffinity="3" rgba="0.5 0.55 0.5 1"/>

    <body name="pelvis" pos="0 0 0.93">
      <freejoint name="root"/>
      <geom name="pelvis" type="box" size="0.13 0.09 0.08" pos="0 0 0.04" mass="9.94"/>

      <body name="torso" pos="0 0 0.12">
        <joint name="waist_x" axis="1 0 0"/>
        <joint name="waist_y" axis="0 1 0"/>
        <joint name="waist_z" axis="0 0 1"/>
        <geom name="torso" type="box" size="0.14 0.1 0.2" pos="0 0 0.2" mass="24.85"/>

        <body name="head" pos="0 0 0.45">
          <joint name="neck_x" axis="1 0 0"/>
          <joint name="neck_z" axis="0 0 1"/>
          <geom name="head" type="sphere" size="0.1" pos="0 -0.01 0.14" mass="5.67"/>
        </body>

        <body name="upper_arm.L" pos="0.19 0 0.38">
          <joint name="shoulder.L_x" axis="1 0 0"/>
          <joint name="shoulder.L_y" axis="0 1 0"/>
          <joint name="shoulder.L_z" axis="0 0 1"/>
          <geom name="upper_arm.L" type="capsule" fromto="0 0 0 0 0 -0.3255" size="0.045" mass="1.96"/>
          <body name="forearm.L" pos="0 0 -0.3255">
            <joint name="elbow.L_x" axis="1 0 0"/>
            <geom name="forearm.L" type="capsule" fromto="0 0 0 0 0 -0.2555" size="0.038" mass="1.12"/>
            <body name="hand.L" pos="0 0 -0.2555">
              <joint name="wrist.L_z" axis="0 0 1"/>
              <joint name="wrist.L_x" axis="1 0 0"/>
              <joint name="wrist.L_y" axis="0 1 0"/>
              <geom name="hand.L" type="box" size="0.025 0.05 0.09" pos="0 0 -0.09" mass="0.42"/>
              <site name="palm.L" pos="0 0 -0.08" size="0.02"/>
            </body>
          </body>
        </body>

        <body name="upper_arm.R" pos="-0.19 0 0.38">
          <joint name="shoulder.R_x" axis="1 0 0"/>
          <joint name="shoulder.R_y" axis="0 1 0"/>
          <joint name="shoulder.R_z" axis="0 0 1"/>
          <geom name="upper_arm.R" type="capsule" fromto="0 0 0 0 0 -0.3255" size="0.045" mass="1.96"/>
          <body name="forearm.R" pos="0 0 -0.3255">
            <joint name="elbow.R_x" axis="1 0 0"/>
            <geom name="forearm.R" type="capsule" fromto="0 0 0 0 0 -0.2555" size="0.038" mass="1.12"/>
            <body name="hand.R" pos="0 0 -0.2555">
              <joint name="wrist.R_z" axis="0 0 1"/>
              <joint name="wrist.R_x" axis="1 0 0"/>
              <joint name="wrist.R_y" axis="0 1 0"/>
              <geom name="hand.R" type="box" size="0.025 0.05 0.09" pos="0 0 -0.09" mass="0.42"/>
              <site name="palm.R" pos="0 0 -0.08" size="0.02"/>
            </body>
          </body>
        </body>
      </body>

      <body name="thigh.L" pos="0.09 0 0">
        <joint name="hip.L_x" axis="1 0 0"/>
        <joint name="hip.L_y" axis="0 1 0"/>
        <joint name="hip.L_z" axis="0 0 1"/>
        <geom name="thigh.L" type="capsule" fromto="0 0 -0.03 0 0 -0.40" size="0.065" mass="7.0"/>
        <body name="shin.L" pos="0 0 -0.43">
          <joint name="knee.L_x" axis="1 0 0"/>
          <geom name="shin.L" type="capsule" fromto="0 0 -0.02 0 0 -0.38" size="0.05" mass="3.255"/>
          <body name="foot.L" pos="0 0 -0.43">
            <joint name="ankle.L_x" axis="1 0 0"/>
            <joint name="ankle.L_y" axis="0 1 0"/>
            <geom name="foot.L" class="foot" type="box" size="0.045 0.13 0.035" pos="0 -0.08 -0.035" mass="1.015"/>
          </body>
        </body>
      </body>

      <body name="thigh.R" pos="-0.09 0 0">
        <joint name="hip.R_x" axis="1 0 0"/>
        <joint name="hip.R_y" axis="0 1 0"/>
        <joint name="hip.R_z" axis="0 0 1"/>
        <geom name="thigh.R" type="capsule" fromto="0 0 -0.03 0 0 -0.40" size="0.065" mass="7.0"/>
        <body name="shin.R" pos="0 0 -0.43">
          <joint name="knee.R_x" axis="1 0 0"/>
          <geom name="shin.R" type="capsule" fromto="0 0 -0.02 0 0 -0.38" size="0.05" mass="3.255"/>
          <body name="foot.R" pos="0 0 -0.43">
            <joint name="ankle.R_x" axis="1 0 0"/>
            <joint name="ankle.R_y" axis="0 1 0"/>
            <geom name="foot.R" class="foot" type="box" size="0.045 0.13 0.035" pos="0 -0.08 -0.035" mass="1.015"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>   <!-- the pairs of body parts that collide (the default contype/conaffinity keep others apart) -->
    <pair geom1="foot.L" geom2="foot.R"/>
    <pair geom1="shin.L" geom2="shin.R"/>
    <pair geom1="foot.L" geom2="shin.R"/>
    <pair geom1="foot.R" geom2="shin.L"/>
    <pair geom1="thigh.L" geom2="thigh.R"/>
    <pair geom1="thigh.L" geom2="shin.R"/>
    <pair geom1="thigh.R" geom2="shin.L"/>
    <pair geom1="forearm.L" geom2="torso" friction="0.3 0.3 0.005 0.0001 0.0001"/>
    <pair geom1="forearm.L" geom2="pelvis"/>
    <pair geom1="forearm.L" geom2="head"/>
    <pair geom1="forearm.L" geom2="thigh.L"/>
    <pair geom1="forearm.L" geom2="thigh.R"/>
    <pair geom1="hand.L" geom2="torso" friction="0.3 0.3 0.005 0.0001 0.0001"/>
    <pair geom1="hand.L" geom2="pelvis"/>
    <pair geom1="hand.L" geom2="head"/>
    <pair geom1="hand.L" geom2="thigh.L"/>
    <pair geom1="hand.L" geom2="thigh.R"/>
    <pair geom1="forearm.R" geom2="torso" friction="0.3 0.3 0.005 0.0001 0.0001"/>
    <pair geom1="forearm.R" geom2="pelvis"/>
    <pair geom1="forearm.R" geom2="head"/>
    <pair geom1="forearm.R" geom2="thigh.L"/>
    <pair geom1="forearm.R" geom2="thigh.R"/>
    <pair geom1="hand.R" geom2="torso" friction="0.3 0.3 0.005 0.0001 0.0001"/>
    <pair geom1="hand.R" geom2="pelvis"/>
    <pair geom1="hand.R" geom2="head"/>
    <pair geom1="hand.R" geom2="thigh.L"/>
    <pair geom1="hand.R" geom2="thigh.R"/>
    <pair geom1="forearm.L" geom2="forearm.R"/>
    <pair geom1="hand.L" geom2="forearm.R"/>
    <pair geom1="hand.R" geom2="forearm.L"/>
  </contact>
</mujoco>
