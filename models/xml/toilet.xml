<mujoco model="toilet">
  <!-- toilet: white tank at -x, bowl and open seat to +x.
       Size (x depth, y width, z height) 0.700 x 0.400 x 0.800 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.96 0.96 0.95 1" specular="0.5"/>
    <material name="water" rgba="0.45 0.55 0.62 1" specular="0.8"/>
    <material name="chrome" rgba="0.85 0.87 0.9 1" specular="1" shininess="0.95"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="-0.245 0 0.585" size="0.095 0.19 0.185"/>
    <geom type="box" material="main" pos="-0.245 0 0.785" size="0.105 0.2 0.015"/>
    <geom type="box" material="chrome" pos="-0.25 0 0.8015" size="0.02 0.02 0.0015"/>
    <geom type="box" material="main" pos="-0.05 0 0.15" size="0.15 0.11 0.15"/>
    <geom type="ellipsoid" material="main" pos="0.07 0 0.33" size="0.28 0.18 0.1"/>
    <geom type="ellipsoid" material="main" pos="0.08 0 0.41" size="0.27 0.18 0.03"/>
    <geom type="ellipsoid" material="water" pos="0.1 0 0.435" size="0.16 0.1 0.01"/>
    <geom type="box" material="main" pos="-0.16 0 0.36" size="0.02 0.16 0.06"/>
  </worldbody>
</mujoco>
