# Distractor: a ball; metres.
params:
  radius: 0.045
