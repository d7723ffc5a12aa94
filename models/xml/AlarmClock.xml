<mujoco model="AlarmClock">
  <!-- AlarmClock: a small box clock with a lit digital face on the front (+x).
       Size (x depth, y width, z height) 0.080 x 0.140 x 0.100 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.8 0.12 0.12 1" specular="0.4"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
    <material name="screen" rgba="0.05 0.05 0.05 1"/>
    <material name="digits" rgba="1 0.25 0.1 1" emission="0.9"/>
  </asset>
  <worldbody>
    <geom type="box" material="dark" pos="-0.005 -0.045 0.005" size="0.03 0.01 0.005"/>
    <geom type="box" material="dark" pos="-0.005 0.045 0.005" size="0.03 0.01 0.005"/>
    <geom type="box" material="main" pos="-0.005 0 0.049" size="0.035 0.07 0.039"/>
    <geom type="box" material="main" pos="-0.015 0 0.094" size="0.015 0.03 0.006"/>
    <geom type="box" material="screen" pos="0.034 0 0.05" size="0.004 0.058 0.028"/>
    <!-- digits 12:30 -->
    <geom type="box" material="digits" pos="0.039 -0.0265 0.05" size="0.001 0.0185 0.018"/>
    <geom type="box" material="digits" pos="0.039 0.0265 0.05" size="0.001 0.0185 0.018"/>
    <geom type="box" material="digits" pos="0.039 0 0.06" size="0.001 0.003 0.003"/>
    <geom type="box" material="digits" pos="0.039 0 0.04" size="0.001 0.003 0.003"/>
  </worldbody>
</mujoco>
