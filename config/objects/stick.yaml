# Straight round stick; metres.
params:
  length: 0.50
  radius: 0.016
