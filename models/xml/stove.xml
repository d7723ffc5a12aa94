<mujoco model="stove">
  <!-- stove: range with an oven door (dark window, bar handle), knob panel and a dark cooktop.
       Size (x depth, y width, z height) 0.600 x 0.750 x 0.900 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.85 0.86 0.87 1" specular="0.6"/>
    <material name="top" rgba="0.06 0.06 0.07 1" specular="0.8"/>
    <material name="glass" rgba="0.04 0.06 0.09 1" specular="1" shininess="0.9"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="dark" pos="-0.025 0 0.03" size="0.275 0.37 0.03"/>
    <geom type="box" material="main" pos="-0.015 0 0.435" size="0.285 0.375 0.435"/>
    <geom type="box" material="top" pos="0 0 0.885" size="0.3 0.375 0.015"/>
    <geom type="box" material="main" pos="0.2775 0 0.37" size="0.0075 0.36 0.27"/>
    <geom type="box" material="glass" pos="0.286 0 0.36" size="0.001 0.26 0.16"/>
    <geom type="capsule" material="metal" fromto="0.292 -0.3 0.6 0.292 0.3 0.6" size="0.008"/>
    <geom type="box" material="main" pos="0.2775 0 0.055" size="0.0075 0.36 0.035"/>
    <geom type="box" material="dark" pos="0.276 0 0.77" size="0.006 0.375 0.09"/>
    <geom type="cylinder" material="metal" fromto="0.282 -0.26 0.77 0.3 -0.26 0.77" size="0.022"/>
    <geom type="cylinder" material="metal" fromto="0.282 -0.13 0.77 0.3 -0.13 0.77" size="0.022"/>
    <geom type="cylinder" material="metal" fromto="0.282 0.13 0.77 0.3 0.13 0.77" size="0.022"/>
    <geom type="cylinder" material="metal" fromto="0.282 0.26 0.77 0.3 0.26 0.77" size="0.022"/>
    <geom type="box" material="metal" pos="0.283 0 0.77" size="0.001 0.06 0.02"/>
  </worldbody>
</mujoco>
