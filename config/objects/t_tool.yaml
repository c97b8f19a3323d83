# T-shaped tool: shaft and a crossbar at its far end; metres.
params:
  shaft_length: 0.35
  width: 0.03
  thickness: 0.025
  bar_length: 0.16
  bar_width: 0.03
