<!-- pushjax procedural object val09_T (pushjax.shapes). -->
<mujoco model="val09_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00757 0.00201 0" mass="0.35" diaginertia="1.482e-04 1.482e-04 2.032e-04"/>
      <geom name="val09_T_a" type="box" size="0.02951 0.01772 0.02" pos="0.00000 0.01179 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="val09_T_b" type="box" size="0.01772 0.01179 0.02" pos="0.00000 -0.01772 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
