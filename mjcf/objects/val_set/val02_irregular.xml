<!-- pushjax procedural object val02_irregular (pushjax.shapes). -->
<mujoco model="val02_irregular">
  <asset>
    <mesh name="val02_irregular_mesh" vertex="-0.019493 0.004991 -0.020000  -0.015603 -0.009206 -0.020000  0.011504 -0.018151 -0.020000  0.034119 0.002678 -0.020000  -0.010526 0.019689 -0.020000  -0.019493 0.004991 0.020000  -0.015603 -0.009206 0.020000  0.011504 -0.018151 0.020000  0.034119 0.002678 0.020000  -0.010526 0.019689 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01420 -0.00605 0" mass="0.35" diaginertia="1.552e-04 1.552e-04 2.171e-04"/>
      <geom name="val02_irregular" type="mesh" mesh="val02_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
