# A tiny suite for tests and smoke runs: 2 layouts per family, 4 starts each.
name: smoke
families: [obstacles, wall_hole, corridor, obstacles_wall]
count: 2
starts: 4
seed: 7
params: sampled
attempts: 50
