<!-- pushjax procedural object vl09_T (pushjax.shapes). -->
<mujoco model="vl09_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00553 -0.00109 0" mass="0.35" diaginertia="2.678e-04 2.678e-04 4.422e-04"/>
      <geom name="vl09_T_a" type="box" size="0.04354 0.01707 0.02" pos="0.00000 0.02647 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="vl09_T_b" type="box" size="0.01707 0.02647 0.02" pos="0.00000 -0.01707 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
