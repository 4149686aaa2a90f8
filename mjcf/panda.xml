<!--
  Franka Emika Panda arm with a closed Franka Hand used as a pusher.

  Written for pushjax from Franka's published figures (no third-party model files):
    * kinematics: Franka's modified-DH table (Craig convention); each body below applies the
      DH transform of its joint, so body frames coincide with Franka's link frames;
    * joint position limits, joint torque limits (87 N m joints 1-4, 12 N m joints 5-7);
    * link masses, centres of mass and inertia tensors from the published dynamic
      identification (Gaz et al., 2019, RA-L, "Dynamic identification of the Franka Emika
      Panda robot with retrieval of feasible parameters using penalty-based optimization");
    * Franka Hand: 0.73 kg, TCP (fingertip centre) 0.1034 m along the flange z axis, hand
      rotated -pi/4 about z relative to the flange.

  Modelling choices (see README, "Scene"):
    * Only the pusher collides (contype=2); arm links are visual only (contype=conaffinity=0),
      which keeps MJX collision detection to pusher/object and object/table pairs.
    * The fingers are closed and fixed (no finger joints): pushing needs no grasp.
    * The pusher is one box around the closed fingertips, 2.1 cm (hand x) by 2.8 cm (hand y)
      by 4.5 cm long, so the hand's yaw (the action's dtheta) changes the contact geometry.
    * Gravity compensation (gravcomp=1) on every arm body, as Franka's controller does, plus
      position servos (kp N m/rad, kv N m s/rad) clamped at Franka's torque limits.
    * Servo gains (2026-12-15, bench/bench_tracking.py): with the 5 ms implicitfast step a
      servo is integrated implicitly only while its force is inside forcerange; clamped, it is
      explicit, and a damping gain with kv * h / I > 2 (I: the joint's inertia incl. armature)
      jumps across the whole unclamped band in one step. The old gains (kv 450 / 350 / 200,
      kv h / I up to 9.4 on the wrist) did exactly that: the torque flipped between +limit and
      -limit every substep and the arm froze short of its target. Now kv h / I <= 0.92 at every
      posture of the pushing workspace (IK of a 9 x 9 x 7 grid of pusher poses over the
      end-effector box and yaws -1.5..1.5 rad, plus the ready pose; I: 0.63-3.6 kg m^2 for
      joint 1, 0.35-1.6 for joint 3, 0.107 for joint 7; tests/test_servo.py), with damping
      ratios 0.5-1.3 over those postures and natural frequencies of 37-89 rad/s at the ready
      pose. The servo reference comes from pushjax.servo (Franka's joint velocity and
      acceleration limits, velocity feed-forward through ctrl = q_ref + kv/kp v_ref).
-->
<mujoco model="panda_pusher">
  <default>
    <default class="panda">
      <joint axis="0 0 1" armature="0.1" damping="1.0" range="-2.8973 2.8973"/>
      <position kp="4500" kv="150" forcerange="-87 87" ctrlrange="-2.8973 2.8973"/>
      <geom contype="0" conaffinity="0" group="2" rgba="0.95 0.95 0.95 1" type="capsule"/>
      <default class="wrist">
        <position kp="1000" kv="23" forcerange="-12 12"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial mass="0.629769" pos="-0.041018 -0.00014 0.049974"
                fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom type="cylinder" size="0.06 0.07" pos="0 0 0.07" rgba="0.3 0.3 0.3 1"/>
      <!-- DH 1: a=0, d=0.333, alpha=0 -->
      <body name="link1" pos="0 0 0.333" gravcomp="1">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762"
                  fullinertia="0.70337 0.70661 0.0091170 -0.000139 0.006772 0.019169"/>
        <joint name="joint1"/>
        <geom fromto="0 0 -0.2 0 0 0" size="0.06"/>
        <!-- DH 2: a=0, d=0, alpha=-pi/2 -->
        <body name="link2" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
                    fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom fromto="0 0 0 0 -0.25 0" size="0.06"/>
          <!-- DH 3: a=0, d=0.316, alpha=pi/2 -->
          <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502"
                      fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3"/>
            <geom fromto="0 0 -0.1 0.08 0 0" size="0.055"/>
            <!-- DH 4: a=0.0825, d=0, alpha=pi/2 -->
            <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454"
                        fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom fromto="0 0 0 -0.08 0.1 0" size="0.055"/>
              <!-- DH 5: a=-0.0825, d=0.384, alpha=-pi/2 -->
              <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437"
                          fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5"/>
                <geom fromto="0 0 -0.25 0 0 0" size="0.05"/>
                <!-- DH 6: a=0, d=0, alpha=pi/2 -->
                <body name="link6" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517"
                            fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom fromto="0 0 0 0.088 0 0" size="0.045"/>
                  <!-- DH 7: a=0.088, d=0, alpha=pi/2 -->
                  <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597"
                              fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7"/>
                    <geom fromto="0 0 0 0 0 0.09" size="0.04"/>
                    <!-- flange: d=0.107; Franka Hand rotated -pi/4 about the flange z axis -->
                    <body name="hand" pos="0 0 0.107" quat="0.92387953 0 0 -0.38268343" gravcomp="1">
                      <inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                      <geom type="box" size="0.03 0.1 0.028" pos="0 0 0.03" rgba="0.9 0.9 0.9 1"/>
                      <geom type="box" size="0.009 0.012 0.0225" pos="0 0.013 0.0809" rgba="0.25 0.25 0.25 1"/>
                      <geom type="box" size="0.009 0.012 0.0225" pos="0 -0.013 0.0809" rgba="0.25 0.25 0.25 1"/>
                      <!-- The only colliding geom of the robot: the closed fingertips. -->
                      <geom name="pusher_fingers" type="box" size="0.0105 0.014 0.0225" pos="0 0 0.0809"
                            contype="2" conaffinity="0" group="3" friction="0.5 0.005 0.0001"
                            rgba="0.2 0.5 0.9 0.3"/>
                      <!-- TCP: fingertip centre, 0.1034 m below the flange. (ex, ey) = xy of this site. -->
                      <site name="pusher" pos="0 0 0.1034" size="0.004" rgba="1 0 0 1" group="2"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position class="panda" name="actuator1" joint="joint1" kp="3000" kv="110"/>
    <position class="panda" name="actuator2" joint="joint2" ctrlrange="-1.7628 1.7628"/>
    <position class="panda" name="actuator3" joint="joint3" kp="1500" kv="60"/>
    <position class="panda" name="actuator4" joint="joint4" kp="3500" kv="120" ctrlrange="-3.0718 -0.0698"/>
    <position class="wrist" name="actuator5" joint="joint5"/>
    <position class="wrist" name="actuator6" joint="joint6" kp="1000" kv="27" ctrlrange="-0.0175 3.7525"/>
    <position class="wrist" name="actuator7" joint="joint7" kp="843" kv="19"/>
  </actuator>
  <!-- Franka's ready pose (its examples' start), rad, joint1..7: pushjax.franka.READY_Q reads it. -->
  <keyframe>
    <key name="ready" qpos="0 -0.7853981633974483 0 -2.356194490192345 0 1.5707963267948966 0.7853981633974483"
         ctrl="0 -0.7853981633974483 0 -2.356194490192345 0 1.5707963267948966 0.7853981633974483"/>
  </keyframe>
</mujoco>
