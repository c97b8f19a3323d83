# Closed umbrella: shaft, folded canopy and a J-shaped (curved) handle; metres.
params:
  shaft_length: 0.62
  shaft_radius: 0.011
  canopy_radius: 0.03
  canopy_start: 0.05
  canopy_length: 0.38
  handle_bend_radius: 0.045
  handle_radius: 0.014
  handle_tip: 0.03
