# Dustpan with a long handle pitched up by handle_pitch [rad]; metres.
params:
  floor_depth: 0.18
  floor_width: 0.21
  floor_thickness: 0.005
  wall_thickness: 0.004
  back_height: 0.10
  side_height: 0.03
  handle_length: 0.30
  handle_radius: 0.01
  handle_pitch: 0.5
