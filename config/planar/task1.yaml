# Task 1 (paper Sec. 4.5): push the object from (0.8, -0.2) to the target (0.5, 0). Metres.
name: task1
object: {position: [0.8, -0.2], radius: 0.04}
target: [0.5, 0.0]
