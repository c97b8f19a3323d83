# Table S4, without obstacle: the umbrella. World frame of Tables S2-S4 [m].
name: s4_no_obstacle
object: [0.85, 0.40]
target: [0.86, 0.50]
rack: [umbrella, mug, bottle]
seed: 21
