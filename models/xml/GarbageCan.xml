<mujoco model="GarbageCan">
  <!-- GarbageCan: round pedal bin, dark rim and a black bag showing on top.
       Size (x depth, y width, z height) 0.300 x 0.300 x 0.450 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.35 0.55 0.4 1" specular="0.4"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
    <material name="bag" rgba="0.02 0.02 0.02 1" specular="0.6"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="dark" pos="0 0 0.01" size="0.135 0.01"/>
    <geom type="cylinder" material="main" pos="0 0 0.22" size="0.14 0.2"/>
    <geom type="cylinder" material="dark" pos="0 0 0.43" size="0.15 0.01"/>
    <geom type="cylinder" material="bag" pos="0 0 0.445" size="0.13 0.005"/>
    <geom type="box" material="dark" pos="0.135 0 0.03" size="0.015 0.04 0.01"/>
  </worldbody>
</mujoco>
