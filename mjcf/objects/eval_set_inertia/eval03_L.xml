<!-- pushjax procedural object eval03_L (pushjax.shapes). -->
<mujoco model="eval03_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00674 0.00124 0" mass="0.35" fullinertia="3.1533e-04 3.1533e-04 5.3732e-04 1.2146e-04 0 0"/>
      <geom name="eval03_L_a" type="box" size="0.04952 0.01965 0.02" pos="0.00000 -0.02986 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="eval03_L_b" type="box" size="0.01965 0.02986 0.02" pos="-0.02986 0.01965 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
