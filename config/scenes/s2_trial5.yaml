# Table S2, trial 5: L-shaped tool, no obstacle. World frame of Tables S2-S4 [m].
name: s2_trial5
object: [0.94, -0.21]
target: [1.02, 0.02]
rack: [l_tool, umbrella, mug, bottle]
seed: 5
