# Hockey stick lying on its side: shaft and an upright blade bent by blade_angle [rad]; metres.
params:
  shaft_length: 0.50
  shaft_width: 0.03
  shaft_height: 0.025
  blade_length: 0.14
  blade_thickness: 0.018
  blade_height: 0.05
  blade_angle: 1.05
