# Spatula lying flat: handle and a thin flat blade; metres.
params:
  handle_length: 0.20
  handle_width: 0.022
  handle_thickness: 0.012
  blade_length: 0.09
  blade_width: 0.07
  blade_thickness: 0.004
