<!--
  Franka Emika Panda hand, built from boxes with the real dimensions, free-floating.

  Frame: the ACRONYM / 6-DOF GraspNet grasp frame (objects/include/graspflow/objects/grasp_frame.h):
  x = closing axis, z = approach axis, origin at the hand base. The palm spans z 0..0.0584 m, the
  fingers are mounted at z = 0.0584 m and each slides 0..0.04 m along +-x (joint value = distance
  of the fingertip's inner face from the hand's centre plane), so the opening is 0..0.08 m.

  Each finger collides as the real finger does (ACRONYM's franka_gripper_collision_mesh.stl, the
  shape FleX labeled with; REFERENCE.md section 1), in convex pieces that are all boxes, so that
  every hand-object contact goes through graspflow's exact box-mesh test
  (sim/src/convex_collision.cc; a mesh geom would fall back to MuJoCo's MPR). Hand frame,
  fingers at the 0.08 m opening (the left finger; the right one mirrored):
    pad   the fingertip, rubber pad and the metal behind it: x 0.0400..0.0543, y +-0.0087,
          z 0.0946..0.1122 (a 17.4 x 17.6 mm face centred on the TCP, z 0.1034);
    base  the finger's foot, tilted 3.49 deg about y: its inner face runs up the finger's inner
          side from x 0.0425 at z 0.0585, its back from x 0.0663 to 0.0652 at z 0.0776;
          y +-0.0105;
    web   on from the base to the pad, tilted likewise: the inner side reaches x 0.0403 at
          z 0.0946 (the wedge under the pad that the old axis-aligned finger box missed);
          y +-0.0087, the pad's width;
    back  the chamfer of the finger's back, x 0.0653 at z 0.0776 to x 0.0557 at z 0.0941
          (tilted 30.2 deg); y +-0.0097.
  The pad's face stands 0.3 mm proud of the web's top edge. Flush, a flat face pressed into the
  pad was as deep at the web's edge, and MuJoCo gave that edge half of the squeeze, 8.8 mm
  towards the palm; 0.3 mm is more than a 70 N squeeze presses the pads into a 13 g box
  (0.25 mm; 0.05 mm into 0.2 kg), and a 2 g box, 0.41 mm in, puts 3 of its 70 N on the web. On
  the real finger the metal below the rubber pad lies about 8 mm behind the pad's face
  (Franka's finger mesh); ACRONYM's mesh bridges it.
  The inner side, the extents (x 0.0400..0.0663, y +-0.0105, z 0.0585..0.1122) and the tip face
  follow ACRONYM's mesh as measured; the back's profile and the widths above the foot, which the
  reference does not give, follow Franka's finger (finger_0.obj of MuJoCo Menagerie's panda).
  The base's bottom face, tilted with it, leaves a 1.5 mm sliver above the palm at the back.
  tests/sim_hand_test.cc checks the compiled shape against the reference to 0.5 mm.

  The hand body is driven through the mocap body `hand_target` and the weld `hand_weld`, so the
  harness sets its pose and moves it. The finger joints are coupled (`finger_coupling`, as
  Menagerie couples them: the real fingers move symmetrically). Each finger has a force-limited
  position servo: commanded to a width it goes there, commanded past closed it squeezes with the
  actuator's force limit. Grip force, gains, contact softness and the equalities' time constant
  are set from the config after compiling (sim/src/world.cc); the values here are the defaults of
  configs/label.yaml.

  Hand geoms collide with the object only: contype 1 / conaffinity 0 here, and the object's
  geoms use contype 0 / conaffinity 1. Hand-object contacts take the object's friction (its
  geoms have contact priority), so the friction here does not act.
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
        <geom name="left_pad" class="pad" type="box" size="0.00715 0.0087 0.0088" pos="0.00715 0 0.045"/>
        <geom name="left_finger_base" type="box" size="0.0119221 0.0105 0.0088412"
              pos="0.0138622 0 0.00965" axisangle="0 1 0 -0.0608666"/>
        <geom name="left_finger_web" type="box" size="0.007 0.0087 0.0092423"
              pos="0.0078492 0 0.0274006" axisangle="0 1 0 -0.0608666"/>
        <geom name="left_finger_back" type="box" size="0.005 0.0097 0.0095448"
              pos="0.0161783 0 0.0249355" axisangle="0 1 0 -0.5269432"/>
      </body>
      <body name="right_finger" pos="0 0 0.0584">
        <joint name="right_finger" class="finger" axis="-1 0 0"/>
        <inertial pos="-0.009 0 0.025" mass="0.015" diaginertia="3e-6 3e-6 1e-6"/>
        <geom name="right_pad" class="pad" type="box" size="0.00715 0.0087 0.0088" pos="-0.00715 0 0.045"/>
        <geom name="right_finger_base" type="box" size="0.0119221 0.0105 0.0088412"
              pos="-0.0138622 0 0.00965" axisangle="0 1 0 0.0608666"/>
        <geom name="right_finger_web" type="box" size="0.007 0.0087 0.0092423"
              pos="-0.0078492 0 0.0274006" axisangle="0 1 0 0.0608666"/>
        <geom name="right_finger_back" type="box" size="0.005 0.0097 0.0095448"
              pos="-0.0161783 0 0.0249355" axisangle="0 1 0 0.5269432"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="hand_weld" body1="hand_target" body2="hand" solref="0.004 1"/>
    <!-- The fingers' mechanical coupling: as stiff as the contacts (MuJoCo's default solimp,
         0.9-0.95, let a finger driven alone lead the other by 0.3 mm under 35 N); the time
         constant comes from the config (sim/src/world.cc). -->
    <joint name="finger_coupling" joint1="left_finger" joint2="right_finger" polycoef="0 1 0 0 0"
           solref="0.004 1" solimp="0.995 0.9995 0.0005 0.5 2"/>
  </equality>
  <actuator>
    <general name="left_finger" joint="left_finger" ctrlrange="-0.05 0.04" gaintype="fixed" biastype="affine" gainprm="2000"
             biasprm="0 -2000 -12" forcerange="-70 70"/>
    <general name="right_finger" joint="right_finger" ctrlrange="-0.05 0.04" gaintype="fixed" biastype="affine" gainprm="2000"
             biasprm="0 -2000 -12" forcerange="-70 70"/>
  </actuator>
</mujoco>
