<!-- pushjax procedural object train02_irregular (pushjax.shapes). -->
<mujoco model="train02_irregular">
  <asset>
    <mesh name="train02_irregular_mesh" vertex="-0.035876 0.041297 -0.020000  -0.008186 -0.023421 -0.020000  0.008036 -0.024042 -0.020000  0.016058 -0.011127 -0.020000  0.019969 0.017293 -0.020000  -0.035876 0.041297 0.020000  -0.008186 -0.023421 0.020000  0.008036 -0.024042 0.020000  0.016058 -0.011127 0.020000  0.019969 0.017293 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00030 -0.00848 0" mass="0.35" diaginertia="2.140e-04 2.140e-04 3.346e-04"/>
      <geom name="train02_irregular" type="mesh" mesh="train02_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
