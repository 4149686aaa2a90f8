<!-- pushjax procedural object vl02_irregular (pushjax.shapes). -->
<mujoco model="vl02_irregular">
  <asset>
    <mesh name="vl02_irregular_mesh" vertex="-0.055846 0.016756 -0.020000  0.020678 -0.048897 -0.020000  0.040798 -0.011367 -0.020000  -0.005630 0.043508 -0.020000  -0.055846 0.016756 0.020000  0.020678 -0.048897 0.020000  0.040798 -0.011367 0.020000  -0.005630 0.043508 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00686 0.01139 0" mass="0.35" diaginertia="3.381e-04 3.381e-04 5.829e-04"/>
      <geom name="vl02_irregular" type="mesh" mesh="vl02_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
