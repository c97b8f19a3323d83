# Rake: round handle, a head across it and forward tines; metres.
params:
  handle_length: 0.50
  handle_radius: 0.012
  head_depth: 0.025
  head_width: 0.20
  head_height: 0.03
  tine_length: 0.04
  tine_width: 0.008
  tine_count: 7
