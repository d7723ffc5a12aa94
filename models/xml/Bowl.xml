<mujoco model="Bowl">
  <!-- Bowl: flared round bowl on a small foot, coloured outside, pale inside.
       Size (x depth, y width, z height) 0.160 x 0.160 x 0.070 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.85 0.45 0.2 1" specular="0.5"/>
    <material name="inside" rgba="0.95 0.93 0.88 1"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="main" pos="0 0 0.005" size="0.035 0.005"/>
    <geom type="cylinder" material="inside" pos="0 0 0.012" size="0.05 0.004"/>
    <geom type="box" material="main" pos="0.0569 0 0.039" size="0.004 0.0171 0.0347" quat="0.9732 0 0.2298 0"/>
    <geom type="box" material="main" pos="0.0493 0.0285 0.039" size="0.004 0.0171 0.0347" quat="0.9401 -0.0595 0.2219 0.2519"/>
    <geom type="box" material="main" pos="0.0285 0.0493 0.039" size="0.004 0.0171 0.0347" quat="0.8429 -0.1149 0.199 0.4866"/>
    <geom type="box" material="main" pos="0 0.0569 0.039" size="0.004 0.0171 0.0347" quat="0.6882 -0.1625 0.1625 0.6882"/>
    <geom type="box" material="main" pos="-0.0285 0.0493 0.039" size="0.004 0.0171 0.0347" quat="0.4866 -0.199 0.1149 0.8429"/>
    <geom type="box" material="main" pos="-0.0493 0.0285 0.039" size="0.004 0.0171 0.0347" quat="0.2519 -0.2219 0.0595 0.9401"/>
    <geom type="box" material="main" pos="-0.0569 0 0.039" size="0.004 0.0171 0.0347" quat="0 -0.2298 0 0.9732"/>
    <geom type="box" material="main" pos="-0.0493 -0.0285 0.039" size="0.004 0.0171 0.0347" quat="-0.2519 -0.2219 -0.0595 0.9401"/>
    <geom type="box" material="main" pos="-0.0285 -0.0493 0.039" size="0.004 0.0171 0.0347" quat="-0.4866 -0.199 -0.1149 0.8429"/>
    <geom type="box" material="main" pos="0 -0.0569 0.039" size="0.004 0.0171 0.0347" quat="-0.6882 -0.1625 -0.1625 0.6882"/>
    <geom type="box" material="main" pos="0.0285 -0.0493 0.039" size="0.004 0.0171 0.0347" quat="-0.8429 -0.1149 -0.199 0.4866"/>
    <geom type="box" material="main" pos="0.0493 -0.0285 0.039" size="0.004 0.0171 0.0347" quat="-0.9401 -0.0595 -0.2219 0.2519"/>
  </worldbody>
</mujoco>
