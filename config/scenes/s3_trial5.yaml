# Table S3, trial 5: L-shaped tool, one obstacle. World frame of Tables S2-S4 [m].
name: s3_trial5
object: [0.92, -0.07]
target: [0.95, 0.26]
obstacles: [[0.92, 0.09]]
rack: [l_tool, umbrella, mug, bottle]
seed: 15
