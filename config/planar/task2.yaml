# Task 2 (paper Sec. 4.5): from (0.6, -0.4) to (0.5, 0) around an obstacle of diameter 0.1 m
# placed on the straight path (the paper does not give its position: we use the midpoint).
name: task2
object: {position: [0.6, -0.4], radius: 0.04}
target: [0.5, 0.0]
obstacles:
  - {position: [0.55, -0.2], radius: 0.05}
