# Table S4, with obstacle: the umbrella. World frame of Tables S2-S4 [m].
name: s4_obstacle
object: [0.55, 0.40]
target: [0.60, 0.25]
obstacles: [[0.79, 0.35]]
rack: [umbrella, mug, bottle]
seed: 22
