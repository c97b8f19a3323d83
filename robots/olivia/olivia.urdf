<?xml version="1.0"?>
<!--
  olivia: our stand-in for the Olivia III robot of the paper (Sec. 4.6).

  A pedestal with a 3-DoF torso (lift along z, waist yaw about z, waist pitch about y) that
  carries one 7-DoF Franka Panda arm with its parallel gripper (kinematics, inertias and
  meshes from the example-robot-data package: meshes are referenced, not copied), and a
  fixed head with an RGBD camera.

  World frame = base_link: origin on the floor under the robot, x towards the table,
  y to the robot's left, z up. Metres, radians, kilograms.

  Joint order (Pinocchio and SAPIEN alike, 12 DoF):
    torso_lift_joint, torso_yaw_joint, torso_pitch_joint, panda_joint1..7,
    panda_finger_joint1, panda_finger_joint2 (two independent prismatic joints; command
    both to the same opening, 0 = closed, 0.04 = open).

  Named frames (fixed links):
    head_camera  camera body frame, SAPIEN convention: x forward (view axis), y left, z up.
    tcp          grasp frame (tool centre point) between the finger pads, z along the
                 approach, y along the finger motion (the Panda's panda_hand_tcp).
    palm         on the flat facet of the hand's broad +x side (the "open palm"; the
                 facet leans 14 deg towards the fingers): z = its outward normal,
                 x = the hand's -y (finger-opening) axis, y = along the facet, away from
                 the fingers.
    palm_side    centre of the hand's narrow +y end face (the side of the palm, beyond
                 the left finger): z = outward normal, x = the hand's -x (thickness)
                 axis, y = the hand's z (along the fingers).
    hand_flat    on the flat facet of the hand's broad -x side, the surface that faces up
                 when the hand carries an object: z = its outward normal, x = along the
                 facet towards the fingers.
    palm_hook    on the hand's underside (the face the fingers stand on), 1 cm beside the
                 closed left finger's outer face: the floor of the hooking corner that
                 underside and finger make (a bay round an object's back when pulling):
                 z = the underside's outward normal (the hand's z), x, y = the hand's x, y
                 (the finger's wall lies 1 cm along -y).
  Each touching frame has z along the outward normal of its surface, so a task controller
  moves an object along +z of the frame that touches it; the controllers turn x up (for a
  push) or forward (for a lift), which keeps the fingers pointing away from the arm.

  Collision geometry: primitives for the torso and head; the Panda's STL meshes (convex
  hulls in SAPIEN) and its finger boxes. Within the limits the arm's base stays above a
  0.72 m table top (lift down).

  Proportions and torso limits are chosen so that the bare hand reaches only the near part
  of the table and the tool-use task needs a tool (docs/deviations.md, "Scenes and the
  bare-hand check"): the torso box is 0.35 m tall (its top below the shoulder); the arm is
  mounted 0.15 m above the waist pitch axis, 0.26 m to the right, turned 0.2 rad outwards;
  the torso turns only to the right (yaw -1.6..0 rad, towards the rack) and leans back but
  not forward (pitch -0.2..0 rad).
-->
<robot name="olivia">
  <link name="base_link">
    <visual><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.18" length="0.5"/></geometry></visual>
    <collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.18" length="0.5"/></geometry></collision>
    <inertial><origin xyz="0 0 0.25"/><mass value="30"/><inertia ixx="0.87" ixy="0" ixz="0" iyy="0.87" iyz="0" izz="0.49"/></inertial>
  </link>

  <link name="torso_lift_link">
    <visual><origin xyz="0 0 -0.1"/><geometry><cylinder radius="0.12" length="0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1"/><geometry><cylinder radius="0.12" length="0.2"/></geometry></collision>
    <inertial><origin xyz="0 0 -0.1"/><mass value="5"/><inertia ixx="0.035" ixy="0" ixz="0" iyy="0.035" iyz="0" izz="0.036"/></inertial>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="0 0 0.50" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.3" effort="1000" velocity="0.2"/>
  </joint>

  <link name="torso_yaw_link">
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.14" length="0.1"/></geometry></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.14" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0.05"/><mass value="4"/><inertia ixx="0.023" ixy="0" ixz="0" iyy="0.023" iyz="0" izz="0.039"/></inertial>
  </link>
  <joint name="torso_yaw_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="torso_yaw_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="0.0" effort="300" velocity="1.0"/>
  </joint>

  <link name="torso_link">
    <visual><origin xyz="0 0 0.195"/><geometry><box size="0.24 0.36 0.35"/></geometry></visual>
    <collision><origin xyz="0 0 0.195"/><geometry><box size="0.24 0.36 0.35"/></geometry></collision>
    <inertial><origin xyz="0 0 0.195"/><mass value="15"/><inertia ixx="0.47" ixy="0" ixz="0" iyy="0.38" iyz="0" izz="0.23"/></inertial>
  </link>
  <joint name="torso_pitch_joint" type="revolute">
    <parent link="torso_yaw_link"/>
    <child link="torso_link"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="0.0" effort="500" velocity="0.8"/>
  </joint>

  <link name="head_link">
    <visual><geometry><box size="0.16 0.2 0.16"/></geometry></visual>
    <collision><geometry><box size="0.16 0.2 0.16"/></geometry></collision>
    <inertial><mass value="1.5"/><inertia ixx="0.008" ixy="0" ixz="0" iyy="0.0064" iyz="0" izz="0.008"/></inertial>
  </link>
  <joint name="head_joint" type="fixed">
    <parent link="torso_link"/>
    <child link="head_link"/>
    <origin xyz="0 0 0.62" rpy="0 0 0"/>
  </joint>

  <!-- RGBD camera, looking forward and down at the table -->
  <link name="head_camera"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_link"/>
    <child link="head_camera"/>
    <origin xyz="0.085 0 0.02" rpy="0 0.75 0"/>
  </joint>

  <!-- the arm is mounted low on the torso's right front corner, clear of its side -->
  <joint name="arm_mount_joint" type="fixed">
    <parent link="torso_link"/>
    <child link="panda_link0"/>
    <origin xyz="0.089 -0.263 0.15" rpy="0 0 -0.2"/>
  </joint>

    <link name="panda_link0">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link0.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link0.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="-0.041018 -0.00014 0.049974"/>
            <mass value="0.629769"/>
            <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
        </inertial>
    </link>
    <link name="panda_link1">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link1.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link1.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="0.003875 0.002081 -0.04762"/>
            <mass value="4.970684"/>
            <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
        </inertial>
    </link>
    <joint name="panda_joint1" type="revolute">
        <origin rpy="0 0 0" xyz="0 0 0.333"/>
        <parent link="panda_link0"/>
        <child link="panda_link1"/>
        <axis xyz="0 0 1"/>
        <limit effort="87.0" lower="-2.8973" upper="2.8973" velocity="2.175"/>
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16"/>
    </joint>
    <link name="panda_link2">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link2.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link2.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="-0.003141 -0.02872  0.003495"/>
            <mass value="0.646926"/>
            <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
        </inertial>
    </link>
    <joint name="panda_joint2" type="revolute">
        <origin rpy="-1.5707963267948966 0 0" xyz="0 0 0"/>
        <parent link="panda_link1"/>
        <child link="panda_link2"/>
        <axis xyz="0 0 1"/>
        <limit effort="87.0" lower="-1.7628" upper="1.7628" velocity="2.175"/>
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16"/>
    </joint>
    <link name="panda_link3">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link3.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link3.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="2.7518e-02 3.9252e-02 -6.6502e-02"/>
            <mass value="3.228604"/>
            <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
        </inertial>
    </link>
    <joint name="panda_joint3" type="revolute">
        <origin rpy="1.5707963267948966 0 0" xyz="0 -0.316 0"/>
        <parent link="panda_link2"/>
        <child link="panda_link3"/>
        <axis xyz="0 0 1"/>
        <limit effort="87.0" lower="-2.8973" upper="2.8973" velocity="2.175"/>
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16"/>
    </joint>
    <link name="panda_link4">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link4.dae"/>
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link4.stl"/>
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="-5.317e-02 1.04419e-01 2.7454e-02"/>
            <mass value="3.587895"/>
            <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
        </inertial>
    </link>
    <joint name="panda_joint4" type="revolute">
        <origin rpy="1.5707963267948966 0 0" xyz="0.0825 0 0"/>
        <parent link="panda_link3"/>
        <child link="panda_link4"/>
        <axis xyz="0 0 1"/>
        <limit effort="87.0" lower="-3.0718" upper="-0.0698" velocity="2.175"/>
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16"/>
    </joint>
    <link name="panda_link5">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link5.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link5.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="-1.1953e-02 4.1065e-02 -3.8437e-02"/>
            <mass value="1.225946"/>
            <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
        </inertial>
    </link>
    <joint name="panda_joint5" type="revolute">
        <origin rpy="-1.5707963267948966 0 0" xyz="-0.0825 0.384 0"/>
        <parent link="panda_link4"/>
        <child link="panda_link5"/>
        <axis xyz="0 0 1"/>
        <limit effort="12.0" lower="-2.8973" upper="2.8973" velocity="2.61"/>
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16"/>
    </joint>
    <link name="panda_link6">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link6.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link6.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="6.0149e-02 -1.4117e-02 -1.0517e-02"/>
            <mass value="1.666555"/>
            <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
        </inertial>
    </link>
    <joint name="panda_joint6" type="revolute">
        <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
        <parent link="panda_link5"/>
        <child link="panda_link6"/>
        <axis xyz="0 0 1"/>
        <limit effort="12.0" lower="-0.0175" upper="3.7525" velocity="2.61"/>
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16"/>
    </joint>
    <link name="panda_link7">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link7.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link7.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="1.0517e-02 -4.252e-03 6.1597e-02"/>
            <mass value="0.735522"/>
            <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
        </inertial>
    </link>
    <joint name="panda_joint7" type="revolute">
        <origin rpy="1.5707963267948966 0 0" xyz="0.088 0 0"/>
        <parent link="panda_link6"/>
        <child link="panda_link7"/>
        <axis xyz="0 0 1"/>
        <limit effort="12.0" lower="-2.8973" upper="2.8973" velocity="2.61"/>
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16"/>
    </joint>
    <link name="panda_link8">
        <inertial>
          <mass value="0.001"/>
          <origin rpy="0 0 0" xyz="0 0 0"/>
          <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
        </inertial>
    </link>
    <joint name="panda_joint8" type="fixed">
        <origin rpy="0 0 0" xyz="0 0 0.107"/>
        <parent link="panda_link7"/>
        <child link="panda_link8"/>
    </joint>
    <joint name="panda_hand_joint" type="fixed">
        <parent link="panda_link8"/>
        <child link="panda_hand"/>
        <origin rpy="0 0 -0.7853981633974483" xyz="0 0 0"/>
    </joint>
    <link name="panda_hand">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/hand.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/hand.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="-0.01 0 0.03"/>
            <mass value="0.73"/>
            <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
        </inertial>
    </link>
    <link name="panda_leftfinger">
        <visual>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/finger.dae" />
            </geometry>
        </visual>
        <!-- screw mount -->
        <collision>
            <origin rpy="0 0 0" xyz="0 18.5e-3 11e-3"/>
            <geometry>
                <box size="22e-3 15e-3 20e-3"/>
            </geometry>
        </collision>
        <!-- cartriage sledge -->
        <collision>
            <origin rpy="0 0 0" xyz="0 6.8e-3 2.2e-3"/>
            <geometry>
                <box size="22e-3 8.8e-3 3.8e-3"/>
            </geometry>
        </collision>
        <!-- diagonal finger -->
        <collision>
            <origin rpy="0.5235987755982988 0 0" xyz="0 15.9e-3 28.35e-3"/>
            <geometry>
                <box size="17.5e-3 7e-3 23.5e-3"/>
            </geometry>
        </collision>
        <!-- rubber tip with which to grasp -->
        <collision>
            <origin rpy="0 0 0" xyz="0 7.58e-3 45.25e-3"/>
            <geometry>
                <box size="17.5e-3 15.2e-3 18.5e-3"/>
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="0 0 0"/>
            <mass value="0.015"/>
            <inertia ixx="2.3749999999999997e-06" ixy="0" ixz="0" iyy="2.3749999999999997e-06" iyz="0" izz="7.5e-07"/>
        </inertial>
    </link>
    <link name="panda_rightfinger">
        <visual>
            <origin rpy="0 0 3.141592653589793" xyz="0 0 0"/>
            <geometry>
                <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/finger.dae" />
            </geometry>
        </visual>
        <!-- screw mount -->
        <collision>
            <origin rpy="0 0 0" xyz="0 -18.5e-3 11e-3"/>
            <geometry>
                <box size="22e-3 15e-3 20e-3"/>
            </geometry>
        </collision>
        <!-- cartriage sledge -->
        <collision>
            <origin rpy="0 0 0" xyz="0 -6.8e-3 2.2e-3"/>
            <geometry>
                <box size="22e-3 8.8e-3 3.8e-3"/>
            </geometry>
        </collision>
        <!-- diagonal finger -->
        <collision>
            <origin rpy="-0.5235987755982988 0 0" xyz="0 -15.9e-3 28.35e-3"/>
            <geometry>
                <box size="17.5e-3 7e-3 23.5e-3"/>
            </geometry>
        </collision>
        <!-- rubber tip with which to grasp -->
        <collision>
            <origin rpy="0 0 0" xyz="0 -7.58e-3 45.25e-3"/>
            <geometry>
                <box size="17.5e-3 15.2e-3 18.5e-3"/>
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="0 0 0"/>
            <mass value="0.015"/>
            <inertia ixx="2.3749999999999997e-06" ixy="0" ixz="0" iyy="2.3749999999999997e-06" iyz="0" izz="7.5e-07"/>
        </inertial>
    </link>
    <joint name="panda_finger_joint1" type="prismatic">
        <parent link="panda_hand"/>
        <child link="panda_leftfinger"/>
        <origin rpy="0 0 0" xyz="0 0 0.0584"/>
        <axis xyz="0 1 0"/>
        <limit effort="100" lower="0.0" upper="0.04" velocity="0.2"/>
        <dynamics damping="0.3"/>
    </joint>
    <joint name="panda_finger_joint2" type="prismatic">
        <parent link="panda_hand"/>
        <child link="panda_rightfinger"/>
        <origin rpy="0 0 0" xyz="0 0 0.0584"/>
        <axis xyz="0 -1 0"/>
        <limit effort="100" lower="0.0" upper="0.04" velocity="0.2"/>
        <!-- independent of panda_finger_joint1 (no mimic): same joint set in Pinocchio and SAPIEN -->
        <dynamics damping="0.3"/>
    </joint>

  <!-- grasp frame (TCP) -->
  <link name="tcp"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <!-- open palm: the flat facet of the hand's broad +x side -->
  <link name="palm"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="palm_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="palm"/>
    <origin xyz="0.02445 0 0.03526" rpy="-1.329456 0 -1.5707963267948966"/>
  </joint>
  <!-- side of the palm: the hand's narrow +y end face -->
  <link name="palm_side"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="palm_side_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="palm_side"/>
    <origin xyz="0 0.1004 0.0396" rpy="1.5707963267948966 0 3.141592653589793"/>
  </joint>
  <!-- flat surface of the hand: the flat facet of its broad -x side -->
  <link name="hand_flat"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="hand_flat_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="hand_flat"/>
    <origin xyz="-0.02388 0 0.03511" rpy="0 -1.309807 0"/>
  </joint>
  <!-- hooking corner: the hand's underside beside the closed left finger -->
  <link name="palm_hook"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="palm_hook_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="palm_hook"/>
    <origin xyz="0 0.036 0.066" rpy="0 0 0"/>
  </joint>
</robot>
