<mujoco model="shelf">
  <!-- shelf: open bookcase, two sides, dark back panel and five shelf boards.
       Size (x depth, y width, z height) 0.350 x 0.900 x 1.800 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.7 0.52 0.34 1"/>
    <material name="back" rgba="0.32 0.24 0.17 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="back" pos="-0.169 0 0.889" size="0.006 0.428 0.889"/>
    <geom type="box" material="main" pos="0 -0.439 0.9" size="0.175 0.011 0.9"/>
    <geom type="box" material="main" pos="0 0.439 0.9" size="0.175 0.011 0.9"/>
    <geom type="box" material="main" pos="0 0 1.789" size="0.175 0.45 0.011"/>
    <geom type="box" material="main" pos="0.165 0 0.035" size="0.01 0.428 0.035"/>
    <geom type="box" material="main" pos="0.006 0 0.081" size="0.169 0.428 0.011"/>
    <geom type="box" material="main" pos="0.006 0 0.471" size="0.169 0.428 0.011"/>
    <geom type="box" material="main" pos="0.006 0 0.851" size="0.169 0.428 0.011"/>
    <geom type="box" material="main" pos="0.006 0 1.231" size="0.169 0.428 0.011"/>
    <geom type="box" material="main" pos="0.006 0 1.511" size="0.169 0.428 0.011"/>
  </worldbody>
</mujoco>
