<!-- pushjax procedural object eval01_polygon (pushjax.shapes). -->
<mujoco model="eval01_polygon">
  <asset>
    <mesh name="eval01_polygon_mesh" vertex="-0.032954 -0.017502 -0.020000  0.017502 -0.032954 -0.020000  0.032954 0.017502 -0.020000  -0.017502 0.032954 -0.020000  -0.032954 -0.017502 0.020000  0.017502 -0.032954 0.020000  0.032954 0.017502 0.020000  -0.017502 0.032954 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00272 0.00149 0" mass="0.35" fullinertia="1.2788e-04 1.2788e-04 1.6243e-04 5.1015e-20 0 0"/>
      <geom name="eval01_polygon" type="mesh" mesh="eval01_polygon_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
