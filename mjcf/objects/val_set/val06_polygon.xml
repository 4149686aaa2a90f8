<!-- pushjax procedural object val06_polygon (pushjax.shapes). -->
<mujoco model="val06_polygon">
  <asset>
    <mesh name="val06_polygon_mesh" vertex="-0.030784 -0.015707 -0.020000  -0.001789 -0.034513 -0.020000  0.028995 -0.018806 -0.020000  0.030784 0.015707 -0.020000  0.001789 0.034513 -0.020000  -0.028995 0.018806 -0.020000  -0.030784 -0.015707 0.020000  -0.001789 -0.034513 0.020000  0.028995 -0.018806 0.020000  0.030784 0.015707 0.020000  0.001789 0.034513 0.020000  -0.028995 0.018806 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00666 -0.00844 0" mass="0.35" diaginertia="1.860e-04 1.860e-04 2.787e-04"/>
      <geom name="val06_polygon" type="mesh" mesh="val06_polygon_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
