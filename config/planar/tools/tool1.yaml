# Tool 1: a short L, handle 0.26 m, hook 0.14 m, 0.04 m wide (S5: 40 push, 6 grasp candidates).
name: tool1
outline: [[0.0, 0.0], [0.26, 0.0], [0.26, 0.14], [0.22, 0.14], [0.22, 0.04], [0.0, 0.04]]
