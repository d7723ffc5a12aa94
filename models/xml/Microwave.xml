<mujoco model="Microwave">
  <!-- Microwave: box with a dark glass door, handle, and a keypad panel at +y.
       Size (x depth, y width, z height) 0.380 x 0.500 x 0.300 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.9 0.9 0.9 1" specular="0.5"/>
    <material name="glass" rgba="0.04 0.06 0.09 1" specular="1" shininess="0.9"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="display" rgba="0.2 1 0.4 1" emission="0.9"/>
    <material name="keys" rgba="0.6 0.62 0.65 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="dark" pos="0 -0.21 0.005" size="0.16 0.01 0.005"/>
    <geom type="box" material="dark" pos="0 0.21 0.005" size="0.16 0.01 0.005"/>
    <geom type="box" material="main" pos="-0.006 0 0.155" size="0.184 0.25 0.145"/>
    <geom type="box" material="glass" pos="0.181 -0.075 0.155" size="0.003 0.15 0.11"/>
    <geom type="box" material="metal" pos="0.184 0.0875 0.155" size="0.006 0.0075 0.085"/>
    <geom type="box" material="dark" pos="0.18 0.175 0.155" size="0.002 0.065 0.125"/>
    <geom type="box" material="display" pos="0.1835 0.175 0.245" size="0.0015 0.045 0.015"/>
    <geom type="box" material="keys" pos="0.184 0.175 0.1925" size="0.002 0.05 0.0125"/>
    <geom type="box" material="keys" pos="0.184 0.175 0.1525" size="0.002 0.05 0.0125"/>
    <geom type="box" material="keys" pos="0.184 0.175 0.1125" size="0.002 0.05 0.0125"/>
    <geom type="box" material="keys" pos="0.184 0.175 0.06" size="0.002 0.035 0.015"/>
  </worldbody>
</mujoco>
