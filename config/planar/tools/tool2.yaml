# Tool 2: an L-shaped hook, handle 0.44 m, hook 0.24 m, 0.04 m wide (S5: 68 push, 12 grasp).
name: tool2
outline: [[0.0, 0.0], [0.44, 0.0], [0.44, 0.24], [0.40, 0.24], [0.40, 0.04], [0.0, 0.04]]
