<mujoco model="door">
  <!-- door: wooden panel in a white frame with a chrome lever handle; back at -x (wall side).
       Size (x depth, y width, z height) 0.040 x 0.900 x 2.050 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.6 0.42 0.26 1"/>
    <material name="frame" rgba="0.93 0.92 0.9 1"/>
    <material name="chrome" rgba="0.85 0.87 0.9 1" specular="1" shininess="0.95"/>
    <material name="inset" rgba="0.52 0.36 0.22 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="frame" pos="0 -0.4275 1" size="0.02 0.0225 1"/>
    <geom type="box" material="frame" pos="0 0.4275 1" size="0.02 0.0225 1"/>
    <geom type="box" material="frame" pos="0 0 2.025" size="0.02 0.45 0.025"/>
    <geom type="box" material="main" pos="-0.01 0 1" size="0.01 0.405 1"/>
    <geom type="box" material="inset" pos="0.0015 0 0.55" size="0.0015 0.3 0.35"/>
    <geom type="box" material="inset" pos="0.0015 0 1.475" size="0.0015 0.3 0.375"/>
    <geom type="cylinder" material="chrome" fromto="0 0.33 1 0.012 0.33 1" size="0.025"/>
    <geom type="capsule" material="chrome" fromto="0.013 0.33 1 0.013 0.2 1" size="0.007"/>
  </worldbody>
</mujoco>
