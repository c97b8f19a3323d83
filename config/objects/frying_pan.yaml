# Frying pan: flat bottom, low wall, flat handle; metres.
params:
  radius: 0.11
  bottom_thickness: 0.005
  wall_height: 0.04
  wall_thickness: 0.004
  handle_length: 0.20
  handle_width: 0.025
  handle_thickness: 0.012
