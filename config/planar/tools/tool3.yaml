# Tool 3: a T-shaped tool, stem 0.28 m, cross-bar 0.22 m, 0.04 m wide (S5: 55 push, 7 grasp).
name: tool3
outline:
  - [0.0, -0.02]
  - [0.28, -0.02]
  - [0.28, -0.11]
  - [0.32, -0.11]
  - [0.32, 0.11]
  - [0.28, 0.11]
  - [0.28, 0.02]
  - [0.0, 0.02]
