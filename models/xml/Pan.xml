<mujoco model="Pan">
  <!-- Pan: round frying pan at -y with a long black handle out to +y.
       Size (x depth, y width, z height) 0.250 x 0.450 x 0.060 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.15 0.15 0.16 1" specular="0.6"/>
    <material name="inner" rgba="0.28 0.28 0.3 1" specular="0.8"/>
    <material name="handle" rgba="0.04 0.04 0.04 1"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="main" pos="0 -0.1 0.005" size="0.11 0.005"/>
    <geom type="box" material="main" pos="0.1156 -0.1 0.0245" size="0.003 0.0287 0.0215" quat="0.9882 0 0.1529 0"/>
    <geom type="box" material="main" pos="0.1042 -0.0498 0.0245" size="0.003 0.0287 0.0215" quat="0.9635 -0.034 0.1491 0.2199"/>
    <geom type="box" material="main" pos="0.0721 -0.0096 0.0245" size="0.003 0.0287 0.0215" quat="0.8904 -0.0663 0.1378 0.4288"/>
    <geom type="box" material="main" pos="0.0257 0.0127 0.0245" size="0.003 0.0287 0.0215" quat="0.7726 -0.0953 0.1196 0.6162"/>
    <geom type="box" material="main" pos="-0.0257 0.0127 0.0245" size="0.003 0.0287 0.0215" quat="0.6162 -0.1196 0.0953 0.7726"/>
    <geom type="box" material="main" pos="-0.0721 -0.0096 0.0245" size="0.003 0.0287 0.0215" quat="0.4288 -0.1378 0.0663 0.8904"/>
    <geom type="box" material="main" pos="-0.1042 -0.0498 0.0245" size="0.003 0.0287 0.0215" quat="0.2199 -0.1491 0.034 0.9635"/>
    <geom type="box" material="main" pos="-0.1156 -0.1 0.0245" size="0.003 0.0287 0.0215" quat="0 -0.1529 0 0.9882"/>
    <geom type="box" material="main" pos="-0.1042 -0.1502 0.0245" size="0.003 0.0287 0.0215" quat="-0.2199 -0.1491 -0.034 0.9635"/>
    <geom type="box" material="main" pos="-0.0721 -0.1904 0.0245" size="0.003 0.0287 0.0215" quat="-0.4288 -0.1378 -0.0663 0.8904"/>
    <geom type="box" material="main" pos="-0.0257 -0.2127 0.0245" size="0.003 0.0287 0.0215" quat="-0.6162 -0.1196 -0.0953 0.7726"/>
    <geom type="box" material="main" pos="0.0257 -0.2127 0.0245" size="0.003 0.0287 0.0215" quat="-0.7726 -0.0953 -0.1196 0.6162"/>
    <geom type="box" material="main" pos="0.0721 -0.1904 0.0245" size="0.003 0.0287 0.0215" quat="-0.8904 -0.0663 -0.1378 0.4288"/>
    <geom type="box" material="main" pos="0.1042 -0.1502 0.0245" size="0.003 0.0287 0.0215" quat="-0.9635 -0.034 -0.1491 0.2199"/>
    <geom type="cylinder" material="inner" pos="0 -0.1 0.01" size="0.112 0.001"/>
    <geom type="capsule" material="handle" fromto="0 0.02 0.035 0 0.212 0.05" size="0.01"/>
  </worldbody>
</mujoco>
