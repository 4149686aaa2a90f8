<!-- pushjax procedural object train07_irregular (pushjax.shapes). -->
<mujoco model="train07_irregular">
  <asset>
    <mesh name="train07_irregular_mesh" vertex="-0.041750 0.003931 -0.020000  0.027923 -0.034072 -0.020000  0.039126 0.013615 -0.020000  -0.025299 0.016525 -0.020000  -0.041750 0.003931 0.020000  0.027923 -0.034072 0.020000  0.039126 0.013615 0.020000  -0.025299 0.016525 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00441 -0.00829 0" mass="0.35" diaginertia="2.401e-04 2.401e-04 3.869e-04"/>
      <geom name="train07_irregular" type="mesh" mesh="train07_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
