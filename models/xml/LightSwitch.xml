<mujoco model="LightSwitch">
  <!-- LightSwitch: wall plate (back at -x touches the wall) with a rocker facing +x.
       Size (x depth, y width, z height) 0.020 x 0.080 x 0.120 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.95 0.95 0.93 1" specular="0.4"/>
    <material name="rocker" rgba="0.78 0.78 0.76 1"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="dark" pos="-0.008 0 0.06" size="0.002 0.04 0.06"/>
    <geom type="box" material="main" pos="-0.002 0 0.06" size="0.004 0.038 0.058"/>
    <geom type="box" material="rocker" pos="0.006 0 0.06" size="0.004 0.016 0.025"/>
    <geom type="box" material="dark" pos="0.0101 0 0.074" size="0.0001 0.012 0.004"/>
  </worldbody>
</mujoco>
