# L-shaped tool like the 3D-printed one (paper Sec. 4.6), lying flat; metres.
params:
  long_length: 0.40
  short_length: 0.12
  width: 0.03
  thickness: 0.025
