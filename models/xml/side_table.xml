<mujoco model="side_table">
  <!-- side_table: round top on a central pedestal and a disc foot.
       Size (x depth, y width, z height) 0.450 x 0.450 x 0.600 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.5 0.32 0.2 1"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="main" pos="0 0 0.015" size="0.18 0.015"/>
    <geom type="cylinder" material="main" pos="0 0 0.3" size="0.035 0.27"/>
    <geom type="cylinder" material="main" pos="0 0 0.585" size="0.225 0.015"/>
    <geom type="cylinder" material="dark" pos="0 0 0.5625" size="0.1 0.0075"/>
  </worldbody>
</mujoco>
