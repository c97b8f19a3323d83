# Walking cane: round shaft with a J-shaped crook; metres.
params:
  shaft_length: 0.70
  shaft_radius: 0.013
  handle_bend_radius: 0.05
  handle_tip: 0.05
