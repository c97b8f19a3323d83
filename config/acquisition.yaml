# Functionality acquisition (paper Sec. 4.1, eqs. 1-6). Loaded by toolcog.functionality.config;
# an unknown key is an error. Metres, seconds, radians.
version: 1

robot: olivia
limb_frame: panda_hand          # reference frame O_B of the limb voxels
voxel_size: 0.005               # edge of the cubic voxels of B, O and C [m]
contact_margin: 0.0015          # a limb voxel is in contact when its surface point is this close to the object [m]

# Contracting spheres, eq. 4: r_N = max(theta - gamma * n_C, r_min), n_C = accumulated
# contact count (limb voxels in contact, summed over the 100 Hz samples of the successful
# trials so far). A task may override these under tasks.<task>.spheres: a trial gives about
# 3000 counts in a side push or pull, 4600 in a palm push and 7600 in a lift, so gamma is set
# per task for r_N to reach r_min after about 30 successful trials.
spheres:
  theta: 0.25                   # [m]; larger than the hand, so trial 1 keeps the whole limb
  gamma: 2.6e-6                 # [m per contact count]
  r_min: 0.008                  # [m]

trials: 60                      # trials per task (paper: 60)
snapshots: [1, 10, 20, 40]      # successful-trial counts pictured (Fig. 2) and kept in the template
perturbation: 0.02              # object start: uniform in +-this around the nominal position, x and y [m]
nominal_object: [0.75, -0.2]    # nominal object position on the table, world x, y [m]
lift_height: 1.0                # height of the hand's flat surface when a lift starts [m]
table_z: 0.72                   # table-top height [m]

objects:
  shapes: [box, cylinder]       # cubes and upright cylinders (paper: cylindrical and cubic)
  min_size: 0.02                # a cube's side, a cylinder's diameter and height: uniform in [min, max] [m]
  max_size: 0.08
  density: 400.0                # [kg/m^3]

physics:
  timestep: 0.002               # [s]
  contact_rate: 100.0           # contact samples per second [Hz] (paper: 100 Hz); 1/(rate*timestep) must be whole
  contact_distance: 0.001       # PhysX contact points closer than this count as touching [m]
  friction: 0.5
  solver_iterations: 10

motion:
  speed: 0.15                   # mean speed of the touching frame [m/s]
  approach_clearance: 0.02      # start gap between the touching surface and the object [m]
  table_clearance: 0.003        # the hand's lowest point stays this far above the table [m]
  settle: 0.2                   # still time after the move [s]
  lift_hold: 0.3                # still time before a lift, for the object to settle [s]

# distance: how far the object must move [m]; tolerance: a trial succeeds when the object's
# displacement is within this distance of distance * direction [m] and it did not tip over
# by more than max_tilt [rad]. finger_opening: each finger [m] (0 closed, 0.04 open).
tasks:
  push-forward:  {touch_frame: palm,      distance: 0.10, tolerance: 0.02, max_tilt: 0.35, finger_opening: 0.04,
                  spheres: {theta: 0.25, gamma: 1.75e-6, r_min: 0.008}}
  push-sideways: {touch_frame: palm_side, distance: 0.10, tolerance: 0.02, max_tilt: 0.35, finger_opening: 0.0}
  # pull-back hooks the object: the hand's underside pulls it while the closed fingers' outer
  # face runs along its side (object_side_y: the object's near side 0.2 mm off that wall,
  # 1 cm along -y of palm_hook); objects of 4-8 cm, so that they reach the underside's face
  # above the hand's rounded lower edge
  pull-back:     {touch_frame: palm_hook, distance: 0.10, tolerance: 0.02, max_tilt: 0.35, finger_opening: 0.0,
                  object_side_y: -0.0098,
                  objects: {shapes: [box, cylinder], min_size: 0.04, max_size: 0.08, density: 400.0}}
  lift:          {touch_frame: hand_flat, distance: 0.10, tolerance: 0.02, max_tilt: 0.35, finger_opening: 0.0,
                  spheres: {theta: 0.25, gamma: 1.05e-6, r_min: 0.008}}
