<!-- pushjax procedural object train04_T (pushjax.shapes). -->
<mujoco model="train04_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00895 0.00637 0" mass="0.35" diaginertia="1.279e-04 1.279e-04 1.625e-04"/>
      <geom name="train04_T_a" type="box" size="0.02639 0.01351 0.02" pos="0.00000 0.01288 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="train04_T_b" type="box" size="0.01351 0.01288 0.02" pos="0.00000 -0.01351 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
