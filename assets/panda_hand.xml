<!--
  Franka Emika Panda hand, built from primitives with the real dimensions, free-floating.

  Frame: the ACRONYM / 6-DOF GraspNet grasp frame (sim/include/graspflow/sim/grasp_frame.h):
  x = closing axis, z = approach axis, origin at the hand base. The palm spans z 0..0.0584 m, the
  fingers are mounted at z = 0.0584 m and each slides 0..0.04 m along +-x (joint value = distance
  of the pad's inner face from the hand's centre plane), so the opening is 0..0.08 m.
  Pads: 17.5 x 15.2 x 18.5 mm rubber tips spanning z 0.094..0.1125 m.

  The hand body is driven through the mocap body `hand_target` and the weld `hand_weld`, so the
  harness sets its pose and moves it. Each finger has a force-limited position servo: commanded
  to a width it goes there, commanded past closed it squeezes with the actuator's force limit.
  Grip force, gains, friction and contact softness are set from the config after compiling
  (sim/src/world.cc); the values here are the defaults of configs/label.yaml.

  Hand geoms collide with the object only: contype 1 / conaffinity 0 here, and the object's
  geoms use contype 0 / conaffinity 1.
-->
<mujoco model="panda_hand">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="hand">
      <geom contype="1" conaffinity="0" condim="3" friction="1 0.005 0.0001" solref="0.004 1"
            rgba="0.92 0.92 0.95 1" group="1"/>
      <default class="pad">
        <geom condim="4" rgba="0.12 0.12 0.12 1"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.04" armature="0.005" solreflimit="0.004 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="hand_target" mocap="true"/>
    <body name="hand" childclass="hand">
      <freejoint name="hand_free"/>
      <inertial pos="0 0 0.0292" mass="0.73" diaginertia="0.00043 0.00264 0.00265"/>
      <geom name="palm" type="box" size="0.1 0.03 0.0292" pos="0 0 0.0292"/>
      <body name="left_finger" pos="0 0 0.0584">
        <joint name="left_finger" class="finger" axis="1 0 0"/>
        <inertial pos="0.009 0 0.025" mass="0.015" diaginertia="3e-6 3e-6 1e-6"/>
        <geom name="left_finger_link" type="box" size="0.006 0.01 0.0178" pos="0.0096 0 0.0178"/>
        <geom name="left_pad" class="pad" type="box" size="0.0076 0.00875 0.00925" pos="0.0076 0 0.04485"/>
      </body>
      <body name="right_finger" pos="0 0 0.0584">
        <joint name="right_finger" class="finger" axis="-1 0 0"/>
        <inertial pos="-0.009 0 0.025" mass="0.015" diaginertia="3e-6 3e-6 1e-6"/>
        <geom name="right_finger_link" type="box" size="0.006 0.01 0.0178" pos="-0.0096 0 0.0178"/>
        <geom name="right_pad" class="pad" type="box" size="0.0076 0.00875 0.00925" pos="-0.0076 0 0.04485"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="hand_weld" body1="hand_target" body2="hand" solref="0.004 1"/>
  </equality>
  <actuator>
    <general name="left_finger" joint="left_finger" ctrlrange="-0.05 0.04" gaintype="fixed" biastype="affine" gainprm="2000"
             biasprm="0 -2000 -12" forcerange="-70 70"/>
    <general name="right_finger" joint="right_finger" ctrlrange="-0.05 0.04" gaintype="fixed" biastype="affine" gainprm="2000"
             biasprm="0 -2000 -12" forcerange="-70 70"/>
  </actuator>
</mujoco>
