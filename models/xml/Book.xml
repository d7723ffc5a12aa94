<mujoco model="Book">
  <!-- Book: a closed hardcover lying flat, cover colour plus pale page edges.
       Size (x depth, y width, z height) 0.200 x 0.150 x 0.040 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.15 0.3 0.6 1"/>
    <material name="pages" rgba="0.95 0.92 0.82 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0 0 0.0025" size="0.1 0.075 0.0025"/>
    <geom type="box" material="main" pos="0 0 0.0375" size="0.1 0.075 0.0025"/>
    <geom type="box" material="main" pos="-0.095 0 0.02" size="0.005 0.075 0.015"/>
    <geom type="box" material="pages" pos="0.003 0 0.02" size="0.093 0.072 0.015"/>
  </worldbody>
</mujoco>
