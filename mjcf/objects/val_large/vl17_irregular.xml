<!-- pushjax procedural object vl17_irregular (pushjax.shapes). -->
<mujoco model="vl17_irregular">
  <asset>
    <mesh name="vl17_irregular_mesh" vertex="-0.026442 -0.011135 -0.020000  0.030219 -0.032997 -0.020000  0.021772 0.014178 -0.020000  -0.001887 0.022113 -0.020000  -0.023663 0.007841 -0.020000  -0.026442 -0.011135 0.020000  0.030219 -0.032997 0.020000  0.021772 0.014178 0.020000  -0.001887 0.022113 0.020000  -0.023663 0.007841 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01169 -0.00058 0" mass="0.35" diaginertia="1.790e-04 1.790e-04 2.647e-04"/>
      <geom name="vl17_irregular" type="mesh" mesh="vl17_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
