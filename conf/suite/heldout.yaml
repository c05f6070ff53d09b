# The held-out suite: 20 layouts from each family, each with every parameter drawn
# uniformly within the family's range, and 10 fixed evaluation starts per layout.
# A policy's suite score is its success rate over these 800 starts (pipeline/design/scoring.py).
# Layouts and starts depend on `seed` alone (pipeline/design/suite.py).
name: heldout
families: [obstacles, wall_hole, corridor, obstacles_wall]
count: 20          # layouts per family
starts: 10         # evaluation starts per layout
seed: 20060        # of the layouts, their parameters and their starts
params: sampled    # sampled: each layout draws its parameters; default: the families' defaults
attempts: 50       # draws per layout before a family counts as unusable
