# The plain fixed-base Franka Panda of example-robot-data (no torso), standing on a
# pedestal at the near edge of the table, where olivia would stand, so that it reaches a
# tool laid on the table in front of it and the table's work area (x 0.35-1.0 m).
# World frame: origin on the floor under olivia's base, x towards the table, y left, z up.
# Metres, radians, seconds. Read by toolcog.kinematics.robot_config.load_robot_config.
name: panda
urdf: package://example-robot-data/robots/panda_description/urdf/panda.urdf
srdf: package://example-robot-data/robots/panda_description/srdf/panda.srdf
base_pose: {xyz: [0.2, 0.0, 0.72], rpy: [0.0, 0.0, 0.0]}   # panda_link0 on the pedestal top
pedestal:
  size: [0.25, 0.25]           # box from the floor up to the base [m]

# The same hand frames as olivia's (robots/olivia/olivia.urdf), on the Panda's hand.
extra_frames:
  tcp: {parent: panda_hand, xyz: [0.0, 0.0, 0.1034]}
  palm: {parent: panda_hand, xyz: [0.02445, 0.0, 0.03526], rpy: [-1.329456, 0.0, -1.5707963267948966]}
  palm_side: {parent: panda_hand, xyz: [0.0, 0.1004, 0.0396], rpy: [1.5707963267948966, 0.0, 3.141592653589793]}
  hand_flat: {parent: panda_hand, xyz: [-0.02388, 0.0, 0.03511], rpy: [0.0, -1.309807, 0.0]}
  palm_hook: {parent: panda_hand, xyz: [0.0, 0.036, 0.066]}

planning_joints:
  - panda_joint1
  - panda_joint2
  - panda_joint3
  - panda_joint4
  - panda_joint5
  - panda_joint6
  - panda_joint7

frames:
  end_effector: panda_hand
  tcp: tcp
  palm: palm

gripper:
  joints: [panda_finger_joint1, panda_finger_joint2]
  open_width: 0.08
  closed_width: 0.0
  joint_per_width: 0.5
  force: 70.0

limits:
  # velocity: from the URDF (2.175 / 2.61 rad/s)
  acceleration:                # a third of Franka's documented limits [rad/s^2]
    panda_joint1: 5.0
    panda_joint2: 2.5
    panda_joint3: 3.3
    panda_joint4: 4.2
    panda_joint5: 5.0
    panda_joint6: 6.7
    panda_joint7: 6.7
  jerk:                        # [rad/s^3]
    panda_joint1: 50.0
    panda_joint2: 25.0
    panda_joint3: 33.0
    panda_joint4: 42.0
    panda_joint5: 50.0
    panda_joint6: 67.0
    panda_joint7: 67.0

home:                          # panda.srdf's "default" state
  panda_joint1: 0.0
  panda_joint2: -0.785398
  panda_joint3: 0.0
  panda_joint4: -2.35619
  panda_joint5: 0.0
  panda_joint6: 1.5707
  panda_joint7: 0.785398

cameras: {}                    # the Panda carries none; the world's cameras are fixed
