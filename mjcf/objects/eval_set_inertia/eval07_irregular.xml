<!-- pushjax procedural object eval07_irregular (pushjax.shapes). -->
<mujoco model="eval07_irregular">
  <asset>
    <mesh name="eval07_irregular_mesh" vertex="-0.048906 0.000792 -0.020000  -0.027898 -0.014724 -0.020000  0.022368 -0.042080 -0.020000  0.028148 -0.039089 -0.020000  0.028691 0.041644 -0.020000  -0.002403 0.053456 -0.020000  -0.048906 0.000792 0.020000  -0.027898 -0.014724 0.020000  0.022368 -0.042080 0.020000  0.028148 -0.039089 0.020000  0.028691 0.041644 0.020000  -0.002403 0.053456 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01130 -0.00084 0" mass="0.35" fullinertia="2.1112e-04 1.6408e-04 2.8186e-04 7.1028e-06 0 0"/>
      <geom name="eval07_irregular" type="mesh" mesh="eval07_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
