# Table S2, trial 3: L-shaped tool, no obstacle. World frame of Tables S2-S4 [m].
name: s2_trial3
object: [0.90, -0.16]
target: [0.76, -0.15]
rack: [l_tool, umbrella, mug, bottle]
seed: 3
