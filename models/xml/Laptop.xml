<mujoco model="Laptop">
  <!-- Laptop: open; silver base with dark keyboard, lid raised at -x with its screen facing +x.
       Size (x depth, y width, z height) 0.250 x 0.340 x 0.240 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.72 0.73 0.75 1" specular="0.6"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
    <material name="screen" rgba="0.2 0.35 0.6 1" emission="0.6" specular="1"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0.025 0 0.009" size="0.1 0.17 0.009"/>
    <geom type="box" material="dark" pos="0.006 0 0.0187" size="0.059 0.145 0.0008"/>
    <geom type="box" material="dark" pos="0.095 0 0.0185" size="0.02 0.045 0.0005"/>
    <!-- lid, tilted back 11 degrees about the hinge -->
    <geom type="box" material="main" pos="-0.0985 0 0.1282" size="0.004 0.17 0.113" quat="0.9954 0 -0.0958 0"/>
    <geom type="box" material="screen" pos="-0.0944 0 0.133" size="0.001 0.155 0.097" quat="0.9954 0 -0.0958 0"/>
  </worldbody>
</mujoco>
