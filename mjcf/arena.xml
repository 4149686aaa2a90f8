<!--
  The pushing arena without an object: table, Panda with its hand as pusher, target marker,
  lights and cameras. pushjax.scene.build_scene() attaches an object file (mjcf/objects/*.xml
  or a user file) to this arena; mjcf/scene.xml is this arena plus the training block, for
  viewing (python -m mujoco.viewer --mjcf mjcf/scene.xml).

  Frames and units: world = robot base frame (link0), x forward, y left, z up, metres.
  The table top is the plane z = 0 (the robot stands on the table, as in the paper's setup).

  Physics: 5 ms timestep, implicitfast integrator, 10 substeps per 20 Hz control step.
  Newton solver, 6 iterations, 4 line-search iterations (MJX-JAX runs every line-search
  iteration of every world, converged or not), pyramidal cones. Joint-limit constraint rows are
  disabled (limit="disable"): the IK clips every joint target to Franka's limits and the position
  servos hold it, so the rows are never needed, and dropping them shrinks the constraint problem
  from 39 to 32 rows. Together: +28 % control steps/s on an H100 (191k -> 244k at 4096 envs),
  with the same task success on C MuJoCo and MJX (BENCHMARKS.md, "MJX on the GPU"). Before
  2026-12-15: 8 line-search iterations, limit rows on; the shipped checkpoints trained with that.
  Contact bits: table contype=1; pusher contype=2; the object (set by the loader) has
  contype=0, conaffinity=3, so only object/table and object/pusher pairs collide.
-->
<mujoco model="pushjax_arena">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" iterations="6" ls_iterations="4" cone="pyramidal">
    <flag warmstart="enable" limit="disable"/>
  </option>
  <size memory="4M"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.45 0.35" rgb2="0.5 0.4 0.3"
             width="512" height="512"/>
    <material name="table" texture="grid" texrepeat="8 8" reflectance="0.05"/>
  </asset>

  <include file="panda.xml"/>

  <worldbody>
    <light name="top" pos="0.5 0 1.5" dir="0 0 -1" directional="false"/>
    <geom name="table" type="plane" size="1.0 1.0 0.05" material="table"
          contype="1" conaffinity="0" friction="0.5 0.005 0.0001"/>
    <!-- Visual-only target marker (moved by the environment when the target is randomized). -->
    <body name="target" mocap="true" pos="0.5 -0.1 0">
      <geom name="target_marker" type="cylinder" size="0.02 0.0005" rgba="0.1 0.8 0.1 0.6"
            contype="0" conaffinity="0" group="1"/>
    </body>
    <camera name="overview" pos="1.3 0.0 0.9" xyaxes="0 1 0 -0.55 0 0.83" fovy="45"/>
    <camera name="top" pos="0.5 0.05 1.1" xyaxes="0 -1 0 1 0 0" fovy="45"/>
  </worldbody>
</mujoco>
