<mujoco model="vanity">
  <!-- vanity: bathroom cabinet with two doors and a pale stone top (a Sink stands on it).
       Size (x depth, y width, z height) 0.550 x 0.900 x 0.850 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.95 0.95 0.93 1"/>
    <material name="stone" rgba="0.8 0.78 0.74 1" specular="0.6"/>
    <material name="chrome" rgba="0.85 0.87 0.9 1" specular="1" shininess="0.95"/>
    <material name="gap" rgba="0.12 0.1 0.09 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="gap" pos="-0.0475 0 0.05" size="0.2275 0.44 0.05"/>
    <geom type="box" material="main" pos="-0.0175 0 0.46" size="0.2575 0.45 0.36"/>
    <geom type="box" material="gap" pos="0.242 0 0.46" size="0.002 0.44 0.35"/>
    <geom type="box" material="main" pos="0.252 -0.2235 0.457" size="0.008 0.2205 0.342"/>
    <geom type="box" material="chrome" pos="0.266 -0.043 0.65" size="0.006 0.008 0.035"/>
    <geom type="box" material="main" pos="0.252 0.2235 0.457" size="0.008 0.2205 0.342"/>
    <geom type="box" material="chrome" pos="0.266 0.043 0.65" size="0.006 0.008 0.035"/>
    <geom type="box" material="stone" pos="0 0 0.835" size="0.275 0.45 0.015"/>
  </worldbody>
</mujoco>
