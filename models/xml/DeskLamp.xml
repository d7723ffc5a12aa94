<mujoco model="DeskLamp">
  <!-- DeskLamp: round base, a jointed metal arm and an open cone shade over a lit bulb at +x.
       Size (x depth, y width, z height) 0.200 x 0.200 x 0.450 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.15 0.45 0.35 1" specular="0.5"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="bulb" rgba="1 0.95 0.7 1" emission="1"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="main" pos="0 0 0.0125" size="0.1 0.0125"/>
    <geom type="capsule" material="metal" fromto="-0.05 0 0.02 -0.05 0 0.26" size="0.012"/>
    <geom type="capsule" material="metal" fromto="-0.05 0 0.26 0 0 0.43" size="0.012"/>
    <geom type="sphere" material="metal" pos="0 0 0.43" size="0.02"/>
    <geom type="box" material="main" pos="0.0788 0 0.37" size="0.003 0.0161 0.0441" quat="0.9766 0 -0.2149 0"/>
    <geom type="box" material="main" pos="0.0704 0.0257 0.37" size="0.003 0.0161 0.0441" quat="0.9288 0.0664 -0.2044 0.3018"/>
    <geom type="box" material="main" pos="0.0485 0.0416 0.37" size="0.003 0.0161 0.0441" quat="0.7901 0.1263 -0.1739 0.5741"/>
    <geom type="box" material="main" pos="0.0215 0.0416 0.37" size="0.003 0.0161 0.0441" quat="0.5741 0.1739 -0.1263 0.7901"/>
    <geom type="box" material="main" pos="-0.0004 0.0257 0.37" size="0.003 0.0161 0.0441" quat="0.3018 0.2044 -0.0664 0.9288"/>
    <geom type="box" material="main" pos="-0.0088 0 0.37" size="0.003 0.0161 0.0441" quat="0 0.2149 0 0.9766"/>
    <geom type="box" material="main" pos="-0.0004 -0.0257 0.37" size="0.003 0.0161 0.0441" quat="-0.3018 0.2044 0.0664 0.9288"/>
    <geom type="box" material="main" pos="0.0215 -0.0416 0.37" size="0.003 0.0161 0.0441" quat="-0.5741 0.1739 0.1263 0.7901"/>
    <geom type="box" material="main" pos="0.0485 -0.0416 0.37" size="0.003 0.0161 0.0441" quat="-0.7901 0.1263 0.1739 0.5741"/>
    <geom type="box" material="main" pos="0.0704 -0.0257 0.37" size="0.003 0.0161 0.0441" quat="-0.9288 0.0664 0.2044 0.3018"/>
    <geom type="cylinder" material="main" pos="0.035 0 0.4175" size="0.03 0.0125"/>
    <geom type="sphere" material="bulb" pos="0.035 0 0.37" size="0.028"/>
  </worldbody>
</mujoco>
