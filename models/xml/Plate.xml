<mujoco model="Plate">
  <!-- Plate: white dinner plate with a raised rim.
       Size (x depth, y width, z height) 0.240 x 0.240 x 0.020 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.96 0.96 0.94 1" specular="0.5"/>
    <material name="well" rgba="0.9 0.9 0.88 1"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="main" pos="0 0 0.003" size="0.07 0.003"/>
    <geom type="cylinder" material="well" pos="0 0 0.0085" size="0.1 0.0025"/>
    <geom type="box" material="main" pos="0.106 0 0.013" size="0.003 0.0228 0.0143" quat="0.8627 0 0.5057 0"/>
    <geom type="box" material="main" pos="0.098 0.0406 0.013" size="0.003 0.0228 0.0143" quat="0.8462 -0.0987 0.4959 0.1683"/>
    <geom type="box" material="main" pos="0.075 0.075 0.013" size="0.003 0.0228 0.0143" quat="0.7971 -0.1935 0.4672 0.3302"/>
    <geom type="box" material="main" pos="0.0406 0.098 0.013" size="0.003 0.0228 0.0143" quat="0.7173 -0.2809 0.4204 0.4793"/>
    <geom type="box" material="main" pos="0 0.106 0.013" size="0.003 0.0228 0.0143" quat="0.61 -0.3576 0.3576 0.61"/>
    <geom type="box" material="main" pos="-0.0406 0.098 0.013" size="0.003 0.0228 0.0143" quat="0.4793 -0.4204 0.2809 0.7173"/>
    <geom type="box" material="main" pos="-0.075 0.075 0.013" size="0.003 0.0228 0.0143" quat="0.3302 -0.4672 0.1935 0.7971"/>
    <geom type="box" material="main" pos="-0.098 0.0406 0.013" size="0.003 0.0228 0.0143" quat="0.1683 -0.4959 0.0987 0.8462"/>
    <geom type="box" material="main" pos="-0.106 0 0.013" size="0.003 0.0228 0.0143" quat="0 -0.5057 0 0.8627"/>
    <geom type="box" material="main" pos="-0.098 -0.0406 0.013" size="0.003 0.0228 0.0143" quat="-0.1683 -0.4959 -0.0987 0.8462"/>
    <geom type="box" material="main" pos="-0.075 -0.075 0.013" size="0.003 0.0228 0.0143" quat="-0.3302 -0.4672 -0.1935 0.7971"/>
    <geom type="box" material="main" pos="-0.0406 -0.098 0.013" size="0.003 0.0228 0.0143" quat="-0.4793 -0.4204 -0.2809 0.7173"/>
    <geom type="box" material="main" pos="0 -0.106 0.013" size="0.003 0.0228 0.0143" quat="-0.61 -0.3576 -0.3576 0.61"/>
    <geom type="box" material="main" pos="0.0406 -0.098 0.013" size="0.003 0.0228 0.0143" quat="-0.7173 -0.2809 -0.4204 0.4793"/>
    <geom type="box" material="main" pos="0.075 -0.075 0.013" size="0.003 0.0228 0.0143" quat="-0.7971 -0.1935 -0.4672 0.3302"/>
    <geom type="box" material="main" pos="0.098 -0.0406 0.013" size="0.003 0.0228 0.0143" quat="-0.8462 -0.0987 -0.4959 0.1683"/>
  </worldbody>
</mujoco>
