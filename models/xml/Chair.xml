<mujoco model="Chair">
  <!-- Chair: four legs, a cushioned seat and a backrest at -x; the seat opens to +x.
       Size (x depth, y width, z height) 0.500 x 0.450 x 0.900 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.55 0.35 0.2 1"/>
    <material name="seat" rgba="0.35 0.4 0.5 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0.23 -0.205 0.215" size="0.02 0.02 0.215"/>
    <geom type="box" material="main" pos="-0.23 -0.205 0.45" size="0.02 0.02 0.45"/>
    <geom type="box" material="main" pos="0.23 0.205 0.215" size="0.02 0.02 0.215"/>
    <geom type="box" material="main" pos="-0.23 0.205 0.45" size="0.02 0.02 0.45"/>
    <geom type="box" material="main" pos="0 0 0.43" size="0.25 0.225 0.02"/>
    <geom type="box" material="seat" pos="0.0175 0 0.465" size="0.2275 0.215 0.015"/>
    <geom type="box" material="main" pos="-0.2325 0 0.72" size="0.0125 0.185 0.16"/>
    <geom type="box" material="main" pos="-0.23 0 0.86" size="0.02 0.225 0.04"/>
  </worldbody>
</mujoco>
