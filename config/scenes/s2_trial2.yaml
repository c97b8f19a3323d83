# Table S2, trial 2: L-shaped tool, no obstacle. World frame of Tables S2-S4 [m].
name: s2_trial2
object: [0.75, -0.47]
target: [0.90, -0.33]
rack: [l_tool, umbrella, mug, bottle]
seed: 2
