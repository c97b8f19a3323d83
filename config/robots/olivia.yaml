# olivia: pedestal, 3-DoF torso and one Franka Panda arm with its gripper (robots/olivia).
# World frame: origin on the floor under olivia's base, x towards the table, y left, z up.
# Metres, radians, seconds. Read by toolcog.kinematics.robot_config.load_robot_config.
name: olivia
urdf: ../../robots/olivia/olivia.urdf          # relative to this file, or package://...
srdf: ../../robots/olivia/olivia.srdf
base_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}

# The paper appends the torso to the arm chain (Sec. 4.6): 3 torso + 7 arm joints.
planning_joints:
  - torso_lift_joint
  - torso_yaw_joint
  - torso_pitch_joint
  - panda_joint1
  - panda_joint2
  - panda_joint3
  - panda_joint4
  - panda_joint5
  - panda_joint6
  - panda_joint7

frames:
  end_effector: panda_hand     # the hand's flange frame
  tcp: tcp                     # between the finger pads, z along the approach
  palm: palm                   # the open palm's flat facet, z its outward normal

gripper:
  joints: [panda_finger_joint1, panda_finger_joint2]
  open_width: 0.08             # between the finger pads [m]
  closed_width: 0.0
  joint_per_width: 0.5         # each finger moves half the opening
  force: 70.0                  # [N] (Franka Hand: 70 N continuous)

limits:
  # velocity: from the URDF (torso 0.2 m/s, 1.0 and 0.8 rad/s; arm 2.175 / 2.61 rad/s)
  acceleration:                # [m/s^2 or rad/s^2]; the arm's are a third of Franka's
    torso_lift_joint: 0.5
    torso_yaw_joint: 1.5
    torso_pitch_joint: 1.0
    panda_joint1: 5.0
    panda_joint2: 2.5
    panda_joint3: 3.3
    panda_joint4: 4.2
    panda_joint5: 5.0
    panda_joint6: 6.7
    panda_joint7: 6.7
  jerk:                        # [m/s^3 or rad/s^3]
    torso_lift_joint: 5.0
    torso_yaw_joint: 15.0
    torso_pitch_joint: 10.0
    panda_joint1: 50.0
    panda_joint2: 25.0
    panda_joint3: 33.0
    panda_joint4: 42.0
    panda_joint5: 50.0
    panda_joint6: 67.0
    panda_joint7: 67.0

# olivia.srdf's "home" state but for panda_joint1 and 2 (0 and -0.785 there): there the
# shoulder (panda_link2) is 1.5 mm inside the head's box; here it clears it by 2.7 cm
# (convex hulls), more than the planner's 1 cm margin.
home:
  torso_lift_joint: 0.1
  torso_yaw_joint: 0.0
  torso_pitch_joint: 0.0
  panda_joint1: -0.2
  panda_joint2: 0.0
  panda_joint3: 0.0
  panda_joint4: -2.35619
  panda_joint5: 0.0
  panda_joint6: 1.5707
  panda_joint7: 0.785398

cameras:
  head: head_camera
