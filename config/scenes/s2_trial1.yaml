# Table S2, trial 1: L-shaped tool, no obstacle. World frame of Tables S2-S4 [m].
name: s2_trial1
object: [0.89, 0.16]
target: [0.94, -0.09]
rack: [l_tool, umbrella, mug, bottle]
seed: 1
