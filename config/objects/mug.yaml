# Distractor: a mug with a looped handle; metres.
params:
  radius: 0.04
  height: 0.095
  wall_thickness: 0.005
  handle_bend_radius: 0.03
  handle_tube_radius: 0.007
