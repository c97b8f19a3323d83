# Table S2, trial 4: L-shaped tool, no obstacle. World frame of Tables S2-S4 [m].
name: s2_trial4
object: [0.73, -0.17]
target: [0.97, -0.28]
rack: [l_tool, umbrella, mug, bottle]
seed: 4
