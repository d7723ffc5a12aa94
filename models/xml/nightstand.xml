<mujoco model="nightstand">
  <!-- nightstand: small two-drawer cabinet with knobs, top at 0.55 m.
       Size (x depth, y width, z height) 0.450 x 0.450 x 0.550 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.55 0.38 0.24 1"/>
    <material name="gap" rgba="0.12 0.1 0.09 1"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="-0.18 -0.18 0.03" size="0.02 0.02 0.03"/>
    <geom type="box" material="main" pos="-0.18 0.18 0.03" size="0.02 0.02 0.03"/>
    <geom type="box" material="main" pos="0.18 -0.18 0.03" size="0.02 0.02 0.03"/>
    <geom type="box" material="main" pos="0.18 0.18 0.03" size="0.02 0.02 0.03"/>
    <geom type="box" material="main" pos="-0.0125 0 0.2925" size="0.2125 0.225 0.2325"/>
    <geom type="box" material="gap" pos="0.202 0 0.2925" size="0.002 0.215 0.2225"/>
    <geom type="box" material="main" pos="0 0 0.5375" size="0.225 0.225 0.0125"/>
    <geom type="box" material="main" pos="0.209 0 0.1825" size="0.005 0.217 0.1075"/>
    <geom type="sphere" material="metal" pos="0.214 0 0.1825" size="0.011"/>
    <geom type="box" material="main" pos="0.209 0 0.4075" size="0.005 0.217 0.1075"/>
    <geom type="sphere" material="metal" pos="0.214 0 0.4075" size="0.011"/>
  </worldbody>
</mujoco>
