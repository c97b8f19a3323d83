# Table S3, trial 4: L-shaped tool, one obstacle. World frame of Tables S2-S4 [m].
name: s3_trial4
object: [0.68, -0.07]
target: [1.01, 0.19]
obstacles: [[0.83, 0.09]]
rack: [l_tool, umbrella, mug, bottle]
seed: 14
