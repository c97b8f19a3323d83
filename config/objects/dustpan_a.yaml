# Dustpan with a short horizontal handle; metres.
params:
  floor_depth: 0.22
  floor_width: 0.24
  floor_thickness: 0.004
  wall_thickness: 0.004
  back_height: 0.07
  side_height: 0.035
  handle_length: 0.14
  handle_radius: 0.012
