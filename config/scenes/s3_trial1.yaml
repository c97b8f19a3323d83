# Table S3, trial 1: L-shaped tool, one obstacle. World frame of Tables S2-S4 [m].
name: s3_trial1
object: [0.78, 0.28]
target: [1.07, -0.03]
obstacles: [[0.94, 0.16]]
rack: [l_tool, umbrella, mug, bottle]
seed: 11
