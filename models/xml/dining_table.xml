<mujoco model="dining_table">
  <!-- dining_table: wooden top on four legs with aprons.
       Size (x depth, y width, z height) 0.900 x 1.400 x 0.750 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.55 0.36 0.2 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0 0 0.73" size="0.45 0.7 0.02"/>
    <geom type="box" material="main" pos="-0.37 -0.62 0.355" size="0.03 0.03 0.355"/>
    <geom type="box" material="main" pos="-0.37 0.62 0.355" size="0.03 0.03 0.355"/>
    <geom type="box" material="main" pos="0.37 -0.62 0.355" size="0.03 0.03 0.355"/>
    <geom type="box" material="main" pos="0.37 0.62 0.355" size="0.03 0.03 0.355"/>
    <geom type="box" material="main" pos="-0.4 0 0.66" size="0.01 0.65 0.05"/>
    <geom type="box" material="main" pos="0 -0.65 0.66" size="0.4 0.01 0.05"/>
    <geom type="box" material="main" pos="0.4 0 0.66" size="0.01 0.65 0.05"/>
    <geom type="box" material="main" pos="0 0.65 0.66" size="0.4 0.01 0.05"/>
  </worldbody>
</mujoco>
