<mujoco model="bed">
  <!-- bed: wooden frame, headboard at -x, mattress, blanket and two pillows.
       Size (x depth, y width, z height) 2.050 x 1.500 x 1.000 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.5 0.33 0.2 1"/>
    <material name="sheet" rgba="0.95 0.95 0.93 1"/>
    <material name="blanket" rgba="0.3 0.45 0.7 1"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="-0.995 0 0.5" size="0.03 0.75 0.5"/>
    <geom type="box" material="main" pos="-0.985 0 0.77" size="0.03 0.7 0.17"/>
    <geom type="box" material="main" pos="0.03 0 0.225" size="0.995 0.75 0.105"/>
    <geom type="box" material="main" pos="1 0 0.225" size="0.025 0.75 0.225"/>
    <geom type="box" material="dark" pos="-0.895 -0.72 0.06" size="0.03 0.03 0.06"/>
    <geom type="box" material="dark" pos="-0.895 0.72 0.06" size="0.03 0.03 0.06"/>
    <geom type="box" material="sheet" pos="0.005 0 0.445" size="0.96 0.72 0.115"/>
    <geom type="box" material="blanket" pos="0.3125 0 0.5" size="0.6625 0.735 0.1"/>
    <geom type="ellipsoid" material="sheet" pos="-0.765 -0.34 0.6" size="0.16 0.3 0.06"/>
    <geom type="ellipsoid" material="sheet" pos="-0.765 0.34 0.6" size="0.16 0.3 0.06"/>
  </worldbody>
</mujoco>
