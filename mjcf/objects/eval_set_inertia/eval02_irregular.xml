<!-- pushjax procedural object eval02_irregular (pushjax.shapes). -->
<mujoco model="eval02_irregular">
  <asset>
    <mesh name="eval02_irregular_mesh" vertex="-0.012077 -0.008567 -0.020000  0.019616 -0.034694 -0.020000  0.004425 0.018345 -0.020000  -0.001192 0.020888 -0.020000  -0.010771 0.004029 -0.020000  -0.012077 -0.008567 0.020000  0.019616 -0.034694 0.020000  0.004425 0.018345 0.020000  -0.001192 0.020888 0.020000  -0.010771 0.004029 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00659 -0.00044 0" mass="0.35" fullinertia="9.8236e-05 6.3564e-05 6.8466e-05 1.5601e-05 0 0"/>
      <geom name="eval02_irregular" type="mesh" mesh="eval02_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
