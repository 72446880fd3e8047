<!--
  data/robot/icub_like.xml: an iCub-like humanoid for MuJoCo 2.2.2, with the 32 revolute DOF of the paper
  (torso 3, neck 3, arms 2x7, legs 2x6) on a floating base (`root_link`, the pelvis), position actuators,
  a head camera, an external camera, a floor and the `home` keyframe.

  Source of the numbers: robotology/icub-models at commit dca8c618c264be70ce285bad38040411725e3551
  (iCubGazeboV2_7 / iCubGenova04 URDF, licensed CC BY-SA 4.0), through the project's facts file
  /work/shared/notes/icub-model-facts.md. Taken from it: the joint names, joint axes (converted, see below),
  joint limits (degrees, written as in the facts table), the leg effort limits (forcerange), the segment
  masses, the joint positions (hip, knee, ankle, torso, neck and shoulder axes, upper arm 0.1591 m,
  forearm 0.1423 m, wrist to hand bottom 0.156 m, legs 0.1403 m apart, arms 0.2188 m apart), the sole frame
  (0.0645 m below the ankle) and the foot contact box (0.16 x 0.072 m, 0.106 m in front of and 0.054 m
  behind the ankle axis, centre 0.005 m outside the leg axis, bottom 0.075 m below the ankle).
  This file is a derived work of that model and is shared under the same licence, CC BY-SA 4.0.
  Not taken from it: the shapes (primitive capsules, boxes and spheres of my choosing instead of the 37
  meshes), the split of a segment's mass between the bodies of that segment (the facts file only gives sums:
  each body gets the share of the URDF links it stands for, split evenly where a link's own mass is unknown),
  the position gains, damping and armature, the contact parameters (see the foot_contact class), the cameras,
  the home pose.

  Frame convention: the world and every body use x FORWARD, y LEFT, z UP (MuJoCo/ROS). The facts file uses
  the URDF root_link frame (x backward, y right, z up): that is a half turn about z, so a vector or an axis
  (ax, ay, az) there is (-ax, -ay, az) here. Because it is a rotation, iCub's joint SIGN conventions are
  kept: positive torso_pitch leans forward, negative shoulder_pitch raises the arm forward, positive
  shoulder_roll abducts, positive elbow bends the forearm forward, positive hip_pitch swings the leg
  forward, knee flexion is negative, negative neck_pitch looks down. Every body frame is parallel to its
  parent's at the zero pose, so the joint axes below are the facts file's "root frame" axes, converted.
  Joint zero is iCub's zero (legs straight, arms hanging); the elbow's zero lies outside its limits
  (15..106 deg), which is why `home` bends the elbows.

  Masses: the geom masses below are the facts file's masses (total 33.06 kg, the public model); the compiler
  scales all masses and inertias uniformly (settotalmass) to the paper's 22 kg for the real robot, a factor
  22 / 33.06 = 0.6655. Inertias are computed by MuJoCo from the primitive shapes with those scaled masses
  (inertiafromgeom). Geoms of class `visual` carry mass only where a mass is written on them.

  Contacts: robot geoms have contype 2, conaffinity 1, so they touch the floor and any object with the default
  contype/conaffinity 1, but not each other (no self-collision). The feet touch the floor with thin boxes of
  the facts file's size, a stiff contact and an elliptic friction cone (the foot_contact class says why).
  Position actuators hold every joint (iCub is position-controlled); their targets are not limited here:
  prescient::sim::Plant clamps them to the joint limits.

  Angles: joint ranges are in degrees (MJCF default); keyframe values are in radians.
-->
<mujoco model="icub_like">
  <compiler angle="degree" autolimits="true" inertiafromgeom="true" settotalmass="22"/>
  <!-- cone="elliptic": the friction cone of an isotropic rubber sole, |f_t| <= mu f_n in every direction. MuJoCo's
       default pyramid caps |f_x| + |f_y| <= mu f_n, 1/sqrt(2) of the friction on the diagonals: a nearly unloaded
       foot, pushed sideways and forward at once by the other leg, crept on its toe corner (2.7 mm in
       box_place_container/2). -->
  <option timestep="0.001" integrator="Euler" cone="elliptic" solver="Newton" iterations="50" tolerance="1e-10"/>
  <statistic center="0 0 0.55" extent="1.2"/>

  <visual>
    <global offwidth="1280" offheight="960" fovy="45"/>
    <quality shadowsize="1024" offsamples="0" numslices="16" numstacks="8"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>
    <map znear="0.01"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.92 0.94 0.97" width="64" height="64"/>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.32 0.36 0.40" rgb2="0.45 0.50 0.55" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="10 10" reflectance="0"/>
    <material name="shell" rgba="0.92 0.92 0.94 1" specular="0.3"/>
    <material name="joint" rgba="0.30 0.31 0.34 1" specular="0.2"/>
    <material name="hand" rgba="0.22 0.22 0.24 1"/>
    <material name="sole" rgba="0.15 0.15 0.15 1"/>
    <material name="eye" rgba="0.05 0.05 0.05 1" specular="0.8"/>
  </asset>

  <default>
    <joint type="hinge" damping="1" armature="0.01"/>
    <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" material="shell"/>
    <site group="3" size="0.01" rgba="0.9 0.1 0.1 1"/>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
    <!-- the soles: friction 1 (the default above; iCub's rubber soles on a floor, about 1.0). solref 0.004 s
         (time constant, critically damped) instead of MuJoCo's default 0.02 s: at 0.02 s the contact behaves as a
         soft mat, the feet roll by up to 10 mrad in it under the shifting load, a lightly loaded foot ends on one
         corner and creeps. 0.004 s is 4 physics steps (MuJoCo asks for at least 2 for stability). The largest slide
         of the 48 shipped motions (`prescient sim --all ...`): 2.7 mm before, 1.0 mm with this and the elliptic
         cone, 0.47 mm with also the controller's knee bound (wbc::ControllerConfig::knee_min_flexion_rad).
         priority="1": the sole's solref is used as is against the floor, not averaged with the floor's default. -->
    <default class="foot_contact">
      <geom type="box" size="0.08 0.036 0.0005" mass="0" material="sole" solref="0.004 1" priority="1"/>
    </default>
    <!-- gains: stiff enough to hold a 22 kg robot (about 0.01 rad sag under its own weight), damped for a 1 ms step -->
    <default class="torso">
      <joint damping="8" armature="0.05"/>
      <position kp="400"/>
    </default>
    <default class="neck">
      <joint damping="1" armature="0.01"/>
      <position kp="40"/>
    </default>
    <default class="shoulder">
      <joint damping="3" armature="0.02"/>
      <position kp="150"/>
    </default>
    <default class="elbow">
      <joint damping="2" armature="0.02"/>
      <position kp="80"/>
    </default>
    <default class="wrist">
      <joint damping="0.5" armature="0.01"/>
      <position kp="20"/>
    </default>
    <default class="hip_pitch">
      <joint damping="10" armature="0.05"/>
      <position kp="800" forcerange="-55.5 55.5"/>
    </default>
    <default class="leg">
      <joint damping="10" armature="0.05"/>
      <position kp="800" forcerange="-37 37"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="8 8 0.1" material="floor" contype="1" conaffinity="1"/>
    <light name="sun" directional="true" pos="0 0 4" dir="0.3 0.2 -1" diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1" castshadow="true"/>
    <light name="fill" directional="true" pos="0 0 4" dir="-0.6 0.4 -0.5" diffuse="0.2 0.2 0.2" specular="0 0 0" castshadow="false"/>
    <!-- third-person view from the robot's front-right, 1.6 m from the pelvis, looking at it -->
    <camera name="external_camera" pos="1.3 -0.8 0.95" xyaxes="0.524 0.852 0 -0.241 0.148 0.959" fovy="45"/>

    <!-- the pelvis; its origin is the torso pitch axis, 0.63 m above the ground when standing straight -->
    <body name="root_link" pos="0 0 0.6233">
      <freejoint name="root"/>
      <geom name="pelvis" type="box" pos="0 0 -0.06" size="0.055 0.085 0.05" mass="5.091"/>
      <site name="root_site" pos="0 0 0"/>

      <!-- torso: pitch at the root_link origin, roll 0.032 above it, yaw 0.082 above it -->
      <body name="torso_1" pos="0 0 0">
        <joint name="torso_pitch" class="torso" axis="0 1 0" range="-20 70"/>
        <geom name="torso_1" type="capsule" fromto="0 -0.045 0 0 0.045 0" size="0.03" mass="0.671" material="joint"/>
        <body name="torso_2" pos="0 0 0.032">
          <joint name="torso_roll" class="torso" axis="-1 0 0" range="-30 30"/>
          <geom name="torso_2" type="cylinder" fromto="0 0 0 0 0 0.05" size="0.045" mass="0.426" material="joint"/>
          <body name="chest" pos="0 0 0.05">
            <joint name="torso_yaw" class="torso" axis="0 0 -1" range="-50 50"/>
            <geom name="chest" type="box" pos="0 0 0.085" size="0.06 0.075 0.085" mass="7.638"/>
            <site name="chest_site" pos="0 0 0.085"/>

            <!-- neck: pitch 0.2548 and roll 0.2643 above the root_link origin, then yaw -->
            <body name="neck_1" pos="0 0 0.1728">
              <joint name="neck_pitch" class="neck" axis="0 -1 0" range="-40 22"/>
              <geom name="neck_1" type="sphere" size="0.02" mass="0.126" material="joint"/>
              <body name="neck_2" pos="0 0 0.0095">
                <joint name="neck_roll" class="neck" axis="1 0 0" range="-20 20"/>
                <geom name="neck_2" type="capsule" fromto="0 0 0 0 0 0.045" size="0.02" mass="0.177" material="joint"/>
                <body name="head" pos="0 0 0">
                  <joint name="neck_yaw" class="neck" axis="0 0 1" range="-50 50"/>
                  <!-- top of the head 0.4525 above the root_link origin, eyes at the height of the head IMU (0.3754) -->
                  <geom name="head" type="sphere" pos="0.005 0 0.1132" size="0.075" mass="1.507"/>
                  <geom name="l_eye" class="visual" type="sphere" pos="0.064 0.034 0.1111" size="0.014" material="eye"/>
                  <geom name="r_eye" class="visual" type="sphere" pos="0.064 -0.034 0.1111" size="0.014" material="eye"/>
                  <site name="head_site" pos="0 0 0.1111"/>
                  <!-- looks along +x of the head (forward), image up along +z -->
                  <camera name="head_camera" pos="0.082 0 0.1111" xyaxes="0 -1 0 0 0 1" fovy="55"/>
                </body>
              </body>
            </body>

            <!-- left arm: shoulder centre 0.1748 above the root_link origin on the arm line y = +0.1094 -->
            <body name="l_shoulder_1" pos="0 0.1094 0.0928">
              <joint name="l_shoulder_pitch" class="shoulder" axis="0.259 0.966 0" range="-95.5 10"/>
              <geom name="l_shoulder_1" type="sphere" size="0.035" mass="0.36475" material="joint"/>
              <body name="l_shoulder_2" pos="0 0 0">
                <joint name="l_shoulder_roll" class="shoulder" axis="0.966 -0.259 0" range="0 160.8"/>
                <geom name="l_shoulder_2" type="capsule" fromto="0 0 0 0 0 -0.04" size="0.032" mass="0.36475"/>
                <body name="l_upper_arm" pos="0 0 0">
                  <joint name="l_shoulder_yaw" class="shoulder" axis="0 0 -1" range="-37 80"/>
                  <geom name="l_upper_arm" type="capsule" fromto="0 0 -0.035 0 0 -0.13" size="0.029" mass="0.7295"/>
                  <body name="l_elbow_1" pos="0 0 -0.1591">
                    <joint name="l_elbow" class="elbow" axis="0 -1 0" range="15 106"/>
                    <geom name="l_elbow_1" type="sphere" size="0.028" mass="0.452" material="joint"/>
                    <body name="l_forearm" pos="0 0 0">
                      <joint name="l_wrist_prosup" class="wrist" axis="0 0 -1" range="-60 60"/>
                      <geom name="l_forearm" type="capsule" fromto="0 0 -0.025 0 0 -0.12" size="0.025" mass="0.452"/>
                      <body name="l_wrist_1" pos="0 0 -0.1423">
                        <joint name="l_wrist_pitch" class="wrist" axis="-1 0 0" range="-80 25"/>
                        <geom name="l_wrist_1" type="sphere" size="0.019" mass="0.142" material="joint"/>
                        <body name="l_hand" pos="0 0 0">
                          <joint name="l_wrist_yaw" class="wrist" axis="0 1 0" range="-20 25"/>
                          <geom name="l_palm" type="box" pos="0 0 -0.055" size="0.028 0.012 0.04" mass="0.1" material="hand"/>
                          <geom name="l_fingers" type="box" pos="0 0 -0.1255" size="0.025 0.009 0.0305" mass="0.042" material="hand"/>
                          <site name="l_hand_site" pos="0 0 -0.07"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>

            <!-- right arm: the mirror image of the left one (y = -0.1094) -->
            <body name="r_shoulder_1" pos="0 -0.1094 0.0928">
              <joint name="r_shoulder_pitch" class="shoulder" axis="-0.259 0.966 0" range="-95.5 10"/>
              <geom name="r_shoulder_1" type="sphere" size="0.035" mass="0.36425" material="joint"/>
              <body name="r_shoulder_2" pos="0 0 0">
                <joint name="r_shoulder_roll" class="shoulder" axis="-0.966 -0.259 0" range="0 160.8"/>
                <geom name="r_shoulder_2" type="capsule" fromto="0 0 0 0 0 -0.04" size="0.032" mass="0.36425"/>
                <body name="r_upper_arm" pos="0 0 0">
                  <joint name="r_shoulder_yaw" class="shoulder" axis="0 0 1" range="-37 80"/>
                  <geom name="r_upper_arm" type="capsule" fromto="0 0 -0.035 0 0 -0.13" size="0.029" mass="0.7285"/>
                  <body name="r_elbow_1" pos="0 0 -0.1591">
                    <joint name="r_elbow" class="elbow" axis="0 -1 0" range="15 106"/>
                    <geom name="r_elbow_1" type="sphere" size="0.028" mass="0.4515" material="joint"/>
                    <body name="r_forearm" pos="0 0 0">
                      <joint name="r_wrist_prosup" class="wrist" axis="0 0 1" range="-60 60"/>
                      <geom name="r_forearm" type="capsule" fromto="0 0 -0.025 0 0 -0.12" size="0.025" mass="0.4515"/>
                      <body name="r_wrist_1" pos="0 0 -0.1423">
                        <joint name="r_wrist_pitch" class="wrist" axis="1 0 0" range="-80 25"/>
                        <geom name="r_wrist_1" type="sphere" size="0.019" mass="0.1425" material="joint"/>
                        <body name="r_hand" pos="0 0 0">
                          <joint name="r_wrist_yaw" class="wrist" axis="0 1 0" range="-20 25"/>
                          <geom name="r_palm" type="box" pos="0 0 -0.055" size="0.028 0.012 0.04" mass="0.1" material="hand"/>
                          <geom name="r_fingers" type="box" pos="0 0 -0.1255" size="0.025 0.009 0.0305" mass="0.0425" material="hand"/>
                          <site name="r_hand_site" pos="0 0 -0.07"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- left leg: hip pitch/roll axes cross 0.1199 below the root_link origin, on the leg axis y = +0.0702;
           hip yaw at 0.2086, knee at 0.3544, ankle pitch/roll (crossing) at 0.5549 below it -->
      <body name="l_hip_1" pos="0 0.0702 -0.1199">
        <joint name="l_hip_pitch" class="hip_pitch" axis="0 -1 0" range="-45 134"/>
        <geom name="l_hip_1" type="sphere" size="0.04" mass="0.48667" material="joint"/>
        <body name="l_hip_2" pos="0 0 0">
          <joint name="l_hip_roll" class="leg" axis="1 0 0" range="-20 120"/>
          <geom name="l_hip_2" type="capsule" fromto="0 0 -0.025 0 0 -0.08" size="0.042" mass="0.97333"/>
          <body name="l_upper_leg" pos="0 0 -0.0887">
            <joint name="l_hip_yaw" class="leg" axis="0 0 1" range="-80 80"/>
            <geom name="l_upper_leg" type="capsule" fromto="0 0 0 0 0 -0.115" size="0.041" mass="1.81"/>
            <body name="l_lower_leg" pos="0 0 -0.1458">
              <joint name="l_knee" class="leg" axis="0 -1 0" range="-124 4"/>
              <geom name="l_knee" class="visual" type="sphere" size="0.036" material="joint"/>
              <geom name="l_lower_leg" type="capsule" fromto="0 0 -0.01 0 0 -0.165" size="0.035" mass="1.472"/>
              <body name="l_ankle_1" pos="0 0 -0.2005">
                <joint name="l_ankle_pitch" class="leg" axis="0 1 0" range="-35 35"/>
                <geom name="l_ankle_1" type="sphere" size="0.028" mass="0.44267" material="joint"/>
                <body name="l_foot" pos="0 0 0">
                  <joint name="l_ankle_roll" class="leg" axis="1 0 0" range="-25 25"/>
                  <geom name="l_foot_contact" class="foot_contact" pos="0.026 0.005 -0.0745"/>
                  <geom name="l_foot_shell" class="visual" type="box" pos="0.026 0.005 -0.052" size="0.078 0.034 0.022" mass="0.88533"/>
                  <site name="l_sole" pos="0 0 -0.0645"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right leg: the mirror image of the left one (y = -0.0701) -->
      <body name="r_hip_1" pos="0 -0.0701 -0.1199">
        <joint name="r_hip_pitch" class="hip_pitch" axis="0 -1 0" range="-45 134"/>
        <geom name="r_hip_1" type="sphere" size="0.04" mass="0.48433" material="joint"/>
        <body name="r_hip_2" pos="0 0 0">
          <joint name="r_hip_roll" class="leg" axis="-1 0 0" range="-20 120"/>
          <geom name="r_hip_2" type="capsule" fromto="0 0 -0.025 0 0 -0.08" size="0.042" mass="0.96867"/>
          <body name="r_upper_leg" pos="0 0 -0.0887">
            <joint name="r_hip_yaw" class="leg" axis="0 0 -1" range="-80 80"/>
            <geom name="r_upper_leg" type="capsule" fromto="0 0 0 0 0 -0.115" size="0.041" mass="1.81"/>
            <body name="r_lower_leg" pos="0 0 -0.1458">
              <joint name="r_knee" class="leg" axis="0 -1 0" range="-124 4"/>
              <geom name="r_knee" class="visual" type="sphere" size="0.036" material="joint"/>
              <geom name="r_lower_leg" type="capsule" fromto="0 0 -0.01 0 0 -0.165" size="0.035" mass="1.472"/>
              <body name="r_ankle_1" pos="0 0 -0.2005">
                <joint name="r_ankle_pitch" class="leg" axis="0 1 0" range="-35 35"/>
                <geom name="r_ankle_1" type="sphere" size="0.028" mass="0.44267" material="joint"/>
                <body name="r_foot" pos="0 0 0">
                  <joint name="r_ankle_roll" class="leg" axis="-1 0 0" range="-25 25"/>
                  <geom name="r_foot_contact" class="foot_contact" pos="0.026 -0.005 -0.0745"/>
                  <geom name="r_foot_shell" class="visual" type="box" pos="0.026 -0.005 -0.052" size="0.078 0.034 0.022" mass="0.88533"/>
                  <site name="r_sole" pos="0 0 -0.0645"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- one position actuator per joint, named as the joint, in the paper's joint order -->
  <actuator>
    <position name="torso_pitch" joint="torso_pitch" class="torso"/>
    <position name="torso_roll" joint="torso_roll" class="torso"/>
    <position name="torso_yaw" joint="torso_yaw" class="torso"/>
    <position name="neck_pitch" joint="neck_pitch" class="neck"/>
    <position name="neck_roll" joint="neck_roll" class="neck"/>
    <position name="neck_yaw" joint="neck_yaw" class="neck"/>
    <position name="l_shoulder_pitch" joint="l_shoulder_pitch" class="shoulder"/>
    <position name="l_shoulder_roll" joint="l_shoulder_roll" class="shoulder"/>
    <position name="l_shoulder_yaw" joint="l_shoulder_yaw" class="shoulder"/>
    <position name="l_elbow" joint="l_elbow" class="elbow"/>
    <position name="l_wrist_prosup" joint="l_wrist_prosup" class="wrist"/>
    <position name="l_wrist_pitch" joint="l_wrist_pitch" class="wrist"/>
    <position name="l_wrist_yaw" joint="l_wrist_yaw" class="wrist"/>
    <position name="r_shoulder_pitch" joint="r_shoulder_pitch" class="shoulder"/>
    <position name="r_shoulder_roll" joint="r_shoulder_roll" class="shoulder"/>
    <position name="r_shoulder_yaw" joint="r_shoulder_yaw" class="shoulder"/>
    <position name="r_elbow" joint="r_elbow" class="elbow"/>
    <position name="r_wrist_prosup" joint="r_wrist_prosup" class="wrist"/>
    <position name="r_wrist_pitch" joint="r_wrist_pitch" class="wrist"/>
    <position name="r_wrist_yaw" joint="r_wrist_yaw" class="wrist"/>
    <position name="l_hip_pitch" joint="l_hip_pitch" class="hip_pitch"/>
    <position name="l_hip_roll" joint="l_hip_roll" class="leg"/>
    <position name="l_hip_yaw" joint="l_hip_yaw" class="leg"/>
    <position name="l_knee" joint="l_knee" class="leg"/>
    <position name="l_ankle_pitch" joint="l_ankle_pitch" class="leg"/>
    <position name="l_ankle_roll" joint="l_ankle_roll" class="leg"/>
    <position name="r_hip_pitch" joint="r_hip_pitch" class="hip_pitch"/>
    <position name="r_hip_roll" joint="r_hip_roll" class="leg"/>
    <position name="r_hip_yaw" joint="r_hip_yaw" class="leg"/>
    <position name="r_knee" joint="r_knee" class="leg"/>
    <position name="r_ankle_pitch" joint="r_ankle_pitch" class="leg"/>
    <position name="r_ankle_roll" joint="r_ankle_roll" class="leg"/>
  </actuator>

  <!-- home: standing on both feet (flat, touching the floor), knees slightly bent (hip 10, knee -20,
       ankle -10 deg), arms forward (shoulder pitch -30, roll 25, elbow 50 deg), torso and head upright.
       qpos: root position (m) and orientation (w x y z), then the 32 joints in the paper's order (rad);
       ctrl: the same 32 angles as position targets. The root height puts the bottom of both foot boxes at z = 0. -->
  <keyframe>
    <key name="home"
         qpos="0 0 0.6232913725603104 1 0 0 0
               0 0 0
               0 0 0
               -0.5235987755982988 0.4363323129985824 0 0.8726646259971648 0 0 0
               -0.5235987755982988 0.4363323129985824 0 0.8726646259971648 0 0 0
               0.17453292519943295 0 0 -0.3490658503988659 -0.17453292519943295 0
               0.17453292519943295 0 0 -0.3490658503988659 -0.17453292519943295 0"
         ctrl="0 0 0
               0 0 0
               -0.5235987755982988 0.4363323129985824 0 0.8726646259971648 0 0 0
               -0.5235987755982988 0.4363323129985824 0 0.8726646259971648 0 0 0
               0.17453292519943295 0 0 -0.3490658503988659 -0.17453292519943295 0
               0.17453292519943295 0 0 -0.3490658503988659 -0.17453292519943295 0"/>
  </keyframe>
</mujoco>
