<mujoco model="coffee_table">
  <!-- coffee_table: low wooden table with an under-shelf.
       Size (x depth, y width, z height) 0.600 x 1.100 x 0.450 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.45 0.3 0.18 1"/>
    <material name="shelf" rgba="0.3 0.2 0.12 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0 0 0.43" size="0.3 0.55 0.02"/>
    <geom type="box" material="main" pos="-0.245 -0.495 0.205" size="0.025 0.025 0.205"/>
    <geom type="box" material="main" pos="-0.245 0.495 0.205" size="0.025 0.025 0.205"/>
    <geom type="box" material="main" pos="0.245 -0.495 0.205" size="0.025 0.025 0.205"/>
    <geom type="box" material="main" pos="0.245 0.495 0.205" size="0.025 0.025 0.205"/>
    <geom type="box" material="shelf" pos="0 0 0.11" size="0.25 0.5 0.01"/>
  </worldbody>
</mujoco>
