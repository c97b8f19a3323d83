# Distractor: a closed box; metres.
params:
  length: 0.09
  width: 0.07
  height: 0.06
