<mujoco model="RemoteControl">
  <!-- RemoteControl: thin dark bar with a red power button and grey keys.
       Size (x depth, y width, z height) 0.170 x 0.050 x 0.020 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.1 0.1 0.11 1" specular="0.4"/>
    <material name="red" rgba="0.85 0.1 0.1 1"/>
    <material name="keys" rgba="0.55 0.57 0.6 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0 0 0.008" size="0.085 0.025 0.008"/>
    <geom type="cylinder" material="red" pos="0.06 0 0.018" size="0.008 0.002"/>
    <geom type="cylinder" material="keys" pos="0.025 0 0.0175" size="0.013 0.0015"/>
    <geom type="box" material="keys" pos="-0.01 0 0.017" size="0.007 0.016 0.001"/>
    <geom type="box" material="keys" pos="-0.03 0 0.017" size="0.007 0.016 0.001"/>
    <geom type="box" material="keys" pos="-0.05 0 0.017" size="0.007 0.016 0.001"/>
  </worldbody>
</mujoco>
