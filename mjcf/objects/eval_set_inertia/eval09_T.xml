<!-- pushjax procedural object eval09_T (pushjax.shapes). -->
<mujoco model="eval09_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00854 0.00418 0" mass="0.35" fullinertia="2.8844e-04 1.9960e-04 3.9471e-04 5.1024e-21 0 0"/>
      <geom name="eval09_T_a" type="box" size="0.04589 0.01354 0.02" pos="0.00000 0.03235 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="eval09_T_b" type="box" size="0.01354 0.03235 0.02" pos="0.00000 -0.01354 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
