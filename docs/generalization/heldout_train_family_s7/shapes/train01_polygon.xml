<!-- pushjax procedural object train01_polygon (pushjax.shapes). -->
<mujoco model="train01_polygon">
  <asset>
    <mesh name="train01_polygon_mesh" vertex="-0.031322 -0.020667 -0.020000  0.009976 -0.036176 -0.020000  0.037488 -0.001691 -0.020000  0.013192 0.035131 -0.020000  -0.029334 0.023403 -0.020000  -0.031322 -0.020667 0.020000  0.009976 -0.036176 0.020000  0.037488 -0.001691 0.020000  0.013192 0.035131 0.020000  -0.029334 0.023403 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00387 -0.00348 0" mass="0.35" diaginertia="2.110e-04 2.110e-04 3.286e-04"/>
      <geom name="train01_polygon" type="mesh" mesh="train01_polygon_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
