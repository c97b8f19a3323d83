# Table S3, trial 2: L-shaped tool, one obstacle. World frame of Tables S2-S4 [m].
name: s3_trial2
object: [0.99, 0.19]
target: [0.68, -0.08]
obstacles: [[0.79, -0.01]]
rack: [l_tool, umbrella, mug, bottle]
seed: 12
