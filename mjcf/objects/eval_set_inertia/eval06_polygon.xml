<!-- pushjax procedural object eval06_polygon (pushjax.shapes). -->
<mujoco model="eval06_polygon">
  <asset>
    <mesh name="eval06_polygon_mesh" vertex="-0.028406 -0.005158 -0.020000  -0.013678 -0.025425 -0.020000  0.011350 -0.026546 -0.020000  0.027831 -0.007678 -0.020000  0.023355 0.016973 -0.020000  0.001292 0.028842 -0.020000  -0.021744 0.018993 -0.020000  -0.028406 -0.005158 0.020000  -0.013678 -0.025425 0.020000  0.011350 -0.026546 0.020000  0.027831 -0.007678 0.020000  0.023355 0.016973 0.020000  0.001292 0.028842 0.020000  -0.021744 0.018993 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00122 -0.01313 0" mass="0.35" fullinertia="1.1045e-04 1.1045e-04 1.2756e-04 -4.0617e-21 0 0"/>
      <geom name="eval06_polygon" type="mesh" mesh="eval06_polygon_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
