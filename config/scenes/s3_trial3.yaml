# Table S3, trial 3: L-shaped tool, one obstacle. World frame of Tables S2-S4 [m].
name: s3_trial3
object: [0.63, -0.07]
target: [1.03, 0.20]
obstacles: [[0.82, 0.03]]
rack: [l_tool, umbrella, mug, bottle]
seed: 13
