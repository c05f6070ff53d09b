# The held-out gauntlets: 24 layouts of the gauntlet family, each with every parameter drawn
# uniformly within the family's range, and 5 fixed evaluation starts per layout (120 in all).
# The hierarchy's held-out success is over these starts (pipeline/hierarchy).
name: gauntlet
families: [gauntlet]
count: 24          # layouts
starts: 5          # evaluation starts per layout
seed: 20061        # of the layouts, their parameters and their starts
params: sampled
attempts: 50
