# Distractor: a bottle (body, shoulder, neck); metres.
params:
  radius: 0.035
  body_height: 0.15
  shoulder_height: 0.03
  neck_radius: 0.013
  neck_height: 0.05
