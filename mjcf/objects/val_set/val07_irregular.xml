<!-- pushjax procedural object val07_irregular (pushjax.shapes). -->
<mujoco model="val07_irregular">
  <asset>
    <mesh name="val07_irregular_mesh" vertex="-0.046695 0.031624 -0.020000  -0.026396 -0.028849 -0.020000  0.014392 -0.033996 -0.020000  0.021575 -0.015162 -0.020000  0.037122 0.046383 -0.020000  -0.046695 0.031624 0.020000  -0.026396 -0.028849 0.020000  0.014392 -0.033996 0.020000  0.021575 -0.015162 0.020000  0.037122 0.046383 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01113 -0.00674 0" mass="0.35" diaginertia="2.963e-04 2.963e-04 4.993e-04"/>
      <geom name="val07_irregular" type="mesh" mesh="val07_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
