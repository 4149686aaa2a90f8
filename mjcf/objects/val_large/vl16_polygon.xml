<!-- pushjax procedural object vl16_polygon (pushjax.shapes). -->
<mujoco model="vl16_polygon">
  <asset>
    <mesh name="vl16_polygon_mesh" vertex="-0.042264 0.020279 -0.020000  -0.032347 -0.033928 -0.020000  0.022272 -0.041248 -0.020000  0.046112 0.008436 -0.020000  0.006226 0.046462 -0.020000  -0.042264 0.020279 0.020000  -0.032347 -0.033928 0.020000  0.022272 -0.041248 0.020000  0.046112 0.008436 0.020000  0.006226 0.046462 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.01081 0.00081 0" mass="0.35" diaginertia="3.030e-04 3.030e-04 5.127e-04"/>
      <geom name="vl16_polygon" type="mesh" mesh="vl16_polygon_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
