# A second held-out suite like heldout (20 layouts per family, 10 starts each) from another
# seed: a layout designed on heldout (python -m pipeline.stages.design -m suite=heldout) is
# judged here on layouts the search never scored it on
# (python -m pipeline.stages.design_report SWEEP_DIR --suite unseen --seeds 1 2 3).
name: unseen
families: [obstacles, wall_hole, corridor, obstacles_wall]
count: 20
starts: 10
seed: 20061
params: sampled
attempts: 50
