# Three gauntlets of the held-out suite's kind, 2 starts each: the smoke size of the
# hierarchy (conf/hierarchy.yaml), which runs every stage and learns nothing.
name: gauntlet-smoke
families: [gauntlet]
count: 3           # layouts
starts: 2          # evaluation starts per layout
seed: 20061        # of the layouts, their parameters and their starts
params: sampled
attempts: 50
