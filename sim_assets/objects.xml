<mujoco model="him_objects">
  <!--
    The objects of the ten in-hand motions (him.motions.MOTIONS, field `object`), at real-world sizes.
    Each object is a mocap body named after the object, so that a scripted pose trajectory drives it
    (data.mocap_pos / data.mocap_quat). The poses written here are the parked poses: under the desk
    top of scene.xml, where the Kinect camera cannot see them. Objects never take part in contacts
    (contype = conaffinity = 0): the hand's contact with them is shown, not simulated.

    Colours are blue, green or cyan: their BT.601 Cr (Eq. 16 of the paper) lies below the skin
    interval 125-188, so a Cr skin mask does not take them for the hand (checked by a test).
    Valid stand-alone MJCF (own worldbody); sim_assets/scene.xml includes it. Written for this package.
  -->
  <default>
    <default class="object">
      <geom contype="0" conaffinity="0" group="0" density="1000"/>
    </default>
  </default>

  <asset>
    <material name="obj_blue" rgba="0.12 0.30 0.85 1" specular="0.2" shininess="0.3"/>
    <material name="obj_navy" rgba="0.10 0.20 0.60 1" specular="0.2" shininess="0.3"/>
    <material name="obj_green" rgba="0.15 0.65 0.25 1" specular="0.1" shininess="0.1"/>
    <material name="obj_teal" rgba="0.10 0.60 0.60 1" specular="0.2" shininess="0.3"/>
    <material name="obj_cyan" rgba="0.15 0.55 0.90 1" specular="0.2" shininess="0.3"/>
    <material name="obj_lime" rgba="0.35 0.90 0.20 1" specular="0.1" shininess="0.1"/>
    <material name="obj_steel" rgba="0.30 0.45 0.70 1" specular="0.4" shininess="0.5"/>
    <!-- A hexagonal prism, 14 mm across flats, 8 mm thick (the nut); its axis is the body's z. -->
    <mesh name="hex_nut" vertex="0.00808 0 -0.004  0.00404 0.007 -0.004  -0.00404 0.007 -0.004
                                 -0.00808 0 -0.004  -0.00404 -0.007 -0.004  0.00404 -0.007 -0.004
                                 0.00808 0 0.004  0.00404 0.007 0.004  -0.00404 0.007 0.004
                                 -0.00808 0 0.004  -0.00404 -0.007 0.004  0.00404 -0.007 0.004"/>
  </asset>

  <worldbody>
    <!-- Long objects lie along their body's z axis. Parked 0.3 m under the desk top, 0.1 m apart. -->
    <body name="bead" mocap="true" pos="-0.40 0 -0.3">
      <geom name="bead" class="object" type="sphere" size="0.006" material="obj_blue"/>
    </body>
    <body name="pen" mocap="true" pos="-0.30 0 -0.3">
      <geom name="pen" class="object" type="capsule" size="0.0045 0.0655" material="obj_navy"/>
    </body>
    <body name="bulb" mocap="true" pos="-0.20 0 -0.3">
      <geom name="bulb" class="object" type="ellipsoid" size="0.0175 0.0175 0.0225" material="obj_green"/>
    </body>
    <body name="nut" mocap="true" pos="-0.10 0 -0.3">
      <geom name="nut" class="object" type="mesh" mesh="hex_nut" material="obj_steel"/>
    </body>
    <body name="lid" mocap="true" pos="0 0 -0.3">
      <geom name="lid" class="object" type="cylinder" size="0.025 0.006" material="obj_teal"/>
    </body>
    <body name="thread" mocap="true" pos="0.10 0 -0.3">
      <geom name="thread" class="object" type="capsule" size="0.0005 0.0295" material="obj_green"/>
    </body>
    <body name="ball" mocap="true" pos="0.20 0 -0.3">
      <geom name="ball" class="object" type="sphere" size="0.015" material="obj_cyan"/>
    </body>
    <body name="dial" mocap="true" pos="0.30 0 -0.3">
      <geom name="dial" class="object" type="cylinder" size="0.0175 0.0075" material="obj_navy"/>
      <geom name="dial_marker" class="object" type="box" pos="0.011 0 0.0078" size="0.005 0.0015 0.0005"
            material="obj_lime"/>
    </body>
    <body name="pencil" mocap="true" pos="0.40 0 -0.3">
      <geom name="pencil" class="object" type="capsule" size="0.0035 0.0815" material="obj_green"/>
    </body>
  </worldbody>
</mujoco>
