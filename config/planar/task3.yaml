# Task 3 (paper Sec. 4.5): from (0.5, 0) into a channel 0.096 m wide to the target (0.65, 0).
# The walls are segments [x0, y0, x1, y1]; the channel opens at x = 0.55.
name: task3
object: {position: [0.5, 0.0], radius: 0.04}
target: [0.65, 0.0]
channel:
  walls:
    - [0.55, 0.048, 0.85, 0.048]
    - [0.55, -0.048, 0.85, -0.048]
