<!-- pushjax procedural object eval04_T (pushjax.shapes). -->
<mujoco model="eval04_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01410 0.00048 0" mass="0.35" fullinertia="1.5860e-04 1.2735e-04 1.9262e-04 -3.0172e-22 0 0"/>
      <geom name="eval04_T_a" type="box" size="0.03192 0.01245 0.02" pos="0.00000 0.01948 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="eval04_T_b" type="box" size="0.01245 0.01948 0.02" pos="0.00000 -0.01245 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
