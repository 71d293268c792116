<mujoco model="him_desk_scene">
  <!--
    The desk scene of the synthetic demonstrator: the human-like right hand (hands/human/right_hand.xml), the
    objects of the ten motions (objects.xml), a desk, a back wall, a floor, lights without shadow maps
    and a Kinect v1 camera named "kinect". Written for this package; see sim_assets/README.md.

    World frame: z up, the desk top at z = 0, the hand upright above it with its palm towards -y, where
    the Kinect stands 0.9 m away on the desk, looking along +y. The back wall is 1.6 m behind the hand.

    The demonstrator sits behind the desk, facing the camera, and holds the right hand up in front of
    the chest: torso, head and left upper arm (mocap body "person"), right upper arm and forearm (mocap
    bodies "person_upper_arm", "person_forearm"). Sizes are 50th-percentile adult dimensions of
    Pheasant & Haslegrave, Bodyspace (3rd ed., 2006, British adults 19-65, mean of men and women),
    consistent with NASA-STD-3000 Vol. I, section 3: shoulder (biacromial) breadth 0.365 m, chest
    depth 0.25 m, sitting shoulder height 0.575 m above the seat, seat 0.28 m below the desk top,
    shoulder-elbow length 0.35 m, elbow-wrist length 0.27 m. The poses written here hold the reference
    hand in its scene pose with the chest 0.36 m behind the hand; teleop.sim.scene.place_person moves
    them with the wrist and the subject's body distance. Every person geom's name starts with
    "person_" (the "body" label of the ground truth).

    Colours: the desk (sage laminate), the wall (pale blue), the floor (blue-grey) and the person's shirt
    (navy) all have a BT.601 Cr (Eq. 16 of the paper) below the skin interval 125-188, so a Cr skin mask
    keeps only skin: the hand, the bare forearm and the face (skin material).
    Neutral greys and browns would not do: grey has Cr = 128 and wood tones lie inside the interval.
  -->
  <include file="hands/human/right_hand.xml"/>
  <include file="objects.xml"/>

  <!-- extent = 1 makes visual/map znear and zfar read in metres (MuJoCo scales them by the extent). -->
  <statistic extent="1" center="0 0 0.15"/>

  <visual>
    <!-- Offscreen buffer of a Kinect v1 frame; no shadow maps, no multisampling (a depth camera does
         not blend the depth of neighbouring surfaces, and segmentation ids stay exact). -->
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0" offsamples="0"/>
    <!-- Clip planes 0.1 m and 6 m: the Kinect v1 measures 0.4 (near mode) to 4 m. -->
    <map znear="0.1" zfar="6"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <default>
    <default class="scene">
      <!-- Props are static and visual only: no contacts with the hand or the objects. -->
      <geom contype="0" conaffinity="0" group="0"/>
      <light castshadow="false" directional="true"/>
    </default>
  </default>

  <asset>
    <material name="desk" rgba="0.40 0.58 0.50 1" specular="0.05" shininess="0.1"/>
    <material name="desk_leg" rgba="0.30 0.40 0.45 1" specular="0.1" shininess="0.2"/>
    <material name="wall" rgba="0.55 0.70 0.85 1" specular="0" shininess="0"/>
    <material name="floor" rgba="0.35 0.42 0.50 1" specular="0" shininess="0"/>
    <material name="shirt" rgba="0.20 0.30 0.45 1" specular="0.02" shininess="0.05"/>
    <!-- The demonstrator's own skin (forearm, neck, face): the same tone as the hand's material "skin",
         defined here so that the scene also compiles around a hand without it (e.g. the robot hand);
         teleop.HandModel gives both the subject's skin colour. -->
    <material name="person_skin" rgba="0.87 0.67 0.55 1" specular="0.1" shininess="0.1"/>
  </asset>

  <worldbody>
    <light name="ceiling" class="scene" pos="0 -0.8 2.2" dir="0 0.35 -1" diffuse="0.45 0.45 0.45"
           specular="0.05 0.05 0.05"/>
    <light name="fill" class="scene" pos="-1.5 -1.5 1" dir="1 1 -0.3" diffuse="0.2 0.2 0.2" specular="0 0 0"/>

    <!-- Desk: 1.4 m wide, 1.25 m deep (its far edge 0.25 m behind the hand, 0.11 m in front of the
         demonstrator's chest), 30 mm thick, top face at z = 0, on four legs; floor 0.75 m below. -->
    <geom name="desk" class="scene" type="box" pos="0 -0.375 -0.015" size="0.7 0.625 0.015" material="desk"/>
    <geom name="desk_leg_1" class="scene" type="box" pos="-0.65 -0.95 -0.39" size="0.025 0.025 0.36"
          material="desk_leg"/>
    <geom name="desk_leg_2" class="scene" type="box" pos="0.65 -0.95 -0.39" size="0.025 0.025 0.36"
          material="desk_leg"/>
    <geom name="desk_leg_3" class="scene" type="box" pos="-0.65 0.2 -0.39" size="0.025 0.025 0.36"
          material="desk_leg"/>
    <geom name="desk_leg_4" class="scene" type="box" pos="0.65 0.2 -0.39" size="0.025 0.025 0.36"
          material="desk_leg"/>
    <geom name="floor" class="scene" type="plane" pos="0 0 -0.75" size="3 3 0.05" material="floor"/>
    <!-- Back wall: 1.6 m behind the hand (2.5 m from the camera), 3 m tall above the floor. -->
    <geom name="wall" class="scene" type="box" pos="0 1.65 0.75" size="3 0.05 1.5" material="wall"/>

    <!-- The demonstrator. Chest front 0.36 m behind the wrist, the midline 0.12 m to the left of the
         hand (world +x: the person faces -y), the seat 0.28 m below the desk top. -->
    <body name="person" mocap="true" pos="0.12 0.485 0">
      <geom name="person_torso" class="scene" type="box" pos="0 0 0" size="0.16 0.125 0.30" material="shirt"/>
      <geom name="person_neck" class="scene" type="capsule" fromto="0 0 0.29 0 0 0.36" size="0.055"
            material="person_skin"/>
      <geom name="person_head" class="scene" type="ellipsoid" pos="0 -0.01 0.46" size="0.075 0.095 0.115"
            material="person_skin"/>
      <geom name="person_left_upper_arm" class="scene" type="capsule" fromto="0.1825 0 0.275 0.20 -0.05 -0.07"
            size="0.045" material="shirt"/>
    </body>
    <!-- Right upper arm and forearm: capsules along their body's z axis, centred on the body; the
         half-lengths are rescaled with the hand (scene pose: shoulder (-0.0625, 0.485, 0.275), wrist
         (0, 0, 0.11)). -->
    <body name="person_upper_arm" mocap="true" pos="-0.1 0.36 0.12">
      <geom name="person_upper_arm" class="scene" type="capsule" size="0.045 0.155" material="shirt"/>
    </body>
    <body name="person_forearm" mocap="true" pos="-0.07 0.13 0.05">
      <geom name="person_forearm" class="scene" type="capsule" size="0.032 0.135" material="person_skin"/>
    </body>

    <!-- Kinect v1: fovy = 2 atan(240 / 580 px) = 44.96 deg (him.depth.camera.KINECT_V1), 640 x 480.
         MuJoCo cameras look along their -z with image up along +y: x right = world +x, up = world +z,
         so the camera looks along world +y at the palm (palm centre 0.886 m along the axis). -->
    <camera name="kinect" pos="0 -0.9 0.16" xyaxes="1 0 0 0 0 1" fovy="44.959"/>
  </worldbody>
</mujoco>
