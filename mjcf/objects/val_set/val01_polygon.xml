<!-- pushjax procedural object val01_polygon (pushjax.shapes). -->
<mujoco model="val01_polygon">
  <asset>
    <mesh name="val01_polygon_mesh" vertex="-0.037204 0.004925 -0.020000  0.014337 -0.034682 -0.020000  0.022868 0.029757 -0.020000  -0.037204 0.004925 0.020000  0.014337 -0.034682 0.020000  0.022868 0.029757 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.01021 0.00704 0" mass="0.35" diaginertia="2.110e-04 2.110e-04 3.286e-04"/>
      <geom name="val01_polygon" type="mesh" mesh="val01_polygon_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
