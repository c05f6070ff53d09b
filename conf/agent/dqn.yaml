# Neural Q-learning (DQN, TorchRL), one setting for every arena (pipeline/agents/dqn/).
# Observation: the 11 raw sensor values scaled to about [-1, 1] (ObsTransform in
# pipeline/arena/torchrl_env.py); actions: the robot's 3 discrete actions.
defaults:
  - /agent_dqn_schema@_here_             # pipeline/runtime/schema.py
  - _self_

name: dqn
total_steps: 300000        # env frames (robot-steps) over all copies and workers
gamma: 0.98                # as the tabular agent
torch_threads: 1           # torch intra-op threads of the learner (tiny net; cores are shared)
network:                   # torchrl.modules.MLP: 11 -> hidden -> n_actions
  hidden: [128, 128]
buffer:                    # torchrl ReplayBuffer(LazyTensorStorage), uniform sampling
  size: 400000             # transitions kept (more than the whole default run)
  batch_size: 256
  warmup_frames: 10000     # no gradient step before this many frames are stored
loss:                      # torchrl DQNLoss(delay_value=True, double_dqn=...)
  double_dqn: true
  loss_function: smooth_l1
  reward_scale: 0.01       # the loss sees reward * reward_scale (+100 -> 1); metrics use eq. 1 as is
  target_tau: 0.005        # SoftUpdate of the target net after every gradient step
  n_steps: 3               # n-step returns (torchrl MultiStep in the collector); 1: one-step TD
optim:                     # Adam
  lr: 0.001
  max_grad_norm: 10.0
collector:                 # torchrl Collector over the batched env (K = arena.copies)
  ticks_per_batch: 16      # one batch = ticks_per_batch x K frames per worker
  frames_per_grad_step: 16 # one gradient step per this many collected frames
  epsilon_start: 1.0       # EGreedyModule, annealed linearly ...
  epsilon_end: 0.05
  epsilon_frames: 150000   # ... over this many frames, then constant
checkpoint:
  every_steps: 100000      # train: checkpoint.pt in <out_dir>.checkpoint/ (atomic); resume=true continues from it
  replay: true             # include the replay buffer contents (else it restarts empty)
log_every_steps: 20000     # one learning-curve point per this many frames
progress_every_s: 15       # progress line on the console at most this often
# Policy selection (as the tabular agent): every select_every_steps the greedy policy runs
# from select_episodes fixed validation starts (from the training seed); the best net is kept.
select_every_steps: 50000
select_episodes: 100
